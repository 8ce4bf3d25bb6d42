// Helpers the engine and schema tests share: TempDir, a fresh directory under /tmp for one test's
// databases (removed with everything in it when the object goes out of scope), file helpers,
// ASSERT_OK / EXPECT_OK, which print the Status when it is not OK, and kUnderAddressSanitizer.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

#include "engine/status.h"

namespace cellar {

// True in the sanitized build (-DCELLAR_SANITIZE=address,...; GCC defines __SANITIZE_ADDRESS__,
// clang answers __has_feature): its allocator replaces glibc's heap and it reserves terabytes of
// address space, so tests of the heap or of an address-space limit (ulimit -v) skip there.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kUnderAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kUnderAddressSanitizer = true;
#else
inline constexpr bool kUnderAddressSanitizer = false;
#endif
#else
inline constexpr bool kUnderAddressSanitizer = false;
#endif

class TempDir {
 public:
  TempDir() {
    char name[] = "/tmp/cellar-test-XXXXXX";
    if (::mkdtemp(name) == nullptr) {
      ADD_FAILURE() << "mkdtemp failed";
      return;
    }
    path_ = name;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  // A path inside the directory (not created).
  std::string Sub(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// The whole content of a file, or "" when it cannot be read.
inline std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline bool PathExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

inline ::testing::AssertionResult IsOk(const Status& s) {
  if (s.ok()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << s.ToString();
}

}  // namespace cellar

#define ASSERT_OK(expr) ASSERT_TRUE(::cellar::IsOk(expr))
#define EXPECT_OK(expr) EXPECT_TRUE(::cellar::IsOk(expr))
