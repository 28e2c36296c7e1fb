// The paper's bitonic sort against std::sort in DESIGN.md's visibility order: bit-identical lists; and the
// same network as chunked_bitonic drives it, window by window.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "core/error.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/device_memory.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "sorters/bitonic_network.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

// Lists of the given lengths over a W×H image cut in tiles, filled with random segments drawn from few
// distinct values so that many keys tie, and some lists made of one value repeated.
SegmentLists make_lists(int w, int h, int tx, int ty, const std::vector<uint32_t>& lengths, uint32_t seed) {
  TileLayout layout(w, h, tx, ty);
  std::vector<uint32_t> counts(layout.pixel_count());
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = lengths[i % lengths.size()];
  SegmentLists lists;
  lists.allocate(layout, counts);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> few(0, 6);
  std::uniform_real_distribution<float> any(-5.0f, 5.0f);
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    auto l = lists.list(i);
    const int mode = static_cast<int>(i % 3);
    for (auto& s : l) {
      if (mode == 0) s = {any(rng), std::abs(any(rng)), any(rng), any(rng)};
      else if (mode == 1) s = {0.5f * few(rng), 0.25f * few(rng), float(few(rng)), float(few(rng))};
      else s = {1.0f, 2.0f, 3.0f, 4.0f};
    }
  }
  return lists;
}

void sort_on_device(Sorter& sorter, SegmentLists& lists) {
  DeviceLists dev(vulkan());
  sorter.begin_frame();
  for (Batch& b : plan_batches(lists, DeviceLists::max_segments(vulkan()))) {
    b.device = &dev;
    dev.upload(b);
    sorter.sort(b);
    dev.download(b);
  }
}

ModuleInstance<Sorter> bitonic(const std::string& extra = "") {
  return create_module<Sorter>("bitonic", toml::parse(extra), "test", &vulkan());
}

class Bitonic : public testing_support::VulkanTest {};

TEST_F(Bitonic, BitIdenticalToStdSort) {
  const std::vector<uint32_t> lengths = {0, 1, 2, 3, 5, 63, 64, 65, 1000, 4096, 7, 31, 32, 33, 127, 128, 129, 255, 256, 257, 0, 17};
  SegmentLists lists = make_lists(23, 6, 3, 2, lengths, 1);
  SegmentLists expected = lists;
  for (std::size_t i = 0; i < expected.list_count(); ++i) {
    auto l = expected.list(i);
    std::sort(l.begin(), l.end(), visibility_before);
  }
  auto sorter = bitonic();
  sort_on_device(*sorter.impl, lists);
  ASSERT_EQ(lists.segments.size(), expected.segments.size());
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    auto a = lists.list(i), b = expected.list(i);
    ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << "list " << i << " of length " << a.size();
  }
  EXPECT_EQ(count_inversions(lists), 0u);
  EXPECT_GT(sorter->report()["passes"].get<int>(), 60);  // log2(4096) = 12 phases: 78 passes
}

TEST_F(Bitonic, RandomLengthsAcrossManyTiles) {
  std::mt19937 rng(3);
  std::vector<uint32_t> lengths(97);
  for (auto& n : lengths) n = std::uniform_int_distribution<uint32_t>(0, 300)(rng);
  SegmentLists lists = make_lists(64, 48, 8, 6, lengths, 2);
  SegmentLists expected = lists;
  for (std::size_t i = 0; i < expected.list_count(); ++i) {
    auto l = expected.list(i);
    std::sort(l.begin(), l.end(), visibility_before);
  }
  auto sorter = bitonic();
  sort_on_device(*sorter.impl, lists);
  EXPECT_EQ(std::memcmp(lists.segments.data(), expected.segments.data(), lists.segments.size() * sizeof(Segment)), 0);
}

TEST_F(Bitonic, OverflowIsAClearErrorByDefault) {
  SegmentLists lists = make_lists(8, 4, 2, 1, {3, 40, 2}, 4);
  auto sorter = bitonic("max_list = 32");
  try {
    sort_on_device(*sorter.impl, lists);
    FAIL() << "a list longer than max_list must stop the run";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("holds 40 segments, more than max_list = 32"));
    EXPECT_THAT(e.what(), testing::HasSubstr("pixel (1, 0) in tile 0"));
  }
}

TEST_F(Bitonic, TruncateKeepsTheFirstSegmentsAndReportsTheRest) {
  SegmentLists lists = make_lists(8, 4, 2, 1, {3, 40, 2}, 5);
  const SegmentLists original = lists;
  auto sorter = bitonic("max_list = 32\non_overflow = \"truncate\"");
  sort_on_device(*sorter.impl, lists);
  std::size_t long_lists = 0;
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    auto got = lists.list(i);
    auto in = original.list(i);
    std::vector<Segment> want(in.begin(), in.begin() + std::min<std::size_t>(in.size(), 32));
    std::sort(want.begin(), want.end(), visibility_before);
    ASSERT_EQ(std::memcmp(got.data(), want.data(), want.size() * sizeof(Segment)), 0) << "list " << i;
    if (in.size() > 32) {
      ++long_lists;
      for (std::size_t k = 32; k < got.size(); ++k) {
        EXPECT_EQ(got[k].length, 0.0f);  // dropped: a null that adds nothing
        EXPECT_EQ(got[k].z_back, -INFINITY);
      }
    }
  }
  const auto r = sorter->report();
  EXPECT_EQ(r["overflow_lists"].get<std::size_t>(), long_lists);
  EXPECT_EQ(r["dropped_segments"].get<std::size_t>(), long_lists * 8);
}

TEST_F(Bitonic, RefusesAMaxListThatIsNotAPowerOfTwo) {
  EXPECT_THROW(bitonic("max_list = 1000"), Error);
}

// chunked_bitonic's network alone (BitonicNetwork::sort_windows, its row table built on the device): every
// window of `chunk` of every list comes back as std::sort sorts that window, bit for bit, the list otherwise
// untouched, for windows that pad to a whole chunk, a shorter last window and a last window of one
// segment; under a budget that cuts the lists into several submissions, with lists too long for any
// submission, whose windows go up as rows from the host instead. Both memory modes.
TEST(ChunkedBitonicNetwork, EveryWindowSortedAsStdSortSortsItInSubmissionsABudgetCuts) {
  constexpr uint32_t kChunk = 8;
  const std::vector<uint32_t> lengths = {0, 1, 2, 3, 5, 7, 8, 9, 12, 13, 15, 16, 17, 24, 25, 33, 100, 1001, 20000};
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
    SCOPED_TRACE(to_string(mode));
    SegmentLists lists = make_lists(12, 6, 3, 2, lengths, 7);
    SegmentLists expected = lists;
    for (std::size_t i = 0; i < expected.list_count(); ++i) {
      auto l = expected.list(i);
      for (std::size_t c = 0; c < l.size(); c += kChunk)
        std::sort(l.begin() + c, l.begin() + std::min<std::size_t>(c + kChunk, l.size()), visibility_before);
    }
    auto options = [&](uint64_t budget) {
      VulkanContext::Options o;
      o.validation = true;
      o.memory = to_string(mode);
      o.budget_bytes = budget;
      return o;
    };
    // What the lists take on the device, measured without a budget; then room for about 4,000 sorting
    // elements beside them (32 B each, and 24 B a row): the 20,000-segment lists fit no submission.
    uint64_t lists_bytes = 0;
    {
      VulkanContext free_ctx(options(0));
      DeviceLists dev(free_ctx);
      Batch b = plan_batches(lists, lists.segments.size()).front();
      b.device = &dev;
      dev.upload(b);
      lists_bytes = free_ctx.kernel_bytes();
    }
    VulkanContext ctx(options(lists_bytes + 4000 * 44 + 4096));
    DeviceLists dev(ctx);
    std::vector<Batch> batches = plan_batches(lists, lists.segments.size());
    ASSERT_EQ(batches.size(), 1u);
    Batch& b = batches.front();
    b.device = &dev;
    dev.upload(b);
    BitonicNetwork network(ctx);
    GpuSortStats stats;
    network.sort_windows(b, kChunk, dev, stats);
    dev.download(b);
    for (std::size_t i = 0; i < lists.list_count(); ++i) {
      auto got = lists.list(i), want = expected.list(i);
      ASSERT_EQ(std::memcmp(got.data(), want.data(), got.size_bytes()), 0) << "list " << i << " of length " << got.size();
    }
    EXPECT_GT(network.submissions(), 3u);
    EXPECT_GT(network.rows_built(), 0u);
    // Each long list's 2,500 windows, one row each, sent up.
    std::size_t alone = 0;
    for (std::size_t i = 0; i < lists.list_count(); ++i) alone += lists.list_size(i) == 20000;
    EXPECT_EQ(network.rows_sent(), alone * 20000 / kChunk);
  }
}

}  // namespace
}  // namespace strata
