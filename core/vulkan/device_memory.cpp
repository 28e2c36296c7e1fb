#include "core/vulkan/device_memory.hpp"

#include "core/error.hpp"

namespace strata {

namespace {

std::string gib(uint64_t bytes) {
  char s[32];
  std::snprintf(s, sizeof s, "%.2f GiB", double(bytes) / double(1ull << 30));
  return s;
}

}  // namespace

const char* to_string(MemoryMode m) { return m == MemoryMode::mapped ? "mapped" : "staged"; }

MemoryChoice choose_memory_mode(const VkPhysicalDeviceMemoryProperties& memory, const std::string& asked) {
  // The largest device-local heap, whether a host-visible type reaches it, and whether one that does is
  // cached on the host: memory the host reads through its own caches is the host's (unified memory); a
  // discrete GPU's heap seen through a resizable BAR is write-combined and uncached, each host read a
  // transaction across the bus, so there the host's fills, gathers and downloads belong in staging buffers.
  uint64_t local = 0;
  int local_heap = -1;
  bool visible = false, cached = false;
  for (uint32_t h = 0; h < memory.memoryHeapCount; ++h)
    if ((memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) && memory.memoryHeaps[h].size > local)
      local = memory.memoryHeaps[h].size, local_heap = static_cast<int>(h);
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  for (uint32_t t = 0; t < memory.memoryTypeCount; ++t) {
    const VkMemoryType& type = memory.memoryTypes[t];
    if (static_cast<int>(type.heapIndex) != local_heap || (type.propertyFlags & host) != host) continue;
    visible = true;
    cached |= (type.propertyFlags & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) != 0;
  }
  if (asked == "mapped") {
    if (local_heap < 0 || !visible)
      return {MemoryMode::mapped, "asked for (render.memory = \"mapped\"); the device-local heap is not host-visible, so kernels "
                                  "read host memory across the bus"};
    return {MemoryMode::mapped, "asked for (render.memory = \"mapped\")"};
  }
  if (asked == "staged") return {MemoryMode::staged, "asked for (render.memory = \"staged\")"};
  if (asked != "auto") throw Error("render.memory = \"" + asked + "\" is unknown (valid: auto, mapped, staged)");
  if (local_heap < 0) return {MemoryMode::mapped, "auto: the device reports no device-local heap"};
  if (visible && cached)
    return {MemoryMode::mapped, "auto: the device-local heap (" + gib(local) + ") is host-visible and host-cached (unified "
                                "memory), so the host reads and writes it in place"};
  return {MemoryMode::staged, "auto: the device-local heap (" + gib(local) + ") is " +
                                  (visible ? std::string("host-visible only uncached (a BAR window across the bus)")
                                           : std::string("not host-visible")) +
                                  ", so buffers live there and copies go through staging buffers"};
}

int pick_memory_type(const VkPhysicalDeviceMemoryProperties& memory, uint32_t allowed, BufferRole role, MemoryMode mode) {
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  // Scores each usable type; the best wins (ties: the lower index, as the spec orders types by preference).
  auto score = [&](VkMemoryPropertyFlags f) -> int {
    const bool local = f & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, visible = (f & host) == host;
    if (role == BufferRole::staging) {
      if (!visible) return -1;
      // Plain system memory first: the host-visible part of device memory is scarce on a discrete GPU.
      return 2 + (local ? 0 : 2) + ((f & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) ? 1 : 0);
    }
    if (mode == MemoryMode::mapped) {
      if (!visible) return -1;
      return 1 + (local ? 2 : 0);
    }
    return local ? 3 + (visible ? 0 : 1) : 1;
  };
  int best = -1, best_score = -1;
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if (!(allowed & (1u << i))) continue;
    const int s = score(memory.memoryTypes[i].propertyFlags);
    if (s > best_score) best = static_cast<int>(i), best_score = s;
  }
  return best;
}

nlohmann::json describe_heaps(const VkPhysicalDeviceMemoryProperties& memory, const VkPhysicalDeviceMemoryBudgetPropertiesEXT* budget) {
  nlohmann::json heaps = nlohmann::json::array();
  for (uint32_t h = 0; h < memory.memoryHeapCount; ++h) {
    bool visible = false;
    for (uint32_t t = 0; t < memory.memoryTypeCount; ++t)
      visible |= memory.memoryTypes[t].heapIndex == h && (memory.memoryTypes[t].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
    nlohmann::json j = {{"heap", h},
                        {"bytes", memory.memoryHeaps[h].size},
                        {"device_local", bool(memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)},
                        {"host_visible", visible}};
    if (budget) j["budget_bytes"] = budget->heapBudget[h], j["usage_bytes"] = budget->heapUsage[h];
    heaps.push_back(j);
  }
  return heaps;
}

TransferQueueChoice choose_transfer_queue(const std::vector<VkQueueFamilyProperties>& families, uint32_t compute_family) {
  for (uint32_t i = 0; i < families.size(); ++i) {
    const VkQueueFlags f = families[i].queueFlags;
    if (i != compute_family && (f & VK_QUEUE_TRANSFER_BIT) && !(f & (VK_QUEUE_COMPUTE_BIT | VK_QUEUE_GRAPHICS_BIT)) && families[i].queueCount > 0)
      return {i, 0, "dedicated transfer family"};
  }
  if (compute_family < families.size() && families[compute_family].queueCount >= 2) return {compute_family, 1, "second queue of the compute family"};
  return {compute_family, 0, "the compute queue"};
}

}  // namespace strata
