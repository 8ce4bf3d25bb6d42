// ReadProcessMemory reads this process's own /proc/self/status: memory it touches shows up as
// RssAnon, and the peak (VmHWM) never falls below what is resident.
#include "engine/process_memory.h"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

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

}  // namespace
}  // namespace cellar
