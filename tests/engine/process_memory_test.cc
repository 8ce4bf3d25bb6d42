// ReadProcessMemory reads this process's own /proc/self/status: memory it touches shows up as
// RssAnon, and the peak (VmHWM) never falls below what is resident. PrepareProcessHeap (run in a
// child process, so that the other tests keep the usual heap) serves the blocks allocated after it
// from a range advised for huge pages. ReadMemoryHeadroom names the limit that binds.
#include "engine/process_memory.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "tests/support/sanitizers.h"

namespace cellar {
namespace {

TEST(ProcessMemory, TouchedMemoryShowsAsAnonymousAndThePeakCoversIt) {
  const ProcessMemory before = ReadProcessMemory();
  ASSERT_GT(before.anon_bytes, 0u);
  ASSERT_GT(before.file_bytes, 0u);  // the executable and its libraries
  constexpr size_t kBytes = size_t(64) << 20;
  std::unique_ptr<char[]> block(new char[kBytes]);
  std::memset(block.get(), 1, kBytes);  // resident only once written
  const ProcessMemory after = ReadProcessMemory();
  EXPECT_EQ(block[kBytes / 2], 1);
  // Every page of the block is resident; other allocations may come and go by a few MiB.
  EXPECT_GE(after.anon_bytes + (size_t(4) << 20), before.anon_bytes + kBytes);
  EXPECT_GE(after.peak_rss_bytes, after.anon_bytes + after.file_bytes - (size_t(1) << 20));
  PeakMemory peak;
  peak.Sample();
  EXPECT_GE(peak.anon_bytes, after.anon_bytes - (size_t(4) << 20));
}

TEST(ProcessMemory, HeadroomIsBoundedByWhatTheKernelCanHandOut) {
  const MemoryHeadroom headroom = ReadMemoryHeadroom();
  EXPECT_GT(headroom.bytes, 0u);
  EXPECT_LT(headroom.bytes, UINT64_MAX) << "MemAvailable is always there";
  EXPECT_FALSE(headroom.limited_by.empty());
}

// An address-space limit 64 MiB above what the process maps leaves it at most 64 MiB, whatever
// the machine has (the limit is set for the length of one reading, then restored).
TEST(ProcessMemory, HeadroomUnderUlimitVIsTheLimitLessTheMappings) {
  struct rlimit saved;
  ASSERT_EQ(getrlimit(RLIMIT_AS, &saved), 0);
  if (saved.rlim_max != RLIM_INFINITY) GTEST_SKIP() << "the hard RLIMIT_AS is already set";
  constexpr uint64_t kMargin = uint64_t(64) << 20;
  struct rlimit tight = saved;
  tight.rlim_cur = ReadProcessMemory().virtual_bytes + kMargin;
  ASSERT_EQ(setrlimit(RLIMIT_AS, &tight), 0);
  const MemoryHeadroom headroom = ReadMemoryHeadroom();
  ASSERT_EQ(setrlimit(RLIMIT_AS, &saved), 0);
  EXPECT_EQ(headroom.limited_by, "ulimit -v");
  EXPECT_LE(headroom.bytes, kMargin);
  EXPECT_GE(headroom.bytes, kMargin / 2) << "the reading itself maps little";
}

// Whether the mapping of this process that holds `p` has the huge-page advice (VmFlags "hg").
bool AdvisedForHugePages(const void* p) {
  std::ifstream smaps("/proc/self/smaps");
  const uintptr_t at = reinterpret_cast<uintptr_t>(p);
  bool inside = false;
  for (std::string line; std::getline(smaps, line);) {
    uintptr_t lo, hi;
    char dash;
    std::istringstream range(line);
    if (std::isxdigit(static_cast<unsigned char>(line[0])) &&
        (range >> std::hex >> lo >> dash >> hi) && dash == '-') {
      inside = lo <= at && at < hi;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line.find(" hg") != std::string::npos;
    }
  }
  return false;
}

TEST(ProcessMemory, PreparedHeapServesLaterBlocksFromHugePageAdvisedMemory) {
  if (kUnderAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's allocator replaces glibc's heap";
  if (!std::filesystem::exists("/sys/kernel/mm/transparent_hugepage")) {
    GTEST_SKIP() << "this kernel has no transparent huge pages";
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    PrepareProcessHeap(size_t(64) << 20);
    // Blocks of several sizes, as a room visit allocates them, all inside the reservation.
    int failures = 0;
    for (size_t bytes : {size_t(3) << 20, size_t(1) << 20, size_t(8) << 20}) {
      void* block = std::malloc(bytes);
      std::memset(block, 1, bytes);
      failures += AdvisedForHugePages(static_cast<char*>(block) + bytes / 2) ? 0 : 1;
      std::free(block);
    }
    std::_Exit(failures);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "blocks outside the huge-page advised heap";
}

}  // namespace
}  // namespace cellar
