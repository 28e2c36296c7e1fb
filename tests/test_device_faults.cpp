// What the device cannot give: a budget for the kernels' buffers (render.device_budget) cuts a whole-device
// frame into more batches, the same image as an unbudgeted frame, and the most the buffers ever held stays
// under it; a mesh that cannot fit is an error naming the buffer, its size and the budget; a lost device
// (VK_ERROR_DEVICE_LOST, injected by render.lose_device_after) ends the frame with an error saying so, and
// the context refuses every later submission instead of waiting on a device that will not answer; a
// module that needs a shader feature the device lacks is refused with the feature's name; a storage-buffer
// range smaller than the mesh's cells binds them in parts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;

const std::vector<std::string> kWholeDevice = {"render.projector.name=\"vulkan\"", "render.sorter.name=\"bitonic\"",
                                               "render.compositor.name=\"exact\""};

Scene scene_of(const std::string& text, std::vector<std::string> sets) {
  toml::table t = toml::parse(text);
  for (const auto& s : sets) apply_override(t, s);
  return parse_scene(std::move(t), ".");
}

std::unique_ptr<VulkanContext> context(MemoryMode mode, uint64_t budget_bytes, uint64_t lose_after = 0) {
  VulkanContext::Options o;
  o.validation = true;
  o.memory = to_string(mode);
  o.budget_bytes = budget_bytes;
  o.lose_device_after = lose_after;
  return std::make_unique<VulkanContext>(o);
}

// A 160² frame of about 190 k segments (3 MB of them): room for the mesh and the per-pixel buffers in
// 2 MiB, not for the frame's segments in one batch.
const std::string kFrame =
    "[mesh]\ngenerate = \"lattice\"\ncells = 10\nfield = \"marschner_lobb\"\n[image]\nwidth = 160\nheight = 160\n"
    "[render]\ntiles = [4, 4]\n";

TEST(DeviceBudget, CutsTheFrameIntoBatchesThatFitAndKeepsTheImage) {
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
    SCOPED_TRACE(to_string(mode));
    const Scene scene = scene_of(kFrame, kWholeDevice);
    auto free_ctx = context(mode, 0);
    Pipeline whole(scene, free_ctx.get());
    const FrameResult a = whole.render(1);
    const uint64_t unbudgeted_peak = free_ctx->kernel_bytes_peak();

    constexpr uint64_t kBudget = uint64_t{2} << 20;
    auto ctx = context(mode, kBudget);
    Pipeline cut(scene, ctx.get());
    const FrameResult b = cut.render(1);
    EXPECT_EQ(a.batches, 1u);
    EXPECT_GT(b.batches, 2u);
    EXPECT_GT(a.stats.segments * sizeof(Segment), kBudget) << "the frame's segments alone must not fit the budget";
    EXPECT_GT(unbudgeted_peak, kBudget);
    EXPECT_LE(ctx->kernel_bytes_peak(), kBudget);
    EXPECT_GT(ctx->kernel_bytes_peak(), kBudget / 2) << "the batches should use the budget, not a sliver of it";
    EXPECT_EQ(a.stats.segments, b.stats.segments);
    double d = 0.0;
    for (std::size_t k = 0; k < a.image.pixels.size(); ++k)
      for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(double(a.image.pixels[k][c]) - double(b.image.pixels[k][c])));
    EXPECT_LE(d, 1e-6);
    const nlohmann::json rec = cut.run_record(b);
    EXPECT_EQ(rec["provenance"]["vulkan_device"]["memory"]["budget_bytes"].get<uint64_t>(), kBudget);
    EXPECT_EQ(ctx->validation_messages(), 0u);
  }
}

TEST(DeviceBudget, AMeshOverTheBudgetIsAnErrorNamingTheSizes) {
  // 24³ × 6 cells of 16 bytes: 1.3 MiB of cells alone, against a budget of 1 MiB.
  const Scene scene = scene_of("[mesh]\ngenerate = \"lattice\"\ncells = 24\n[image]\nwidth = 32\nheight = 32\n", kWholeDevice);
  auto ctx = context(MemoryMode::staged, uint64_t{1} << 20);
  Pipeline p(scene, ctx.get());
  try {
    p.render(1);
    FAIL() << "a mesh over the device budget rendered";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("render.device_budget (1.0 MiB)"), std::string::npos) << m;
    EXPECT_NE(m.find("mesh"), std::string::npos) << m;
    EXPECT_NE(m.find(" MiB"), std::string::npos) << m;
  }
  // What failed was given back: nothing stays counted but what the pipeline still holds.
  EXPECT_LE(ctx->kernel_bytes(), uint64_t{1} << 20);
}

// A device whose storage-buffer range holds fewer cells than the mesh has (lavapipe's 128 MiB: 8.4 M): the
// vulkan projector binds the cells in parts, the scalar projector's image and counts; a mesh past four
// parts, or vertices past one binding, is an error naming the array and the range.
TEST(DeviceBindingRange, CellsOverOneBindingAreBoundInPartsAndPastFourAreAnError) {
  // 10³ × 6 = 6,000 cells (96,000 B) and 1,331 vertices (42,592 B on screen).
  const std::string mesh = "[mesh]\ngenerate = \"lattice\"\ncells = 10\nfield = \"marschner_lobb\"\n"
                           "[image]\nwidth = 48\nheight = 40\n[render]\ntiles = [4, 4]\n";
  auto limited = [](uint64_t range) {
    VulkanContext::Options o;
    o.validation = true;
    o.binding_limit = range;
    return std::make_unique<VulkanContext>(o);
  };
  for (const char* sorter : {"radix", "bitonic"}) {
    SCOPED_TRACE(sorter);
    const std::vector<std::string> m = {"render.sorter.name=\"" + std::string(sorter) + "\"", "render.compositor.name=\"exact\""};
    std::vector<std::string> device = m, host = m;
    device.push_back("render.projector.name=\"vulkan\"");
    host.push_back("render.projector.name=\"scalar\"");
    auto ctx = limited(80000);  // 5,000 cells a binding: two parts
    Pipeline parts(scene_of(mesh, device), ctx.get());
    const FrameResult a = parts.render(1);
    Pipeline reference(scene_of(mesh, host), &vulkan());
    const FrameResult b = reference.render(1);
    EXPECT_EQ(parts.run_record(a)["modules"]["projector"]["report"]["cell_bindings"].get<int>(), 2);
    EXPECT_GT(a.batches, 1u) << "the range also cuts the batches";
    EXPECT_EQ(a.stats.segments, b.stats.segments);
    EXPECT_EQ(a.stats.covered_pixels, b.stats.covered_pixels);
    double d = 0.0;
    for (std::size_t k = 0; k < a.image.pixels.size(); ++k)
      for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(double(a.image.pixels[k][c]) - double(b.image.pixels[k][c])));
    EXPECT_LE(d, 1e-5);
    EXPECT_GT(b.stats.segments, 0u);
    EXPECT_EQ(ctx->validation_messages(), 0u);
  }
  const std::vector<std::string> whole = {"render.projector.name=\"vulkan\"", "render.sorter.name=\"radix\"",
                                          "render.compositor.name=\"exact\""};
  const std::vector<std::pair<uint64_t, std::string>> refused = {
      {20000, "6000 cells"},                // 1,250 cells a binding, four parts hold 5,000
      {40000, "1331 vertices on screen"}};  // the cells fit three parts; the vertices' 42,592 B no binding
  for (const auto& [range, names] : refused) {
    SCOPED_TRACE(range);
    auto ctx = limited(range);
    try {
      Pipeline p(scene_of(mesh, whole), ctx.get());
      p.render(1);
      FAIL() << "a mesh past the binding range rendered";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("render.projector (vulkan)"), std::string::npos) << m;
      EXPECT_NE(m.find(names), std::string::npos) << m;
      EXPECT_NE(m.find("maxStorageBufferRange " + std::to_string(range)), std::string::npos) << m;
      EXPECT_EQ(m.find("internal"), std::string::npos) << m;
    }
  }
}

TEST(DeviceBudget, ABufferFreedIsNoLongerCounted) {
  auto ctx = context(MemoryMode::mapped, uint64_t{1} << 20);
  const uint64_t before = ctx->kernel_bytes();
  {
    Buffer a(*ctx, 600 << 10, "first buffer");
    EXPECT_GE(ctx->kernel_bytes(), before + (600 << 10));
    EXPECT_THROW(Buffer(*ctx, 600 << 10, "second buffer"), Error);
    Buffer moved = std::move(a);
    EXPECT_GE(ctx->kernel_bytes(), before + (600 << 10));
  }
  EXPECT_EQ(ctx->kernel_bytes(), before);
  Buffer again(*ctx, 600 << 10, "second buffer");
  EXPECT_GE(ctx->kernel_bytes(), before + (600 << 10));
}

TEST(DeviceFeatures, AModuleNeedingAMissingShaderFeatureNamesItBeforeBuildingAKernel) {
  // A device created without the feature, as one that lacks it: the module is refused with the feature's
  // name, before a shader that uses it reaches the driver (the validation layer stays silent).
  struct Case {
    std::string withheld, module, needs;
    std::vector<std::string> sets;
  };
  const std::vector<Case> cases = {
      {"shaderFloat64", "render.projector (vulkan)", "shaderFloat64", kWholeDevice},
      {"shaderInt64", "render.projector (vulkan)", "shaderInt64", kWholeDevice},
      {"shaderFloat16", "render.compositor (sampled)", "shaderFloat16",
       {"render.sorter.name=\"radix\"", "render.compositor.name=\"sampled\"", "render.compositor.precision=\"fp16\""}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.withheld);
    VulkanContext::Options o;
    o.validation = true;
    o.withhold_features = {c.withheld};
    VulkanContext ctx(o);
    try {
      Pipeline p(scene_of(kFrame, c.sets), &ctx);
      FAIL() << "a module ran without " << c.withheld;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(c.module), std::string::npos) << m;
      EXPECT_NE(m.find(c.needs), std::string::npos) << m;
    }
    EXPECT_EQ(ctx.validation_messages(), 0u);
  }
}

TEST(DeviceLost, EndsTheFrameWithAnErrorAndRefusesLaterWork) {
  // The first submissions come while the pipeline is built (a sorter's measurements, the first uploads),
  // the later ones within the frame: the loss is an error wherever it falls.
  const Scene scene = scene_of(kFrame, kWholeDevice);
  for (const uint64_t after : {1u, 3u, 6u, 12u}) {
    SCOPED_TRACE(after);
    auto ctx = context(MemoryMode::staged, 0, after);
    std::unique_ptr<Pipeline> p;
    try {
      p = std::make_unique<Pipeline>(scene, ctx.get());
      p->render(1);
      FAIL() << "a frame rendered on a lost device";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("the Vulkan device was lost (VK_ERROR_DEVICE_LOST"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(ctx->lost());
    auto refused = [](auto&& work) {
      try {
        work();
        return std::string("ran");
      } catch (const Error& e) {
        return std::string(e.what());
      }
    };
    EXPECT_NE(refused([&] { ctx->run([](VkCommandBuffer) {}); }).find("lost earlier in this run"), std::string::npos);
    if (p) {
      EXPECT_NE(refused([&] { p->render(1); }).find("lost earlier in this run"), std::string::npos);
    }
  }
}

TEST(DeviceLost, DuringOverlappedUploadsEndsTheFrameWithAnError) {
  // Host projection, a device sort in batches whose uploads run on their own thread and, staged, on the
  // transfer queue: a loss on either thread's submission ends the frame with the error, never a hang on a
  // copy that was never submitted.
  const Scene scene = scene_of(kFrame, {"render.projector.name=\"scalar\"", "render.sorter.name=\"radix\"",
                                        "render.compositor.name=\"exact\"", "render.batch_segments=20000", "render.overlap_uploads=true"});
  for (MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
    uint64_t total = 0;
    {
      auto ctx = context(mode, 0);
      Pipeline p(scene, ctx.get());
      const FrameResult f = p.render(0);
      ASSERT_GT(f.batches, 4u);
      total = ctx->submissions();
    }
    for (uint64_t after = 1; after <= total; after += std::max<uint64_t>(1, total / 12)) {
      SCOPED_TRACE(std::string(to_string(mode)) + ", submission " + std::to_string(after));
      auto ctx = context(mode, 0, after);
      try {
        Pipeline p(scene, ctx.get());
        p.render(0);
        FAIL() << "a frame rendered on a lost device";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("VK_ERROR_DEVICE_LOST"), std::string::npos) << e.what();
      }
      EXPECT_TRUE(ctx->lost());
    }
  }
}

}  // namespace
}  // namespace strata
