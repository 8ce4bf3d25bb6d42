// The process's resident memory, read from /proc/self/status.
//
// Anonymous memory (RssAnon) is what the process allocated; file-backed memory (RssFile) is mostly
// pages of the memory-mapped database, which belong to the kernel's page cache and are reclaimable.
// Cellar's memory targets are stated on RssAnon; RssFile is reported beside it.
//
// ReadMemoryHeadroom says how much more memory the process can still have, so that a command can
// refuse a job that cannot fit before it starts, rather than fail half-way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace cellar {

struct ProcessMemory {
  uint64_t anon_bytes = 0;      // RssAnon
  uint64_t file_bytes = 0;      // RssFile
  uint64_t peak_rss_bytes = 0;  // VmHWM (anonymous and file-backed together)
  uint64_t virtual_bytes = 0;   // VmSize: the address space mapped, what RLIMIT_AS limits
  uint64_t data_bytes = 0;      // VmData: private writable mappings, what RLIMIT_DATA limits
};

// Zeros when /proc is unavailable.
ProcessMemory ReadProcessMemory();

// The bytes of memory this process can still allocate before some limit refuses them, and that
// limit: the smallest of
//  - RLIMIT_AS minus VmSize ("ulimit -v") and RLIMIT_DATA minus VmData ("ulimit -d"), when set;
//  - for each cgroup from the process's own up to the root that sets a memory limit, the limit
//    minus what the cgroup uses, its reclaimable page cache (inactive file pages) not counted:
//    cgroup v2's memory.max and memory.current ("cgroup memory.max"), or v1's
//    memory.limit_in_bytes and memory.usage_in_bytes ("cgroup memory.limit_in_bytes");
//  - MemAvailable of /proc/meminfo, the kernel's estimate of what it can hand out without
//    swapping ("MemAvailable").
// The address-space limits count mappings, the others resident memory: an estimate of what a job
// allocates and fills is compared with all of them. bytes is UINT64_MAX and limited_by empty when
// none of them can be read.
struct MemoryHeadroom {
  uint64_t bytes = UINT64_MAX;
  std::string limited_by;  // "ulimit -v", "ulimit -d", "cgroup memory.max", ... (see above)
};
MemoryHeadroom ReadMemoryHeadroom();

// Keeps the high-water marks of repeated readings.
struct PeakMemory {
  uint64_t anon_bytes = 0, file_bytes = 0;
  void Sample() {
    ProcessMemory m = ReadProcessMemory();
    if (m.anon_bytes > anon_bytes) anon_bytes = m.anon_bytes;
    if (m.file_bytes > file_bytes) file_bytes = m.file_bytes;
  }
};

// How a process that allocates and frees buffers of many megabytes over and over (room visits,
// map builds, renders) sets up the C library's heap (glibc). On the development machine, a
// paravirtualized guest, each 4 KiB page of anonymous memory costs about 11 us to fault in, every
// time it is handed back to the kernel and touched again, against 0.23 us per 4 KiB in a 2 MiB
// transparent huge page (a throwaway program that maps, touches and unmaps 64 MiB, six times:
// docs/results.md). So:
//  - freed blocks stay in the heap, however large (no mmap per block, no trimming);
//  - every thread allocates from the one heap: glibc gives each thread that allocates an arena of
//    its own, a separate mapping it unmaps whenever it empties, so the tracer's workers faulted
//    their decode buffers in again at every room;
//  - the first `huge_page_bytes` of the heap are reserved at once (address space only: nothing is
//    touched) and advised for transparent huge pages (MADV_HUGEPAGE), so that the heap the process
//    grows into is faulted in 2 MiB at a time where the kernel allows (THP "madvise" or
//    "always"); past them the heap grows as usual.
// Call once, first thing in main, before any thread starts. Does nothing beyond the glibc
// settings when the reservation cannot be made.
void PrepareProcessHeap(size_t huge_page_bytes);

}  // namespace cellar
