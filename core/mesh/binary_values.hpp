#pragma once
// Fixed-size numbers in a mesh file's binary data (VTK legacy BINARY is big-endian, VTU says which), read
// byte by byte so that neither alignment nor the host's byte order matters.
#include <bit>
#include <cstddef>
#include <cstdint>

namespace strata {

enum class ValueKind { signed_int, unsigned_int, real, bit, text };

template <std::size_t N, bool BigEndian>
std::uint64_t load_bytes(const char* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < N; ++i) v = (v << 8) | static_cast<unsigned char>(p[BigEndian ? i : N - 1 - i]);
  return v;
}

inline std::uint64_t load_bytes(const char* p, std::size_t n, bool big_endian) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v = (v << 8) | static_cast<unsigned char>(p[big_endian ? i : n - 1 - i]);
  return v;
}

inline std::int64_t sign_extend(std::uint64_t bits, std::size_t size) {
  const unsigned shift = static_cast<unsigned>(64 - 8 * size);
  return static_cast<std::int64_t>(bits << shift) >> shift;
}

// A number of `size` bytes (a float or double for real) as a double.
inline double decode_number(std::uint64_t bits, ValueKind kind, std::size_t size) {
  switch (kind) {
    case ValueKind::real:
      return size == 4 ? static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(bits))) : std::bit_cast<double>(bits);
    case ValueKind::signed_int:
      return static_cast<double>(sign_extend(bits, size));
    default:
      return static_cast<double>(bits);
  }
}

}  // namespace strata
