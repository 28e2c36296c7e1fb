#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <vulkan/vulkan.h>

namespace strata {

// How the kernels' buffers meet the host (`render.memory`). `mapped`: they live in host-visible memory
// and the host reads and writes them in place, right where the device-local memory is the host's own
// (lavapipe, integrated GPUs). `staged`: they live in device-local memory, never mapped,
// and every upload and download goes through a host-visible staging buffer and a copy command, as a
// discrete GPU needs (its host-visible window may be 256 MiB, and a kernel reading host memory reads it
// over PCIe).
enum class MemoryMode { mapped, staged };
const char* to_string(MemoryMode m);

// The mode `asked` ("auto", "mapped" or "staged") comes to on a device with these heaps, and why. `auto`
// maps where a host-visible, host-cached type reaches the largest device-local heap (unified memory), and
// stages otherwise (a resizable BAR's uncached window included).
struct MemoryChoice {
  MemoryMode mode;
  std::string reason;
};
MemoryChoice choose_memory_mode(const VkPhysicalDeviceMemoryProperties& memory, const std::string& asked);

// What a buffer is for, which decides its memory type: a kernel's storage (device-local first, and
// host-visible as well in mapped mode), or a staging buffer the host fills or reads (host-visible).
enum class BufferRole { kernel, staging };

// The memory type for a buffer of `role` among `allowed`, or −1 when the device has none that fits.
int pick_memory_type(const VkPhysicalDeviceMemoryProperties& memory, uint32_t allowed, BufferRole role, MemoryMode mode);

// The heaps, for run records and error messages: size, flags, and budget and usage where the device
// reports them (VK_EXT_memory_budget).
nlohmann::json describe_heaps(const VkPhysicalDeviceMemoryProperties& memory, const VkPhysicalDeviceMemoryBudgetPropertiesEXT* budget);

// The queue the overlapped uploads copy on (transfers.hpp, AsyncUpload), from the device's queue families
// and the compute queue's family: a family of its own that transfers and neither computes nor draws (a
// discrete GPU's copy engines, which run beside the compute units), else a second queue of the compute
// family, else the compute queue itself (lavapipe: one family, one queue), where the copies still run in
// submission order with the kernels and only the host's filling of the staging buffer overlaps them.
struct TransferQueueChoice {
  uint32_t family = 0, index = 0;
  // "dedicated transfer family", "second queue of the compute family" or "the compute queue".
  std::string kind;
  bool separate_family() const { return kind == "dedicated transfer family"; }
  bool own_queue() const { return kind != "the compute queue"; }
};
TransferQueueChoice choose_transfer_queue(const std::vector<VkQueueFamilyProperties>& families, uint32_t compute_family);

}  // namespace strata
