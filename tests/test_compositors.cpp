// The compositors against the truth (reference) on the same lists: exact within 1e-4 everywhere, even
// on a narrow opaque band where Ns = 8 samples visibly fail; the pre-integration table converging with
// its size; the CPU path bit-stable across threads; every registered compositor sane, the reference itself
// against a brute-force integration rather than against itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/config.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/projector.hpp"
#include "tests/registered.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;
const std::string kData = STRATA_TEST_DATA_DIR;

Image render(const std::string& text, const std::vector<std::string>& sets, FrameResult* frame = nullptr) {
  toml::table t = toml::parse(text);
  for (const auto& s : sets) apply_override(t, s);
  Pipeline p(parse_scene(std::move(t), "."), &vulkan());
  FrameResult f = p.render(0);
  if (frame) *frame = f;
  return f.image;
}

const std::string kImage = "[image]\nwidth = 48\nheight = 40\n[render]\nsorter = \"cpu\"\ntiles = [2, 2]\n";
// A narrow, nearly opaque band at s = 0.5 ± 0.01 over a faint background.
const std::string kBand = "[transfer_function]\nrange = [0.0, 1.0]\npoints = [[0.0, 0.1, 0.1, 0.6, 0.05], [0.49, 0.1, 0.1, 0.6, 0.05], "
                          "[0.5, 1.0, 0.1, 0.0, 300.0], [0.51, 0.1, 0.1, 0.6, 0.05], [1.0, 0.9, 0.9, 0.2, 0.5]]\n";

std::vector<std::string> scenes() {
  return {
      "[mesh]\ngenerate = \"lattice\"\ncells = 8\nfield = \"marschner_lobb\"\n" + kImage,
      "[mesh]\ngenerate = \"lattice\"\ncells = 6\nvariant = \"hole\"\njitter = 0.2\n" + kImage,
      "[mesh]\ngenerate = \"lattice\"\ncells = 3\nfield = \"ramp\"\n" + kImage,
      "[mesh]\npath = \"" + kData + "/elbow.vtk\"\n" + kImage,
      "[mesh]\npath = \"" + kData + "/pulley.vtk\"\n" + kImage,
  };
}

class Compositors : public testing_support::VulkanTest {};

TEST_F(Compositors, ExactWithinOneTenThousandthOfTheTruthEverywhere) {
  for (const std::string& tf : {std::string(), kBand}) {
    for (const std::string& scene : scenes()) {
      const Image truth = render(scene + tf, {"render.compositor=reference"});
      const Accuracy exact = compare_images(truth, render(scene + tf, {"render.compositor=exact"}));
      EXPECT_LE(exact.max_abs, 1e-4) << scene << tf;
      const Accuracy cpu = compare_images(truth, render(scene + tf, {"render.compositor=cpu"}));
      EXPECT_LE(cpu.max_abs, 1e-5) << scene << tf;
    }
  }
}

TEST_F(Compositors, SamplingMissesANarrowBandThatExactCatches) {
  const std::string scene = scenes()[2] + kBand;  // a ramp: every ray crosses s = 0.5 once, inside a cell
  const Image truth = render(scene, {"render.compositor=reference"});
  const Accuracy sampled = compare_images(truth, render(scene, {"render.compositor=sampled"}));
  const Accuracy exact = compare_images(truth, render(scene, {"render.compositor=exact"}));
  RecordProperty("sampled_max", std::to_string(sampled.max_abs));
  RecordProperty("exact_max", std::to_string(exact.max_abs));
  EXPECT_GT(sampled.max_abs, 0.1) << "Ns = 8 should visibly fail on a band narrower than a sample step";
  EXPECT_LE(exact.max_abs, 1e-4);
}

TEST_F(Compositors, PreintegrationConvergesAtSecondOrderInItsTableSize) {
  // Thick, dense cells: optical depths per piece of order one and more, where the table matters.
  const std::string scene = "[mesh]\ngenerate = \"lattice\"\ncells = 2\nfield = \"marschner_lobb\"\n" + kImage +
                            "[transfer_function]\nrange = [0.0, 1.0]\npoints = [[0.0, 0.2, 0.3, 0.9, 1.0], [1.0, 1.0, 0.6, 0.1, 9.0]]\n";
  const Image truth = render(scene, {"render.compositor=reference"});
  std::vector<double> x, y;
  for (int n : {16, 32, 64, 128}) {
    const Accuracy a = compare_images(truth, render(scene, {"render.compositor.name=preintegrated",
                                                            "render.compositor.table_size=" + std::to_string(n)}));
    x.push_back(std::log(n));
    y.push_back(std::log(a.max_abs));
  }
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += x[i] / x.size(), my += y[i] / y.size();
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
  RecordProperty("convergence_slope", std::to_string(sxy / sxx));
  EXPECT_LE(sxy / sxx, -1.5) << "bilinear interpolation of a smooth table: error ~ 1/n²";
}

// Twelve points, two of them a jump, colour and extinction changing at each: most segments of a lattice
// cross one or more, so the exact CPU path cuts them into pieces.
const std::string kTwelve = "[transfer_function]\nrange = [0.0, 1.0]\npoints = [[0.0, 0.1, 0.2, 0.9, 0.0], [0.09, 0.2, 0.3, 0.8, 4.0], "
                            "[0.18, 0.3, 0.4, 0.7, 1.0], [0.27, 0.4, 0.5, 0.6, 9.0], [0.36, 0.5, 0.6, 0.5, 2.0], [0.45, 0.6, 0.7, 0.4, 12.0], "
                            "[0.45, 0.9, 0.1, 0.1, 0.5], [0.55, 0.8, 0.2, 0.2, 6.0], [0.64, 0.7, 0.3, 0.3, 1.0], [0.73, 0.6, 0.4, 0.4, 8.0], "
                            "[0.82, 0.5, 0.5, 0.5, 3.0], [1.0, 1.0, 0.9, 0.1, 10.0]]\n";

TEST_F(Compositors, CpuPathIsBitStableAcrossThreadsAndFusedMatchesUnfused) {
  for (const std::string& scene : {scenes()[0], scenes()[0] + kBand, scenes()[0] + kTwelve}) {
    for (const char* method : {"exact", "sampled"}) {
      FrameResult one;
      const Image a = render(scene, {"render.compositor.name=cpu", std::string("render.compositor.method=") + method,
                                     "render.compositor.threads=1"}, &one);
      for (int t : {2, 3}) {
        const Image b = render(scene, {"render.compositor.name=cpu", std::string("render.compositor.method=") + method,
                                       "render.compositor.threads=" + std::to_string(t)});
        EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(glm::vec4)), 0) << method << " " << t;
      }
      FrameResult f;
      const Image fused = render(scene, {"render.sorter=bitonic", "render.compositor.name=cpu",
                                         std::string("render.compositor.method=") + method, "render.compositor.fused=true"}, &f);
      EXPECT_EQ(f.phases.sort, 0.0);
      EXPECT_EQ(f.stats.inversions, 0u);
      EXPECT_EQ(std::memcmp(a.pixels.data(), fused.pixels.data(), a.pixels.size() * sizeof(glm::vec4)), 0) << method;
    }
  }
}

// The exact CPU path where most segments cross control points, against the truth on the same lists: DESIGN.md's
// 1e-6 a channel.
TEST_F(Compositors, CpuExactWithinOneMillionthWhereSegmentsCrossManyPoints) {
  for (const std::string& scene : {scenes()[0] + kTwelve, scenes()[4] + kTwelve, scenes()[0] + kBand}) {
    const Image truth = render(scene, {"render.compositor=reference"});
    EXPECT_LE(compare_images(truth, render(scene, {"render.compositor.name=cpu", "render.compositor.fused=true"})).max_abs, 1e-6) << scene;
  }
}

// DESIGN.md's integral along one ray by brute force, sharing no code with the reference compositor (its
// order, closed forms and quadrature in optical_model.cpp): the list put front to back here by z_back alone
// (cells do not overlap, so only segments of zero length, which add nothing, can tie), then `steps` pieces
// a segment, each of the colour and extinction at its midpoint, integrated exactly as a constant medium.
glm::dvec4 brute_force(const TransferFunction& tf, std::vector<Segment> list, int steps) {
  std::sort(list.begin(), list.end(), [](const Segment& a, const Segment& b) { return a.z_back < b.z_back; });
  glm::dvec3 colour(0.0);
  double depth = 0.0;  // optical depth from the eye to the current piece
  for (const Segment& s : list) {
    const double dt = double(s.length) / steps;
    for (int k = 0; k < steps; ++k) {
      const double f = (k + 0.5) / steps;
      const TransferSample x = tf.at(tf.normalise(s.s_front + (double(s.s_back) - s.s_front) * f));
      colour += glm::dvec3(x.r, x.g, x.b) * std::exp(-depth) * -std::expm1(-x.tau * dt);
      depth += x.tau * dt;
    }
  }
  return {colour, -std::expm1(-depth)};
}

// The scene's truth, brute force on the lists its own projector makes.
Image brute_force_image(const std::string& text, int steps) {
  Pipeline p(parse_scene(toml::parse(text), "."), &vulkan());
  const ModuleChoice& choice = p.scene().projector;
  auto projector = create_module<Projector>(choice.name, choice.params, choice.where, &vulkan());
  const SegmentLists lists = projector->project(p.mesh(), p.camera(), p.layout());
  Image image(p.layout().width(), p.layout().height());
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const auto l = lists.list(p.layout().list_index(x, y));
      image.at(x, y) = glm::vec4(brute_force(p.transfer_function(), {l.begin(), l.end()}, steps));
    }
  return image;
}

class EveryCompositor : public testing_support::VulkanTest, public testing::WithParamInterface<std::string> {};

TEST_P(EveryCompositor, CloseToTheTruthAndPremultiplied) {
  const std::string scene = scenes()[3];
  const Image img = render(scene, {"render.compositor=" + GetParam()});
  for (const auto& p : img.pixels) {
    for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(p[c]) && p[c] >= -1e-6f && p[c] <= 1.0f + 1e-6f);
    for (int c = 0; c < 3; ++c) ASSERT_LE(p[c], p.a + 1e-5f);
  }
  if (GetParam() == "reference") {
    // The truth is not measured against itself but against the brute-force sum, at two step counts whose
    // difference shows the sum's own error (second order in the step) to be well below the bound.
    const Image fine = brute_force_image(scene, 400), coarse = brute_force_image(scene, 200);
    const double sum_error = compare_images(fine, coarse).max_abs / 3.0;  // fine's error, from fine − coarse ≈ 3 × it
    const double off = compare_images(fine, img).max_abs;
    RecordProperty("brute_force_error", testing::PrintToString(sum_error));
    RecordProperty("reference_max_abs", testing::PrintToString(off));
    EXPECT_LE(sum_error, 1e-7);
    // DESIGN.md: the reference is within 1e-6 a channel of the truth; besides, the sum's error and float32.
    EXPECT_LE(off, 1.2e-6) << "the reference against a brute-force integration";
  } else {
    const Image truth = render(scene, {"render.compositor=reference"});
    EXPECT_LE(compare_images(truth, img).max_abs, 4.0 / 255.0) << GetParam() << " with its defaults, on a smooth scene";
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryCompositor, testing::ValuesIn(registered_names<Compositor>()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace strata
