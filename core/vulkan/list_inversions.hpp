#pragma once
#include <cstdint>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

class DeviceLists;
class VulkanContext;

// count_inversions() (segment_lists.hpp) on lists that live on the device: adjacent pairs out of
// visibility order, so that a frame sorted on the device reports its `stats.inversions` without its
// segments coming back to the host.
class ListInversions {
 public:
  explicit ListInversions(const VulkanContext& ctx);
  uint64_t count(const DeviceLists& lists);

 private:
  const VulkanContext& ctx_;
  ComputeKernel kernel_;
  Buffer counters_;
};

}  // namespace strata
