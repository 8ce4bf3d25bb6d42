// `cellar plan`, the real command on a generated building: its JSON matches the building (two
// rooms joined by a door, one light), its text names every effect, and bad input gets one line.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/cellar_command.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

class PlanCommand : public ::testing::Test {
 protected:
  CommandResult Run(const std::string& args) { return RunCellar(tmp_.path(), args); }
  TempDir tmp_;
};

TEST_F(PlanCommand, PrintsWhatWillBeSimulated) {
  const std::string db = tmp_.Sub("b");
  ASSERT_EQ(Run("generate --preset two-rooms " + db).exit_code, 0);
  CommandResult r = Run("plan --json " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rooms"], 2);
  EXPECT_EQ(j["lights"], 1);
  EXPECT_EQ(j["emitting_lights"], 1);
  EXPECT_EQ(j["effects"]["direct"]["rooms"], 2);
  EXPECT_EQ(j["effects"]["unreached"]["rooms"], 0);
  EXPECT_EQ(j["effects"]["indirect"]["on"], true);
  ASSERT_EQ(j["per_room"].size(), 2u);
  for (const auto& room : j["per_room"]) {
    EXPECT_EQ(room["reached"], true);
    EXPECT_EQ(room["effects"][0], "direct");
  }
  EXPECT_FALSE(j.contains("trace"));  // not traced yet

  r = Run("plan " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* line : {"direct light", "indirect light", "mirror paths", "caustic map",
                           "read the facts records of 2 rooms"}) {
    EXPECT_NE(r.out.find(line), std::string::npos) << line << " in\n" << r.out;
  }

  ASSERT_EQ(Run("trace --photons-per-light 2000 " + db).exit_code, 0);
  r = Run("plan --json " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["trace"]["rooms_never_loaded"], 0);
}

TEST_F(PlanCommand, BadInputGetsOneLine) {
  CommandResult r = Run("plan " + tmp_.Sub("missing"));
  ExpectOneLineError(r, "no such database");
  r = Run("plan --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--json"), std::string::npos);
}

}  // namespace
}  // namespace cellar
