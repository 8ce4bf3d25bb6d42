// The database file stays bounded: after a full trace of a real building, data.mdb is at most 1.3
// times its live data as `cellar info --json` counts it; after the photon maps, which consume the
// impact blocks and reuse their pages, it is no larger than after the trace plus the slack of the
// maps written before the first blocks' pages come free (stated below), with and without
// --writemap, and WRITEMAP changes nothing in the results.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/cellar_command.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

// Checks `cellar info --json` on db: the space classes add up to the file, the file is the size
// on disk, and file/live <= 1.3 (when `ratio`). Returns the storage object.
nlohmann::json CheckBounded(const TempDir& dir, const std::string& db, const char* after,
                            bool ratio = true) {
  CommandResult r = RunCellar(dir.path(), "info --json " + db);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (r.exit_code != 0) return {};
  nlohmann::json s = nlohmann::json::parse(r.out)["storage"];
  const uint64_t file = s["file_bytes"], live = s["live_bytes"];
  EXPECT_EQ(file, uint64_t(std::filesystem::file_size(db + "/data.mdb"))) << after;
  EXPECT_EQ(file, live + s["free_page_bytes"].get<uint64_t>() +
                      s["freelist_bytes"].get<uint64_t>() + s["tail_bytes"].get<uint64_t>())
      << after;
  EXPECT_EQ(s["tail_bytes"].get<uint64_t>(), 0u) << after;
  if (ratio) {
    EXPECT_LE(double(file), 1.3 * double(live)) << after << ": file " << file << ", live " << live;
  }
  EXPECT_NEAR(s["file_to_live_ratio"].get<double>(), double(file) / double(live), 1e-9);
  return s;
}

TEST(StorageBound, FullTraceAndMapsOfLShapeStayWithinOnePointThreeTimesLiveData) {
  TempDir dir;
  const std::string db = dir.Sub("lshape"), wm = dir.Sub("lshape-writemap");
  CommandResult r = RunCellar(dir.path(), "generate --preset lshape " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::filesystem::copy(db, wm, std::filesystem::copy_options::recursive);

  r = RunCellar(dir.path(), "trace --photons-per-light 5000 --sync none " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json traced = CheckBounded(dir, db, "after trace");
  CommandResult stats = RunCellar(dir.path(), "stats --json " + db);
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  const uint64_t impacts = nlohmann::json::parse(stats.out)["totals"]["impacts"];
  // At least the default room16 layout's 16 bytes an impact.
  EXPECT_GE(traced["tables"]["impacts"]["bytes"].get<uint64_t>(), impacts * 16);
  EXPECT_EQ(traced["tables"]["pending"]["entries"].get<uint64_t>(), 0u);

  // The slack: LMDB reuses a page only in a commit after the one that freed it, so the maps of
  // the first commit (the writer streams up to 64 MiB of maps into one transaction,
  // render/map_builder.cc) and of the largest room (written before its own blocks are freed) may
  // need new pages: at most the largest room's map plus 64 MiB. This run stays far below it.
  const uint64_t slack = (uint64_t(64) << 20);
  auto room_photons = [&](const std::string& path) {
    CommandResult st = RunCellar(dir.path(), "stats --json " + path);
    EXPECT_EQ(st.exit_code, 0) << st.err;
    uint64_t largest = 0;
    const nlohmann::json parsed = nlohmann::json::parse(st.out);  // outlives the loop over it
    for (const auto& room : parsed["rooms"]) {
      largest = std::max(largest, room["impacts"].get<uint64_t>());
    }
    return largest;
  };
  const uint64_t largest_map = room_photons(db) * 16;
  auto check_maps = [&](const std::string& path, const nlohmann::json& before, const char* after) {
    nlohmann::json mapped = CheckBounded(dir, path, after, /*ratio=*/false);
    EXPECT_LE(mapped["file_bytes"].get<uint64_t>(),
              before["file_bytes"].get<uint64_t>() + largest_map + slack)
        << after;
    EXPECT_LT(mapped["live_bytes"].get<uint64_t>(), before["live_bytes"].get<uint64_t>()) << after;
    EXPECT_EQ(mapped["tables"]["impacts"]["entries"].get<uint64_t>(), 0u) << after;
  };
  r = RunCellar(dir.path(), "maps --sync none " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  check_maps(db, traced, "after maps");

  // WRITEMAP: the file is as long as the map while the trace runs, and cut back at its end.
  r = RunCellar(dir.path(), "trace --photons-per-light 5000 --sync none --writemap " + wm);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json traced_wm = CheckBounded(dir, wm, "after trace --writemap");
  r = RunCellar(dir.path(), "maps --sync none --writemap " + wm);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  check_maps(wm, traced_wm, "after maps --writemap");
  CommandResult d1 = RunCellar(dir.path(), "digest " + db),
                d2 = RunCellar(dir.path(), "digest " + wm);
  ASSERT_EQ(d1.exit_code, 0) << d1.err;
  EXPECT_EQ(d1.out, d2.out);
}

}  // namespace
}  // namespace cellar
