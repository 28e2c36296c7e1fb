#include "core/vulkan/list_inversions.hpp"

#include <numeric>
#include <vector>

#include "core/segment.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "list_inversions.spv.h"

namespace strata {

namespace {
// Invocations spread their adds over this many 32-bit counters (by workgroup), so no counter can wrap
// below 2^32 segments a counter.
constexpr uint32_t kCounters = 1024;
struct Push {
  uint32_t segment_count, list_count;
};
}  // namespace

ListInversions::ListInversions(const VulkanContext& ctx)
    : ctx_(ctx), kernel_(ctx, list_inversions_spv, 3, sizeof(Push), "list_inversions"),
      counters_(ctx, kCounters * sizeof(uint32_t), "inversion counters") {}

uint64_t ListInversions::count(const DeviceLists& lists) {
  if (lists.segment_count() == 0) return 0;
  const Push p{lists.segment_count(), lists.list_count()};
  ctx_.run([&](VkCommandBuffer cmd) {
    vkCmdFillBuffer(cmd, counters_.handle(), 0, kCounters * sizeof(uint32_t), 0);
    compute_barrier(cmd);
    kernel_.dispatch(cmd, {&lists.segments(), &lists.offsets(), &counters_}, &p, p.segment_count,
                     {uint64_t{p.segment_count} * 2 * sizeof(Segment), 0});
    compute_barrier(cmd);
  });
  std::vector<uint32_t> counts(kCounters);
  download(ctx_, counters_, 0, counts.data(), kCounters * sizeof(uint32_t));
  return std::accumulate(counts.begin(), counts.end(), uint64_t{0});
}

}  // namespace strata
