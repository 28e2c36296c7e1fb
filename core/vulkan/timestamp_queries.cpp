#include "core/vulkan/timestamp_queries.hpp"

#include "core/vulkan/vulkan_context.hpp"

namespace strata {

TimestampQueries::TimestampQueries(const VulkanContext& ctx, uint32_t count) : ctx_(ctx), count_(count) {
  VkQueryPoolCreateInfo qi{};
  qi.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
  qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
  qi.queryCount = count;
  vk_check(vkCreateQueryPool(ctx.device(), &qi, nullptr, &pool_), "vkCreateQueryPool");
}

TimestampQueries::~TimestampQueries() {
  if (pool_) vkDestroyQueryPool(ctx_.device(), pool_, nullptr);
}

void TimestampQueries::reset(VkCommandBuffer cmd) const { vkCmdResetQueryPool(cmd, pool_, 0, count_); }

void TimestampQueries::write(VkCommandBuffer cmd, uint32_t index) const {
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_, index);
}

double TimestampQueries::seconds(uint32_t from, uint32_t to) const {
  uint64_t t[2];
  vk_check(vkGetQueryPoolResults(ctx_.device(), pool_, from, 1, sizeof(uint64_t), &t[0], sizeof(uint64_t),
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
           "vkGetQueryPoolResults");
  vk_check(vkGetQueryPoolResults(ctx_.device(), pool_, to, 1, sizeof(uint64_t), &t[1], sizeof(uint64_t),
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
           "vkGetQueryPoolResults");
  // Only the queue's valid bits count, and a counter of fewer than 64 may wrap between the two.
  const uint32_t bits = ctx_.timestamp_bits();
  const uint64_t mask = bits >= 64 ? ~uint64_t{0} : (uint64_t{1} << bits) - 1;
  const double s = static_cast<double>((t[1] - t[0]) & mask) * ctx_.timestamp_period_ns() * 1e-9;
  WorkCounters w;
  w.gpu_seconds = s;
  ctx_.add_work(w);
  return s;
}

}  // namespace strata
