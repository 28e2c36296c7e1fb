// sort_list_cpu against std::stable_sort with the visibility comparator (a second, independent method),
// on each of its three paths and across its limits, with the inputs that break a radix sort on floats:
// negative depths, −0 beside +0, runs of equal depth broken only by the other keys, huge and tiny values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "core/cpu_list_sort.hpp"
#include "core/error.hpp"

namespace strata {
namespace {

std::vector<Segment> expected(std::vector<Segment> l) {
  std::stable_sort(l.begin(), l.end(), visibility_before);
  return l;
}

void expect_same(const std::vector<Segment>& got, const std::vector<Segment>& want, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(std::memcmp(&got[i], &want[i], sizeof(Segment)), 0)
        << what << ": position " << i << " holds z_back " << got[i].z_back << " length " << got[i].length
        << ", expected z_back " << want[i].z_back << " length " << want[i].length;
  }
}

std::vector<Segment> tricky_list(std::size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> pick(0, 9);
  const float specials[] = {0.0f, -0.0f, 1e-38f, -1e-38f, 3e38f, -3e38f, 1.0f, -1.0f};
  std::vector<Segment> l(n);
  for (auto& s : l) {
    const int p = pick(rng);
    s.z_back = p < 3 ? specials[pick(rng) % 8] : p < 5 ? 0.25f : u(rng) * 100.0f;
    s.length = pick(rng) < 5 ? 0.5f : std::abs(u(rng));
    s.s_front = pick(rng) < 5 ? 0.0f : u(rng);
    s.s_back = u(rng);
  }
  return l;
}

TEST(CpuListSort, EveryPathGivesTheVisibilityOrder) {
  std::mt19937 rng(3);
  for (std::size_t n : {0, 1, 2, 3, 31, 32, 33, 95, 96, 97, 200, 255, 256, 257, 1000, 5000}) {
    for (int trial = 0; trial < 4; ++trial) {
      const std::vector<Segment> input = tricky_list(n, rng);
      const std::vector<Segment> want = expected(input);
      auto chosen = input;
      sort_list_cpu(chosen);
      expect_same(chosen, want, "sort_list_cpu, n = " + std::to_string(n));
      auto radix = input;
      if (n > 0) detail::radix_sort_segments(radix);
      expect_same(radix, want, "radix, n = " + std::to_string(n));
      auto insertion = input;
      if (n <= 1000) {
        detail::insertion_sort_segments(insertion);
        expect_same(insertion, want, "insertion, n = " + std::to_string(n));
      }
    }
  }
}

TEST(CpuListSort, LimitsDoNotChangeTheResult) {
  std::mt19937 rng(5);
  const std::vector<Segment> input = tricky_list(700, rng);
  const std::vector<Segment> want = expected(input);
  for (std::size_t insertion : {0, 16, 4096})
    for (std::size_t budget : {0, 1, 4, 100000})
      for (bool comparison : {false, true}) {
        auto l = input;
        sort_list_cpu(l, {insertion, budget, comparison});
        expect_same(l, want, "insertion limit " + std::to_string(insertion) + ", shift budget " + std::to_string(budget) +
                                 (comparison ? ", std::sort" : ", radix"));
      }
}

// Nearly ordered lists stay with insertion sort until one element has travelled too far: both the list
// insertion sort finishes and the one it gives up on halfway come out in order.
TEST(CpuListSort, InsertionSortGivingUpLeavesAPermutationThatIsThenSorted) {
  std::mt19937 rng(11);
  std::vector<Segment> nearly = expected(tricky_list(400, rng));
  for (std::size_t i = 0; i + 1 < nearly.size(); i += 7) std::swap(nearly[i], nearly[i + 1]);
  auto far = nearly;
  std::rotate(far.begin(), far.begin() + 1, far.end());  // the backmost segment arrives last: 399 shifts
  for (auto* input : {&nearly, &far}) {
    const std::vector<Segment> want = expected(*input);
    auto bounded = *input;
    const bool finished = detail::insertion_sort_bounded(bounded, bounded.size() / 2);
    EXPECT_EQ(finished, input == &nearly);
    if (finished) expect_same(bounded, want, "bounded insertion");
    EXPECT_TRUE(std::is_permutation(bounded.begin(), bounded.end(), input->begin(), [](const Segment& a, const Segment& b) {
      return std::memcmp(&a, &b, sizeof(Segment)) == 0;
    }));
    auto l = *input;
    sort_list_cpu(l);
    expect_same(l, want, input == &nearly ? "nearly ordered" : "one far-displaced segment");
  }
}

TEST(CpuListSort, LongRunOfEqualDepthsIsOrderedByTheOtherKeys) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Segment> l(20000);
  for (auto& s : l) s = {u(rng) < 0.5f ? 0.0f : -0.0f, u(rng), u(rng), u(rng)};
  const std::vector<Segment> want = expected(l);
  detail::radix_sort_segments(l);
  expect_same(l, want, "20000 segments at depth ±0");
}

// Lists reversed at the top level and ordered within (blocks back to front, each block in order, as a
// lattice visited in storage order gives from some views) and fully reversed ones, which insertion sort
// hands on to radix: in order.
TEST(CpuListSort, ListsArrivingReversedComeOutInOrder) {
  std::mt19937 rng(17);
  for (std::size_t n : {3, 7, 32, 33, 90, 235, 1000}) {
    const std::vector<Segment> sorted = expected(tricky_list(n, rng));
    std::vector<Segment> reversed(sorted.rbegin(), sorted.rend());
    std::vector<Segment> blocks;
    for (std::size_t end = n; end > 0;) {
      const std::size_t begin = end > 5 ? end - 5 : 0;
      blocks.insert(blocks.end(), sorted.begin() + begin, sorted.begin() + end);
      end = begin;
    }
    for (auto* input : {&reversed, &blocks}) {
      auto l = *input;
      sort_list_cpu(l);
      expect_same(l, sorted, (input == &reversed ? "reversed, n = " : "reversed blocks, n = ") + std::to_string(n));
    }
  }
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

std::vector<int> rank_lane_widths() {
  std::vector<int> widths;
  for (int w : {4, 8, 16})
    if (w <= detail::widest_rank_lanes()) widths.push_back(w);
  return widths;
}

// Any order at all, up to kRankWindow + 1 segments: the window sees the whole list, on every lane width;
// longer shuffled lists are refused (a segment far from its place) and left as they were.
TEST(CpuListSort, WindowRanksSortEveryShortList) {
  std::mt19937 rng(21);
  for (std::size_t n = 0; n <= 3 * detail::kRankWindow; ++n)
    for (int trial = 0; trial < 6; ++trial) {
      const std::vector<Segment> input = tricky_list(n, rng);
      const std::vector<Segment> want = expected(input);
      for (int lanes : rank_lane_widths()) {
        const std::string what = "window ranks, n = " + std::to_string(n) + ", " + std::to_string(lanes) + " lanes";
        auto l = input;
        const bool sorted = detail::window_rank_sort(l, lanes);
        if (n <= detail::kRankWindow + 1) {
          ASSERT_TRUE(sorted) << what;
        }
        expect_same(l, sorted ? want : input, what);
      }
    }
}

// Longer lists in which no segment is more than 16 places from its place (blocks of 9 shuffled: at most
// 8) are sorted; one segment 17 places out (a block of 18 rotated) is refused and the list left as it was.
TEST(CpuListSort, WindowRanksSortNearbyDisorderAndRefuseFarther) {
  std::mt19937 rng(23);
  for (std::size_t n : {18, 19, 33, 34, 64, 100, 257, 1000}) {
    const std::vector<Segment> sorted = expected(tricky_list(n, rng));
    std::vector<Segment> near = sorted;
    for (std::size_t b = 0; b < n; b += 9) std::shuffle(near.begin() + b, near.begin() + std::min(n, b + 9), rng);
    // Distinct depths, so that the moved segment is out of place by its depth alone.
    std::vector<Segment> distinct = sorted;
    for (std::size_t i = 0; i < n; ++i) distinct[i].z_back = float(n - i);
    std::vector<Segment> far = distinct;
    const std::size_t at = (n - 18) / 2;
    std::rotate(far.begin() + at, far.begin() + at + 17, far.begin() + at + 18);  // one segment moved 17 forward
    for (int lanes : rank_lane_widths()) {
      const std::string what = "n = " + std::to_string(n) + ", " + std::to_string(lanes) + " lanes";
      auto l = near;
      ASSERT_TRUE(detail::window_rank_sort(l, lanes)) << what;
      expect_same(l, sorted, "blocks of 9 shuffled, " + what);
      l = far;
      EXPECT_FALSE(detail::window_rank_sort(l, lanes)) << what;
      expect_same(l, far, "refused list left as it was, " + what);
    }
    auto l = far;
    sort_list_cpu(l);
    expect_same(l, distinct, "one segment 17 places out, sorted by the fallback, n = " + std::to_string(n));
  }
}

// Equal depths in the window (including −0 beside +0) are ordered by the rest of the visibility order.
TEST(CpuListSort, WindowRanksBreakDepthTiesByTheOtherKeys) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t n : {5, 17, 33, 200}) {
    std::vector<Segment> l(n);
    for (std::size_t i = 0; i < n; ++i) {
      const float depth = float(i / 6) * 0.5f;  // runs of six equal depths, ordered front to back
      l[i] = {depth == 0.0f && u(rng) < 0.5f ? -0.0f : depth, u(rng) < 0.3f ? 0.5f : u(rng), u(rng), u(rng)};
    }
    std::reverse(l.begin(), l.end());  // depths back to front, each run's other keys in no order
    const std::vector<Segment> want = expected(l);
    for (int lanes : rank_lane_widths()) {
      auto got = l;
      ASSERT_TRUE(detail::window_rank_sort(got, lanes)) << "n = " << n;
      expect_same(got, want, "ties, n = " + std::to_string(n) + ", " + std::to_string(lanes) + " lanes");
    }
    auto got = l;
    sort_list_cpu(got);
    expect_same(got, want, "ties through sort_list_cpu, n = " + std::to_string(n));
  }
}

TEST(CpuListSort, WindowRanksOnLanesTheCpuLacksAreAnError) {
  std::vector<Segment> l(3);
  EXPECT_THROW(detail::window_rank_sort(l, 5), Error);
  if (detail::widest_rank_lanes() < 16) {
    EXPECT_THROW(detail::window_rank_sort(l, 16), Error);
  }
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

// Lists loaded from elsewhere (an MPI compositor's shares) and ranked straight into place: the visibility
// order, on every path (window ranks, and the fallback for lists they refuse); and the two-span ranks.
TEST(CpuListSort, GatheredListsComeOutInOrder) {
  std::mt19937 rng(31);
  for (std::size_t n : {0, 1, 2, 5, 17, 18, 40, 257}) {
    const std::vector<Segment> input = tricky_list(n, rng);
    const std::vector<Segment> want = expected(input);
    std::vector<Segment> near = want;
    for (std::size_t b = 0; b < n; b += 9) std::shuffle(near.begin() + b, near.begin() + std::min(n, b + 9), rng);
    for (const std::vector<Segment>* source : {&input, const_cast<const std::vector<Segment>*>(&near)}) {
      std::vector<Segment> l(n, Segment{-1.0f, -1.0f, -1.0f, -1.0f});
      std::size_t loads = 0;
      sort_list_cpu_gathered(l, [&](Segment* out) { std::copy(source->begin(), source->end(), out), ++loads; });
      EXPECT_EQ(loads, n > 0 ? 1u : 0u);
      expect_same(l, want, "gathered, n = " + std::to_string(n));
    }
    for (int lanes : rank_lane_widths()) {
      std::vector<Segment> to(n);
      if (detail::window_rank_sort(std::span<const Segment>(near), to, lanes)) {
        expect_same(to, want, "ranked from one span into another, n = " + std::to_string(n));
      } else {
        EXPECT_GT(n, detail::kRankWindow + 1);
      }
    }
  }
}

}  // namespace
}  // namespace strata
