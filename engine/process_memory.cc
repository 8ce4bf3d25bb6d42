#include "engine/process_memory.h"

#include <cstdio>
#include <cstring>

namespace cellar {

ProcessMemory ReadProcessMemory() {
  ProcessMemory m;
  FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return m;
  char line[256];
  while (std::fgets(line, sizeof line, f)) {
    unsigned long long kb = 0;
    if (std::sscanf(line, "RssAnon: %llu kB", &kb) == 1) m.anon_bytes = kb * 1024;
    if (std::sscanf(line, "RssFile: %llu kB", &kb) == 1) m.file_bytes = kb * 1024;
    if (std::sscanf(line, "VmHWM: %llu kB", &kb) == 1) m.peak_rss_bytes = kb * 1024;
  }
  std::fclose(f);
  return m;
}

}  // namespace cellar
