#pragma once
// The memory work (issue 14). Diagnostics: with STIPPLE_MEMORY_TRACE set, trace_memory(where)
// prints the process's resident set now and its peak so far (VmRSS, VmHWM of /proc/self/status,
// MiB) to stderr, so a run shows which step raised the peak. Never changes the output.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <malloc.h>

namespace stipple {

// Hands the allocator's free pages back to the system (glibc keeps what large vectors freed in
// its heaps and arenas, and that counts as resident until reused): called after each stage that
// freed much, so the next peak starts from what is live. Never changes the output.
inline void return_free_memory() { malloc_trim(0); }

inline void trace_memory(const char* where) {
  static const bool on = std::getenv("STIPPLE_MEMORY_TRACE") != nullptr;
  if (!on) return;
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return;
  char line[256];
  long rss = -1, hwm = -1;
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, "VmRSS:", 6) == 0) rss = std::atol(line + 6);
    if (std::strncmp(line, "VmHWM:", 6) == 0) hwm = std::atol(line + 6);
  }
  std::fclose(f);
  std::fprintf(stderr, "memory %-28s rss %7.1f MiB  peak %7.1f MiB\n", where, double(rss) / 1024,
               double(hwm) / 1024);
}

}  // namespace stipple
