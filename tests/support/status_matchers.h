// GoogleTest checks of a Status that print its message when it is not OK:
// ASSERT_OK(expr) / EXPECT_OK(expr), and IsOk(status) for EXPECT_TRUE(IsOk(s)) << more.
#pragma once

#include <gtest/gtest.h>

#include "engine/status.h"

namespace cellar {

inline ::testing::AssertionResult IsOk(const Status& s) {
  if (s.ok()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << s.ToString();
}

}  // namespace cellar

#define ASSERT_OK(expr) ASSERT_TRUE(::cellar::IsOk(expr))
#define EXPECT_OK(expr) EXPECT_TRUE(::cellar::IsOk(expr))
