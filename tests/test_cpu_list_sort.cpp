// sort_list_cpu against std::stable_sort with the visibility comparator (a second, independent method),
// on each of its three paths and across its limits, with the inputs that break a radix sort on floats:
// negative depths, −0 beside +0, runs of equal depth broken only by the other keys, huge and tiny values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "core/cpu_list_sort.hpp"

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
