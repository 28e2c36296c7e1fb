#include "compositors/piecewise_gpu.hpp"

#include <algorithm>
#include <cstring>

#include "compositors/long_lists.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

PiecewiseGpuCompositor::PiecewiseGpuCompositor(VulkanContext& ctx, std::span<const uint32_t> spirv, uint32_t buffers,
                                               std::string name, uint32_t psi_loop_steps)
    : ctx_(ctx), kernel_(ctx, spirv, buffers, sizeof(Push), std::move(name)), timer_(ctx, 2), psi_steps_(psi_loop_steps) {}

void PiecewiseGpuCompositor::begin_frame(const TransferFunction& tf) {
  const auto& pts = tf.points();
  points_count_ = static_cast<uint32_t>(pts.size());
  std::vector<float> p(pts.size() * 8, 0.0f);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float v[8] = {float(pts[i].r), float(pts[i].g), float(pts[i].b), float(pts[i].tau), float(pts[i].s), 0, 0, 0};
    std::memcpy(p.data() + 8 * i, v, sizeof v);
  }
  upload_array<float>(ctx_, points_, p, "transfer function points");
  range_min_ = static_cast<float>(tf.range_min());
  const double span = tf.range_max() - tf.range_min();
  range_scale_ = span == 0.0 ? 0.0f : static_cast<float>(1.0 / span);
  // A segment walks every control point once and meets at most points + 1 pieces, each evaluating the
  // function twice (a scan of the points each) and Ψ.
  const uint64_t per_segment = (points_count_ + 1ull) * (2ull * points_count_ + psi_steps_ + 4) + 8;
  window_ = static_cast<uint32_t>(std::max<uint64_t>(1, std::min<uint64_t>(ctx_.loop_budget(), UINT32_MAX) / per_segment));
  device_seconds_ = 0.0;
  windowed_ = 0;
}

void PiecewiseGpuCompositor::composite(const Batch& batch, std::span<glm::vec4> rgba) {
  const DeviceLists& dev = *batch.device;
  const LongLists longs = upload_long_lists(ctx_, longs_, batch, window_);
  windowed_ += longs.index.size();
  ensure_capacity(ctx_, out_, rgba.size() * sizeof(glm::vec4), "composited colour buffer");
  std::vector<const Buffer*> bufs = {&dev.segments(), &dev.offsets(), &points_, &out_, &longs_};
  for (const Buffer* b : extra_buffers()) bufs.push_back(b);
  auto dispatch = [&](VkCommandBuffer cmd, const Push& push, uint64_t n, Traffic t) {
    switch (bufs.size()) {
      case 5: kernel_.dispatch(cmd, {bufs[0], bufs[1], bufs[2], bufs[3], bufs[4]}, &push, n, t); break;
      default: kernel_.dispatch(cmd, {bufs[0], bufs[1], bufs[2], bufs[3], bufs[4], bufs[5]}, &push, n, t); break;
    }
    compute_barrier(cmd);
  };
  // The first dispatch reads the lists that fit a window, the later ones the long lists window by window.
  const uint64_t rest = windowed_segments(batch, window_);
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    dispatch(cmd, Push{dev.list_count(), points_count_, range_min_, range_scale_, window_, 0, 0, extra_push()}, dev.list_count(),
             {(dev.segment_count() - rest) * sizeof(Segment), (rgba.size() - longs.index.size()) * sizeof(glm::vec4)});
    for (std::size_t w = 0; w < longs.longest; w += window_)
      dispatch(cmd,
               Push{static_cast<uint32_t>(longs.index.size()), points_count_, range_min_, range_scale_, window_, 1,
                    static_cast<uint32_t>(w), extra_push()},
               longs.index.size(), {windowed_segments(batch, window_, w) * sizeof(Segment), longs.index.size() * sizeof(glm::vec4)});
    timer_.write(cmd, 1);
  });
  device_seconds_ += timer_.seconds(0, 1);
  download(ctx_, out_, 0, rgba.data(), rgba.size_bytes());
}

nlohmann::json PiecewiseGpuCompositor::report() const {
  return {{"device_seconds", device_seconds_}, {"window", window_}, {"windowed_lists", windowed_}, {"precision", "fp32"}};
}

}  // namespace strata
