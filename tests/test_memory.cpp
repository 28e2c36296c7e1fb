// A buffer that cannot be had is an Error naming it, its size and the machine's memory (core/memory.hpp),
// here through an allocator that refuses; the real thing, a frame too large for a limited address space,
// is the CTest case memory.frame_too_large.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <new>
#include <vector>

#include "core/error.hpp"
#include "core/memory.hpp"

namespace strata {
namespace {

using testing::HasSubstr;

// Refuses any block of more than `kLimit` elements, as an exhausted heap would.
template <class T>
struct RefusingAllocator {
  using value_type = T;
  static constexpr std::size_t kLimit = 1000;
  RefusingAllocator() = default;
  template <class U>
  RefusingAllocator(const RefusingAllocator<U>&) {}
  T* allocate(std::size_t n) {
    if (n > kLimit) throw std::bad_alloc();
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) { std::allocator<T>().deallocate(p, n); }
  template <class U>
  bool operator==(const RefusingAllocator<U>&) const { return true; }
};

TEST(BufferSizing, BytesAreWrittenInBinaryUnits) {
  EXPECT_EQ(format_bytes(0), "0 bytes");
  EXPECT_EQ(format_bytes(1023), "1023 bytes");
  EXPECT_EQ(format_bytes(1536), "1.5 KiB");
  EXPECT_EQ(format_bytes(std::uint64_t{8} << 30), "8.0 GiB");
  EXPECT_EQ(format_bytes(std::uint64_t{3} << 40), "3.0 TiB");
  EXPECT_EQ(frame_name(32768, 100), "a 32768x100 frame");
}

TEST(BufferSizing, TheMachinesMemoryComesFromProcMeminfo) {
  const MemoryFigures m = memory_figures();
  EXPECT_GT(m.total, std::uint64_t{1} << 20);
  EXPECT_GT(m.available, 0u);
  EXPECT_LE(m.available, m.total);
  EXPECT_THAT(describe_memory(), HasSubstr("the machine has " + format_bytes(m.total) + " of memory"));
  EXPECT_THAT(describe_memory(), HasSubstr("MemAvailable in /proc/meminfo"));
}

TEST(BufferSizing, ABufferThatCannotBeHadIsAnErrorNamingItAndItsSize) {
  std::vector<double, RefusingAllocator<double>> v;
  size_buffer(v, 1000, "a small buffer");
  EXPECT_EQ(v.size(), 1000u);
  try {
    size_buffer(v, 4096, "the test buffer of " + frame_name(64, 48));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot allocate the test buffer of a 64x48 frame: 32.0 KiB asked (32768 bytes); "
                                    "the machine has "));
  }
  EXPECT_EQ(v.size(), 1000u) << "a refused buffer keeps what it had";
  // Shrinking and growing within capacity ask for nothing.
  size_buffer(v, 10, "shrunk");
  size_buffer(v, 1000, "regrown", 2.0);
  EXPECT_EQ(v.back(), 2.0);
}

TEST(BufferSizing, AllocatingPassesResultsThroughAndTurnsBadAllocIntoAnError) {
  EXPECT_EQ(allocating("nothing", 0, [] { return 7; }), 7);
  try {
    allocating("the lists", std::uint64_t{5} << 30, []() -> int { throw std::bad_alloc(); });
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot allocate the lists: 5.0 GiB asked (5368709120 bytes); the machine has "));
  }
  EXPECT_THAT(out_of_memory_message(), HasSubstr("out of memory (std::bad_alloc); the machine has "));
}

}  // namespace
}  // namespace strata
