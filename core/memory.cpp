#include "core/memory.hpp"

#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace strata {

MemoryFigures memory_figures() {
  MemoryFigures m;
  std::ifstream in("/proc/meminfo");
  std::string key;
  uint64_t kib = 0;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    if (!(fields >> key >> kib)) continue;
    if (key == "MemTotal:") m.total = kib * 1024;
    if (key == "MemAvailable:") m.available = kib * 1024;
  }
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) m.address_limit = static_cast<uint64_t>(as.rlim_cur);
  return m;
}

std::string format_bytes(uint64_t bytes) {
  if (bytes < 1024) return std::to_string(bytes) + " bytes";
  const char* units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(bytes) / 1024.0;
  int u = 0;
  while (v >= 1024.0 && u < 5) v /= 1024.0, ++u;
  char text[32];
  std::snprintf(text, sizeof text, "%.1f %s", v, units[u]);
  return text;
}

std::string describe_memory() {
  const MemoryFigures m = memory_figures();
  std::string s;
  if (m.total) {
    s = "the machine has " + format_bytes(m.total) + " of memory";
    if (m.available) s += ", " + format_bytes(m.available) + " available";
    s += m.available ? " (MemTotal, MemAvailable in /proc/meminfo)" : " (MemTotal in /proc/meminfo)";
  } else {
    s = "the machine's memory is unknown (no /proc/meminfo)";
  }
  if (m.address_limit)
    s += ", and this process may use " + format_bytes(m.address_limit) + " of address space in all (RLIMIT_AS, ulimit -v)";
  return s;
}

std::string frame_name(int width, int height) { return "a " + std::to_string(width) + "x" + std::to_string(height) + " frame"; }

std::string out_of_memory_message() { return "out of memory (std::bad_alloc); " + describe_memory(); }

void throw_allocation_error(const std::string& what, uint64_t bytes) {
  throw Error("cannot allocate " + what + ": " + format_bytes(bytes) + " asked (" + std::to_string(bytes) + " bytes); " +
              describe_memory());
}

}  // namespace strata
