#pragma once
// The Vulkan side shared by the exact and pre-integrated compositors: the transfer function's points on
// the device, one dispatch per list, and windows of long lists within lavapipe's loop budget.
#include <span>
#include <string>
#include <vector>

#include "core/compositor.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

class VulkanContext;

class PiecewiseGpuCompositor : public Compositor {
 public:
  // `loop_cost_per_point`: extra loop steps per control point a segment may cost in the shader (Ψ's
  // quadrature for exact, none for the table).
  PiecewiseGpuCompositor(VulkanContext& ctx, std::span<const uint32_t> spirv, uint32_t buffers, std::string name,
                         uint32_t psi_loop_steps);

  Residence residence() const override { return Residence::device; }
  void begin_frame(const TransferFunction& tf) override;
  // Only the lists longer than a window (long_lists.hpp) are looked for on the host.
  bool reads_list_sizes(std::size_t longest) const override { return longest > window_; }
  void composite(const Batch& batch, std::span<glm::vec4> rgba) override;
  nlohmann::json report() const override;

 protected:
  // The buffers after segments, offsets, points, rgba and the long-list table (the Ψ table).
  virtual std::vector<const Buffer*> extra_buffers() const { return {}; }
  virtual uint32_t extra_push() const { return 0; }

  VulkanContext& ctx_;

 private:
  struct Push {
    uint32_t count, points_count;
    float range_min, range_scale;
    uint32_t window, mode, window_begin, extra;
  };

  ComputeKernel kernel_;
  TimestampQueries timer_;
  Buffer points_, out_, longs_;
  uint32_t psi_steps_, points_count_ = 0, window_ = 0;
  float range_min_ = 0.0f, range_scale_ = 0.0f;
  double device_seconds_ = 0.0;
  uint64_t windowed_ = 0;
};

}  // namespace strata
