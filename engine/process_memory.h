// The process's resident memory, read from /proc/self/status.
//
// Anonymous memory (RssAnon) is what the process allocated; file-backed memory (RssFile) is mostly
// pages of the memory-mapped database, which belong to the kernel's page cache and are reclaimable.
// Cellar's memory targets are stated on RssAnon; RssFile is reported beside it.
#pragma once

#include <cstddef>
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
