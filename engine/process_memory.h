// The process's resident memory, read from /proc/self/status.
//
// Anonymous memory (RssAnon) is what the process allocated; file-backed memory (RssFile) is mostly
// pages of the memory-mapped database, which belong to the kernel's page cache and are reclaimable.
// Cellar's memory targets are stated on RssAnon; RssFile is reported beside it.
#pragma once

#include <cstdint>

namespace cellar {

struct ProcessMemory {
  uint64_t anon_bytes = 0;      // RssAnon
  uint64_t file_bytes = 0;      // RssFile
  uint64_t peak_rss_bytes = 0;  // VmHWM (anonymous and file-backed together)
};

// Zeros when /proc is unavailable.
ProcessMemory ReadProcessMemory();

// Keeps the high-water marks of repeated readings.
struct PeakMemory {
  uint64_t anon_bytes = 0, file_bytes = 0;
  void Sample() {
    ProcessMemory m = ReadProcessMemory();
    if (m.anon_bytes > anon_bytes) anon_bytes = m.anon_bytes;
    if (m.file_bytes > file_bytes) file_bytes = m.file_bytes;
  }
};

}  // namespace cellar
