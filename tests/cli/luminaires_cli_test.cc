// `cellar generate --luminaires` and `cellar info`'s luminous flux, run as a user runs them:
// a schedule with an IES file lights the building; a malformed IES file, a luminaire in no room
// or a bad schedule is one line on stderr naming it, exit 1, and no database at DB.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/cellar_command.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;

class LuminairesCli : public ::testing::Test {
 protected:
  CommandResult Run(const std::string& args) { return RunCellar(tmp_.path(), args); }
  std::string Path(const std::string& name) const { return tmp_.Sub(name); }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(Path(name)) << text;
  }
  TempDir tmp_;
};

// Rotationally symmetric, 1,000 cd straight down falling to 0 at 90 degrees, linearly in
// cos theta: I = 1000 cos theta, whose flux is 1000 pi = 3,141.6 lm.
constexpr const char* kIes =
    "IESNA:LM-63-2002\n[TEST] cli\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 20\n0 90\n0\n1000 0\n";

TEST_F(LuminairesCli, GenerateWithAScheduleAndInfoListsTheFlux) {
  Write("down.ies", kIes);
  Write("s.json", R"({"luminaires": [
      {"name": "a", "position": [2, 2, 2.9], "ies": "down.ies", "cct": 3000},
      {"name": "b", "position": [1, 1, 2.9], "lumens": 3600, "cct": 4000}]})");
  const std::string db = Path("box");
  CommandResult r = Run("generate --preset box --luminaires " + Path("s.json") + " " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("luminaires 2 from"), std::string::npos) << r.out;
  r = Run("info --json " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["lights"], 2);
  const double flux = 1000 * 3.14159265358979;
  EXPECT_NEAR(info["luminous_flux_lm"].get<double>(), flux + 3600, 1e-3 * (flux + 3600));
  ASSERT_EQ(info["light_colour_temperatures"].size(), 2u);
  EXPECT_NEAR(info["light_colour_temperatures"][0]["cct_k"].get<double>(), 3000, 30);
  EXPECT_NEAR(info["light_colour_temperatures"][1]["cct_k"].get<double>(), 4000, 40);
  r = Run("info " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("luminous flux   6,742 lm"), std::string::npos) << r.out;
  // The preset's own light (box: 100 W white) is listed in lumens: 683 lm/W.
  r = Run("generate --preset box " + Path("plain"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Run("info " + Path("plain"));
  EXPECT_NE(r.out.find("luminous flux   68,300 lm"), std::string::npos) << r.out;
  r = Run("verify " + db);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  r = Run("trace --photons-per-light 2000 " + db);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST_F(LuminairesCli, BadInputIsOneLineAndNoDatabase) {
  Write("bad.ies", "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 20\n0 90\n0\n1000 x\n");
  Write("bad.json", R"({"luminaires": [{"name": "spot", "position": [2, 2, 2.9], "ies": "bad.ies"}]})");
  Write("out.json", R"({"luminaires": [{"name": "roof", "position": [2, 2, 9], "lumens": 100}]})");
  Write("key.json", R"({"luminaires": [{"name": "k", "position": [2, 2, 2], "lumen": 100}]})");
  const std::string db = Path("db");
  ExpectOneLineError(Run("generate --preset box --luminaires " + Path("bad.json") + " " + db),
                     "luminaire 'spot': " + Path("bad.ies") + ":7: 'x' is not a number");
  EXPECT_FALSE(fs::exists(db + "/data.mdb"));
  ExpectOneLineError(Run("generate --preset box --luminaires " + Path("out.json") + " " + db),
                     "luminaire 'roof' at (2, 2, 9) lies in no room");
  EXPECT_FALSE(fs::exists(db + "/data.mdb"));
  ExpectOneLineError(Run("generate --preset box --luminaires " + Path("key.json") + " " + db),
                     "unknown key \"lumen\"");
  ExpectOneLineError(Run("generate --preset box --luminaires " + Path("none.json") + " " + db),
                     "cannot read the luminaire schedule");
  EXPECT_FALSE(fs::exists(db + "/data.mdb"));
  CommandResult r = Run("generate --preset box --keep-preset-lights " + db);
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace cellar
