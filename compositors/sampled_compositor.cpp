// The paper's Ns-sample compositor on Vulkan: midpoint samples of each segment, transfer function from a
// 1-D table, fp32 or fp16 accumulation.
#include <algorithm>
#include <chrono>
#include <cstring>

#include "compositors/long_lists.hpp"
#include "core/compositor.hpp"
#include "core/error.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "sampled_composite.spv.h"
#include "sampled_composite_fp16.spv.h"

namespace strata {
namespace {

struct Push {
  uint32_t count, samples, table_size;
  float range_min, range_scale;
  uint32_t window, mode, window_begin;
};

// Refused before the kernel is built: a driver may fail to build an fp16 shader on a device without fp16
// before this error could name what is missing.
bool fp16_precision(const ModuleParams& p, const VulkanContext& ctx) {
  const bool fp16 = p.text("precision") == "fp16";
  if (fp16 && !ctx.float16())
    throw Error("render.compositor (sampled): precision = \"fp16\" needs shaderFloat16 and 16-bit storage, which "
                "this Vulkan device lacks");
  return fp16;
}

class SampledCompositor final : public Compositor {
 public:
  SampledCompositor(const ModuleParams& p, VulkanContext& ctx)
      : ctx_(ctx),
        samples_(static_cast<uint32_t>(p.integer("samples"))),
        table_size_(static_cast<uint32_t>(p.integer("table_size"))),
        fp16_(fp16_precision(p, ctx)),
        kernel_(ctx, fp16_ ? std::span<const uint32_t>(sampled_composite_fp16_spv) : std::span<const uint32_t>(sampled_composite_spv),
                5, sizeof(Push), "sampled_composite"),
        timer_(ctx, 2),
        table_(ctx, table_size_ * sizeof(glm::vec4), "transfer function table") {
    // A segment costs Ns + 2 loop steps (samples, the sample loop's exit, the segment loop).
    window_ = static_cast<uint32_t>(std::min<uint64_t>(ctx.loop_budget(), UINT32_MAX) / (samples_ + 2));
  }

  Residence residence() const override { return Residence::device; }

  void begin_frame(const TransferFunction& tf) override {
    std::vector<glm::vec4> t(table_size_);
    for (uint32_t i = 0; i < table_size_; ++i) {
      const TransferSample x = tf.at(static_cast<double>(i) / (table_size_ - 1));
      t[i] = glm::vec4(x.r, x.g, x.b, x.tau);
    }
    upload(ctx_, table_, 0, t.data(), t.size() * sizeof(glm::vec4));
    range_min_ = static_cast<float>(tf.range_min());
    const double span = tf.range_max() - tf.range_min();
    range_scale_ = span == 0.0 ? 0.0f : static_cast<float>(1.0 / span);
    device_seconds_ = 0.0;
    windowed_ = 0;
  }

  // Only the lists longer than a window (long_lists.hpp) are looked for on the host.
  bool reads_list_sizes(std::size_t longest) const override { return longest > window_; }

  void composite(const Batch& batch, std::span<glm::vec4> rgba) override {
    const DeviceLists& dev = *batch.device;
    const LongLists longs = upload_long_lists(ctx_, longs_, batch, window_);
    windowed_ += longs.index.size();
    ensure_capacity(ctx_, out_, rgba.size() * sizeof(glm::vec4), "composited colour buffer");
    ctx_.run([&](VkCommandBuffer cmd) {
      timer_.reset(cmd);
      timer_.write(cmd, 0);
      const Push push{dev.list_count(), samples_, table_size_, range_min_, range_scale_, window_, 0, 0};
      // The first dispatch reads the lists that fit a window, the later ones the long lists window by window.
      const uint64_t rest = windowed_segments(batch, window_);
      kernel_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &table_, &out_, &longs_}, &push, dev.list_count(),
                       {(dev.segment_count() - rest) * sizeof(Segment), (rgba.size() - longs.index.size()) * sizeof(glm::vec4)});
      compute_barrier(cmd);
      for (std::size_t w = 0; w < longs.longest; w += window_) {
        const Push wp{static_cast<uint32_t>(longs.index.size()), samples_, table_size_, range_min_, range_scale_, window_, 1,
                      static_cast<uint32_t>(w)};
        kernel_.dispatch(cmd, {&dev.segments(), &dev.offsets(), &table_, &out_, &longs_}, &wp, longs.index.size(),
                         {windowed_segments(batch, window_, w) * sizeof(Segment), longs.index.size() * sizeof(glm::vec4)});
        compute_barrier(cmd);
      }
      timer_.write(cmd, 1);
    });
    device_seconds_ += timer_.seconds(0, 1);
    download(ctx_, out_, 0, rgba.data(), rgba.size_bytes());
  }

  nlohmann::json report() const override {
    return {{"samples", samples_}, {"table_size", table_size_}, {"precision", fp16_ ? "fp16" : "fp32"},
            {"device_seconds", device_seconds_}, {"windowed_lists", windowed_}};
  }

 private:
  VulkanContext& ctx_;
  uint32_t samples_, table_size_, window_ = 0;
  bool fp16_;
  ComputeKernel kernel_;
  TimestampQueries timer_;
  Buffer table_, out_, longs_;
  uint64_t windowed_ = 0;
  float range_min_ = 0.0f, range_scale_ = 0.0f;
  double device_seconds_ = 0.0;
};

[[maybe_unused]] const bool registered = CompositorRegistry::instance().add(
    {"sampled",
     "the paper's compositor on Vulkan: Ns midpoint samples per segment, transfer function from a 1-D table",
     {{"samples", int64_t{8}, "Ns: samples per segment", {}, 1.0, 4096.0},
      {"table_size", int64_t{1024}, "entries of the transfer-function table over [0, 1]", {}, 2.0, double(1 << 20)},
      {"precision", std::string("fp32"), "accumulation precision (fp16: the paper's 16-bit framebuffer)", {"fp32", "fp16"}}},
     [](const ModuleEnv& env) { return std::make_unique<SampledCompositor>(env.params, *env.vulkan); },
     true});

}  // namespace
}  // namespace strata
