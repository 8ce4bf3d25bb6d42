// ExpectVerifies: a database passes every check of `cellar verify` (audit/verify.h). Header-only,
// so that only the test programs that link cellar_audit depend on it.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "audit/verify.h"
#include "schema/building_db.h"
#include "tests/support/status_matchers.h"

namespace cellar {

// The whole database passes `cellar verify`'s checks; *report (when not null) receives the report.
inline void ExpectVerifies(BuildingDb& db, VerifyReport* report = nullptr) {
  VerifyReport r;
  ASSERT_OK(VerifyBuilding(db, &r));
  std::string lines;
  for (const VerifyProblem& p : r.problems) lines += p.ToString() + "\n";
  EXPECT_TRUE(r.ok()) << lines;
  if (report != nullptr) *report = r;
}

}  // namespace cellar
