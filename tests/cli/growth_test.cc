// The real command on databases whose memory map must grow while it runs, each under a watchdog
// (RunCellarWatched) that fails the test instead of letting a hang stop CI. A growth waits
// for every transaction of the process to end, so a thread that waited for a commit while it held
// one would wait on itself (docs/architecture.md, "No wait on itself").
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

uint64_t DataFileBytes(const std::string& db) {
  struct stat st;
  return ::stat((db + "/data.mdb").c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
}

// Runs `cellar args` and fails unless it ends by itself within `seconds` (times kSlowdown), with
// exit code 0.
void ExpectFinishes(const TempDir& tmp, const std::vector<std::string>& args, int seconds) {
  std::string line = "cellar";
  for (const std::string& a : args) line += " " + a;
  CommandResult r = RunCellarWatched(tmp.path(), args, seconds);
  ASSERT_FALSE(r.killed) << line;
  ASSERT_EQ(r.exit_code, 0) << line << ": " << r.err;
}

// The command a new user runs: a fresh database (a 64 MiB map) and a million photons per light.
// The trace's visits hold up to max_photons_per_visit photons, so each waits for the commit of
// the one before it, while that commit grows the map from 64 MiB to 2 GiB. It used to hang at the
// first growth that came during such a wait (the file stopped at 200,474,624 bytes).
TEST(GrowthCli, TraceOfAMillionPhotonsPerLightFromAFreshMapFinishes) {
  TempDir tmp;
  const std::string db = tmp.Sub("lshape.db");
  ExpectFinishes(tmp, {"generate", "--preset", "lshape", db}, 120);
  ExpectFinishes(tmp, {"trace", db, "--photons-per-light", "1000000", "--threads", "2"}, 400);
  EXPECT_GT(DataFileBytes(db), uint64_t(1) << 30) << "the map was expected to grow past 1 GiB";
  CommandResult r = RunCellarWatched(tmp.path(), {"stats", db, "--json"}, 120);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json stats = nlohmann::json::parse(r.out);
  EXPECT_TRUE(stats["traced"].get<bool>());
  EXPECT_EQ(stats["totals"]["emitted_paths"].get<uint64_t>(), 24000000u);  // 24 lights
  EXPECT_TRUE(stats["totals"]["ledger_balanced"].get<bool>());
}

// `cellar maps` writes a room's map before the transaction that writes it frees the room's impact
// blocks: the integrating sphere's one room, 2 M impacts (48 MB of blocks, 32 MB of map), needs
// more than the map opened at one and a half times the traced file, and the map grows while the
// pipeline reads, builds and hands the room to its writer. Once the blocks are freed the file
// holds them and the map: no more than the two.
TEST(GrowthCli, MapsFinishWhileTheirWritesGrowTheMap) {
  TempDir tmp;
  const std::string db = tmp.Sub("sphere.db");
  ExpectFinishes(tmp, {"generate", "--preset", "sphere", "--albedo", "0.5", db}, 120);
  ExpectFinishes(tmp, {"trace", db, "--photons-per-light", "1000000"}, 120);
  const uint64_t traced = DataFileBytes(db);
  ExpectFinishes(tmp, {"maps", db}, 120);
  EXPECT_GT(DataFileBytes(db), traced + traced / 2) << "the map was expected to grow";
  EXPECT_LT(DataFileBytes(db), 2 * traced);
  ExpectFinishes(tmp, {"verify", db}, 120);
}

// A render whose camera room sends every shadow ray through the door queues more rays than the
// 64 MiB map holds before the lit room is visited: the map grows between batches.
TEST(GrowthCli, RenderFinishesWhileQueuedRaysGrowTheMap) {
  TempDir tmp;
  const std::string db = tmp.Sub("two-rooms.db");
  ExpectFinishes(tmp, {"generate", "--preset", "two-rooms", db}, 60);
  ExpectFinishes(tmp, {"trace", db, "--photons-per-light", "20000"}, 60);
  ExpectFinishes(tmp, {"maps", db}, 60);
  ASSERT_LT(DataFileBytes(db), uint64_t(32) << 20);
  ExpectFinishes(
      tmp,
      {"render", db, "--camera", "1", "7.4", "2.0", "1.5", "1.0", "2.0", "0.9", "--width", "512",
       "--height", "512", "--spp", "16", "--out", tmp.Sub("image.png")},
      120);
  EXPECT_GT(DataFileBytes(db), uint64_t(64) << 20) << "the map was expected to grow";
  EXPECT_TRUE(PathExists(tmp.Sub("image.png")));
}

}  // namespace
}  // namespace cellar
