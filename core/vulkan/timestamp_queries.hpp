#pragma once
#include <cstdint>
#include <vector>

#include <vulkan/vulkan.h>

namespace strata {

class VulkanContext;

// GPU timestamps around a module's work, so its report gives device time apart from host overhead.
class TimestampQueries {
 public:
  TimestampQueries(const VulkanContext& ctx, uint32_t count);
  ~TimestampQueries();
  TimestampQueries(const TimestampQueries&) = delete;
  TimestampQueries& operator=(const TimestampQueries&) = delete;

  void reset(VkCommandBuffer cmd) const;
  void write(VkCommandBuffer cmd, uint32_t index) const;
  // Seconds between timestamps `from` and `to` of the last submission that wrote them.
  double seconds(uint32_t from, uint32_t to) const;

 private:
  const VulkanContext& ctx_;
  VkQueryPool pool_ = VK_NULL_HANDLE;
  uint32_t count_;
};

}  // namespace strata
