#pragma once
#include <cstddef>

namespace strata {
class VulkanContext;
}

namespace strata::bench {

// The device's copy bandwidth in bytes per second, bytes read and written counted together: a kernel
// copies `bytes` of 16-byte elements from one buffer to another (copy_kernel.comp), GPU timestamps, the
// best of a few runs after a warm-up. Each method's memory-bound limit on that device, the same for every
// method, is 32 B a segment (read once, written once) over this.
double copy_bandwidth(const VulkanContext& ctx, std::size_t bytes = std::size_t{64} << 20);

}  // namespace strata::bench
