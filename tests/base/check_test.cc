#include "base/check.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace cellar {
namespace {

TEST(CheckTest, PassingChecksEvaluateEachOperandOnce) {
  int calls = 0;
  auto next = [&calls] { return ++calls; };
  CELLAR_CHECK(next() == 1);
  CELLAR_CHECK_EQ(next(), 2);
  CELLAR_CHECK_NE(next(), 0, "with a message %d", 7);
  CELLAR_CHECK_LT(next(), 5);
  CELLAR_CHECK_LE(next(), 5);
  CELLAR_CHECK_GT(next(), 5);
  CELLAR_CHECK_GE(next(), 7);
  EXPECT_EQ(calls, 7);
}

TEST(CheckDeathTest, FailurePrintsTheConditionAndBothOperands) {
  const uint64_t n = 5;
  const uint64_t limit = 3;
  EXPECT_DEATH(CELLAR_CHECK_LE(n, limit),
               "check_test.cc:[0-9]+: CHECK failed: n <= limit \\(5 vs. 3\\)");
  EXPECT_DEATH(CELLAR_CHECK_EQ(-1, 2, "while %s", "testing"),
               "CHECK failed: -1 == 2 \\(-1 vs. 2\\): while testing");
  EXPECT_DEATH(CELLAR_CHECK_GE(0.5, 1.0), "\\(0.5 vs. 1\\)");
  EXPECT_DEATH(CELLAR_CHECK(n == 4), "CHECK failed: n == 4\n");
  EXPECT_DEATH(CELLAR_CHECK(n == 4, "n is %d", int(n)), "CHECK failed: n == 4: n is 5");
}

TEST(CheckTest, DcheckFollowsNdebug) {
  int calls = 0;
  CELLAR_DCHECK_EQ(++calls, 1);
#ifdef NDEBUG
  EXPECT_EQ(calls, 0);  // compiled out: the operand is not evaluated
#else
  EXPECT_EQ(calls, 1);
#endif
}

}  // namespace
}  // namespace cellar
