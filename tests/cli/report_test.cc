// `cellar report`, `render`'s outputs and rooms by name, run as a user runs them, on the box
// preset (one 4 x 4 x 3 m room, one point light) and the lshape preset (27 named rooms), traced
// and mapped by the real commands.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class ReportCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { tmp_ = new TempDir; }
  static void TearDownTestSuite() { delete tmp_; }
  // Both buildings, traced once by the first test that needs them (20,000 photons a light: the
  // figures compared are the same estimate twice, so their noise does not matter).
  static void Trace() {
    if (traced_) return;
    traced_ = true;
    for (const char* preset : {"box", "lshape"}) {
      const std::string db = tmp_->Sub(preset);
      ASSERT_EQ(Run(std::string("generate --preset ") + preset + " " + db).exit_code, 0);
      CommandResult r = Run("trace --photons-per-light 20000 " + db);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      r = Run("maps " + db);
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    ASSERT_EQ(Run("generate --preset box " + tmp_->Sub("untraced")).exit_code, 0);
  }
  static CommandResult Run(const std::string& args) { return RunCellar(tmp_->path(), args); }
  static std::string Box() { return tmp_->Sub("box"); }
  static std::string LShape() { return tmp_->Sub("lshape"); }
  static std::string Path(const std::string& name) { return tmp_->Sub(name); }

  static TempDir* tmp_;
  static bool traced_;
};

TempDir* ReportCliTest::tmp_ = nullptr;
bool ReportCliTest::traced_ = false;

// The report's figures are the probe's at the same points: the box's floor box divided into 8 x 8
// cells of 0.5 m is `probe --plane` over the same rectangle at 0.8 m with 8 x 8 points, in the
// same order, with the same options, so every point's estimate is the same number.
TEST_F(ReportCliTest, FiguresAreTheProbesAtTheSamePoints) {
  Trace();
  CommandResult r = Run("report " + Box() + " --format json --gather-rays 64");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json rep = json::parse(r.out);
  ASSERT_EQ(rep["rooms"].size(), 1u);
  const json& room = rep["rooms"][0];
  ASSERT_EQ(room["grid"], json::array({8, 8}));
  EXPECT_DOUBLE_EQ(room["floor_area_m2"].get<double>(), 16.0);
  const double x0 = room["floor_box_m"][0][0], y0 = room["floor_box_m"][0][1];
  const double x1 = room["floor_box_m"][1][0], y1 = room["floor_box_m"][1][1];
  const double z = room["work_plane_z_m"];
  std::ostringstream plane;
  plane.precision(17);
  plane << x0 << " " << y0 << " " << z << " " << (x1 - x0) << " 0 0 0 " << (y1 - y0) << " 0 8 8";
  r = Run("probe " + Box() + " --room 0 --json --gather-rays 64 --plane " + plane.str());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json probe = json::parse(r.out);
  ASSERT_EQ(probe["points"].size(), 64u);
  double sum = 0, lo = INFINITY, hi = -INFINITY;
  for (const json& p : probe["points"]) {
    ASSERT_EQ(p["indirect_from"], "gather");  // work-plane points are in free space
    const double lux = p["lux"];
    sum += lux;
    lo = std::min(lo, lux);
    hi = std::max(hi, lux);
  }
  EXPECT_EQ(room["points"], 64);
  EXPECT_DOUBLE_EQ(room["mean_lux"].get<double>(), sum / 64);
  EXPECT_DOUBLE_EQ(room["min_lux"].get<double>(), lo);
  EXPECT_DOUBLE_EQ(room["max_lux"].get<double>(), hi);
  EXPECT_DOUBLE_EQ(room["uniformity"].get<double>(), lo / (sum / 64));
  EXPECT_GT(lo, 0);
}

TEST_F(ReportCliTest, TextCsvAndPlans) {
  Trace();
  CommandResult r = Run("report " + Box() + " --gather-rays 16");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"0.80 m above", "0.50 m", "683", "Emin", "U0", "box"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << " in\n" << r.out;
  }
  r = Run("report " + LShape() + " --format csv --gather-rays 4 --spacing 1 --plan-dir " +
          Path("plans"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("room,name,storey,floor_area_m2,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 13) << line;
  }
  EXPECT_EQ(rows, 27);
  // One map per storey, each a PNG.
  for (const char* f : {"storey-0.png", "storey-1.png"}) {
    const std::string bytes = ReadFileBytes(Path("plans") + "/" + f);
    ASSERT_GE(bytes.size(), 8u) << f;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << f;
  }
}

TEST_F(ReportCliTest, RoomsByNameOrNumber) {
  Trace();
  // The same room by name, by a name in another case, and by number: the same figures.
  CommandResult by_name = Run("report " + LShape() +
                              " --room 'F0 library' --format csv "
                              "--gather-rays 4 --spacing 2");
  ASSERT_EQ(by_name.exit_code, 0) << by_name.err;
  CommandResult by_case = Run("report " + LShape() +
                              " --room 'f0 LIBRARY' --format csv "
                              "--gather-rays 4 --spacing 2");
  ASSERT_EQ(by_case.exit_code, 0) << by_case.err;
  EXPECT_EQ(by_name.out, by_case.out);
  const std::string row = by_name.out.substr(by_name.out.find('\n') + 1);
  const std::string number = row.substr(0, row.find(','));
  EXPECT_NE(row.find(",F0 library,"), std::string::npos) << row;
  CommandResult by_number =
      Run("report " + LShape() + " --room " + number + " --format csv --gather-rays 4 --spacing 2");
  EXPECT_EQ(by_number.out, by_name.out);
  // probe takes names too.
  CommandResult probe =
      Run("probe " + LShape() + " --room 'F0 library' --json --point 0 0 0 0 0 1");
  EXPECT_NE(probe.err.find("outside room " + number), std::string::npos) << probe.err;
  // An unknown name: one line that suggests the near names with their numbers.
  ExpectOneLineError(
      Run("report " + LShape() + " --room 'F0 libary'"),
      "'F0 libary': no room has that name; near names: 'F0 library' (" + number + ")");
  ExpectOneLineError(Run("probe " + LShape() + " --room 'F9 nowhere' --point 0 0 0 0 0 1"),
                     "no room has that name");
  ExpectOneLineError(Run("report " + LShape() + " --room 99"), "room 99 does not exist");
}

TEST_F(ReportCliTest, BadInputGivesOneLine) {
  Trace();
  ExpectOneLineError(Run("report " + Path("untraced")), "has not been traced");
  ExpectOneLineError(Run("report " + Box() + " --spacing 0.0001"), "give a larger spacing");
  ExpectUsageError(Run("report " + Box() + " --spacing 0"), "report", "--spacing");
  ExpectUsageError(Run("report " + Box() + " --scale 0:100"), "report",
                   "--scale goes with --plan-dir");
  ExpectUsageError(Run("report " + Box() + " --plan-dir " + Path("p2") + " --scale 100:1"),
                   "report", "MIN must be below MAX");
  ExpectUsageError(Run("report " + Box() + " --format xml"), "report",
                   "not one of text, csv, json");
  // Nothing written for a report that failed.
  EXPECT_FALSE(fs::exists(Path("p2") + "/storey-0.png"));
}

TEST_F(ReportCliTest, RenderWritesExrAndFalseColourAndListsViews) {
  Trace();
  const std::string r = "render " + Box() + " --width 24 --height 16 --spp 1 ";
  ExpectUsageError(Run(r + "--out " + Path("x.jpg")), "render", "unknown image type");
  EXPECT_FALSE(fs::exists(Path("x.jpg")));
  CommandResult exr = Run(r + "--out " + Path("x.exr"));
  ASSERT_EQ(exr.exit_code, 0) << exr.err;
  EXPECT_NE(exr.out.find("linear radiance"), std::string::npos) << exr.out;
  EXPECT_EQ(ReadFileBytes(Path("x.exr")).substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
  CommandResult png = Run(r + "--ev 1 --out " + Path("x.png"));
  ASSERT_EQ(png.exit_code, 0) << png.err;
  EXPECT_NE(png.out.find("exposure 2 (EV +1.00, --ev)"), std::string::npos) << png.out;
  png = Run(r + "--out " + Path("auto.png"));
  EXPECT_NE(png.out.find("auto"), std::string::npos) << png.out;
  CommandResult fc = Run(r + "--false-colour luminance --scale 1:1000 --out " + Path("fc.png"));
  ASSERT_EQ(fc.exit_code, 0) << fc.err;
  EXPECT_NE(fc.out.find("log scale 1 to 1000 cd/m^2"), std::string::npos) << fc.out;
  ExpectUsageError(Run(r + "--false-colour illuminance --out " + Path("y.png")), "render",
                   "cellar report");
  ExpectUsageError(Run(r + "--ev 1 --out " + Path("y.exr")), "render", "linear radiance");
  ExpectUsageError(Run(r + "--false-colour luminance --ev 1 --out " + Path("y.png")), "render",
                   "do not apply");
  CommandResult plan = Run(r + "--plan box --out " + Path("plan.png"));
  EXPECT_EQ(plan.exit_code, 0) << plan.err;
  CommandResult views = Run("render " + Box() + " --list-views");
  ASSERT_EQ(views.exit_code, 0) << views.err;
  EXPECT_NE(views.out.find("default"), std::string::npos) << views.out;
  EXPECT_NE(views.out.find("--plan ROOM"), std::string::npos) << views.out;
}

}  // namespace
}  // namespace cellar
