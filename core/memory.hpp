#pragma once
// A frame that does not fit memory is a user-facing failure like a bad file: an Error naming the buffer
// that could not be had, its size and the memory the machine has, instead of a bare std::bad_alloc.
#include <cstdint>
#include <new>
#include <string>
#include <utility>

namespace strata {

// What the machine and this process may use, in bytes; 0 where unknown (or, for the limit, unset).
struct MemoryFigures {
  uint64_t total = 0;          // MemTotal in /proc/meminfo
  uint64_t available = 0;      // MemAvailable in /proc/meminfo
  uint64_t address_limit = 0;  // RLIMIT_AS (ulimit -v), when set
};
MemoryFigures memory_figures();

// "512 bytes", "3.1 MiB", "17.2 GiB".
std::string format_bytes(uint64_t bytes);
// "the machine has 23.4 GiB of memory, 18.0 GiB available (MemTotal, MemAvailable in /proc/meminfo)",
// and the address-space limit when one is set.
std::string describe_memory();
// "a 32768x32768 frame", the usual way a buffer's owner is named.
std::string frame_name(int width, int height);

// For a std::bad_alloc from a buffer not named: "out of memory (std::bad_alloc); " + describe_memory().
std::string out_of_memory_message();

// The Error for a failed allocation of `bytes` for `what` ("the per-pixel list counts of a 64x64 frame").
[[noreturn]] void throw_allocation_error(const std::string& what, uint64_t bytes);

// Runs `allocate`, turning a std::bad_alloc into throw_allocation_error(what, bytes).
template <class F>
decltype(auto) allocating(const std::string& what, uint64_t bytes, F&& allocate) {
  try {
    return std::forward<F>(allocate)();
  } catch (const std::bad_alloc&) {
    throw_allocation_error(what, bytes);
  }
}

// v.resize(n), where growing asks for exactly n elements (reserve), and failing to is an Error naming `what`.
template <class Vector, class... Value>
void size_buffer(Vector& v, std::size_t n, const std::string& what, const Value&... value) {
  if (n > v.capacity()) {
    const uint64_t bytes = static_cast<uint64_t>(n) * sizeof(typename Vector::value_type);
    allocating(what, bytes, [&] { v.reserve(n); });
  }
  v.resize(n, value...);
}

}  // namespace strata
