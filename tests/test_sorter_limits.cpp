// Where the approximate sorters break, measured: the k-buffer against the displacement of its input,
// radix against the quantum of its depth key.
#include <gtest/gtest.h>

#include <random>

#include <glm/geometric.hpp>

#include "core/config.hpp"
#include "core/optical_model.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

void run_on_device(const std::string& name, const std::string& params, SegmentLists& lists) {
  auto sorter = create_module<Sorter>(name, toml::parse(params), "test", &vulkan());
  DeviceLists dev(vulkan());
  sorter->begin_frame();
  for (Batch& b : plan_batches(lists, DeviceLists::max_segments(vulkan()))) {
    b.device = &dev;
    dev.upload(b);
    sorter->sort(b);
    dev.download(b);
  }
}

// Lists of n segments, distinct depths, whose incoming order is the visibility order with every segment
// moved by at most m places: position i + U{0..m} re-sorted, which keeps each within m of its place.
SegmentLists displaced_lists(int lists, int n, int m, uint32_t seed) {
  const TileLayout layout(lists, 1, 1, 1);
  SegmentLists out;
  out.allocate(layout, std::vector<uint32_t>(lists, n));
  std::mt19937 rng(seed);
  for (int l = 0; l < lists; ++l) {
    std::vector<std::pair<int, int>> keyed;
    for (int i = 0; i < n; ++i) keyed.emplace_back(i + std::uniform_int_distribution<int>(0, m)(rng), i);
    std::stable_sort(keyed.begin(), keyed.end());
    auto span = out.list(l);
    for (int k = 0; k < n; ++k) {
      const int i = keyed[k].second;  // visibility rank of the segment arriving k-th
      span[k] = {float(n - i) * 0.01f, 0.01f, float(i % 17) / 17.0f, float((i + 5) % 17) / 17.0f};
    }
  }
  return out;
}

class SorterLimits : public testing_support::VulkanTest {};

TEST_F(SorterLimits, KBufferIsExactBelowKAndDegradesMonotonicallyBeyond) {
  const TransferFunction tf({{0.0, 0.9, 0.2, 0.1, 2.0}, {1.0, 0.1, 0.4, 0.9, 40.0}}, 0.0, 1.0);
  std::vector<double> inversions, errors;
  const std::vector<int> ms = {0, 3, 7, 8, 12, 16, 24, 32, 48};
  for (int m : ms) {
    SegmentLists lists = displaced_lists(256, 120, m, 7 + m);
    const SegmentLists input = lists;
    run_on_device("kbuffer", "k = 8", lists);
    const std::size_t inv = count_inversions(lists);
    // Image error: each list composited as the k-buffer left it, against the same list sorted.
    double err = 0.0;
    for (std::size_t i = 0; i < lists.list_count(); ++i) {
      std::vector<Segment> sorted(input.list(i).begin(), input.list(i).end());
      std::sort(sorted.begin(), sorted.end(), visibility_before);
      const glm::dvec4 a = composite_list(tf, lists.list(i)), b = composite_list(tf, sorted);
      err += glm::length(a - b);
    }
    if (m < 8) {
      EXPECT_EQ(inv, 0u) << "displacement " << m << " < k must sort exactly";
      EXPECT_LT(err, 1e-9);
    } else if (m > 8) {
      EXPECT_GT(inv, 0u) << "displacement " << m;
    }
    inversions.push_back(double(inv));
    errors.push_back(err);
  }
  for (std::size_t i = 5; i < ms.size(); ++i) {
    EXPECT_GT(inversions[i], inversions[i - 1]) << "inversions must grow with the displacement (m = " << ms[i] << ")";
    EXPECT_GT(errors[i], errors[i - 1]) << "image error must grow with the displacement (m = " << ms[i] << ")";
  }
}

TEST_F(SorterLimits, KBufferIsExactOnCentroidOrderedConvexLattices) {
  for (const char* dir : {"[-2.6, 1.8, -2.0]", "[0.3, -0.2, -1.0]", "[1.0, 1.0, 1.0]"}) {
    toml::table t = toml::parse(R"(
[mesh]
generate = "lattice"
cells = 8
[image]
width = 48
height = 48
[render]
projector = { name = "scalar", order = "centroid" }
sorter = { name = "kbuffer", k = 8 }
compositor = "sampled"
)");
    apply_override(t, std::string("camera.direction=") + dir);
    Pipeline p(parse_scene(std::move(t), "."), &vulkan());
    const FrameResult f = p.render(0);
    EXPECT_EQ(f.stats.inversions, 0u) << "direction " << dir;
    EXPECT_GT(f.stats.segments, 10000u);
  }
}

// Depths in [1, 2) share sign and exponent (9 bits), so b key bits resolve 2^-(b−9). `ascending`: the
// lists arrive front to back, the reverse of visibility order; otherwise shuffled.
SegmentLists spaced_lists(double gap, bool ascending) {
  const TileLayout layout(64, 1, 1, 1);
  SegmentLists out;
  out.allocate(layout, std::vector<uint32_t>(64, 50));
  std::mt19937 rng(3);
  for (int l = 0; l < 64; ++l) {
    auto span = out.list(l);
    std::vector<int> order(50);
    for (int i = 0; i < 50; ++i) order[i] = i;
    if (!ascending) std::shuffle(order.begin(), order.end(), rng);
    const double base = 1.0 + 0.3 * l / 64.0;
    for (int k = 0; k < 50; ++k) span[k] = {float(base + gap * order[k]), 0.001f, 0.5f, 0.5f};
  }
  return out;
}

TEST_F(SorterLimits, RadixWithFewKeyBitsIsExactAboveItsQuantumAndReportsInversionsBelow) {
  for (int bits : {16, 24}) {
    const double quantum = std::ldexp(1.0, -(bits - 9));
    SegmentLists wide = spaced_lists(2.0 * quantum, false);
    run_on_device("radix", "key_bits = " + std::to_string(bits), wide);
    EXPECT_EQ(count_inversions(wide), 0u) << bits << " bits, gaps of two quanta";

    SegmentLists close = spaced_lists(0.1 * quantum, true);
    run_on_device("radix", "key_bits = " + std::to_string(bits), close);
    EXPECT_GT(count_inversions(close), 0u) << bits << " bits, gaps of a tenth of a quantum";

    toml::table t = toml::parse("[mesh]\ngenerate = \"lattice\"\ncells = 12\n[image]\nwidth = 32\nheight = 32\n[render]\ncompositor = \"sampled\"\n");
    apply_override(t, "render.sorter.name=radix");
    apply_override(t, "render.sorter.key_bits=" + std::to_string(bits));
    Pipeline p(parse_scene(std::move(t), "."), &vulkan());
    const FrameResult f = p.render(0);
    EXPECT_EQ(p.run_record(f)["modules"]["sorter"]["report"]["inversions"].get<std::size_t>(), f.stats.inversions);
  }
}

}  // namespace
}  // namespace strata
