// The device sorters' tables built on the device (core/vulkan/list_plan.hpp), read back and checked
// against what a table must be, worked out here from the lists' lengths: every list that fits a tile is in
// exactly one, tiles hold whole consecutive lists of one block and no more than a chunk, and none could
// have taken the list after it (the greedy packing the host used to do); every chunk of a long list is one
// tile; the long-list table lists exactly the long lists in order with running sums of their segments and
// merge spans; the totals the device measured (which size the tables) are those. Batches that start
// mid-frame, both memory modes.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <utility>

#include <glm/vec4.hpp>

#include "core/batch.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/list_plan.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

// Lengths of every kind a plan meets: empty and single lists (in no tile of their own), lists that share
// tiles, lists that nearly fill one, and lists longer than a chunk.
std::vector<uint32_t> lengths_for(uint32_t chunk, std::size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> kind(0, 19);
  std::vector<uint32_t> n(count);
  for (auto& x : n) {
    const int k = kind(rng);
    if (k < 7) x = std::uniform_int_distribution<uint32_t>(0, 3)(rng);
    else if (k < 15) x = std::uniform_int_distribution<uint32_t>(4, chunk / 4)(rng);
    else if (k < 18) x = std::uniform_int_distribution<uint32_t>(chunk / 2, chunk)(rng);
    else x = std::uniform_int_distribution<uint32_t>(chunk + 1, 4 * chunk + 3)(rng);
  }
  return n;
}

SegmentLists lists_of(const std::vector<uint32_t>& lengths) {
  SegmentLists lists;
  lists.allocate(TileLayout(1, static_cast<int>(lengths.size()), 1, 1), lengths);  // a list a row: batches cut anywhere
  for (std::size_t i = 0; i < lists.list_count(); ++i)
    for (auto& s : lists.list(i)) s = {1.0f, 1.0f, 0.0f, 0.0f};
  return lists;
}

template <class T>
std::vector<T> read(const VulkanContext& ctx, const Buffer& b, std::size_t n) {
  std::vector<T> out(n);
  if (n) download(ctx, b, 0, out.data(), n * sizeof(T));
  return out;
}

// The tables of one batch against what they must be; `tiles`: radix's plan, else long lists only.
void check_batch(const VulkanContext& ctx, ListPlan& plan, const Batch& batch, uint32_t chunk, uint32_t long_above, bool tiles) {
  const uint32_t span = 4;
  DeviceLists dev(ctx);
  dev.upload(batch);
  GpuSortStats stats;
  const ListPlanShape shape = plan.measure(dev, chunk, tiles ? chunk : long_above, span, tiles, stats);
  ctx.run([&](VkCommandBuffer cmd) { plan.record(cmd, dev, shape, stats); });

  const SegmentLists& lists = *batch.lists;
  const uint32_t count = static_cast<uint32_t>(batch.list_count());
  auto size = [&](uint32_t local) { return static_cast<uint32_t>(lists.list_size(batch.list_begin + local)); };
  auto offset = [&](uint32_t local) { return static_cast<uint32_t>(lists.offsets[batch.list_begin + local] - batch.segment_begin); };
  const uint32_t above = tiles ? chunk : long_above;

  // The long-list table: the long lists in list order, with running sums.
  std::vector<uint32_t> longs;
  for (uint32_t i = 0; i < count; ++i)
    if (size(i) > above) longs.push_back(i);
  ASSERT_EQ(shape.long_lists, longs.size());
  const auto table = read<glm::uvec4>(ctx, plan.long_lists(), longs.size());
  uint32_t elements = 0, spans = 0;
  for (std::size_t j = 0; j < longs.size(); ++j) {
    const uint32_t n = size(longs[j]);
    EXPECT_EQ(table[j], glm::uvec4(elements, offset(longs[j]), n, spans)) << "long list " << j << " (list " << longs[j] << ")";
    elements += n;
    spans += (n + span - 1) / span;
  }
  EXPECT_EQ(shape.long_elements, elements);
  EXPECT_EQ(shape.spans, spans);
  uint32_t longest = 0;
  for (const uint32_t i : longs) longest = std::max(longest, size(i));
  EXPECT_EQ(shape.longest, longest);
  if (!tiles) return;

  const auto got = read<glm::uvec4>(ctx, plan.tile_table(), shape.tile_count());
  std::map<uint32_t, uint32_t> tile_of;        // list → its short tile
  std::set<std::pair<uint32_t, uint32_t>> chunks;  // (list, first segment) of each chunk tile
  for (std::size_t t = 0; t < got.size(); ++t) {
    const glm::uvec4 tile = got[t];
    SCOPED_TRACE("tile " + std::to_string(t) + ": lists " + std::to_string(tile.x) + " + " + std::to_string(tile.y));
    ASSERT_GE(tile.y, 1u);
    ASSERT_LE(tile.x + tile.y, count);
    if (tile.y == 1 && size(tile.x) > chunk) {
      const uint32_t c = tile.z - offset(tile.x);
      EXPECT_EQ(c % chunk, 0u);
      EXPECT_EQ(tile.w, std::min(chunk, size(tile.x) - c));
      EXPECT_TRUE(chunks.insert({tile.x, c}).second) << "a chunk twice";
      continue;
    }
    EXPECT_EQ(tile.x / ListPlan::kBlock, (tile.x + tile.y - 1) / ListPlan::kBlock) << "a tile across a block";
    EXPECT_EQ(tile.z, offset(tile.x));
    uint32_t total = 0;
    for (uint32_t i = tile.x; i < tile.x + tile.y; ++i) {
      EXPECT_LE(size(i), chunk);
      total += size(i);
      EXPECT_TRUE(tile_of.emplace(i, uint32_t(t)).second) << "list " << i << " in two tiles";
    }
    EXPECT_EQ(tile.w, total);
    EXPECT_LE(total, chunk);
    EXPECT_GT(total, 1u) << "a tile with nothing to sort";
    const uint32_t next = tile.x + tile.y;
    if (next < count && next / ListPlan::kBlock == tile.x / ListPlan::kBlock && size(next) <= chunk) {
      EXPECT_GT(total + size(next), chunk) << "the tile could have taken list " << next;
    }
  }
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t n = size(i);
    if (n > chunk) {
      for (uint32_t c = 0; c < n; c += chunk) EXPECT_TRUE(chunks.count({i, c})) << "list " << i << " lacks its chunk at " << c;
    } else if (n > 1) {
      EXPECT_TRUE(tile_of.count(i)) << "list " << i << " (" << n << " segments) in no tile";
    }
  }
  std::size_t expected_chunks = 0;
  for (uint32_t i = 0; i < count; ++i)
    if (size(i) > chunk) expected_chunks += (size(i) + chunk - 1) / chunk;
  EXPECT_EQ(chunks.size(), expected_chunks);
  EXPECT_EQ(shape.chunk_tiles, expected_chunks);
}

class ListPlanTest : public testing_support::VulkanTest, public testing::WithParamInterface<MemoryMode> {};

TEST_P(ListPlanTest, TilesAndLongListsAreWhatTheLengthsMake) {
  const VulkanContext& ctx = vulkan(GetParam());
  ListPlan plan(ctx);
  for (const uint32_t chunk : {64u, 512u}) {
    SegmentLists lists = lists_of(lengths_for(chunk, 1500, chunk));
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    // The whole frame in one batch, then in batches that start mid-frame (batch-local lists and offsets).
    for (const uint64_t cap : {uint64_t{1} << 30, uint64_t{chunk} * 40}) {
      for (const Batch& b : plan_batches(lists, cap)) {
        SCOPED_TRACE("batch from list " + std::to_string(b.list_begin));
        check_batch(ctx, plan, b, chunk, chunk, true);
        check_batch(ctx, plan, b, chunk, 3 * chunk, false);
      }
    }
  }
}

// Nothing to tile or merge, a single list, and one list with more chunks than a serial loop on lavapipe
// could afford (the chunk tiles are one invocation each).
TEST_P(ListPlanTest, EdgeBatches) {
  const VulkanContext& ctx = vulkan(GetParam());
  ListPlan plan(ctx);
  for (const auto& lengths : {std::vector<uint32_t>{0, 0, 1}, std::vector<uint32_t>{2}, std::vector<uint32_t>{1, 150001, 3}}) {
    SegmentLists lists = lists_of(lengths);
    for (const Batch& b : plan_batches(lists, uint64_t{1} << 30)) check_batch(ctx, plan, b, 2, 2, true);
  }
}

INSTANTIATE_TEST_SUITE_P(Memory, ListPlanTest, testing::Values(MemoryMode::mapped, MemoryMode::staged),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace strata
