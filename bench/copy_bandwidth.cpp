#include "bench/copy_bandwidth.hpp"

#include <algorithm>
#include <cmath>

#include "core/segment.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "copy_kernel.spv.h"

namespace strata::bench {

double copy_bandwidth(const VulkanContext& ctx, std::size_t bytes) {
  bytes = std::min<std::size_t>(bytes, ctx.limits().maxStorageBufferRange);
  const uint32_t count = static_cast<uint32_t>(bytes / sizeof(Segment));
  const ComputeKernel kernel(ctx, copy_kernel_spv, 2, sizeof(uint32_t), "copy_kernel");
  const Buffer src(ctx, std::size_t{count} * sizeof(Segment), "copy source"), dst(ctx, std::size_t{count} * sizeof(Segment), "copy target");
  const TimestampQueries timer(ctx, 2);
  double best = INFINITY;
  for (int rep = 0; rep < 4; ++rep) {
    ctx.run([&](VkCommandBuffer cmd) {
      timer.reset(cmd);
      timer.write(cmd, 0);
      const uint64_t moved = uint64_t{count} * sizeof(Segment);
      kernel.dispatch(cmd, {&src, &dst}, &count, count, {moved, moved});
      compute_barrier(cmd);
      timer.write(cmd, 1);
    });
    const double s = timer.seconds(0, 1);
    if (rep > 0) best = std::min(best, s);
  }
  return 2.0 * double(count) * sizeof(Segment) / best;
}

}  // namespace strata::bench
