// The conformance suite every registered sorter gets, by name from the registry: exact sorters must give
// std::sort's lists bit for bit; approximate ones must return a permutation of each list and meet an
// independently derived expectation (the k-buffer: the HAVS model of tests/havs_kbuffer_model.hpp, list by
// list and bit for bit; radix with fewer key bits: no inversion across its depth-key buckets); an
// approximate sorter without one fails. A sorter added to the registry is tested here without a line
// written for it. Images are compared with lists sorted by std::sort, never with another sorter's.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "core/compositor.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/projector.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/device_lists.hpp"
#include "tests/havs_kbuffer_model.hpp"
#include "tests/registered.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

// Every registered sorter with its defaults, plus variants that reach paths the defaults leave out
// (merging after short chunks, the device placement of bucketed, the k-buffer's smallest and largest k,
// radix's quantised keys, merged chunks of them included). A variant is "name key=value ...".
std::vector<std::string> sorter_names() {
  std::vector<std::string> names = registered_names<Sorter>();
  for (const char* v : {"bucketed placement=\"device\"", "chunked_bitonic chunk=64", "radix chunk=32",
                        "bucketed placement=\"device\" thread_max=8 subgroup_max=32 workgroup_max=64",
                        "kbuffer k=1", "kbuffer k=2", "kbuffer k=64", "radix key_bits=24", "radix key_bits=16 chunk=32",
                        "radix key_bits=4"})
    names.push_back(v);
  return names;
}

ModuleInstance<Sorter> make(const std::string& variant) {
  const auto space = variant.find(' ');
  std::string params = space == std::string::npos ? "" : variant.substr(space + 1);
  std::replace(params.begin(), params.end(), ' ', '\n');
  return create_module<Sorter>(variant.substr(0, space), toml::parse(params), "test", &vulkan());
}

// The variant's parameters as render.sorter overrides of a scene table.
void apply_sorter(toml::table& t, const std::string& variant) {
  const auto space = variant.find(' ');
  apply_override(t, "render.sorter.name=" + variant.substr(0, space));
  if (space == std::string::npos) return;
  const std::string rest = variant.substr(space + 1);
  for (std::size_t at = 0; at < rest.size();) {
    const auto next = rest.find(' ', at);
    apply_override(t, "render.sorter." + rest.substr(at, next - at));
    at = next == std::string::npos ? rest.size() : next + 1;
  }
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

bool same_bits(std::span<const Segment> a, std::span<const Segment> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
}

std::size_t first_difference(std::span<const Segment> a, std::span<const Segment> b) {
  std::size_t j = 0;
  while (j < a.size() && j < b.size() && std::memcmp(&a[j], &b[j], sizeof(Segment)) == 0) ++j;
  return j;
}

// radix_sort.comp's depth key, from its source: the IEEE bits f of z_back made monotonic (negative: ~f,
// otherwise f | 0x80000000, so ascending keys are ascending depths), then complemented, so that ascending
// keys are decreasing depths; `key_bits` b sorts (stably) on bits [32 − b, 32) of that key alone. Two
// depths are told apart only when key >> (32 − b) differs: that is the quantisation bucket. −0 is taken
// as +0 (one depth in DESIGN.md's order), as the shader's key does.
uint32_t radix_depth_bucket(float z_back, int key_bits) {
  const float z = z_back + 0.0f;  // −0 + 0 = +0
  uint32_t f;
  std::memcpy(&f, &z, sizeof f);
  const uint32_t ascending = (f & 0x80000000u) ? ~f : (f | 0x80000000u);
  return ~ascending >> (32 - key_bits);
}

// Exact: identical bits to std::sort. Approximate: each list a permutation of the input, and the output
// its method's independent expectation: the k-buffer the HAVS model's emitted order, bit for bit; radix
// with b < 32 key bits no adjacent pair out of visibility order whose depths fall in different buckets
// (a run sorted stably by bucket has none; a merge of such runs by the same key keeps that). An
// approximate sorter this function does not know fails: a permutation alone proves nothing.
void expect_conformant(const ModuleInstance<Sorter>& sorter, const SegmentLists& got, const SegmentLists& input) {
  const SegmentLists want = sorted_copy(input);
  ASSERT_EQ(got.segments.size(), want.segments.size());
  ASSERT_EQ(got.offsets, input.offsets);
  if (sorter->exact()) {
    for (std::size_t i = 0; i < got.list_count(); ++i) {
      auto a = got.list(i), b = want.list(i);
      ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << "list " << i << " (length " << a.size() << ")";
    }
    EXPECT_EQ(count_inversions(got), 0u);
    return;
  }
  const SegmentLists resorted = sorted_copy(got);
  ASSERT_EQ(std::memcmp(resorted.segments.data(), want.segments.data(), want.segments.size() * sizeof(Segment)), 0)
      << "an approximate sorter must still return every segment of every list";
  std::size_t bad = 0;
  if (sorter.name == "kbuffer") {
    const std::size_t k = static_cast<std::size_t>(sorter.params.integer("k"));
    for (std::size_t i = 0; i < got.list_count(); ++i) {
      const std::vector<Segment> model = testing_support::havs_kbuffer(input.list(i), k);
      if (!same_bits(got.list(i), model) && ++bad <= 3)
        ADD_FAILURE() << "k = " << k << ", list " << i << " (length " << model.size() << "): differs from the HAVS model at "
                      << first_difference(got.list(i), model);
    }
    EXPECT_EQ(bad, 0u) << "lists that differ from the HAVS k-buffer model";
  } else if (sorter.name == "radix" && sorter.params.integer("key_bits") < 32) {
    const int bits = static_cast<int>(sorter.params.integer("key_bits"));
    std::size_t within = 0;
    for (std::size_t i = 0; i < got.list_count(); ++i) {
      auto l = got.list(i);
      for (std::size_t j = 1; j < l.size(); ++j) {
        if (!visibility_before(l[j], l[j - 1])) continue;
        if (radix_depth_bucket(l[j - 1].z_back, bits) == radix_depth_bucket(l[j].z_back, bits)) {
          ++within;
        } else if (++bad <= 3) {
          ADD_FAILURE() << bits << " key bits, list " << i << ": " << l[j - 1].z_back << " before " << l[j].z_back
                        << " at " << j << ", depths in different buckets";
        }
      }
    }
    EXPECT_EQ(bad, 0u) << "inversions across depth-key buckets (" << within << " within one)";
  } else {
    ADD_FAILURE() << "approximate sorter '" << sorter.name
                  << "' has no independent model or inversion bound in expect_conformant(); add one";
  }
}

class SorterConformance : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

TEST_P(SorterConformance, ShortOddAndTiedListsAcrossTiles) {
  static const uint32_t lengths[] = {0, 1, 2, 3, 5, 7, 16, 17, 31, 32, 33, 63, 64, 65, 100, 255, 256, 257, 1000, 4};
  SegmentLists lists = lists_of(41, 13, 4, 3, [](std::size_t i) { return lengths[i % std::size(lengths)]; }, 11);
  const SegmentLists input = lists;
  auto s = make(GetParam());
  run(*s.impl, lists);
  expect_conformant(s, lists, input);
}

TEST_P(SorterConformance, ManySmallBatches) {
  SegmentLists lists = lists_of(32, 32, 4, 4, [](std::size_t i) { return static_cast<uint32_t>((i * 37) % 70); }, 12);
  const SegmentLists input = lists;
  auto s = make(GetParam());
  run(*s.impl, lists, 5000);
  expect_conformant(s, lists, input);
}

// Vulkan lets a device flush subnormal floats to zero in arithmetic and comparisons; the visibility order of
// DESIGN.md does not, so a depth of 1e-40 is in front of 0 and behind -1e-40 on every device. Keys drawn from
// signed zeros, subnormals and the smallest normals; each segment's s_back is its own subnormal (bits = its
// index), so no two segments of a list tie on every key and the sorted list is one sequence of bits.
TEST_P(SorterConformance, SubnormalAndSignedZeroKeys) {
  static const uint32_t lengths[] = {2, 5, 17, 40, 120, 300, 1100};
  auto s = make(GetParam());
  const uint32_t longest = static_cast<uint32_t>(std::min<std::size_t>(s->max_list(), 1100));
  SegmentLists lists = lists_of(9, 7, 3, 1, [&](std::size_t i) { return std::min(longest, lengths[i % std::size(lengths)]); }, 16);
  auto bits = [](uint32_t b) { float f; std::memcpy(&f, &b, sizeof f); return f; };
  const float tiny[] = {0.0f, bits(0x80000000u), bits(1), bits(2), bits(0x00400000u), bits(0x80000001u), bits(0x80400000u),
                        bits(0x007fffffu), bits(0x00800000u), bits(0x80800000u), 1.0f};
  std::mt19937 rng(17);
  static const std::size_t depths[] = {0, 1, 2, 5, 6, 8, 9};
  std::uniform_int_distribution<std::size_t> pick(0, std::size(tiny) - 1), few(0, 3), depth(0, std::size(depths) - 1);
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    uint32_t k = 0;
    for (auto& s : lists.list(i)) {
      // Few distinct depths and lengths, so that ties reach the later keys.
      s = {tiny[depths[depth(rng)]], std::abs(tiny[few(rng) + 2]), tiny[pick(rng)], bits(++k)};
      if (k % 2) s.s_back = -s.s_back;
    }
  }
  const SegmentLists input = lists;
  run(*s.impl, lists);
  expect_conformant(s, lists, input);
}

TEST_P(SorterConformance, EmptyTilesAndOneHugeList) {
  // 3×3 tiles, nothing in any tile but the centre one, where a single pixel holds a long list.
  auto s = make(GetParam());
  const uint32_t huge = static_cast<uint32_t>(std::min<std::size_t>(s->max_list(), 20000));
  SegmentLists lists = lists_of(30, 30, 3, 3, [&](std::size_t i) { return i == 4 * 100 + 45 ? huge : 0u; }, 13);
  const SegmentLists input = lists;
  run(*s.impl, lists);
  expect_conformant(s, lists, input);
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
  expect_conformant(s, lists, input);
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
  apply_sorter(t, GetParam());
  Pipeline p(parse_scene(std::move(t), "."), &vulkan());
  const FrameResult f = p.render(0);
  const nlohmann::json rec = p.run_record(f);
  const auto& r = rec["modules"]["sorter"]["report"];
  for (const char* k : {"inversions", "device_seconds", "passes", "dispatches", "exact"}) EXPECT_TRUE(r.contains(k)) << k;
  EXPECT_EQ(r["inversions"].get<std::size_t>(), f.stats.inversions);
  if (r["exact"].get<bool>()) {
    EXPECT_EQ(r["inversions"].get<std::size_t>(), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, SorterConformance, testing::ValuesIn(sorter_names()),
                         [](const auto& info) { return test_name(info.param); });

// The image of `text`'s scene from its projector's lists sorted by std::sort under DESIGN.md's
// visibility order and composited by the scene's compositor, batch by batch as the pipeline does: no
// sorter module takes part, so it is a reference for every one of them (cpu included). Kept per scene.
const Image& std_sorted_image(const std::string& text) {
  static std::map<std::string, Image> cache;
  if (auto it = cache.find(text); it != cache.end()) return it->second;
  const Scene scene = parse_scene(toml::parse(text), ".");
  Pipeline p(scene, &vulkan());  // the mesh, camera, tiles and transfer function, as a render sets them
  auto projector = create_module<Projector>(scene.projector.name, scene.projector.params, scene.projector.where, &vulkan());
  SegmentLists lists = projector->project(p.mesh(), p.camera(), p.layout());
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    auto l = lists.list(i);
    std::sort(l.begin(), l.end(), visibility_before);
  }
  auto compositor = create_module<Compositor>(scene.compositor.name, scene.compositor.params, scene.compositor.where, &vulkan());
  EXPECT_FALSE(compositor->sorts_lists());
  const bool device = compositor->residence() == Residence::device;
  DeviceLists dev(vulkan());
  std::vector<glm::vec4> rgba(lists.list_count(), glm::vec4(0.0f));
  compositor->begin_frame(p.transfer_function());
  for (Batch& b : plan_batches(lists, device ? DeviceLists::max_segments(vulkan()) : UINT64_MAX)) {
    b.device = &dev;
    if (device) dev.upload(b);
    compositor->composite(b, std::span<glm::vec4>(rgba.data() + b.list_begin, b.list_count()));
  }
  return cache.emplace(text, assemble_image(p.layout(), rgba)).first->second;
}

// Every exact sorter renders every test scene to the same bits as the std::sort reference above.
class ExactSorterImages : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

TEST_P(ExactSorterImages, IdenticalToStdSortedListsOnTestScenes) {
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
  for (const auto& mesh : scenes) {
    const std::string text = mesh + "[image]\nwidth = 40\nheight = 32\n[render]\ncompositor = \"sampled\"\ntiles = [3, 2]\nwarmup = 0\n";
    const Image& want = std_sorted_image(text);
    ASSERT_TRUE(std::any_of(want.pixels.begin(), want.pixels.end(), [](const glm::vec4& c) { return c.a > 0.0f; }))
        << "the reference image is empty, so the comparison would prove nothing\n" << mesh;
    toml::table t = toml::parse(text);
    apply_sorter(t, GetParam());
    Pipeline p(parse_scene(std::move(t), "."), &vulkan());
    const Image got = p.render(0).image;
    ASSERT_EQ(got.pixels.size(), want.pixels.size());
    EXPECT_EQ(std::memcmp(want.pixels.data(), got.pixels.data(), want.pixels.size() * sizeof(glm::vec4)), 0) << mesh;
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, ExactSorterImages, testing::ValuesIn(sorter_names()),
                         [](const auto& info) { return test_name(info.param); });

// The HAVS model itself, on cases worked by hand. Depths only (length 1, scalars 0); back to front is
// decreasing depth, so {1, 2, 3} arrives front first.
std::vector<float> model_depths(std::initializer_list<float> z, std::size_t k) {
  std::vector<Segment> in;
  for (float d : z) in.push_back({d, 1.0f, 0.0f, 0.0f});
  std::vector<float> out;
  for (const Segment& s : testing_support::havs_kbuffer(in, k)) out.push_back(s.z_back);
  return out;
}

TEST(HavsKBufferModel, HandWorkedLists) {
  using V = std::vector<float>;
  // k = 1: one held; each arrival is compared with it and the farther leaves. Front first, every arrival
  // is farther than the held front one and leaves at once; the front one leaves last.
  EXPECT_EQ(model_depths({1, 2}, 1), (V{2, 1}));
  EXPECT_EQ(model_depths({1, 2, 3}, 1), (V{2, 3, 1}));
  EXPECT_EQ(model_depths({1, 3, 2}, 1), (V{3, 2, 1}));
  EXPECT_EQ(model_depths({2, 1, 3}, 1), (V{2, 3, 1}));  // 3 arrives two places late: one inversion left
  // k = 2: two held; 3 meets {1, 2} and leaves; the held ones flush back to front.
  EXPECT_EQ(model_depths({1, 2, 3}, 2), (V{3, 2, 1}));
  EXPECT_EQ(model_depths({1, 2, 3, 4}, 2), (V{3, 4, 2, 1}));
  EXPECT_EQ(model_depths({}, 3), V{});
  EXPECT_EQ(model_depths({5}, 1), (V{5}));
  // Equal under the order (+0 and −0 depths, nothing else differs): the earliest arrival leaves first.
  const std::vector<Segment> in = {{0.0f, 1.0f, 0.0f, 0.0f}, {-0.0f, 1.0f, 0.0f, 0.0f}, {-0.0f, 1.0f, 0.0f, 0.0f}};
  for (std::size_t k : {1u, 2u, 3u}) {
    const std::vector<Segment> out = testing_support::havs_kbuffer(in, k);
    EXPECT_TRUE(same_bits(out, in)) << "k = " << k;
  }
}

// The property that makes the model the HAVS k-buffer and not one entry short: on distinct depths the
// output is exactly sorted if and only if no segment arrives more than k places after its sorted place.
// Every order of 7 segments, every k from 1 to 6.
TEST(HavsKBufferModel, ExactIffNothingArrivesMoreThanKPlacesLate) {
  std::vector<int> rank = {0, 1, 2, 3, 4, 5, 6};  // rank[t]: sorted place of the t-th arrival (0: backmost)
  do {
    std::vector<Segment> in;
    int late = 0;
    for (int t = 0; t < 7; ++t) {
      in.push_back({float(10 - rank[t]), 1.0f, 0.0f, 0.0f});
      late = std::max(late, t - rank[t]);
    }
    for (std::size_t k = 1; k <= 6; ++k) {
      const std::vector<Segment> out = testing_support::havs_kbuffer(in, k);
      const bool sorted = std::is_sorted(out.begin(), out.end(), visibility_before);
      ASSERT_EQ(sorted, late <= int(k)) << "k = " << k << ", most places late " << late;
    }
  } while (std::next_permutation(rank.begin(), rank.end()));
}

// How a k-buffer test list is made: its incoming order.
enum class Pattern { distinct, ties, front_first, back_first, displaced_k, signed_zeros };
constexpr Pattern kPatterns[] = {Pattern::distinct,  Pattern::ties,        Pattern::front_first,
                                 Pattern::back_first, Pattern::displaced_k, Pattern::signed_zeros};
const char* pattern_name(Pattern p) {
  switch (p) {
    case Pattern::distinct: return "distinct";
    case Pattern::ties: return "ties";
    case Pattern::front_first: return "front first (reversed)";
    case Pattern::back_first: return "back first (sorted)";
    case Pattern::displaced_k: return "at most k places out";
    case Pattern::signed_zeros: return "+0/-0 depths, all else equal";
  }
  return "?";
}

std::vector<Segment> pattern_list(Pattern p, std::size_t n, std::size_t k, std::mt19937& rng) {
  std::uniform_real_distribution<float> any(-10.0f, 10.0f);
  std::uniform_int_distribution<int> few(0, 4);
  std::vector<Segment> l(n);
  for (std::size_t j = 0; j < n; ++j) {
    if (p == Pattern::ties) {
      // Few values: fully equal segments, equal depths with other keys apart, and +0 beside −0.
      const float z = 0.5f * few(rng);
      l[j] = {z == 0.0f && (rng() & 1) ? -0.0f : z, 0.25f * few(rng), float(few(rng)), float(few(rng) % 2)};
    } else if (p == Pattern::signed_zeros) {
      l[j] = {j % 3 == 1 ? -0.0f : 0.0f, 1.0f, 2.0f, 2.0f};
    } else {
      l[j] = {any(rng), std::abs(any(rng)), any(rng), any(rng)};
    }
  }
  if (p == Pattern::front_first || p == Pattern::back_first || p == Pattern::displaced_k)
    std::stable_sort(l.begin(), l.end(), visibility_before);
  if (p == Pattern::front_first) std::reverse(l.begin(), l.end());
  if (p == Pattern::displaced_k)  // shuffled within blocks of k + 1: nothing moves more than k places
    for (std::size_t b = 0; b < n; b += k + 1) std::shuffle(l.begin() + b, l.begin() + std::min(n, b + k + 1), rng);
  return l;
}

int64_t default_k() {
  for (const ParamSpec& p : SorterRegistry::instance().find("kbuffer").params)
    if (p.name == "k") return std::get<int64_t>(p.default_value);
  throw Error("kbuffer has no parameter k");
}

class KBufferSorter : public testing_support::VulkanTest {};

// The kbuffer sorter against the HAVS model, list by list and bit for bit, for k = 1, 2, 4, 8, the
// default and 64, on lists of length 0, 1, 2, k, k + 1, ... and long ones around the sorter's window (so
// that lists streamed in windows, state carried between dispatches, are among them), in every pattern.
// Beside the model, two expectations derived without it: lists of at most k + 1 segments and lists
// nothing arrives more than k places late in come out exactly sorted (std::stable_sort's bits); with
// k = 1 a front-first list comes out as its second to last segments, then its first.
TEST_F(KBufferSorter, EmitsTheHavsModelsOrderListByList) {
  std::set<int64_t> ks = {1, 2, 4, 8, 64, default_k()};
  for (int64_t k : ks) {
    auto s = make("kbuffer k=" + std::to_string(k));
    const uint64_t window = s->report()["window"].get<uint64_t>();
    std::vector<std::size_t> lengths = {0, 1, 2, 3, std::size_t(k) - 1, std::size_t(k), std::size_t(k) + 1, std::size_t(k) + 2,
                                        2 * std::size_t(k) + 1, 100};
    // lavapipe's loop limit makes the window a few thousand segments; elsewhere it covers any list, and
    // these lengths only make long lists.
    constexpr uint64_t kLongest = 25000;
    const bool windowed = 2 * window + 3 <= kLongest;
    if (windowed) {
      for (uint64_t n : {window - 1, window, window + 1, 2 * window + 3}) lengths.push_back(n);
    } else {
      lengths.insert(lengths.end(), {4000, kLongest});
    }
    std::vector<std::pair<Pattern, std::size_t>> kinds;
    for (std::size_t n : lengths)
      for (Pattern p : kPatterns) kinds.emplace_back(p, n);
    const TileLayout layout(int(kinds.size()), 1, 1, 1);
    std::vector<uint32_t> counts;
    for (const auto& [p, n] : kinds) counts.push_back(uint32_t(n));
    SegmentLists lists;
    lists.allocate(layout, counts);
    std::mt19937 rng(uint32_t(100 + k));
    for (std::size_t i = 0; i < kinds.size(); ++i) {
      const std::vector<Segment> l = pattern_list(kinds[i].first, kinds[i].second, std::size_t(k), rng);
      std::copy(l.begin(), l.end(), lists.list(i).begin());
    }
    const SegmentLists input = lists;
    run(*s.impl, lists);
    if (windowed) {
      EXPECT_GT(s->report()["windowed_lists"].get<uint64_t>(), 0u) << "k = " << k;
    }
    std::size_t bad = 0, reordered = 0;
    for (std::size_t i = 0; i < kinds.size(); ++i) {
      const auto [pattern, n] = kinds[i];
      const std::span<const Segment> in = input.list(i), got = lists.list(i);
      const std::string where = "k = " + std::to_string(k) + ", length " + std::to_string(n) + ", " + pattern_name(pattern);
      const std::vector<Segment> model = testing_support::havs_kbuffer(in, std::size_t(k));
      if (!same_bits(got, model)) {
        if (++bad <= 5) ADD_FAILURE() << where << ": differs from the HAVS model at " << first_difference(got, model);
        continue;
      }
      reordered += !same_bits(got, in);
      if (n <= std::size_t(k) + 1 || pattern == Pattern::back_first || pattern == Pattern::displaced_k) {
        std::vector<Segment> sorted(in.begin(), in.end());
        std::stable_sort(sorted.begin(), sorted.end(), visibility_before);
        EXPECT_TRUE(same_bits(got, sorted)) << where << ": must come out exactly sorted";
      }
      if (k == 1 && pattern == Pattern::front_first && n >= 2) {
        std::vector<Segment> want(in.begin() + 1, in.end());
        want.push_back(in[0]);
        EXPECT_TRUE(same_bits(got, want)) << where;
        EXPECT_FALSE(same_bits(got, in)) << where << ": k = 1 must reorder a reversed list";
      }
    }
    EXPECT_EQ(bad, 0u) << "k = " << k << ": lists unlike the HAVS model";
    EXPECT_GT(reordered, 0u) << "k = " << k << ": the sorter left every list as it came";
  }
}

// Radix with b < 32 key bits through expect_conformant's bucket check, on lists one invocation sorts
// whole (at most `chunk`): no inversion may cross a depth-key bucket, and on these lists (close and equal
// depths) the coarser keys must leave some inside one, or the check would test nothing.
class RadixQuantisedKeys : public testing_support::VulkanTest {};

TEST_F(RadixQuantisedKeys, InversionsOnlyWithinADepthBucket) {
  for (int bits : {4, 16, 24}) {
    const std::string variant = "radix key_bits=" + std::to_string(bits);
    auto s = make(variant);
    const uint32_t chunk = uint32_t(s.params.integer("chunk"));
    SegmentLists lists = lists_of(40, 20, 4, 2, [&](std::size_t i) { return uint32_t((i * 53) % (chunk + 1)); }, 40 + bits);
    const SegmentLists input = lists;
    run(*s.impl, lists);
    expect_conformant(s, lists, input);
    if (bits < 24) {
      EXPECT_GT(count_inversions(lists), 0u) << variant << " sorted these lists exactly";
    }
  }
}

// The same on lists longer than `chunk`, whose sorted chunks are merged: the merge must order by the same
// quantised key (left run first on ties), or segments are placed by a rank their run does not keep and
// come back lost and doubled (as they did before chunked_merge.comp took radix's key bits).
TEST_F(RadixQuantisedKeys, MergedLongListsStayPermutationsWithInversionsOnlyWithinABucket) {
  for (const char* variant : {"radix key_bits=24", "radix key_bits=16 chunk=32", "radix key_bits=4"}) {
    auto s = make(variant);
    SegmentLists lists = lists_of(20, 10, 2, 2, [](std::size_t i) { return uint32_t(100 + (i * 97) % 1500); }, 50);
    const SegmentLists input = lists;
    run(*s.impl, lists);
    expect_conformant(s, lists, input);
  }
}

// DESIGN.md's order calls depths +0 and −0 equal, so a longer segment at −0 goes before a shorter one at
// +0 (radix's depth key once ordered them by sign whatever the lengths, and reported itself exact).
TEST_F(RadixQuantisedKeys, SignedZeroDepthsAreOneDepth) {
  auto s = make("radix");
  SegmentLists lists;
  lists.allocate(TileLayout(1, 1, 1, 1), {2});
  lists.list(0)[0] = {0.0f, 1.0f, 0.0f, 0.0f};
  lists.list(0)[1] = {-0.0f, 2.0f, 0.0f, 0.0f};
  const SegmentLists input = lists;
  run(*s.impl, lists);
  expect_conformant(s, lists, input);
}

}  // namespace
}  // namespace strata
