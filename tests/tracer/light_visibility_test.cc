// RunLightRayPass (tracer/light_visibility.h), batch by batch: what a trace's light rays store
// does not depend on the batches here, and a batch done again after an interruption (progress
// set back) stores nothing new; nor on the pass's room cache, which only saves loads. The pass
// reports its progress after each batch.
#include "tracer/light_visibility.h"

#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "modeler/generate.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

std::unique_ptr<BuildingDb> OneFloor(const std::string& dir, const std::string& preset) {
  std::unique_ptr<BuildingDb> db;
  EXPECT_OK(BuildingDb::Create(dir, BuildingOpenOptions(), &db));
  GenerateOptions g;
  g.preset = preset;
  g.floors = 1;
  g.threads = 1;
  EXPECT_OK(Generate(g, db.get()));
  db.reset();
  EXPECT_OK(BuildingDb::Open(dir, BuildingOpenOptions(), &db));
  return db;
}
std::unique_ptr<BuildingDb> LShape(const std::string& dir) { return OneFloor(dir, "lshape"); }

void SetProgress(BuildingDb& db, uint32_t next_room) {
  ASSERT_OK(db.env().Update([&](WriteTransaction& txn) {
    return WriteLightRayProgress(txn, db.tables(), LightRayProgress{16, next_room});
  }));
}

TEST(LightRayPass, BatchesOfOneLightAndARedoneBatchStoreWhatOneBatchStores) {
  TempDir dir;
  TraceOptions o;
  o.photons_per_light = 300;
  o.threads = 2;
  auto whole = LShape(dir.Sub("whole"));
  TraceSummary sum;
  ASSERT_OK(TraceBuilding(*whole, o, &sum));

  auto batched = LShape(dir.Sub("batched"));
  o.light_samples_per_portal = 0;
  ASSERT_OK(TraceBuilding(*batched, o, &sum));
  SetProgress(*batched, 0);
  LightRayOptions lo;
  lo.seed = o.seed;
  lo.batch_lights = 1;
  std::vector<std::pair<uint32_t, uint32_t>> reports;  // (source rooms done, rooms)
  lo.progress = [&](uint32_t done, uint32_t rooms) { reports.emplace_back(done, rooms); };
  LightRaySummary ls;
  ASSERT_OK(RunLightRayPass(*batched, lo, &ls));
  EXPECT_GT(ls.batches, 5u);
  EXPECT_GT(ls.pairs_added, 0u);
  EXPECT_EQ(LightIdsByRoom(*batched), LightIdsByRoom(*whole));
  // A report after each batch's commit, the rooms done rising to the building's.
  ASSERT_EQ(reports.size(), size_t(ls.batches));
  for (size_t i = 0; i < reports.size(); ++i) {
    EXPECT_EQ(reports[i].second, batched->meta().room_count);
    if (i > 0) {
      EXPECT_GT(reports[i].first, reports[i - 1].first);
    }
  }
  EXPECT_EQ(reports.back().first, batched->meta().room_count);

  // Killed after the commit of the batch that started at room 3: it is done again.
  SetProgress(*batched, 3);
  LightRaySummary again;
  ASSERT_OK(RunLightRayPass(*batched, lo, &again));
  EXPECT_GT(again.pairs_found, 0u);
  EXPECT_EQ(again.pairs_added, 0u);
  EXPECT_EQ(LightIdsByRoom(*batched), LightIdsByRoom(*whole));
}

// The same pass without a cache and with one: the same rays cast and the same pairs stored, with
// fewer rooms decoded (one floor of zbuilding: 22 rooms, 69 loads without a cache).
TEST(LightRayPass, TheRoomCacheSavesLoadsAndChangesNoRay) {
  TempDir dir;
  TraceOptions o;
  o.photons_per_light = 300;
  o.threads = 2;
  o.light_samples_per_portal = 0;  // the pass runs below, twice
  LightRaySummary runs[2];
  std::vector<std::vector<uint32_t>> stored[2];
  for (int cached = 0; cached < 2; ++cached) {
    auto db = OneFloor(dir.Sub(cached ? "cached" : "uncached"), "zbuilding");
    TraceSummary sum;
    ASSERT_OK(TraceBuilding(*db, o, &sum));
    SetProgress(*db, 0);
    LightRayOptions lo;
    lo.seed = o.seed;
    lo.cache_bytes = cached ? uint64_t(256) << 20 : 0;
    ASSERT_OK(RunLightRayPass(*db, lo, &runs[cached]));
    stored[cached] = LightIdsByRoom(*db);
  }
  EXPECT_GT(runs[0].pairs_added, 0u);
  EXPECT_EQ(runs[1].rays, runs[0].rays);
  EXPECT_EQ(runs[1].pairs_found, runs[0].pairs_found);
  EXPECT_EQ(stored[1], stored[0]);
  EXPECT_LT(runs[1].room_loads, runs[0].room_loads);
}

}  // namespace
}  // namespace cellar
