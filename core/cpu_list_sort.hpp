#pragma once
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "core/segment.hpp"

namespace strata {

namespace detail {

// Insertion sort that gives up once it has shifted `budget` elements, leaving a permutation of the list.
inline bool insertion_sort_bounded(std::span<Segment> l, std::size_t budget) {
  for (std::size_t k = 1; k < l.size(); ++k) {
    const Segment v = l[k];
    std::size_t j = k;
    for (; j > 0 && visibility_before(v, l[j - 1]); --j) {
      if (budget == 0) {
        l[j] = v;  // the hole the shifts left
        return false;
      }
      --budget;
      l[j] = l[j - 1];
    }
    l[j] = v;
  }
  return true;
}

inline void insertion_sort_segments(std::span<Segment> l) { insertion_sort_bounded(l, SIZE_MAX); }

// An unsigned key that grows as z_back falls (back to front), with −0 and +0 one key as they compare equal.
inline std::uint32_t back_to_front_key(float z) {
  std::uint32_t u = std::bit_cast<std::uint32_t>(z);
  if ((u & 0x7fffffffu) == 0) u = 0;
  const std::uint32_t ascending = (u & 0x80000000u) ? ~u : (u | 0x80000000u);
  return ~ascending;
}

// LSD radix sort by z_back (four 8-bit digits, a digit every key shares skipped: the depths of one pixel
// seldom span the top byte), stable, then each run of equal z_back ordered by the rest of the visibility
// order. Equal depths are rare, so the result is the comparison sort's at linear cost.
inline void radix_sort_segments(std::span<Segment> l) {
  thread_local std::vector<Segment> scratch;
  const std::size_t n = l.size();
  if (scratch.size() < n) scratch.resize(n);
  std::array<std::array<std::uint32_t, 256>, 4> count{};
  for (const Segment& s : l) {
    const std::uint32_t k = back_to_front_key(s.z_back);
    ++count[0][k & 0xff], ++count[1][(k >> 8) & 0xff], ++count[2][(k >> 16) & 0xff], ++count[3][k >> 24];
  }
  Segment* src = l.data();
  Segment* dst = scratch.data();
  const std::uint32_t first = back_to_front_key(l[0].z_back);
  for (int d = 0; d < 4; ++d) {
    const int shift = 8 * d;
    auto& c = count[d];
    if (c[(first >> shift) & 0xff] == n) continue;
    std::uint32_t sum = 0;
    for (auto& x : c) {
      const std::uint32_t v = x;
      x = sum, sum += v;
    }
    for (std::size_t i = 0; i < n; ++i) dst[c[(back_to_front_key(src[i].z_back) >> shift) & 0xff]++] = src[i];
    std::swap(src, dst);
  }
  if (src != l.data()) std::memcpy(l.data(), src, n * sizeof(Segment));
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && l[j].z_back == l[i].z_back) ++j;
    if (j - i > 32)
      std::sort(l.begin() + i, l.begin() + j, visibility_before);
    else if (j - i > 1)
      insertion_sort_segments(l.subspan(i, j - i));
    i = j;
  }
}

// How far from its place window_rank_sort finds a segment: it compares each with this many neighbours on
// either side, so it sorts every list of up to kRankWindow + 1 segments.
inline constexpr std::size_t kRankWindow = 16;

// Sorts `l` by ranking each segment among its kRankWindow neighbours on either side, in vector lanes,
// when that gives every segment its place: always for lists of up to kRankWindow + 1, and for
// longer ones when no segment is further than that from where it belongs (checked). Returns false,
// leaving `l` as it was, otherwise. `lanes`: 16 (AVX-512), 8 (AVX2) or 4 (SSE2) keys a step, all giving
// the same list; 0 the widest this CPU runs (widest_rank_lanes), which is the fastest.
bool window_rank_sort(std::span<Segment> l, int lanes = 0);
// The same from `from` into `to` (as long, not overlapping): the ranks place each segment straight at its
// place in `to`, with no copy back. On false `to` holds no particular order of no particular segments.
bool window_rank_sort(std::span<const Segment> from, std::span<Segment> to, int lanes = 0);
int widest_rank_lanes();

}  // namespace detail

// How sort_list_cpu chooses, per list. With `window_rank`, window_rank_sort takes every list except short
// ones (up to `insertion_limit`) that are already nearly in order (at most one in four segments before
// its predecessor), which insertion sort does faster, and longer lists with a segment further than 16
// places from its place, which it leaves. Those, or all lists without it: up to `insertion_limit` by
// insertion sort; longer ones by insertion sort while it has shifted at most `shift_budget` elements per
// segment, else by radix on the depth, which beats std::sort from about 24 segments up, or by std::sort
// with `comparison_sort` (bench/results/list-sort.md). The result depends on none of them: the
// visibility order is total.
struct ListSortChoice {
  std::size_t insertion_limit = 32;
  std::size_t shift_budget = 4;
  bool comparison_sort = false;
  bool window_rank = true;
};

namespace detail {

// Whether sort_list_cpu tries the window ranks on `l` (not a short list already nearly in order).
inline bool tries_window(std::span<const Segment> l, const ListSortChoice& how) {
  const std::size_t n = l.size();
  if (!how.window_rank || n < 2) return false;
  if (n > how.insertion_limit) return true;
  std::size_t descents = 0;
  for (std::size_t i = 1; i < n; ++i) descents += l[i].z_back > l[i - 1].z_back;
  return 4 * descents > n;
}

// sort_list_cpu after the window ranks: insertion sort, then radix or std::sort.
inline void sort_list_without_window(std::span<Segment> l, const ListSortChoice& how) {
  const std::size_t n = l.size();
  if (n <= how.insertion_limit) {
    insertion_sort_segments(l);
    return;
  }
  if (insertion_sort_bounded(l, how.shift_budget * n)) return;
  if (how.comparison_sort)
    std::sort(l.begin(), l.end(), visibility_before);
  else
    radix_sort_segments(l);
}

}  // namespace detail

inline void sort_list_cpu(std::span<Segment> l, const ListSortChoice& how = {}) {
  if (l.size() < 2) return;
  if (detail::tries_window(l, how) && detail::window_rank_sort(l)) return;
  detail::sort_list_without_window(l, how);
}

// The same for a list whose segments `load(out)` writes (an MPI compositor's gather from its received
// shares): loaded into a buffer that stays in cache, then ranked straight into `l`; only where the window
// ranks leave the list is it copied into `l` and sorted there.
template <class Load>
void sort_list_cpu_gathered(std::span<Segment> l, Load&& load, const ListSortChoice& how = {}) {
  thread_local std::vector<Segment> in;
  const std::size_t n = l.size();
  if (n < 2) {
    if (n == 1) load(l.data());
    return;
  }
  if (in.size() < n) in.resize(n);
  load(in.data());
  const std::span<const Segment> loaded(in.data(), n);
  if (detail::tries_window(loaded, how) && detail::window_rank_sort(loaded, l)) return;
  std::memcpy(l.data(), in.data(), n * sizeof(Segment));
  detail::sort_list_without_window(l, how);
}

}  // namespace strata
