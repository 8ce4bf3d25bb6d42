// The stages of a building's results, run as a user runs them: no result comes from an unfinished
// stage or outlives the stage it came from (docs/architecture.md, "Stages"). The trace is cut short
// by its size limit, which stops it at a commit like a kill does, but at the same commit every
// run.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

// Runs `cellar args` under a watchdog of 120 s (times kSlowdown).
CommandResult RunWatched(const TempDir& tmp, const std::vector<std::string>& args) {
  return RunCellarWatched(tmp.path(), args, 120);
}

void ExpectOk(const CommandResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 0) << what << ": " << r.err;
}

// Exit code 1 and one line on stderr that contains every one of `words`.
void ExpectRefused(const CommandResult& r, const std::vector<std::string>& words,
                   const std::string& what) {
  EXPECT_EQ(r.exit_code, 1) << what << " was not refused: " << r.out << r.err;
  ASSERT_FALSE(r.err.empty()) << what;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << what << ": not one line: " << r.err;
  for (const std::string& w : words) {
    EXPECT_NE(r.err.find(w), std::string::npos) << what << ": '" << w << "' not in: " << r.err;
  }
}

std::string DigestOf(const TempDir& tmp, const std::string& db) {
  CommandResult r = RunWatched(tmp, {"digest", db});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.out.substr(0, r.out.find(' '));
}

// Octagon at 5,000 photons per light: the size limit stops the trace part-way. `maps` refuses
// the unfinished trace; `maps --preview` builds maps of it, which `render` and `probe` read only
// with --preview; the resumed trace deletes the maps of the rooms it adds photons to; `maps` then
// builds those again, and the digest and `verify` are those of an uninterrupted run. On 4403fd9
// `maps` built 57 maps from the partial trace, and after the resumed trace skipped them: the
// digest differed and `verify` found 57 problems.
TEST(StagesCli, MapsOfAnUnfinishedTraceAreRefusedPreviewedAndReplaced) {
  TempDir tmp;
  const std::string ref = tmp.Sub("reference.db"), db = tmp.Sub("octagon.db");
  const std::string photons = "5000";
  for (const std::string& d : {ref, db}) {
    ExpectOk(RunWatched(tmp, {"generate", "--preset", "octagon", d}), "generate");
  }
  ExpectOk(RunWatched(tmp, {"trace", ref, "--photons-per-light", photons}), "trace");
  ExpectOk(RunWatched(tmp, {"maps", ref}), "maps");

  CommandResult r =
      RunWatched(tmp, {"trace", db, "--photons-per-light", photons, "--max-db-gb", "0.05"});
  ASSERT_EQ(r.exit_code, 1) << "the size limit was expected to stop the trace: " << r.err;
  ExpectRefused(RunWatched(tmp, {"maps", db}), {"unfinished", "cellar trace", "--preview"},
                "maps of an unfinished trace");
  ExpectRefused(RunWatched(tmp, {"render", db, "--width", "32", "--height", "24", "--out",
                                 tmp.Sub("unfinished.png")}),
                {"unfinished", "cellar trace"}, "render of an unfinished trace");
  EXPECT_FALSE(PathExists(tmp.Sub("unfinished.png")));
  const std::vector<std::string> probe = {"probe", db,      "--room", "0", "--point", "0",
                                          "0",     "0.001", "0",      "0", "1"};
  ExpectRefused(RunWatched(tmp, probe), {"unfinished"}, "probe of an unfinished trace");

  r = RunWatched(tmp, {"maps", db, "--preview"});
  ExpectOk(r, "maps --preview");
  EXPECT_NE(r.out.find("preview"), std::string::npos) << r.out;
  ExpectRefused(RunWatched(tmp, {"render", db, "--width", "32", "--height", "24", "--out",
                                 tmp.Sub("preview.png")}),
                {"unfinished"}, "render of preview maps without --preview");
  ExpectOk(RunWatched(tmp, {"render", db, "--preview", "--width", "32", "--height", "24", "--out",
                            tmp.Sub("preview.png")}),
           "render --preview");

  ExpectOk(RunWatched(tmp, {"trace", db, "--photons-per-light", photons}), "the resumed trace");
  // The rooms the resumed trace added photons to have no map now: render refuses until `maps`.
  ExpectRefused(RunWatched(tmp, {"render", db, "--width", "32", "--height", "24", "--out",
                                 tmp.Sub("stale.png")}),
                {"no photon map", "cellar maps"}, "render before the maps are built again");
  ExpectOk(RunWatched(tmp, {"maps", db}), "maps after the trace");
  EXPECT_EQ(DigestOf(tmp, db), DigestOf(tmp, ref));
  ExpectOk(RunWatched(tmp, {"verify", db}), "verify");
  ExpectOk(RunWatched(tmp, {"render", db, "--width", "32", "--height", "24", "--out",
                            tmp.Sub("final.png")}),
           "render");
  ExpectOk(RunWatched(tmp, probe), "probe");
}

// A database never traced: maps, render and probe each say so and name the command to run.
TEST(StagesCli, UntracedDatabaseIsRefusedByMapsRenderAndProbe) {
  TempDir tmp;
  const std::string db = tmp.Sub("box.db");
  ExpectOk(RunWatched(tmp, {"generate", "--preset", "box", db}), "generate");
  ExpectRefused(RunWatched(tmp, {"maps", db}), {"has not been traced", "cellar trace"}, "maps");
  ExpectRefused(
      RunWatched(tmp, {"render", db, "--width", "16", "--height", "16", "--out", tmp.Sub("x.png")}),
      {"has not been traced"}, "render");
  ExpectRefused(
      RunWatched(tmp, {"probe", db, "--room", "0", "--point", "2", "2", "0", "0", "0", "1"}),
      {"has not been traced"}, "probe");
}

// `reindex` rebuilds the grids a trace reads, each from its room alone: rebuilt part-way through
// a trace, they are the grids the interrupted part read (every read checks a grid against its
// room's fingerprint), and the resumed trace stores what an uninterrupted one stores.
TEST(StagesCli, ReindexDuringAnUnfinishedTraceChangesNothing) {
  TempDir tmp;
  const std::string ref = tmp.Sub("reference.db"), db = tmp.Sub("octagon.db");
  for (const std::string& d : {ref, db}) {
    ExpectOk(RunWatched(tmp, {"generate", "--preset", "octagon", d}), "generate");
  }
  ExpectOk(RunWatched(tmp, {"trace", ref, "--photons-per-light", "5000"}), "trace");
  CommandResult r =
      RunWatched(tmp, {"trace", db, "--photons-per-light", "5000", "--max-db-gb", "0.05"});
  ASSERT_EQ(r.exit_code, 1) << r.err;
  ExpectOk(RunWatched(tmp, {"reindex", db}), "reindex");
  ExpectOk(RunWatched(tmp, {"trace", db, "--photons-per-light", "5000"}), "the resumed trace");
  EXPECT_EQ(DigestOf(tmp, db), DigestOf(tmp, ref));
}

// A generate killed at any moment leaves no database at its path, or a complete one: the building
// is written beside it and renamed when its rooms, grids and meta are committed. The next generate
// of the path removes what the killed one left, and its building verifies clean. On 4403fd9 a
// generate killed among the grids left a database that opened, verified clean with most grids
// missing, refused a second generate, and traced other impacts than a complete one.
TEST(StagesCli, KilledGenerateLeavesNoHalfBuiltDatabase) {
  TempDir tmp;
  const std::string db = tmp.Sub("octagon.db");
  for (const int kill_ms : {30, 120, 250, 400, 550}) {
    CommandResult r =
        RunCellarArgv(tmp.path(), {"generate", "--preset", "octagon", db}, kill_ms * kSlowdown);
    if (PathExists(db)) {
      ASSERT_TRUE(PathExists(db + "/data.mdb")) << "killed at " << kill_ms << " ms";
      ExpectOk(RunWatched(tmp, {"verify", db}), "verify of a generated building");
      CommandResult info = RunWatched(tmp, {"info", db});
      EXPECT_NE(info.out.find("232"), std::string::npos) << info.out;
      std::filesystem::remove_all(db);
    }
    ExpectOk(RunWatched(tmp, {"generate", "--preset", "octagon", db}),
             "generate after one killed at " + std::to_string(kill_ms) + " ms");
    ExpectOk(RunWatched(tmp, {"verify", db}), "verify");
    std::filesystem::remove_all(db);
    EXPECT_FALSE(PathExists(tmp.Sub(".octagon.db.generating"))) << "staging directory left";
  }
}

}  // namespace
}  // namespace cellar
