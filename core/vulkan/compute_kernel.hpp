#pragma once
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>

#include <vulkan/vulkan.h>

#include "core/vulkan/work_counters.hpp"

namespace strata {

class Buffer;
class VulkanContext;

// How a pipeline's subgroups must be, where the device lets a pipeline ask (VK_EXT_subgroup_size_control):
// `size` (0: the driver's choice) and `full` (every subgroup with all its lanes).
struct SubgroupRequest {
  uint32_t size = 0;
  bool full = false;
};

// One compute shader with its pipeline: storage buffers at bindings 0..n−1 (push descriptors, so no
// descriptor pools), and push constants. Shaders compute a linear invocation index from a 2-D grid, so a
// dispatch of any size stays within the 65535-workgroups-per-dimension limit.
class ComputeKernel {
 public:
  // `subgroups`: how the pipeline's subgroups must be (SubgroupRequest).
  ComputeKernel(const VulkanContext& ctx, std::span<const uint32_t> spirv, uint32_t buffers, uint32_t push_bytes,
                std::string name, SubgroupRequest subgroups = {});
  ~ComputeKernel();
  ComputeKernel(const ComputeKernel&) = delete;
  ComputeKernel& operator=(const ComputeKernel&) = delete;

  // Binds `buffers` (whole, in binding order), pushes `push` and dispatches ceil(invocations/local_size)
  // workgroups of the shader's local size. `traffic`: the bytes this dispatch's kernel reads and writes,
  // as the caller counts them from the lists it processes (the context's work counters, DESIGN.md `work`).
  void dispatch(VkCommandBuffer cmd, std::initializer_list<const Buffer*> buffers, const void* push, uint64_t invocations,
                Traffic traffic) const;

  const std::string& name() const { return name_; }
  static constexpr uint32_t kLocalSize = 64;  // every strata compute shader's local_size_x

 private:
  const VulkanContext& ctx_;
  std::string name_;
  uint32_t buffers_, push_bytes_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
};

// Makes every earlier shader write visible to every later shader read or write (and to host reads).
void compute_barrier(VkCommandBuffer cmd);
// Orders every earlier shader read or write and copy write before the copies and fills that follow.
void copy_barrier(VkCommandBuffer cmd);

}  // namespace strata
