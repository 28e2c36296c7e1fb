// The Ns-sample compositor against the truth (the reference compositor on the same lists).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/compositor.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/vulkan/device_lists.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;
const std::filesystem::path kSource = STRATA_SOURCE_DIR;

Image render(const std::string& scene_text, const std::vector<std::string>& sets, FrameResult* frame = nullptr,
             nlohmann::json* record = nullptr) {
  toml::table t = toml::parse(scene_text);
  for (const auto& s : sets) apply_override(t, s);
  Pipeline p(parse_scene(std::move(t), "."), &vulkan());
  FrameResult f = p.render(0);
  if (record) *record = p.run_record(f);
  if (frame) *frame = f;
  return f.image;
}

Image render_file(const std::filesystem::path& file, const std::vector<std::string>& sets) {
  Pipeline p(load_scene(file, sets), &vulkan());
  return p.render(0).image;
}

// Marschner–Lobb's ripples under a transfer function whose extinction climbs steeply: strong gradients
// along every ray, so sampling error is plain to see.
const char* kGradientScene = R"(
[mesh]
generate = "lattice"
cells = 3
field = "marschner_lobb"
[image]
width = 40
height = 40
[camera]
direction = [0.3, 0.5, -0.8]
up = [0, 0, 1]
[transfer_function]
range = [0.0, 1.0]
points = [[0.0, 0.1, 0.2, 0.9, 0.0], [0.3, 0.1, 0.9, 0.3, 0.5], [0.5, 1.0, 0.8, 0.1, 8.0], [0.6, 0.2, 0.2, 1.0, 1.0], [1.0, 1.0, 0.1, 0.1, 3.0]]
[render]
sorter = "cpu"
tiles = [2, 2]
)";

class Sampled : public testing_support::VulkanTest {};

TEST_F(Sampled, ErrorShrinksWithSamplesAtFirstOrderOrBetter) {
  const Image truth = render(kGradientScene, {"render.compositor=reference"});
  std::vector<double> ns, err;
  for (int n : {2, 4, 8, 16, 32}) {
    const Image img = render(kGradientScene, {"render.compositor.name=sampled", "render.compositor.samples=" + std::to_string(n),
                                              "render.compositor.table_size=16384"});
    const Accuracy a = compare_images(truth, img);
    ns.push_back(std::log(n));
    err.push_back(std::log(a.rmse));
  }
  for (std::size_t i = 1; i < err.size(); ++i) EXPECT_LT(err[i], err[i - 1]) << "error must shrink as Ns grows";
  // Least-squares slope of log RMSE against log Ns.
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < ns.size(); ++i) mx += ns[i] / ns.size(), my += err[i] / ns.size();
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < ns.size(); ++i) sxy += (ns[i] - mx) * (err[i] - my), sxx += (ns[i] - mx) * (ns[i] - mx);
  const double slope = sxy / sxx;
  RecordProperty("convergence_slope", std::to_string(slope));
  EXPECT_LE(slope, -0.9);
}

TEST_F(Sampled, DefaultsWithinFourLevelsOfTheTruthAndHalfPrecisionWithinItsBound) {
  const auto scene = kSource / "configs/default.toml";
  const Image truth = render_file(scene, {"render.sorter=cpu", "render.compositor=reference"});
  const Image fp32 = render_file(scene, {"render.sorter=cpu", "render.compositor=sampled"});
  EXPECT_LE(compare_images(truth, fp32).max_abs, 4.0 / 255.0);
  // fp16 keeps 11 significant bits and the default scene blends ~450 times along its deepest rays (57
  // segments on average × 8 samples): the stated bound is 16/255 max and 1/255 RMSE from fp32
  // (measured here: 10.5/255 and 0.75/255).
  const Image fp16 = render_file(scene, {"render.sorter=cpu", "render.compositor=sampled", "render.compositor.precision=fp16"});
  const Accuracy a = compare_images(fp32, fp16);
  RecordProperty("fp16_vs_fp32_max", std::to_string(a.max_abs));
  RecordProperty("fp16_vs_fp32_rmse", std::to_string(a.rmse));
  EXPECT_GT(a.max_abs, 0.0) << "half precision should differ from single somewhere";
  EXPECT_LE(a.max_abs, 16.0 / 255.0);
  EXPECT_LE(a.rmse, 1.0 / 255.0);
}

// A column of 48 cubes seen end on: every pixel's list holds 48 cells' worth of segments or more.
const char* kDeepScene = R"(
[mesh]
generate = "lattice"
cells = [2, 2, 48]
box = [[-1, -1, -24], [1, 1, 24]]
[image]
width = 16
height = 16
[camera]
direction = [0.05, 0.03, -1]
up = [0, 1, 0]
height = 2.5
[render]
compositor = "sampled"
)";

TEST_F(Sampled, ListsLongerThanMaxListStopTheRunByDefault) {
  try {
    render(kDeepScene, {"render.sorter.name=bitonic", "render.sorter.max_list=32"});
    FAIL() << "the run must stop";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("more than max_list = 32"));
  }
}

TEST_F(Sampled, TruncatedListsGiveAnImageAndTheDroppedCounts) {
  FrameResult f;
  nlohmann::json rec;
  const Image img =
      render(kDeepScene, {"render.sorter.name=bitonic", "render.sorter.max_list=32", "render.sorter.on_overflow=truncate"}, &f, &rec);
  ASSERT_GT(f.stats.longest_list, 32u);
  const auto& r = rec["modules"]["sorter"]["report"];
  EXPECT_GT(r["overflow_lists"].get<int>(), 0);
  EXPECT_GT(r["dropped_segments"].get<int>(), 0);
  EXPECT_EQ(f.stats.inversions, 0u);
  double alpha = 0;
  for (const auto& p : img.pixels) alpha += p.a;
  EXPECT_GT(alpha, 1.0);
  // The full lists, sorted exactly, differ from the truncated ones: the drop is visible, not silent.
  const Image full = render(kDeepScene, {"render.sorter.name=bitonic"});
  EXPECT_GT(compare_images(full, img).max_abs, 1e-3);
}

TEST_F(Sampled, SmallBatchesGiveTheSameImageAsOne) {
  FrameResult one, many;
  const Image a = render(kGradientScene, {"render.sorter=bitonic", "render.compositor=sampled"}, &one);
  const Image b = render(kGradientScene, {"render.sorter=bitonic", "render.compositor=sampled", "render.batch_segments=3000"}, &many);
  EXPECT_EQ(one.batches, 1u);
  EXPECT_GT(many.batches, 3u);
  EXPECT_EQ(compare_images(a, b).max_abs, 0.0);
}

TEST_F(Sampled, ListsBeyondTheLoopBudgetAreCompositedWhole) {
  // lavapipe stops a shader's loops after 65535 iterations in all; a list of 70000 segments × 8 samples
  // must be split across dispatches, not cut short.
  const TileLayout layout(4, 1, 1, 1);
  SegmentLists lists;
  lists.allocate(layout, {20000, 0, 3, 70000});
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    auto l = lists.list(i);
    for (std::size_t k = 0; k < l.size(); ++k)
      l[k] = {float(l.size() - k) * 1e-3f, 1e-3f, float(k % 100) / 100.0f, float((k + 1) % 100) / 100.0f};
  }
  // Optical depth ≈ 1.5 over the longest list (alpha 0.78); cut after 7281 segments it would be 0.15.
  const TransferFunction tf({{0.0, 1.0, 0.2, 0.1, 0.03}, {1.0, 0.1, 0.3, 1.0, 0.012}}, 0.0, 1.0);
  std::vector<glm::vec4> truth(4), got(4);
  auto reference = create_module<Compositor>("reference", toml::table{}, "test", nullptr);
  auto sampled = create_module<Compositor>("sampled", toml::parse("samples = 8"), "test", &vulkan());
  Batch b = plan_batches(lists, UINT64_MAX).at(0);
  reference->begin_frame(tf);
  reference->composite(b, truth);
  DeviceLists dev(vulkan());
  b.device = &dev;
  dev.upload(b);
  sampled->begin_frame(tf);
  sampled->composite(b, got);
  EXPECT_GT(sampled->report()["windowed_lists"].get<int>(), 0);
  // fp32 blending over 560000 samples drifts by up to ~1e-2; a cut list would be off by more than 0.5.
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[i][c], truth[i][c], 2e-2) << "list " << i << " channel " << c;
  EXPECT_GT(truth[3].a, 0.7);
}

TEST_F(Sampled, BitonicAndCpuSortersGiveTheSameImage) {
  const Image a = render(kGradientScene, {"render.sorter=bitonic", "render.compositor=sampled"});
  const Image b = render(kGradientScene, {"render.sorter=cpu", "render.compositor=sampled"});
  EXPECT_EQ(compare_images(a, b).max_abs, 0.0);
}

}  // namespace
}  // namespace strata
