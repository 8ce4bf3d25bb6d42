#include "engine/process_memory.h"

#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>

namespace cellar {
namespace {

// The value of "Key:   123 kB" in `status`, in bytes; 0 when the key is absent.
uint64_t KibibytesOf(const char* status, const char* key) {
  const char* at = std::strstr(status, key);
  if (at == nullptr) return 0;
  return uint64_t(std::strtoull(at + std::strlen(key), nullptr, 10)) * 1024;
}

// Reads the small file at `path` (of /proc or /sys) into buf, NUL-terminated, at most size - 1
// bytes; false when it cannot be opened or is empty.
bool ReadSmallFile(const char* path, char* buf, size_t size) {
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  size_t used = 0;
  for (ssize_t n; used + 1 < size && (n = ::read(fd, buf + used, size - 1 - used)) > 0;) {
    used += size_t(n);
  }
  ::close(fd);
  buf[used] = '\0';
  return used > 0;
}

void Consider(uint64_t bytes, const char* limited_by, MemoryHeadroom* headroom) {
  if (bytes >= headroom->bytes) return;
  headroom->bytes = bytes;
  headroom->limited_by = limited_by;
}

uint64_t Remaining(uint64_t limit, uint64_t used) { return limit > used ? limit - used : 0; }

// The number a cgroup file holds; false for "max" (no limit), for cgroup v1's "no limit"
// (2^63 rounded down to a page) and for a file that cannot be read.
bool ReadCgroupNumber(const std::string& path, uint64_t* value) {
  char buf[64];
  if (!ReadSmallFile(path.c_str(), buf, sizeof buf)) return false;
  char* end = nullptr;
  *value = std::strtoull(buf, &end, 10);
  return end != buf && *value < (uint64_t(1) << 62);
}

// The value of the line "key 123" of a cgroup's memory.stat; 0 when absent.
uint64_t CgroupStat(const std::string& dir, const char* key) {
  char buf[8192];
  if (!ReadSmallFile((dir + "/memory.stat").c_str(), buf, sizeof buf)) return 0;
  const size_t key_size = std::strlen(key);
  for (const char* line = buf; *line != '\0';) {
    if (std::strncmp(line, key, key_size) == 0 && line[key_size] == ' ') {
      return std::strtoull(line + key_size + 1, nullptr, 10);
    }
    const char* next = std::strchr(line, '\n');
    if (next == nullptr) break;
    line = next + 1;
  }
  return 0;
}

// The cgroup files of one hierarchy's memory controller.
struct CgroupMemoryFiles {
  const char* limit;          // memory.max (v2), memory.limit_in_bytes (v1)
  const char* usage;          // memory.current, memory.usage_in_bytes
  const char* inactive_file;  // memory.stat's key of the reclaimable page cache
  const char* limited_by;
};

// Every cgroup from `mount` + `path` (the process's own, as /proc/self/cgroup names it) up to the
// mount's root: a limit set on any of them applies to the process. When the process's cgroup is
// not visible under the mount (a container without its own cgroup namespace), the mount's root
// stands for it.
void ConsiderCgroups(const std::string& mount, std::string path, const CgroupMemoryFiles& files,
                     MemoryHeadroom* headroom) {
  while (!path.empty() && path.back() == '/') path.pop_back();
  if (::access((mount + path).c_str(), F_OK) != 0) path.clear();
  for (;;) {
    const std::string dir = mount + path;
    uint64_t limit = 0, usage = 0;
    if (ReadCgroupNumber(dir + "/" + files.limit, &limit) &&
        ReadCgroupNumber(dir + "/" + files.usage, &usage)) {
      const uint64_t reclaimable = CgroupStat(dir, files.inactive_file);
      Consider(Remaining(limit, usage - std::min(usage, reclaimable)), files.limited_by, headroom);
    }
    if (path.empty()) break;
    path.resize(path.rfind('/'));
  }
}

void ConsiderCgroups(MemoryHeadroom* headroom) {
  char buf[4096];
  if (!ReadSmallFile("/proc/self/cgroup", buf, sizeof buf)) return;
  static constexpr CgroupMemoryFiles kV2{"memory.max", "memory.current", "inactive_file",
                                         "cgroup memory.max"};
  static constexpr CgroupMemoryFiles kV1{"memory.limit_in_bytes", "memory.usage_in_bytes",
                                         "total_inactive_file", "cgroup memory.limit_in_bytes"};
  // Lines "ID:CONTROLLERS:PATH": "0::PATH" is the v2 hierarchy, a v1 one lists "memory".
  for (char* line = buf; *line != '\0';) {
    char* end = std::strchr(line, '\n');
    if (end != nullptr) *end = '\0';
    char* controllers = std::strchr(line, ':');
    char* path = controllers ? std::strchr(controllers + 1, ':') : nullptr;
    if (path != nullptr) {
      const std::string list(controllers + 1, path);
      if (std::strncmp(line, "0:", 2) == 0 && list.empty()) {
        // A pure v2 system mounts the hierarchy at /sys/fs/cgroup, a hybrid one beside v1's.
        const bool unified_root = ::access("/sys/fs/cgroup/cgroup.controllers", F_OK) == 0;
        ConsiderCgroups(unified_root ? "/sys/fs/cgroup" : "/sys/fs/cgroup/unified", path + 1, kV2,
                        headroom);
      } else if (("," + list + ",").find(",memory,") != std::string::npos) {
        ConsiderCgroups("/sys/fs/cgroup/memory", path + 1, kV1, headroom);
      }
    }
    if (end == nullptr) break;
    line = end + 1;
  }
}

}  // namespace

ProcessMemory ReadProcessMemory() {
  // The tracer reads this a few times per room visit: one read() of the whole file and a few
  // searches, rather than stdio and a sscanf per line and key (about four times the cost).
  ProcessMemory m;
  char buf[8192];
  if (!ReadSmallFile("/proc/self/status", buf, sizeof buf)) return m;
  m.anon_bytes = KibibytesOf(buf, "\nRssAnon:");
  m.file_bytes = KibibytesOf(buf, "\nRssFile:");
  m.peak_rss_bytes = KibibytesOf(buf, "\nVmHWM:");
  m.virtual_bytes = KibibytesOf(buf, "\nVmSize:");
  m.data_bytes = KibibytesOf(buf, "\nVmData:");
  return m;
}

MemoryHeadroom ReadMemoryHeadroom() {
  MemoryHeadroom headroom;
  const ProcessMemory m = ReadProcessMemory();
  struct rlimit limit;
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    Consider(Remaining(limit.rlim_cur, m.virtual_bytes), "ulimit -v", &headroom);
  }
  if (::getrlimit(RLIMIT_DATA, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    Consider(Remaining(limit.rlim_cur, m.data_bytes), "ulimit -d", &headroom);
  }
  ConsiderCgroups(&headroom);
  char buf[4096];
  if (ReadSmallFile("/proc/meminfo", buf, sizeof buf)) {
    // KibibytesOf looks for the key after a newline; MemAvailable is never the first line.
    if (std::strstr(buf, "\nMemAvailable:") != nullptr) {
      Consider(KibibytesOf(buf, "\nMemAvailable:"), "MemAvailable", &headroom);
    }
  }
  return headroom;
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
