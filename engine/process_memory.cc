#include "engine/process_memory.h"

#include <fcntl.h>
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

}  // namespace cellar
