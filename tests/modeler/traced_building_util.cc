#include "tests/modeler/traced_building_util.h"

#include <gtest/gtest.h>

#include "audit/verify.h"
#include "tests/modeler/building_test_util.h"
#include "tests/support/status_matchers.h"
#include "tracer/trace.h"

namespace cellar::testing {

RoomStats TraceAndCheck(BuildingDb& db, uint32_t photons_per_light) {
  TraceOptions options;
  options.photons_per_light = photons_per_light;
  TraceSummary summary;
  EXPECT_OK(TraceBuilding(db, options, &summary));
  const RoomStats total = TotalStats(db);
  EXPECT_EQ(total.emitted_paths,
            total.absorbed_paths + total.escaped_paths + total.capped_paths + total.exited_paths);
  VerifyReport report;
  EXPECT_OK(VerifyBuilding(db, &report));
  EXPECT_TRUE(report.problems.empty()) << report.problems.front().ToString();
  return total;
}

}  // namespace cellar::testing
