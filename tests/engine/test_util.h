// Helpers the engine and schema tests share: TempDir, a fresh directory under /tmp for one test's
// databases (removed with everything in it when the object goes out of scope), file helpers,
// ASSERT_OK / EXPECT_OK, which print the Status when it is not OK, kUnderAddressSanitizer, and
// Watchdog, which fails a test that hangs instead of letting it hang CI.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>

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

// Fails the test program when the scope it guards has not ended `seconds` after it began: prints
// what hung and ends the process with exit code 1 (a hung thread cannot be cancelled, so the
// program cannot go on to the next test). Size `seconds` well above the work's time under the
// sanitizers, which run it several times slower.
class Watchdog {
 public:
  Watchdog(double seconds, std::string what)
      : what_(std::move(what)), thread_([this, seconds] {
          std::unique_lock<std::mutex> lock(mu_);
          if (!cv_.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return done_; })) {
            std::fprintf(stderr, "watchdog: %s did not finish within %.0f s: it hangs\n",
                         what_.c_str(), seconds);
            std::fflush(stderr);
            std::_Exit(1);
          }
        }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

 private:
  std::string what_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;  // last: starts once the members above exist
};

}  // namespace cellar

#define ASSERT_OK(expr) ASSERT_TRUE(::cellar::IsOk(expr))
#define EXPECT_OK(expr) EXPECT_TRUE(::cellar::IsOk(expr))
