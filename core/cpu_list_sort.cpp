#include "core/cpu_list_sort.hpp"

#include <climits>
#include <string>

#include "core/error.hpp"

namespace strata::detail {
namespace {

// Insertion sort pays a mispredicted branch for nearly every segment that is out of place; ranking each
// segment by counting, in vector lanes, the neighbours that go before it has no branch that depends on
// the data. A segment's rank is its place in the sorted list once every segment more than kRankWindow
// places away is already on the right side of it, which is checked, unless the window covers the list.
template <int W>
struct KeyLanes {
  // typedef in a class, not using: GCC drops a dependent vector_size from an alias declaration.
  typedef std::int32_t I __attribute__((vector_size(4 * W)));
  static_assert(sizeof(I) == 4 * W);
  [[gnu::always_inline]] static I load(const std::int32_t* p) {
    I v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
};

// From `from` into `to`; in place (the same span) through a scratch copy.
template <int W>
[[gnu::always_inline]] inline bool window_rank_lanes(std::span<const Segment> from, std::span<Segment> to) {
  using I = typename KeyLanes<W>::I;
  constexpr auto load = KeyLanes<W>::load;
  const std::size_t n = from.size();
  const bool in_place = from.data() == to.data();
  const std::size_t reach = std::min(kRankWindow, n - 1);
  // Every segment sees the whole list.
  const bool covered = n <= reach + 1;
  thread_local std::vector<std::int32_t> keys, ranks, placed;
  thread_local std::vector<Segment> scratch;
  // The keys (signed, ascending in visibility order, ties kept in list order), `reach` before the list that
  // every segment counts as before it, and reach + W after it (the last block's spare lanes) that none does.
  keys.resize(n + 2 * reach + W);
  ranks.resize(n + W);
  placed.resize(n);
  if (in_place && scratch.size() < n) scratch.resize(n);
  Segment* out = in_place ? scratch.data() : to.data();
  std::int32_t* k = keys.data() + reach;
  std::fill(keys.data(), k, INT32_MIN);
  for (std::size_t i = 0; i < n; ++i) k[i] = static_cast<std::int32_t>(back_to_front_key(from[i].z_back) ^ 0x80000000u);
  std::fill(k + n, keys.data() + keys.size(), INT32_MAX);
  I lane{};
  for (int j = 0; j < W; ++j) lane[j] = j;
  for (std::size_t b = 0; b < n; b += W) {
    const I key = load(k + b);
    // i − reach, plus one for each neighbour before segment i: the pads before the list count, so that a
    // segment near the front still ends at rank ≥ 0 (and one near the back at most n − 1).
    I rank = lane + static_cast<std::int32_t>(b) - static_cast<std::int32_t>(reach);
    for (std::size_t d = 1; d <= reach; ++d) {
      rank -= load(k + b - d) <= key;
      rank -= load(k + b + d) < key;
    }
    std::memcpy(ranks.data() + b, &rank, sizeof rank);
  }
  // INT32_MIN is no depth's key: a place left empty (two segments given one rank) keeps it.
  if (!covered) std::fill(placed.begin(), placed.end(), INT32_MIN);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t r = ranks[i];
    out[r] = from[i];
    placed[r] = k[i];
  }
  // One pass, W places at a time: are the ranks a permutation in order (every place filled, depths not
  // decreasing), and do any two places hold equal depths?
  // Masks are only subtracted: combined with | or &, GCC 12 takes them lane by lane.
  I bad{}, tie{};
  std::size_t j = 1;
  for (; j + W <= n; j += W) {
    const I prev = load(placed.data() + j - 1), cur = load(placed.data() + j);
    bad -= cur == INT32_MIN;
    bad -= prev > cur;
    tie -= prev == cur;
  }
  bool ordered = placed[0] != INT32_MIN, ties = false;
  for (int lane = 0; lane < W; ++lane) ordered &= bad[lane] == 0, ties |= tie[lane] != 0;
  for (; j < n; ++j) ordered &= (placed[j] != INT32_MIN) & (placed[j - 1] <= placed[j]), ties |= placed[j - 1] == placed[j];
  if (!covered && !ordered) return false;
  if (in_place) std::memcpy(to.data(), scratch.data(), n * sizeof(Segment));
  // Equal depths were ranked in list order; the rest of the visibility order decides between them.
  if (ties)
    for (std::size_t i = 0; i < n;) {
      std::size_t e = i + 1;
      while (e < n && placed[e] == placed[i]) ++e;
      if (e - i > 1) insertion_sort_segments(to.subspan(i, e - i));
      i = e;
    }
  return true;
}

[[gnu::target("avx512f,avx512vl,avx512bw,avx512dq")]] bool window_rank_avx512(std::span<const Segment> from, std::span<Segment> to) {
  return window_rank_lanes<16>(from, to);
}
[[gnu::target("avx2")]] bool window_rank_avx2(std::span<const Segment> from, std::span<Segment> to) {
  return window_rank_lanes<8>(from, to);
}
bool window_rank_portable(std::span<const Segment> from, std::span<Segment> to) { return window_rank_lanes<4>(from, to); }

}  // namespace

int widest_rank_lanes() {
  static const int widest = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                                    __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq")
                                ? 16
                            : __builtin_cpu_supports("avx2") ? 8
                                                             : 4;
  return widest;
}

bool window_rank_sort(std::span<Segment> l, int lanes) { return window_rank_sort(std::span<const Segment>(l), l, lanes); }

bool window_rank_sort(std::span<const Segment> from, std::span<Segment> to, int lanes) {
  if (from.size() != to.size()) throw Error("internal: window_rank_sort from " + std::to_string(from.size()) + " segments into " + std::to_string(to.size()));
  if (from.size() < 2) {
    if (from.size() == 1 && from.data() != to.data()) to[0] = from[0];
    return true;
  }
  if (lanes == 0) lanes = widest_rank_lanes();
  if (lanes != 4 && lanes != 8 && lanes != 16) throw Error("window_rank_sort: " + std::to_string(lanes) + " lanes (4, 8 or 16)");
  if (lanes > widest_rank_lanes())
    throw Error("window_rank_sort: " + std::to_string(lanes) + " lanes need " + (lanes == 16 ? "AVX-512" : "AVX2") +
                ", which this CPU lacks");
  return lanes == 16 ? window_rank_avx512(from, to) : lanes == 8 ? window_rank_avx2(from, to) : window_rank_portable(from, to);
}

}  // namespace strata::detail
