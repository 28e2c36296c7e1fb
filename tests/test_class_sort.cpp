// The segmented sort by size class (core/vulkan/segmented_sort.hpp) against std::sort by DESIGN.md's visibility
// order, bit for bit: each class forced on lists of every awkward length (0, 1, 2, odd, powers of two ±
// 1, past a chunk, 50,000 and 150,001), the subgroup class also at emulated widths of 16, 32 and 64
// lanes (shared memory for shuffles) beside the device's own and at every subgroup size the device lets a
// pipeline require, the measured bounds, both memory modes.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <random>

#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/segmented_sort.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

// Lists of the given lengths: distinct values, many ties, all equal, equal depths with other keys apart.
SegmentLists make_lists(const std::vector<uint32_t>& lengths, uint32_t seed) {
  SegmentLists lists;
  // One list a row, so that batches may cut between any two lists.
  lists.allocate(TileLayout(1, static_cast<int>(lengths.size()), 1, 1), lengths);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> few(0, 5);
  std::uniform_real_distribution<float> any(-10.0f, 10.0f);
  for (std::size_t i = 0; i < lists.list_count(); ++i)
    for (auto& s : lists.list(i)) {
      switch (i % 4) {
        case 0: s = {any(rng), std::abs(any(rng)), any(rng), any(rng)}; break;
        case 1: s = {0.5f * few(rng), 0.25f * few(rng), float(few(rng)), float(few(rng))}; break;
        case 2: s = {3.0f, 1.0f, 2.0f, 2.0f}; break;
        default: s = {0.5f, 0.25f * few(rng), float(few(rng)), 1.0f}; break;
      }
    }
  return lists;
}

// Sorts every list with `sort` on the device (in batches of at most `batch` segments), back on the host.
void run(SegmentedSort& sort, const VulkanContext& ctx, SegmentLists& lists, uint64_t batch = UINT64_MAX) {
  DeviceLists dev(ctx);
  sort.reset_counts();
  GpuSortStats stats;
  for (Batch& b : plan_batches(lists, std::min(batch, DeviceLists::max_segments(ctx)))) {
    b.device = &dev;
    dev.upload(b);
    sort.sort(b, stats);
    dev.download(b);
  }
}

void expect_sorted_like_std(const SegmentLists& got, const SegmentLists& input) {
  ASSERT_EQ(got.offsets, input.offsets);
  for (std::size_t i = 0; i < got.list_count(); ++i) {
    std::vector<Segment> want(input.list(i).begin(), input.list(i).end());
    std::sort(want.begin(), want.end(), visibility_before);
    auto l = got.list(i);
    if (l.empty()) continue;  // memcmp may not be given an empty vector's null data
    ASSERT_EQ(std::memcmp(l.data(), want.data(), l.size_bytes()), 0) << "list " << i << " (length " << l.size() << ")";
  }
}

const std::vector<uint32_t> kLengths = {0,  1,   2,   3,   7,   8,   9,   15,  16,  17,   31,   32,   33,   63,  64,
                                        65, 127, 128, 129, 255, 256, 257, 511, 513, 1023, 1024, 1025, 2049, 5000};

class SegmentedSortTest : public testing_support::VulkanTest, public testing::WithParamInterface<MemoryMode> {};

TEST_P(SegmentedSortTest, EachClassAloneGivesStdSortsBits) {
  const VulkanContext& ctx = vulkan(GetParam());
  SegmentedSort sort(ctx);
  std::vector<uint32_t> lengths = kLengths;
  lengths.push_back(sort.thread_capacity() + 1);  // past the thread class too
  const SegmentLists input = make_lists(lengths, 11);
  struct Forced {
    const char* name;
    ClassBounds bounds;
    SortClass expect;
  };
  // Each class takes every list it can hold; what is longer goes to the global class (chunks + merges).
  for (const Forced& f : {Forced{"thread", {sort.thread_capacity(), 0, 0}, kThreadClass},
                          Forced{"subgroup", {0, sort.subgroup_capacity(), 0}, kSubgroupClass},
                          Forced{"workgroup", {0, 0, SegmentedSort::kWorkgroupCapacity}, kWorkgroupClass},
                          Forced{"small chunks", {0, 0, 64}, kWorkgroupClass},
                          Forced{"workgroup", {16, sort.subgroup_capacity(), 512}, kWorkgroupClass}}) {
    SCOPED_TRACE(f.name);
    if (f.expect == kSubgroupClass && sort.subgroup_capacity() == 0) continue;
    sort.set_bounds(f.bounds);
    SegmentLists lists = input;
    run(sort, ctx, lists);
    expect_sorted_like_std(lists, input);
    const auto per = sort.report()["lists_per_class"];
    // The lists the device counted in each class (sort_classes.comp) are those the host's class_of puts there.
    std::array<uint64_t, kClassCount> want{};
    for (const uint32_t n : lengths) ++want[sort.class_of(n)];
    const char* names[kClassCount] = {"thread", "subgroup", "workgroup", "global"};
    for (int c = 0; c < kClassCount; ++c) EXPECT_EQ(per[names[c]].get<uint64_t>(), want[c]) << names[c];
    EXPECT_GT(per[std::string(f.name) == "small chunks" ? "workgroup" : f.name].get<uint64_t>(), 0u);
    EXPECT_GT(per["global"].get<uint64_t>(), 0u) << "some lists are past every class and must be chunked and merged";
    if (f.expect == kThreadClass) {
      EXPECT_GT(sort.report()["handed_on_by_thread_class"].get<uint64_t>(), 0u)
          << "long random lists exceed the thread class's shift budget and must go on to their length's class";
    }
  }
}

// Long lists that come nearly ordered (a deep list seen end-on): the thread class sorts them within its
// budget and hands none on; the result is still std::sort's.
TEST_P(SegmentedSortTest, NearlyOrderedLongListsStayInTheThreadClass) {
  const VulkanContext& ctx = vulkan(GetParam());
  SegmentedSort sort(ctx);
  sort.set_bounds({sort.thread_capacity(), 0, 0});
  SegmentLists input = make_lists({3000, 5000, 1500}, 14);
  std::mt19937 rng(3);
  for (std::size_t i = 0; i < input.list_count(); ++i) {
    auto l = input.list(i);
    std::sort(l.begin(), l.end(), visibility_before);
    for (std::size_t k = 0; k + 3 < l.size(); k += 7) std::swap(l[k], l[k + 1 + rng() % 3]);  // displaced by at most 3
  }
  SegmentLists lists = input;
  run(sort, ctx, lists);
  expect_sorted_like_std(lists, input);
  EXPECT_EQ(sort.report()["lists_per_class"]["thread"].get<uint64_t>(), 3u);
  EXPECT_EQ(sort.report()["handed_on_by_thread_class"].get<uint64_t>(), 0u);
}

// Every list within the subgroup class's capacity sorted by it alone, as std::sort sorts it, at `width` lanes.
void expect_subgroup_class_sorts(SegmentedSort& sort, const VulkanContext& ctx, const SegmentLists& input, uint32_t width) {
  ASSERT_EQ(sort.subgroup_capacity(), width * SegmentedSort::kPerLane);
  sort.set_bounds({0, sort.subgroup_capacity(), 0});
  SegmentLists lists = input;
  run(sort, ctx, lists);
  expect_sorted_like_std(lists, input);
  EXPECT_GT(sort.report()["lists_per_class"]["subgroup"].get<uint64_t>(), 10u);
  EXPECT_EQ(sort.report()["subgroup_width"].get<uint32_t>(), width);
}

TEST_P(SegmentedSortTest, EmulatedSubgroupWidthsGiveStdSortsBits) {
  const VulkanContext& ctx = vulkan(GetParam());
  const SegmentLists input = make_lists(kLengths, 12);
  for (uint32_t width : {16u, 32u, 64u}) {
    SCOPED_TRACE("emulated width " + std::to_string(width));
    SegmentedSort sort(ctx, width);
    expect_subgroup_class_sorts(sort, ctx, input, width);
  }
}

TEST_P(SegmentedSortTest, EverySubgroupSizeTheDeviceCanRequireGivesStdSortsBits) {
  // VK_EXT_subgroup_size_control: the subgroup class's pipeline built at each size the device lets a
  // pipeline require (lavapipe: 8 alone; a discrete GPU 32, or 32 and 64), full subgroups where offered.
  const VulkanContext& ctx = vulkan(GetParam());
  const std::vector<uint32_t> sizes = ctx.required_subgroup_sizes();
  if (sizes.empty() || !ctx.subgroup_shuffle()) GTEST_SKIP() << "this device lets no pipeline require a subgroup size";
  const SegmentLists input = make_lists(kLengths, 13);
  for (uint32_t size : sizes) {
    if (size > ComputeKernel::kLocalSize) continue;
    SCOPED_TRACE("subgroups of " + std::to_string(size));
    SegmentedSort sort(ctx, 0, size);
    expect_subgroup_class_sorts(sort, ctx, input, size);
  }
}

// The subgroup class's pipeline on devices this machine does not have, their offers as their drivers report
// them (gpuinfo.org): worked by hand from VK_EXT_subgroup_size_control's rules for a 64-invocation workgroup.
TEST(SubgroupPlan, DevicesThisMachineDoesNotHave) {
  auto plan = [](SubgroupOffer o, uint32_t asked = 0) {
    const SubgroupPlan p = plan_subgroup_class(o, asked);
    return std::vector<uint32_t>{p.width, p.required, p.capacity_width, p.full};
  };
  using V = std::vector<uint32_t>;
  EXPECT_EQ(plan({8, 8, 8, {8}, true, true}), (V{8, 0, 8, 1})) << "lavapipe";
  EXPECT_EQ(plan({32, 32, 32, {32}, true, true}), (V{32, 0, 32, 1})) << "NVIDIA";
  EXPECT_EQ(plan({64, 32, 64, {32, 64}, true, true}), (V{64, 0, 32, 1})) << "AMD RDNA: its capacity follows the least size";
  EXPECT_EQ(plan({64, 32, 64, {32, 64}, true, true}, 32), (V{32, 32, 32, 1})) << "AMD asked for 32";
  EXPECT_EQ(plan({16, 8, 32, {8, 16, 32}, true, true}), (V{16, 0, 8, 1})) << "Intel";
  EXPECT_EQ(plan({64, 64, 128, {64, 128}, true, true}), (V{64, 64, 64, 1})) << "Adreno: 128 lanes may not be full in 64 invocations";
  EXPECT_EQ(plan({128, 64, 128, {64, 128}, true, true}), (V{64, 64, 64, 1})) << "Adreno running 128 by default";
  EXPECT_EQ(plan({64, 64, 128, {}, false, true}), (V{64, 0, 64, 0})) << "128-lane device without size control: not full";
  EXPECT_EQ(plan({128, 128, 128, {}, false, true}), (V{0, 0, 0, 0})) << "subgroups wider than a workgroup: no class";
  EXPECT_EQ(plan({32, 32, 32, {32}, true, false}), (V{0, 0, 0, 0})) << "no compute shuffles: no class";
  EXPECT_EQ(plan({32, 32, 32, {32}, false, true}), (V{32, 0, 32, 0})) << "no full subgroups to require";
}

TEST_P(SegmentedSortTest, MeasuredBoundsAndHugeListsGiveStdSortsBits) {
  const VulkanContext& ctx = vulkan(GetParam());
  SegmentedSort sort(ctx);
  sort.measure();
  const nlohmann::json r = sort.report();
  ASSERT_TRUE(r["measured"].is_object());
  EXPECT_GT(r["bounds"]["thread"].get<uint32_t>(), 0u) << "the thread class wins some lengths everywhere";
  std::vector<uint32_t> lengths = kLengths;
  lengths.push_back(50000);
  lengths.push_back(150001);
  const SegmentLists input = make_lists(lengths, 13);
  SegmentLists lists = input;
  run(sort, ctx, lists);
  expect_sorted_like_std(lists, input);
  // The same in small batches: lists stay whole within a batch, so the huge ones travel alone.
  SegmentLists small = input;
  run(sort, ctx, small, 160000);
  expect_sorted_like_std(small, input);
}

INSTANTIATE_TEST_SUITE_P(Memory, SegmentedSortTest, testing::Values(MemoryMode::mapped, MemoryMode::staged),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace strata
