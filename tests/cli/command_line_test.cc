// The command line a user meets, run as a user runs it: the exit codes (0 success, 1 failure, 2 a
// wrong command line, cli/errors.h), the one line a usage error prints, --version and --help, and
// options that mean one thing with one range and one default in every command that has them.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/cellar_command.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

namespace fs = std::filesystem;

class CommandLine : public ::testing::Test {
 protected:
  CommandResult Run(const std::string& args) { return RunCellar(tmp_.path(), args); }
  std::string Path(const std::string& name) const { return tmp_.Sub(name); }
  // The box, generated (not traced).
  std::string Box() {
    const std::string db = Path("box");
    if (!fs::exists(db)) {
      EXPECT_EQ(Run("generate --preset box " + db).exit_code, 0);
    }
    return db;
  }

  TempDir tmp_;
};

TEST_F(CommandLine, UsageErrorIsOneLineNamingTheOptionAndTheCommandsHelp) {
  const std::string db = Box();
  CommandResult r = Run("render " + db + " --width 12.5 --out " + Path("x.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "cellar render: --width: 12.5 is not an integer (see cellar render --help)\n");
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(fs::exists(Path("x.png")));

  ExpectUsageError(Run("render " + db + " --width 0 --out " + Path("x.png")), "render",
                   "--width: 0 is not between 1 and 16384");
  ExpectUsageError(Run("trace --photons-per-light 2.5 " + db), "trace",
                   "--photons-per-light: 2.5 is not an integer");
  ExpectUsageError(Run("render " + db + " --spp 1e3 --out " + Path("x.png")), "render",
                   "--spp: 1e3 is not an integer");
  ExpectUsageError(Run("trace --no-such-option " + db), "trace", "--no-such-option");
  ExpectUsageError(Run("render " + db), "render", "--out is required");
  ExpectUsageError(Run("stats"), "stats", "DB is required");
  ExpectUsageError(Run("render " + db + " --camera 0 1 1 x 2 2 2 --out " + Path("x.png")), "render",
                   "--camera Z must be a finite number, not 'x'");
  ExpectUsageError(Run(""), "", "A subcommand is required");
  ExpectUsageError(Run("castle"), "", "'castle' is not a command; the commands are generate, ");
}

TEST_F(CommandLine, FailureExitsOneAndSuccessZero) {
  const CommandResult missing = Run("info " + Path("nowhere"));
  ExpectOneLineError(missing, "no such database directory");
  EXPECT_EQ(missing.exit_code, 1);
  const std::string db = Box();
  EXPECT_EQ(Run("info " + db).exit_code, 0);
  EXPECT_EQ(Run("verify " + db).exit_code, 0);
  const CommandResult untraced = Run("maps " + db);
  ExpectOneLineError(untraced, "has not been traced");
  EXPECT_EQ(untraced.exit_code, 1);
}

TEST_F(CommandLine, HelpNamesTheCommandAndListsTheExitCodes) {
  const CommandResult r = Run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Usage: cellar [OPTIONS] SUBCOMMAND"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("Usage: /"), std::string::npos) << "the usage line names the build path";
  EXPECT_NE(r.out.find("Exit codes: 0 success; 1 the command failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 the command line is wrong"), std::string::npos) << r.out;
  const CommandResult render = Run("render --help");
  EXPECT_EQ(render.exit_code, 0);
  EXPECT_NE(render.out.find("Usage: cellar render [OPTIONS] DB"), std::string::npos) << render.out;
}

TEST_F(CommandLine, VersionIsTheProjectVersion) {
  const CommandResult r = Run("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "cellar " CELLAR_VERSION "\n");
  EXPECT_EQ(std::string(CELLAR_VERSION), "0.1.0");
}

// --threads: 0 for every core or 1 to 1024, in every command that takes it.
TEST_F(CommandLine, ThreadsAreCheckedTheSameByEveryCommand) {
  const std::string db = Box();
  const std::string commands[] = {"trace " + db, "maps " + db,
                                  "render " + db + " --out " + Path("x.png")};
  for (const std::string& c : commands) {
    const std::string name = c.substr(0, c.find(' '));
    for (const char* bad : {"-3", "1025", "2.5"}) {
      const CommandResult r = Run(c + " --threads " + bad);
      ExpectUsageError(r, name, std::string("--threads: ") + bad + " is not", c);
    }
    const CommandResult help = Run(name + " --help");
    EXPECT_NE(help.out.find("--threads INT:[0, 1024]=0"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("(0: every core)"), std::string::npos) << help.out;
  }
  // Accepted: render goes on to refuse the untraced box (exit 1), not the option.
  const CommandResult r = Run("render " + db + " --threads 1024 --out " + Path("x.png"));
  ExpectOneLineError(r, "has not been traced");
  EXPECT_EQ(r.exit_code, 1);
}

// render and probe estimate from the photon maps with the same --k and --max-radius.
TEST_F(CommandLine, KAndMaxRadiusHaveOneRangeAndOneDefault) {
  for (const char* command : {"render", "probe"}) {
    const CommandResult help = Run(std::string(command) + " --help");
    EXPECT_EQ(help.exit_code, 0);
    EXPECT_NE(help.out.find("--k UINT:[1, 100000]=100"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("--max-radius"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("FLOAT:(0, 1000000]=0.5"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("docs/accuracy.md"), std::string::npos) << help.out;
  }
  const std::string db = Box();
  const std::string render = "render " + db + " --out " + Path("x.png");
  const std::string probe = "probe " + db + " --room 0 --point 2 2 0 0 0 1";
  for (const std::string& c : {render, probe}) {
    const std::string name = c.substr(0, c.find(' '));
    ExpectUsageError(Run(c + " --k 100001"), name, "--k: 100001 is not between 1 and 100000", c);
    ExpectUsageError(Run(c + " --max-radius 0"), name, "--max-radius: 0 is not between", c);
    // In range: the untraced box is refused after the options are accepted.
    const CommandResult r = Run(c + " --k 100000 --max-radius 0.25");
    ExpectOneLineError(r, "has not been traced", c);
    EXPECT_EQ(r.exit_code, 1) << c;
  }
  // render's earlier name of the option is the same option.
  ExpectUsageError(Run(render + " --radius -1"), "render", "--max-radius: -1 is not between");
}

TEST_F(CommandLine, ProbeOptionsAreTypedInItsHelp) {
  const CommandResult help = Run("probe --help");
  for (const char* option :
       {"--room ROOM", "--k UINT", "--max-radius FLOAT", "--min-normal-cos FLOAT:[-1, 1]",
        "--light-samples UINT", "--filter constant|cone|epanechnikov=constant",
        "--direct photons|rays=photons", "--accel embree|grid=embree"}) {
    EXPECT_NE(help.out.find(option), std::string::npos) << option << " in\n" << help.out;
  }
  for (const char* option : {"--room TEXT", "--k TEXT", "--max-radius TEXT",
                             "--min-normal-cos TEXT", "--light-samples TEXT"}) {
    EXPECT_EQ(help.out.find(option), std::string::npos) << option;
  }
}

TEST_F(CommandLine, EnumeratedOptionsListTheirWords) {
  const std::string db = Box();
  ExpectUsageError(Run("trace --accel bvh " + db), "trace",
                   "--accel: 'bvh' is not one of embree, grid");
  // The enumeration's integers are not its words.
  ExpectUsageError(Run("trace --accel 1 " + db), "trace", "--accel: '1' is not one of");
  ExpectUsageError(Run("trace --impact-layout jensen24 " + db), "trace",
                   "--impact-layout: 'jensen24' is not one of cellar24, jensen20, quantized16, room16");
  ExpectUsageError(Run("trace --impact-blocks zstd " + db), "trace",
                   "--impact-blocks: 'zstd' is not one of raw, lz4");
  ExpectUsageError(Run("maps --sync always " + db), "maps",
                   "--sync: 'always' is not one of full, ordered, periodic, none");
  ExpectUsageError(Run("render " + db + " --accel bvh --out " + Path("x.png")), "render",
                   "--accel: 'bvh' is not one of embree, grid");
}

TEST_F(CommandLine, RayCountsOutOfRangeGiveOneLine) {
  const std::string db = Box();
  ExpectUsageError(Run("trace --visibility-rays 5000 " + db), "trace",
                   "--visibility-rays: 5000 is not between 0 and 4096");
  ExpectUsageError(Run("render " + db + " --shadow-rays 2000 --out " + Path("x.png")), "render",
                   "--shadow-rays: 2000 is not between 0 and 1024");
}

TEST_F(CommandLine, FloorsOnlyForPresetsWithFloors) {
  for (const char* preset : {"box", "two-rooms", "sphere"}) {
    const std::string db = Path(std::string("f-") + preset);
    ExpectUsageError(Run(std::string("generate --preset ") + preset + " --floors 3 " + db),
                     "generate",
                     std::string("--floors: ") + preset +
                         " has one layout; the presets with floors are lshape, zbuilding, "
                         "octagon, tower",
                     preset);
    EXPECT_FALSE(fs::exists(db)) << preset;
  }
  ExpectUsageError(Run("generate --preset lshape --floors 0 " + Path("l0")), "generate",
                   "--floors: 0 is not between 1 and 10000");
  const CommandResult one = Run("generate --preset lshape --floors 1 " + Path("l1"));
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_NE(one.out.find(" 1 floors"), std::string::npos) << one.out;
}

TEST_F(CommandLine, RenderOfNeitherLightIsRefused) {
  const std::string db = Box();
  ExpectUsageError(
      Run("render " + db + " --preview --no-direct --no-indirect --out " + Path("black.png")),
      "render", "--no-direct --no-indirect: with neither light the image is black");
  EXPECT_FALSE(fs::exists(Path("black.png")));
  const CommandResult direct =
      Run("render " + db + " --preview --no-indirect --width 16 --height 16 --out " +
          Path("direct.png"));
  EXPECT_EQ(direct.exit_code, 0) << direct.err;
}

TEST_F(CommandLine, UnknownViewListsTheViews) {
  const std::string db = Box();
  const CommandResult r =
      Run("render " + db + " --preview --no-indirect --view nope --out " + Path("x.png"));
  ExpectOneLineError(r,
                     "cellar render: --view nope: no such view; the database's views are default");
  EXPECT_EQ(r.exit_code, 1);
}

TEST_F(CommandLine, StatsExplainsItsColumns) {
  const std::string db = Box();
  ASSERT_EQ(Run("trace --photons-per-light 1000 " + db).exit_code, 0);
  const CommandResult stats = Run("stats " + db);
  const CommandResult help = Run("stats --help");
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  for (const char* line :
       {"loads     visits of the tracer to the room", "disk      of those, visits that read",
        "emitted   photon paths started by the room's lights", "in, out   photons that entered",
        "impacts   photon impacts stored in the room", "absorbed  paths ended in the room",
        "escaped   paths that left the geometry", "capped    paths ended in the room by the",
        "waiting   photons that came through a portal"}) {
    EXPECT_NE(stats.out.find(line), std::string::npos) << line << " in\n" << stats.out;
    EXPECT_NE(help.out.find(line), std::string::npos) << line << " in\n" << help.out;
  }
}

}  // namespace
}  // namespace cellar
