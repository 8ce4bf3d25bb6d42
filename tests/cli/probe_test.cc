// `cellar probe` end to end, run as a user runs it: on the box preset (a 100 W point light at
// (2, 2, 1.5) in a closed 4 x 4 x 3 m room of albedo 0.5), traced and mapped by the real
// commands; then every kind of bad input, each one line naming the problem, a non-zero exit and
// the database untouched (the probe only reads).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "base/math.h"
#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class ProbeCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { tmp_ = new TempDir; }
  // The traced box, made once by the first test that needs it (tracing it is the slow part).
  static void TraceBox() {
    if (traced_) return;
    traced_ = true;
    ASSERT_EQ(Run("generate --preset box " + Db()).exit_code, 0);
    ASSERT_EQ(Run("generate --preset box " + Untraced()).exit_code, 0);
    // 200,000 photons: about 400,000 impacts on 80 m^2 of walls.
    CommandResult r = Run("trace --photons-per-light 200000 " + Db());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = Run("maps " + Db());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete tmp_; }

  static CommandResult Run(const std::string& args) { return RunCellar(tmp_->path(), args); }
  static std::string Db() { return tmp_->Sub("box"); }
  static std::string Untraced() { return tmp_->Sub("untraced"); }
  static std::string Path(const std::string& name) { return tmp_->Sub(name); }

  static json ProbeJson(const std::string& args) {
    CommandResult r = Run("probe " + Db() + " --room 0 --json " + args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out, nullptr, false);
  }

  // Runs `cellar args`, which must fail with one line on stderr that contains `needle`.
  void ExpectOneLineError(const std::string& args, const std::string& needle) {
    cellar::ExpectOneLineError(Run(args), needle, args + "\n");
  }
  // The same for a usage error of `cellar probe`: exit code 2, the line pointing to its help.
  void ExpectUsageError(const std::string& args, const std::string& needle) {
    cellar::ExpectUsageError(Run(args), "probe", needle, args + "\n");
  }

  static TempDir* tmp_;
  static bool traced_;
};

TempDir* ProbeCliTest::tmp_ = nullptr;
bool ProbeCliTest::traced_ = false;

TEST_F(ProbeCliTest, HelpDocumentsThePointsAndThePlane) {
  CommandResult r = Run("probe --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* s : {"--point", "--points", "--plane", "OX OY OZ UX UY UZ VX VY VZ NU NV", "--k",
                        "--max-radius", "--filter", "--direct", "--accel", "--json", "683"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  }
}

// The floor's centre (2, 2, 0), 1.5 m under the light: shadow rays give the direct part
// Phi / (4 pi h^2) = 100 / (9 pi) = 3.5368 W/m^2 exactly (float rounding only). The photons' own
// direct part agrees within its statistics: with k = 1000 the k-th photon sets r (about 0.2 m),
// the direct photons are a fraction f ~ 0.7 of the estimate, so its relative standard deviation
// is 1/sqrt(f k) = 0.038; 5 sigma is 0.19. The irradiance falls off over the disc as
// h^3 / (h^2 + rho^2)^(3/2) ~ 1 - 1.5 rho^2/h^2, whose mean over the disc, 1 - 0.75 r^2/h^2, is
// a bias of about 1.3% (r = 0.2) and k/(k-1) adds 0.1%; tolerance 0.19 + 0.02.
TEST_F(ProbeCliTest, FloorUnderTheLight) {
  TraceBox();
  const double exact = 100.0 / (4 * kPi * 1.5 * 1.5);
  json rays = ProbeJson("--point 2 2 0 0 0 1 --k 1000 --direct rays");
  ASSERT_TRUE(rays.is_object());
  ASSERT_EQ(rays["points"].size(), 1u);
  const json& p = rays["points"][0];
  EXPECT_EQ(rays["direct_from"], "rays");
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p["direct"][c].get<double>(), exact, 1e-5 * exact);
  EXPECT_EQ(p["photons"], 1000);
  EXPECT_GT(p["shadow_rays"].get<int>(), 0);
  EXPECT_NEAR(p["direct_photon_estimate"][0].get<double>(), exact, 0.21 * exact);

  json photons = ProbeJson("--point 2 2 0 0 0 1 --k 1000");
  const json& q = photons["points"][0];
  EXPECT_EQ(photons["direct_from"], "photons");
  EXPECT_EQ(q["direct"], p["direct_photon_estimate"]);
  EXPECT_EQ(q["indirect"], p["indirect"]);  // the same photons either way
  const double direct = q["direct"][0], indirect = q["indirect"][0], total = q["total"][0];
  EXPECT_NEAR(total, direct + indirect, 1e-6 * total);
  EXPECT_GT(indirect, 0);
  // White light: lux = 683 E.
  EXPECT_NEAR(q["lux"].get<double>(), 683 * total, 1e-4 * 683 * total);
  EXPECT_NEAR(q["direct_lux"].get<double>(), 683 * direct, 1e-4 * 683 * direct);
  EXPECT_EQ(q["position"], json::array({2.0, 2.0, 0.0}));
  EXPECT_EQ(q["normal"], json::array({0.0, 0.0, 1.0}));
  EXPECT_GT(q["radius"].get<double>(), 0.05);
  EXPECT_LT(q["radius"].get<double>(), 0.5);

  // The table says the same.
  CommandResult r = Run("probe " + Db() + " --room 0 --point 2 2 0 0 0 1 --k 1000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lux"), std::string::npos);
  EXPECT_NE(r.out.find("2.000 2.000 0.000"), std::string::npos) << r.out;
}

// --plane, --points and the same points as --point give the same numbers; --accel grid casts the
// same shadow rays through the stored grid.
TEST_F(ProbeCliTest, PlaneFileAndPointsAgree) {
  TraceBox();
  // The floor, 2 x 2 cells: centres (1, 1), (3, 1), (1, 3), (3, 3), normal +z.
  json plane = ProbeJson("--plane 0 0 0 4 0 0 0 4 0 2 2");
  ASSERT_EQ(plane["points"].size(), 4u);
  {
    std::ofstream f(Path("points.txt"));
    f << "# x y z nx ny nz\n1 1 0 0 0 1\n\n3,1,0, 0,0,1   # comma separated\n"
      << "1\t3\t0\t0\t0\t2\n3 3 0 0 0 1\n";
  }
  json file = ProbeJson("--points " + Path("points.txt"));
  json points = ProbeJson(
      "--point 1 1 0 0 0 1 --point 3 1 0 0 0 1 --point 1 3 0 0 0 1 "
      "--point 3 3 0 0 0 1");
  ASSERT_EQ(file["points"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(plane["points"][i]["position"], points["points"][i]["position"]) << i;
    EXPECT_EQ(plane["points"][i]["total"], points["points"][i]["total"]) << i;
    EXPECT_EQ(file["points"][i]["total"], points["points"][i]["total"]) << i;
  }
  json embree = ProbeJson("--point 1 1 0 0 0 1 --direct rays --accel embree");
  json grid = ProbeJson("--point 1 1 0 0 0 1 --direct rays --accel grid");
  const double d_embree = embree["points"][0]["direct"][0], d_grid = grid["points"][0]["direct"][0];
  EXPECT_NEAR(d_grid, d_embree, 1e-6 * d_embree);
  // (1, 1, 0): h = 1.5, horizontal distance sqrt(2): cos / d^2 = 1.5 / (4.25)^1.5.
  EXPECT_NEAR(d_embree, 100 / (4 * kPi) * 1.5 / std::pow(4.25, 1.5), 1e-5 * d_embree);
  // Every filter runs and reports itself.
  for (const char* f : {"constant", "cone", "epanechnikov"}) {
    json j = ProbeJson(std::string("--point 2 2 0 0 0 1 --filter ") + f);
    EXPECT_EQ(j["filter"], f);
    EXPECT_GT(j["points"][0]["total"][0].get<double>(), 0);
  }
}

// The integrating sphere's options reach the generator, and only the sphere takes them.
TEST_F(ProbeCliTest, SpherePresetOptions) {
  CommandResult r =
      Run("generate --preset sphere --albedo 0.25 --light-offset 0.5 " + Path("sphere"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Run("info --json " + Path("sphere"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json info = json::parse(r.out);
  EXPECT_EQ(info["generator"], "sphere");
  EXPECT_EQ(info["triangles"], 32768);
  EXPECT_NEAR(info["generator_params"]["albedo"].get<double>(), 0.25, 1e-7);
  EXPECT_NEAR(info["generator_params"]["light_offset"].get<double>(), 0.5, 1e-12);
  ExpectOneLineError("generate --preset box --albedo 0.3 " + Path("box2"),
                     "apply to the sphere preset only");
  ExpectOneLineError("generate --preset sphere --albedo 1 " + Path("s2"),
                     "--albedo must be in [0, 0.99], not 1");
  ExpectOneLineError("generate --preset sphere --light-offset 1 " + Path("s3"),
                     "--light-offset must be in [0, 0.9] m, not 1");
  EXPECT_FALSE(fs::exists(Path("s3") + "/data.mdb"));
}

// A grid that runs past the room: its points outside are marked and counted, the others answered;
// a point in mid-air is gathered.
TEST_F(ProbeCliTest, GridMarksAndCountsPointsOutsideTheRoom) {
  TraceBox();
  CommandResult r =
      Run("probe " + Db() + " --room 0 --gather-rays 16 --plane -2 0.5 0.8 6 0 0 0 3 0 6 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("6 of 18 points not probed (outside room 0 or inside a solid)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("-- outside the room: not probed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gathered"), std::string::npos) << r.out;
}

TEST_F(ProbeCliTest, BadInputsGiveOneLine) {
  TraceBox();
  const std::string before = ReadFileBytes(Db() + "/data.mdb");
  const std::string p = "probe " + Db() + " ";
  ExpectOneLineError(p + "--room 7 --point 2 2 0 0 0 1", "room 7 does not exist");
  // A word that is not a room number is a room name (cli/room_args.h).
  ExpectOneLineError(p + "--room -1 --point 2 2 0 0 0 1", "'-1': no room has that name");
  ExpectOneLineError(p + "--room 0 --point 10 2 0 0 0 1",
                     "point 1 (10.000, 2.000, 0.000) is outside room 0");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 0", "the normal (NX NY NZ) is zero");
  ExpectUsageError(p + "--room 0 --point 2 2 x 0 0 1", "Z must be a finite number, not 'x'");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --point 2 2 0 0 nan 1",
                   "--point 2: NY must be a finite number");
  ExpectUsageError(p + "--room 0 --point 2 2 1e999 0 0 1", "Z must be a finite number");
  ExpectUsageError(p + "--room 0", "no point to probe");
  ExpectOneLineError(p + "--room 0 --points " + Path("missing.txt"), "cannot read points file");
  {
    std::ofstream f(Path("bad.txt"));
    f << "2 2 0 0 0 1\n2 2 0 0 zero 1\n";
  }
  ExpectOneLineError(p + "--room 0 --points " + Path("bad.txt"),
                     "bad.txt:2: NY must be a finite number, not 'zero'");
  {
    std::ofstream f(Path("short.txt"));
    f << "2 2 0 0 0\n";
  }
  ExpectOneLineError(p + "--room 0 --points " + Path("short.txt"), "short.txt:1: 5 numbers");
  {
    std::ofstream f(Path("empty.txt"));
    f << "# nothing\n";
  }
  ExpectOneLineError(p + "--room 0 --points " + Path("empty.txt"), "no point in the file");
  ExpectUsageError(p + "--room 0 --plane 0 0 0 4 0 0 0 4 0 0 2", "NU must be a whole number");
  ExpectUsageError(p + "--room 0 --plane 0 0 0 4 0 0 8 0 0 2 2", "U and V are parallel");
  ExpectUsageError(p + "--room 0 --plane 0 0 0 4 0 0 0 4 0 2000 2000", "more than 1000000");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --k abc", "--k: abc is not an integer");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --k 0", "--k: 0 is not between 1 and 100000");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --max-radius -1",
                   "--max-radius: -1 is not between 0 and 1000000");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --filter gauss",
                   "--filter: 'gauss' is not one of constant, cone, epanechnikov");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --direct magic",
                   "--direct: 'magic' is not one of photons, rays");
  ExpectUsageError(p + "--room 0 --point 2 2 0 0 0 1 --accel bvh",
                   "--accel: 'bvh' is not one of embree, grid");
  ExpectUsageError(p + "--room 0 --point 2 2 1 0 0 1 --gather-rays 0",
                   "--gather-rays: 0 is not between 1 and 1048576");
  ExpectUsageError(p + "--room 0 --point 2 2 1 0 0 1 --indirect magic",
                   "--indirect: 'magic' is not one of auto, photons, gather");
  ExpectOneLineError("probe " + Untraced() + " --room 0 --point 2 2 0 0 0 1", "run `cellar trace");
  ExpectOneLineError("probe " + Path("nowhere") + " --room 0 --point 2 2 0 0 0 1",
                     "no such database directory");
  EXPECT_EQ(ReadFileBytes(Db() + "/data.mdb"), before) << "the probe only reads";
}

}  // namespace
}  // namespace cellar
