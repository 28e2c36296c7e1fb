// The conformance suite every registered sorter gets, by name from the registry: exact sorters must give
// std::sort's lists bit for bit; approximate ones must return a permutation of each list and report the
// inversions they leave. A sorter added to the registry is tested here without a line written for it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "tests/registered.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

// Every registered sorter with its defaults, plus variants that reach paths the defaults leave out
// (merging after short chunks, the device placement of bucketed). A variant is "name key=value ...".
std::vector<std::string> sorter_names() {
  std::vector<std::string> names = registered_names<Sorter>();
  for (const char* v : {"bucketed placement=\"device\"", "chunked_bitonic chunk=64", "radix chunk=32", "bucketed placement=\"device\" medium=64",
                        "kbuffer k=1"})
    names.push_back(v);
  return names;
}

ModuleInstance<Sorter> make(const std::string& variant) {
  const auto space = variant.find(' ');
  std::string params = space == std::string::npos ? "" : variant.substr(space + 1);
  std::replace(params.begin(), params.end(), ' ', '\n');
  return create_module<Sorter>(variant.substr(0, space), toml::parse(params), "test", &vulkan());
}

std::string test_name(const std::string& variant) {
  std::string n;
  for (char c : variant) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return n;
}

// Runs `sorter` over every batch of `lists`, moving them to the device and back when it sorts there.
void run(Sorter& sorter, SegmentLists& lists, uint64_t batch_segments = UINT64_MAX) {
  DeviceLists dev(vulkan());
  sorter.begin_frame();
  const bool device = sorter.residence() == Residence::device;
  for (Batch& b : plan_batches(lists, device ? std::min(batch_segments, DeviceLists::max_segments(vulkan())) : batch_segments)) {
    b.device = &dev;
    if (device) dev.upload(b);
    sorter.sort(b);
    if (device) dev.download(b);
  }
}

SegmentLists lists_of(int w, int h, int tx, int ty, const std::function<uint32_t(std::size_t)>& length, uint32_t seed) {
  TileLayout layout(w, h, tx, ty);
  std::vector<uint32_t> counts(layout.pixel_count());
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = length(i);
  SegmentLists lists;
  lists.allocate(layout, counts);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> few(0, 5);
  std::uniform_real_distribution<float> any(-10.0f, 10.0f);
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    const int mode = static_cast<int>(i % 4);
    for (auto& s : lists.list(i)) {
      if (mode == 0) s = {any(rng), std::abs(any(rng)), any(rng), any(rng)};       // distinct keys
      else if (mode == 1) s = {0.5f * few(rng), 0.25f * few(rng), float(few(rng)), float(few(rng))};  // many ties
      else if (mode == 2) s = {3.0f, 1.0f, 2.0f, 2.0f};                             // all equal
      else s = {0.5f, 0.25f * few(rng), float(few(rng)), 1.0f};                      // equal depths, other keys differ
    }
  }
  return lists;
}

SegmentLists sorted_copy(const SegmentLists& lists) {
  SegmentLists out = lists;
  for (std::size_t i = 0; i < out.list_count(); ++i) {
    auto l = out.list(i);
    std::sort(l.begin(), l.end(), visibility_before);
  }
  return out;
}

// Exact: identical bits. Approximate: each list a permutation of the input (compared after sorting).
void expect_conformant(const Sorter& sorter, const SegmentLists& got, const SegmentLists& input) {
  const SegmentLists want = sorted_copy(input);
  ASSERT_EQ(got.segments.size(), want.segments.size());
  if (sorter.exact()) {
    for (std::size_t i = 0; i < got.list_count(); ++i) {
      auto a = got.list(i), b = want.list(i);
      ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << "list " << i << " (length " << a.size() << ")";
    }
    EXPECT_EQ(count_inversions(got), 0u);
  } else {
    const SegmentLists resorted = sorted_copy(got);
    ASSERT_EQ(std::memcmp(resorted.segments.data(), want.segments.data(), want.segments.size() * sizeof(Segment)), 0)
        << "an approximate sorter must still return every segment of every list";
  }
}

class SorterConformance : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

TEST_P(SorterConformance, ShortOddAndTiedListsAcrossTiles) {
  static const uint32_t lengths[] = {0, 1, 2, 3, 5, 7, 16, 17, 31, 32, 33, 63, 64, 65, 100, 255, 256, 257, 1000, 4};
  SegmentLists lists = lists_of(41, 13, 4, 3, [](std::size_t i) { return lengths[i % std::size(lengths)]; }, 11);
  const SegmentLists input = lists;
  auto s = make(GetParam());
  run(*s.impl, lists);
  expect_conformant(*s.impl, lists, input);
}

TEST_P(SorterConformance, ManySmallBatches) {
  SegmentLists lists = lists_of(32, 32, 4, 4, [](std::size_t i) { return static_cast<uint32_t>((i * 37) % 70); }, 12);
  const SegmentLists input = lists;
  auto s = make(GetParam());
  run(*s.impl, lists, 5000);
  expect_conformant(*s.impl, lists, input);
}

TEST_P(SorterConformance, EmptyTilesAndOneHugeList) {
  // 3×3 tiles, nothing in any tile but the centre one, where a single pixel holds a long list.
  auto s = make(GetParam());
  const uint32_t huge = static_cast<uint32_t>(std::min<std::size_t>(s->max_list(), 20000));
  SegmentLists lists = lists_of(30, 30, 3, 3, [&](std::size_t i) { return i == 4 * 100 + 45 ? huge : 0u; }, 13);
  const SegmentLists input = lists;
  run(*s.impl, lists);
  expect_conformant(*s.impl, lists, input);
  SegmentLists empty = lists_of(8, 8, 2, 2, [](std::size_t) { return 0u; }, 14);
  run(*s.impl, empty);
  EXPECT_TRUE(empty.segments.empty());
}

TEST_P(SorterConformance, ListsOverAHundredThousandOrAClearError) {
  SegmentLists lists = lists_of(6, 2, 2, 1, [](std::size_t i) { return i == 3 ? 150001u : static_cast<uint32_t>(i * 5); }, 15);
  const SegmentLists input = lists;
  auto s = make(GetParam());
  if (s->max_list() < 150001) {
    EXPECT_THROW(run(*s.impl, lists), Error) << "a list beyond the method's limit must stop the run";
    return;
  }
  run(*s.impl, lists);
  expect_conformant(*s.impl, lists, input);
}

TEST_P(SorterConformance, RunRecordHasTheCommonFigures) {
  toml::table t = toml::parse(R"(
[mesh]
generate = "lattice"
cells = 4
[image]
width = 24
height = 24
[render]
compositor = "sampled"
tiles = [2, 2]
)");
  const std::string name = GetParam().substr(0, GetParam().find(' '));
  apply_override(t, "render.sorter=" + name);
  Pipeline p(parse_scene(std::move(t), "."), &vulkan());
  const FrameResult f = p.render(0);
  const nlohmann::json rec = p.run_record(f);
  const auto& r = rec["modules"]["sorter"]["report"];
  for (const char* k : {"inversions", "device_seconds", "passes", "dispatches", "exact"}) EXPECT_TRUE(r.contains(k)) << k;
  if (r["exact"].get<bool>()) {
    EXPECT_EQ(r["inversions"].get<std::size_t>(), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, SorterConformance, testing::ValuesIn(sorter_names()),
                         [](const auto& info) { return test_name(info.param); });

// Every exact sorter renders every test scene to the same bits as the cpu sorter.
class ExactSorterImages : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

TEST_P(ExactSorterImages, IdenticalToCpuOnTestScenes) {
  {
    auto s = make(GetParam());
    if (!s->exact()) GTEST_SKIP() << GetParam() << " is approximate";
  }
  const std::vector<std::string> scenes = {
      "[mesh]\ngenerate = \"lattice\"\ncells = 6\nfield = \"marschner_lobb\"\n",
      "[mesh]\ngenerate = \"lattice\"\ncells = 7\nvariant = \"hole\"\njitter = 0.2\n",
      "[mesh]\ngenerate = \"lattice\"\ncells = [3, 3, 30]\nvariant = \"split\"\n[camera]\ndirection = [0.1, 0.1, -1]\nup = [0, 1, 0]\n",
      "[mesh]\npath = \"" STRATA_TEST_DATA_DIR "/elbow.vtk\"\n",
  };
  for (const auto& text : scenes) {
    auto render = [&](const std::string& sorter) {
      toml::table t = toml::parse(text + "[image]\nwidth = 40\nheight = 32\n[render]\ncompositor = \"sampled\"\ntiles = [3, 2]\nwarmup = 0\n");
      const auto space = sorter.find(' ');
      apply_override(t, "render.sorter.name=" + sorter.substr(0, space));
      if (space != std::string::npos) {
        std::string rest = sorter.substr(space + 1);
        for (std::size_t at = 0; at < rest.size();) {
          const auto next = rest.find(' ', at);
          apply_override(t, "render.sorter." + rest.substr(at, next - at));
          at = next == std::string::npos ? rest.size() : next + 1;
        }
      }
      Pipeline p(parse_scene(std::move(t), "."), &vulkan());
      return p.render(0).image;
    };
    const Image want = render("cpu"), got = render(GetParam());
    EXPECT_EQ(std::memcmp(want.pixels.data(), got.pixels.data(), want.pixels.size() * sizeof(glm::vec4)), 0) << text;
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, ExactSorterImages, testing::ValuesIn(sorter_names()),
                         [](const auto& info) { return test_name(info.param); });

}  // namespace
}  // namespace strata
