#include "core/vulkan/transfers.hpp"

#include <algorithm>
#include <cstring>
#include <utility>

#include "core/error.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {

void barrier(VkCommandBuffer cmd, VkPipelineStageFlags src_stage, VkAccessFlags src, VkPipelineStageFlags dst_stage, VkAccessFlags dst) {
  VkMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  b.srcAccessMask = src;
  b.dstAccessMask = dst;
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 1, &b, 0, nullptr, 0, nullptr);
}

constexpr VkPipelineStageFlags kKernels = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
constexpr VkAccessFlags kKernelAccess =
    VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;

}  // namespace

void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, const void* src, std::size_t bytes) {
  upload(ctx, dst, offset, bytes, 1,
         [src](void* out, std::size_t at, std::size_t n) { std::memcpy(out, static_cast<const char*>(src) + at, n); });
}

void upload(const VulkanContext& ctx, const Buffer& dst, std::size_t offset, std::size_t bytes, std::size_t unit,
            const std::function<void(void* out, std::size_t at, std::size_t n)>& fill) {
  if (bytes == 0) return;
  WorkCounters w;
  w.host_to_device = bytes;
  ctx.add_work(w);
  if (ctx.memory_mode() == MemoryMode::mapped) {
    fill(static_cast<char*>(dst.data()) + offset, 0, bytes);
    return;
  }
  ctx.with_staging(bytes, [&](const Buffer& staging) {
    // The staging buffer may be left from a smaller upload of another unit.
    const std::size_t piece = std::max(unit, staging.size() / unit * unit);
    for (std::size_t done = 0; done < bytes; done += piece) {
      const std::size_t n = std::min(piece, bytes - done);
      fill(staging.data(), done, n);
      ctx.run([&](VkCommandBuffer cmd) {
        // Earlier kernels and copies finish with `dst` before the copy writes it; later ones see the copy.
        barrier(cmd, kKernels, kKernelAccess, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
        const VkBufferCopy region{0, offset + done, n};
        vkCmdCopyBuffer(cmd, staging.handle(), dst.handle(), 1, &region);
        barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, kKernels, kKernelAccess);
      });
    }
  });
}

void download(const VulkanContext& ctx, const Buffer& src, std::size_t offset, void* dst, std::size_t bytes) {
  if (bytes == 0) return;
  WorkCounters w;
  w.device_to_host = bytes;
  ctx.add_work(w);
  if (ctx.memory_mode() == MemoryMode::mapped) {
    std::memcpy(dst, static_cast<const char*>(src.data()) + offset, bytes);
    return;
  }
  ctx.with_staging(bytes, [&](const Buffer& staging) {
    for (std::size_t done = 0; done < bytes; done += staging.size()) {
      const std::size_t n = std::min(staging.size(), bytes - done);
      ctx.run([&](VkCommandBuffer cmd) {
        barrier(cmd, kKernels, kKernelAccess, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
        const VkBufferCopy region{offset + done, 0, n};
        vkCmdCopyBuffer(cmd, src.handle(), staging.handle(), 1, &region);
        barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
      });
      std::memcpy(static_cast<char*>(dst) + done, staging.data(), n);
    }
  });
}

AsyncUpload::AsyncUpload(const VulkanContext& ctx) : ctx_(ctx) {
  const VkDevice dev = ctx.device();
  try {
    VkCommandPoolCreateInfo pi{};
    pi.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = ctx.transfer().family;
    vk_check(vkCreateCommandPool(dev, &pi, nullptr, &pool_), "vkCreateCommandPool (transfer queue)");
    VkCommandBufferAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    ai.commandPool = pool_;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 2;
    vk_check(vkAllocateCommandBuffers(dev, &ai, cmd_), "vkAllocateCommandBuffers (transfer queue)");
    VkFenceCreateInfo fi{};
    fi.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    for (VkFence& f : fence_) vk_check(vkCreateFence(dev, &fi, nullptr, &f), "vkCreateFence (transfer queue)");
    if (ctx.memory_mode() == MemoryMode::staged) {
      if (!ctx.timeline_semaphores()) throw Error("internal: overlapped staged uploads need timeline semaphores");
      VkSemaphoreTypeCreateInfo ti{};
      ti.sType = VK_STRUCTURE_TYPE_SEMAPHORE_TYPE_CREATE_INFO;
      ti.semaphoreType = VK_SEMAPHORE_TYPE_TIMELINE;
      VkSemaphoreCreateInfo si{};
      si.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
      si.pNext = &ti;
      vk_check(vkCreateSemaphore(dev, &si, nullptr, &timeline_), "vkCreateSemaphore (transfer queue)");
    }
  } catch (...) {
    release();
    throw;
  }
}

AsyncUpload::~AsyncUpload() {
  abandon();
  release();
}

void AsyncUpload::release() noexcept {
  const VkDevice dev = ctx_.device();
  // Copies still in flight read the staging buffers and signal the fences and the semaphore. A fence can
  // be signalled before the driver is done signalling the semaphore of the same submission (lavapipe's
  // queue thread touched a destroyed one, 1 run in 10 of the lost-device test), so the queue must be idle.
  for (int k = 0; k < 2; ++k)
    if (in_flight_[k]) vkWaitForFences(dev, 1, &fence_[k], VK_TRUE, UINT64_MAX);
  if (submitted_) ctx_.wait_idle(ctx_.transfer_queue());
  if (timeline_) {
    ctx_.forget_waits(timeline_);
    vkDestroySemaphore(dev, timeline_, nullptr);
  }
  for (VkFence& f : fence_)
    if (f) vkDestroyFence(dev, f, nullptr), f = VK_NULL_HANDLE;
  if (pool_) vkDestroyCommandPool(dev, pool_, nullptr);
  timeline_ = VK_NULL_HANDLE, pool_ = VK_NULL_HANDLE;
}

void AsyncUpload::start(DeviceLists& lists, const Batch& batch) {
  if (thread_.joinable()) throw Error("internal: an upload is already running");
  error_ = nullptr;
  bytes_ = 0;
  thread_ = std::thread([this, &lists, &batch] {
    try {
      lists.upload(batch, [this](const Buffer& dst, std::size_t bytes, std::size_t unit, const DeviceLists::Fill& fill) {
        copy(dst, bytes, unit, fill);
      });
    } catch (...) {
      error_ = std::current_exception();
    }
  });
}

void AsyncUpload::finish() {
  if (!thread_.joinable()) return;
  thread_.join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  WorkCounters w;
  w.host_to_device = bytes_;
  ctx_.add_work(w);
  if (timeline_ && signalled_) ctx_.wait_in_next_run(timeline_, signalled_);
}

void AsyncUpload::abandon() noexcept {
  if (thread_.joinable()) thread_.join();
  error_ = nullptr;
  // The copies the thread submitted may still be writing the lists it filled and reading its staging
  // buffers: a frame that ends early (an error, a viewer's cancelled frame) must not let the next one free
  // or rewrite them under a copy engine that runs beside the compute queue.
  for (int k = 0; k < 2; ++k) {
    if (!in_flight_[k]) continue;
    if (vkWaitForFences(ctx_.device(), 1, &fence_[k], VK_TRUE, UINT64_MAX) == VK_SUCCESS) vkResetFences(ctx_.device(), 1, &fence_[k]);
    in_flight_[k] = false;
  }
}

void AsyncUpload::wait_piece(int k) {
  if (!in_flight_[k]) return;
  ctx_.wait(fence_[k], "vkWaitForFences (transfer queue)");
  vk_check(vkResetFences(ctx_.device(), 1, &fence_[k]), "vkResetFences (transfer queue)");
  in_flight_[k] = false;
}

void AsyncUpload::copy(const Buffer& dst, std::size_t bytes, std::size_t unit, const std::function<void(void*, std::size_t, std::size_t)>& fill) {
  if (bytes == 0) return;
  bytes_ += bytes;
  if (ctx_.memory_mode() == MemoryMode::mapped) {
    fill(dst.data(), 0, bytes);
    return;
  }
  const std::size_t piece = std::max(unit, kPieceBytes / unit * unit);
  for (std::size_t done = 0; done < bytes; done += piece) {
    const std::size_t n = std::min(piece, bytes - done);
    const int k = next_;
    next_ ^= 1;
    wait_piece(k);
    if (staging_[k].size() < n) {
      staging_[k] = Buffer();
      staging_[k] = Buffer(ctx_, n, "transfer queue's staging buffer", BufferRole::staging);
    }
    fill(staging_[k].data(), done, n);
    vk_check(vkResetCommandBuffer(cmd_[k], 0), "vkResetCommandBuffer (transfer queue)");
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(cmd_[k], &bi), "vkBeginCommandBuffer (transfer queue)");
    const VkBufferCopy region{0, done, n};
    vkCmdCopyBuffer(cmd_[k], staging_[k].handle(), dst.handle(), 1, &region);
    vk_check(vkEndCommandBuffer(cmd_[k]), "vkEndCommandBuffer (transfer queue)");
    const uint64_t value = ++signalled_;
    VkTimelineSemaphoreSubmitInfo ti{};
    ti.sType = VK_STRUCTURE_TYPE_TIMELINE_SEMAPHORE_SUBMIT_INFO;
    ti.signalSemaphoreValueCount = 1;
    ti.pSignalSemaphoreValues = &value;
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    si.pNext = &ti;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd_[k];
    si.signalSemaphoreCount = 1;
    si.pSignalSemaphores = &timeline_;
    ctx_.submit(ctx_.transfer_queue(), si, fence_[k], "vkQueueSubmit (transfer queue)");
    in_flight_[k] = true;
    submitted_ = true;
  }
}

}  // namespace strata
