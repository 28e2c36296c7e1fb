#include "core/vulkan/compute_kernel.hpp"

#include <algorithm>
#include <vector>

#include "core/error.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

ComputeKernel::ComputeKernel(const VulkanContext& ctx, std::span<const uint32_t> spirv, uint32_t buffers,
                             uint32_t push_bytes, std::string name, SubgroupRequest subgroups)
    : ctx_(ctx), name_(std::move(name)), buffers_(buffers), push_bytes_(push_bytes) {
  const std::vector<uint32_t> sizes = ctx.required_subgroup_sizes();
  if (subgroups.size && std::find(sizes.begin(), sizes.end(), subgroups.size) == sizes.end())
    throw Error("internal: kernel " + name_ + " asks for subgroups of " + std::to_string(subgroups.size) +
                ", which this device cannot require");
  if (subgroups.full && !ctx.full_subgroups()) throw Error("internal: kernel " + name_ + " asks for full subgroups, which this device cannot require");
  VkDevice d = ctx.device();
  VkShaderModuleCreateInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  si.codeSize = spirv.size_bytes();
  si.pCode = spirv.data();
  vk_check(vkCreateShaderModule(d, &si, nullptr, &module_), ("shader module " + name_).c_str());

  std::vector<VkDescriptorSetLayoutBinding> bindings(buffers);
  for (uint32_t i = 0; i < buffers; ++i)
    bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo li{};
  li.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  li.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  li.bindingCount = buffers;
  li.pBindings = bindings.data();
  vk_check(vkCreateDescriptorSetLayout(d, &li, nullptr, &set_layout_), "vkCreateDescriptorSetLayout");

  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes};
  VkPipelineLayoutCreateInfo pi{};
  pi.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  pi.setLayoutCount = 1;
  pi.pSetLayouts = &set_layout_;
  pi.pushConstantRangeCount = push_bytes ? 1 : 0;
  pi.pPushConstantRanges = &range;
  vk_check(vkCreatePipelineLayout(d, &pi, nullptr, &layout_), "vkCreatePipelineLayout");

  VkComputePipelineCreateInfo ci{};

  ci.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  ci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module_;
  ci.stage.pName = "main";
  VkPipelineShaderStageRequiredSubgroupSizeCreateInfoEXT required{};
  required.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_REQUIRED_SUBGROUP_SIZE_CREATE_INFO_EXT;
  required.requiredSubgroupSize = subgroups.size;
  if (subgroups.size) ci.stage.pNext = &required;
  if (subgroups.full) ci.stage.flags |= VK_PIPELINE_SHADER_STAGE_CREATE_REQUIRE_FULL_SUBGROUPS_BIT_EXT;
  ci.layout = layout_;
  vk_check(vkCreateComputePipelines(d, VK_NULL_HANDLE, 1, &ci, nullptr, &pipeline_), ("compute pipeline " + name_).c_str());
}

ComputeKernel::~ComputeKernel() {
  VkDevice d = ctx_.device();
  if (pipeline_) vkDestroyPipeline(d, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(d, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(d, set_layout_, nullptr);
  if (module_) vkDestroyShaderModule(d, module_, nullptr);
}

void ComputeKernel::dispatch(VkCommandBuffer cmd, std::initializer_list<const Buffer*> buffers, const void* push,
                             uint64_t invocations, Traffic traffic) const {
  if (buffers.size() != buffers_) throw Error("internal: kernel " + name_ + " takes " + std::to_string(buffers_) + " buffers");
  if (invocations == 0) return;
  const uint64_t range = ctx_.limits().maxStorageBufferRange;
  std::vector<VkDescriptorBufferInfo> infos;
  std::vector<VkWriteDescriptorSet> writes;
  infos.reserve(buffers.size());
  uint32_t binding = 0;
  for (const Buffer* b : buffers) {
    if (b->size() > range)
      throw Error("internal: " + name_ + " binds " + std::to_string(b->size()) + " bytes, over the device's " +
                  std::to_string(range) + "-byte storage-buffer range");
    infos.push_back({b->handle(), 0, VK_WHOLE_SIZE});
    VkWriteDescriptorSet w{};
    w.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w.dstBinding = binding++;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w.pBufferInfo = &infos.back();
    writes.push_back(w);
  }
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  ctx_.push_descriptor_set()(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, static_cast<uint32_t>(writes.size()),
                             writes.data());
  if (push_bytes_) vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes_, push);
  const uint64_t groups = (invocations + kLocalSize - 1) / kLocalSize;
  const uint64_t max_x = ctx_.limits().maxComputeWorkGroupCount[0];
  const uint64_t gx = std::min(groups, max_x);
  const uint64_t gy = (groups + gx - 1) / gx;
  if (gy > ctx_.limits().maxComputeWorkGroupCount[1])
    throw Error("internal: " + name_ + " needs " + std::to_string(groups) + " workgroups, over the device's limit");
  vkCmdDispatch(cmd, static_cast<uint32_t>(gx), static_cast<uint32_t>(gy), 1);
  WorkCounters w;
  w.dispatches = 1;
  w.invocations = gx * gy * kLocalSize;
  w.bytes_read = traffic.read, w.bytes_written = traffic.written;
  ctx_.add_work(w);
}

void compute_barrier(VkCommandBuffer cmd) {
  VkMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  b.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &b, 0, nullptr, 0,
                       nullptr);
}

void copy_barrier(VkCommandBuffer cmd) {
  VkMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  b.srcAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &b,
                       0, nullptr, 0, nullptr);
}

}  // namespace strata
