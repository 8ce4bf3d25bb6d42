#include "engine/process_memory.h"

#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace cellar {
namespace {

// The value of "Key:   123 kB" in `status`, in bytes; 0 when the key is absent.
uint64_t KibibytesOf(const char* status, const char* key) {
  const char* at = std::strstr(status, key);
  if (at == nullptr) return 0;
  return uint64_t(std::strtoull(at + std::strlen(key), nullptr, 10)) * 1024;
}

}  // namespace

ProcessMemory ReadProcessMemory() {
  // The tracer reads this a few times per room visit: one read() of the whole file and three
  // searches, rather than stdio and a sscanf per line and key (about four times the cost).
  ProcessMemory m;
  const int fd = ::open("/proc/self/status", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return m;
  char buf[8192];
  size_t size = 0;
  for (ssize_t n;
       size + 1 < sizeof buf && (n = ::read(fd, buf + size, sizeof buf - 1 - size)) > 0;) {
    size += size_t(n);
  }
  ::close(fd);
  buf[size] = '\0';
  m.anon_bytes = KibibytesOf(buf, "\nRssAnon:");
  m.file_bytes = KibibytesOf(buf, "\nRssFile:");
  m.peak_rss_bytes = KibibytesOf(buf, "\nVmHWM:");
  return m;
}

void PrepareProcessHeap(size_t huge_page_bytes) {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_ARENA_MAX, 1);
  if (huge_page_bytes == 0 || huge_page_bytes >= (size_t(1) << 30)) return;
  // One block as large as the reservation, from the top of the heap (below the mmap threshold),
  // freed at once: it merges back into the heap's top, which is never trimmed, and the next
  // allocations are carved out of it. Only its header is written.
  void* block = std::malloc(huge_page_bytes);
  if (block == nullptr) return;
  constexpr uintptr_t kHugePage = uintptr_t(2) << 20;
  // From the huge page the block starts in: the advice only marks the mapping, so the blocks in
  // use below the reservation lose nothing, and the first blocks carved out of it get it too.
  const uintptr_t lo = uintptr_t(block) & ~(kHugePage - 1);
  const uintptr_t hi = (uintptr_t(block) + huge_page_bytes) & ~(kHugePage - 1);
  if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // a hint
  std::free(block);
}

}  // namespace cellar
