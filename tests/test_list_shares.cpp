// A compositor's lists held as N received shares (core/list_shares.hpp): gathered segment ranges against
// the lists the shares were cut from, and the image stage fed by a gather against the same lists whole,
// host and device paths, bit for bit.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "core/list_shares.hpp"
#include "core/pipeline/image_stage.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

const std::filesystem::path kSource = STRATA_SOURCE_DIR;

// A compositor's lists: the lists of `c`'s tiles filled (lengths 0..40, now and then 300), every other one
// empty, each segment distinct.
SegmentLists compositor_lists(const TileLayout& layout, int c, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint32_t> counts(layout.pixel_count(), 0);
  for (std::size_t l = layout.group_begin(c); l < layout.group_end(c); ++l) counts[l] = rng() % 97 == 0 ? 300 : rng() % 41;
  SegmentLists lists;
  lists.allocate(layout, counts);
  std::uniform_real_distribution<float> z(-1.0f, 1.0f), len(0.001f, 0.1f), s(0.0f, 1.0f);
  for (Segment& seg : lists.segments) seg = {z(rng), len(rng), s(rng), s(rng)};
  return lists;
}

// The lists [begin, end) of `whole` cut into `n` shares at random points of each list, as n projection
// ranks would have sent them: each share's offsets start where its sender's lists happened to put them.
struct Cut {
  std::vector<std::vector<uint64_t>> offsets;
  std::vector<std::vector<Segment>> segments;
  std::vector<ListShare> shares() const {
    std::vector<ListShare> out;
    for (std::size_t p = 0; p < offsets.size(); ++p) out.push_back({offsets[p].data(), segments[p].data()});
    return out;
  }
};
Cut cut(const SegmentLists& whole, std::size_t begin, std::size_t end, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  Cut c;
  c.offsets.assign(n, {});
  c.segments.assign(n, {});
  for (int p = 0; p < n; ++p) c.offsets[p].push_back(1000 * p + 7);
  for (std::size_t l = begin; l < end; ++l) {
    const auto list = whole.list(l);
    std::vector<std::size_t> at{0, list.size()};
    for (int p = 1; p < n; ++p) at.push_back(list.empty() ? 0 : rng() % (list.size() + 1));
    std::sort(at.begin(), at.end());
    for (int p = 0; p < n; ++p) {
      c.segments[p].insert(c.segments[p].end(), list.begin() + at[p], list.begin() + at[p + 1]);
      c.offsets[p].push_back(c.offsets[p].back() + (at[p + 1] - at[p]));
    }
  }
  return c;
}

bool same_bits(const Segment* a, const Segment* b, std::size_t n) { return std::memcmp(a, b, n * sizeof(Segment)) == 0; }

TEST(ListShares, GatheredRangesAreTheListsTheSharesWereCutFrom) {
  const TileLayout layout(64, 48, 4, 3, 3, 5);
  for (int c = 0; c < 3; ++c)
    for (int n : {1, 2, 3, 5}) {
      const SegmentLists whole = compositor_lists(layout, c, 11 + c);
      const Cut parts = cut(whole, layout.group_begin(c), layout.group_end(c), n, 7 * n + c);
      SegmentLists lists;
      ListShares shares;
      shares.assign(lists, layout, layout.group_begin(c), layout.group_end(c), parts.shares());
      ASSERT_EQ(lists.offsets, whole.offsets) << "c " << c << ", " << n << " shares";
      ASSERT_EQ(lists.segments.size(), whole.segments.size());
      // Ranges that start and end inside lists, single segments, the whole frame; one and three threads.
      std::mt19937 rng(3);
      const uint64_t total = whole.segments.size();
      std::vector<std::pair<uint64_t, uint64_t>> ranges{{0, total}, {0, 1}, {total - 1, 1}, {0, 0}};
      for (int k = 0; k < 40; ++k) {
        const uint64_t a = rng() % total;
        ranges.push_back({a, rng() % (total - a + 1)});
      }
      for (int threads : {1, 3}) {
        shares.set_threads(threads);
        for (auto [first, count] : ranges) {
          std::vector<Segment> out(count + 1, Segment{-7.0f, -7.0f, -7.0f, -7.0f});
          shares.gather(first, count, out.data());
          ASSERT_TRUE(same_bits(out.data(), whole.segments.data() + first, count)) << first << " + " << count;
          ASSERT_EQ(out[count].z_back, -7.0f) << "wrote past the range";
        }
      }
      // List by list, as a gathering compositor asks: each list whole, nothing past it, nothing for a list
      // outside this compositor's range.
      for (std::size_t l = 0; l < whole.list_count(); ++l) {
        const uint64_t n = whole.offsets[l + 1] - whole.offsets[l];
        std::vector<Segment> out(n + 1, Segment{-7.0f, -7.0f, -7.0f, -7.0f});
        shares.gather_list(l, out.data());
        ASSERT_TRUE(same_bits(out.data(), whole.segments.data() + whole.offsets[l], n)) << "list " << l;
        ASSERT_EQ(out[n].z_back, -7.0f) << "wrote past list " << l;
      }
    }
}

// The image stage on lists gathered from shares against the same lists whole: the same colours and, in
// the end, the same sorted lists, bit for bit. `host_pass`: whether the stage gathers in a pass of its own
// (phase `build`) rather than in the upload or the compositor.
void expect_gather_changes_nothing(const Scene& scene, VulkanContext* vulkan, bool host_pass) {
  const TileLayout layout(64, 48, 4, 3, 2, 9);
  const TransferFunction tf(TransferFunction::default_points(), 0.0, 1.0);
  const int c = 1;
  SegmentLists whole = compositor_lists(layout, c, 21);
  const Cut parts = cut(whole, layout.group_begin(c), layout.group_end(c), 3, 4);
  ImageStage stage(scene, vulkan);
  PhaseTimes ph_whole, ph_gathered;
  std::size_t batches = 0;
  const std::vector<glm::vec4> expected = stage.run(whole, tf, ph_whole, batches);
  SegmentLists lists;
  ListShares shares;
  shares.assign(lists, layout, layout.group_begin(c), layout.group_end(c), parts.shares());
  const std::vector<glm::vec4> got = stage.run(lists, tf, ph_gathered, batches, nullptr, &shares);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) ASSERT_EQ(std::memcmp(&got[i], &expected[i], sizeof(glm::vec4)), 0) << "list " << i;
  ASSERT_EQ(lists.segments.size(), whole.segments.size());
  EXPECT_TRUE(same_bits(lists.segments.data(), whole.segments.data(), whole.segments.size()));
  EXPECT_EQ(ph_whole.build, 0.0);
  EXPECT_EQ(ph_gathered.build > 0.0, host_pass);
  EXPECT_GT(batches, 1u);
}

Scene scene_with(std::vector<std::string> sets) {
  sets.push_back("render.batch_segments=1500");
  return load_scene(kSource / "configs/default.toml", sets);
}

// The cpu sorter gathers each list as it ranks it into place; a host sorter that does not gather (bucketed
// on the host) gets each batch gathered before it; fused, the CPU compositor gathers each list as it loads it.
TEST(ListShares, HostImageStageFromSharesIsTheSame) {
  expect_gather_changes_nothing(scene_with({"render.sorter=cpu", "render.compositor=cpu"}), nullptr, false);
  expect_gather_changes_nothing(scene_with({"render.sorter.name=bucketed", "render.sorter.placement=host", "render.compositor=cpu"}),
                                nullptr, true);
  expect_gather_changes_nothing(scene_with({"render.sorter=cpu", "render.compositor.name=cpu", "render.compositor.fused=true"}),
                                nullptr, false);
}

class DeviceListShares : public testing_support::VulkanTest {};

// Sorted on the device, the batch is gathered as it is uploaded (mapped in place, or through staging, on
// the main thread or, overlapped, on the upload thread);
// sorted on the host, gathered by the cpu sorter and uploaded for the device's compositor.
TEST_F(DeviceListShares, DeviceImageStageFromSharesIsTheSame) {
  for (MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
    SCOPED_TRACE(mode == MemoryMode::mapped ? "mapped" : "staged");
    expect_gather_changes_nothing(scene_with({"render.sorter=radix", "render.compositor=exact"}), &testing_support::vulkan(mode),
                                  false);
    // Each next batch gathered by the upload thread while the device sorts the one before.
    expect_gather_changes_nothing(scene_with({"render.sorter=radix", "render.compositor=exact", "render.overlap_uploads=true"}),
                                  &testing_support::vulkan(mode), false);
    expect_gather_changes_nothing(scene_with({"render.sorter=radix", "render.compositor.name=cpu"}), &testing_support::vulkan(mode),
                                  false);
    expect_gather_changes_nothing(scene_with({"render.sorter=cpu", "render.compositor=exact"}), &testing_support::vulkan(mode), false);
  }
}

}  // namespace
}  // namespace strata
