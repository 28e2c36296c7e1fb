#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>
#include <vulkan/vulkan.h>

namespace strata {

// How the kernels' buffers meet the host (`render.memory`). `mapped`: they live in host-visible memory
// and the host reads and writes them in place, right where the device-local memory is host-visible
// (lavapipe, integrated GPUs, resizable BAR). `staged`: they live in device-local memory, never mapped,
// and every upload and download goes through a host-visible staging buffer and a copy command, as a
// discrete GPU needs (its host-visible window may be 256 MiB, and a kernel reading host memory reads it
// over PCIe).
enum class MemoryMode { mapped, staged };
const char* to_string(MemoryMode m);

// The mode `asked` ("auto", "mapped" or "staged") comes to on a device with these heaps, and why. `auto`
// maps where the largest device-local heap is host-visible in full, and stages otherwise.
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

}  // namespace strata
