#include "core/vulkan/vulkan_context.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "core/error.hpp"
#include "core/vulkan/vulkan_buffer.hpp"

namespace strata {

namespace {

std::mutex g_message_mutex;

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

int preference(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    default: return 3;
  }
}

bool has_layer(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  for (const auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

bool has_device_extension(VkPhysicalDevice d, const char* name) {
  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(d, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> ext(n);
  vkEnumerateDeviceExtensionProperties(d, nullptr, &n, ext.data());
  for (const auto& e : ext)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  return false;
}

VkInstance make_instance(bool validation, const std::vector<std::string>& wanted = {}, bool sync_validation = false) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "strata";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, extensions;
  for (const auto& e : wanted) extensions.push_back(e.c_str());
  if (validation) {
    if (!has_layer("VK_LAYER_KHRONOS_validation"))
      throw Error("the Vulkan validation layer was asked for but is not installed (Debian: vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkInstanceCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ci.pApplicationInfo = &app;
  // Synchronisation validation: the layer reports read-after-write and write-after-read hazards between
  // copies and kernels that a missing barrier leaves, which a device with one memory type never shows.
  const VkValidationFeatureEnableEXT sync = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkValidationFeaturesEXT features{};
  features.sType = VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT;
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = &sync;
  if (validation && sync_validation) ci.pNext = &features;
  ci.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ci.ppEnabledExtensionNames = extensions.data();
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult r = vkCreateInstance(&ci, nullptr, &instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw Error("no Vulkan driver found (Debian: mesa-vulkan-drivers provides lavapipe, a CPU driver)");
  vk_check(r, "vkCreateInstance");
#if defined(__SANITIZE_ADDRESS__)
  // The loader unloads lavapipe when the instance goes; LeakSanitizer then cannot name the driver as the owner
  // of the little it keeps for the process's life, and tests/lsan.supp (which suppresses by module) misses it.
  // Pinning the driver, only in sanitizer builds, keeps its frames named.
  dlopen("libvulkan_lvp.so", RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
#endif
  return instance;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance instance) {
  uint32_t n = 0;
  vk_check(vkEnumeratePhysicalDevices(instance, &n, nullptr), "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> devices(n);
  vk_check(vkEnumeratePhysicalDevices(instance, &n, devices.data()), "vkEnumeratePhysicalDevices");
  return devices;
}

}  // namespace

void vk_check(VkResult result, const char* what) {
  if (result == VK_SUCCESS) return;
  if (result == VK_ERROR_DEVICE_LOST)
    throw Error(std::string(what) + ": the Vulkan device was lost (VK_ERROR_DEVICE_LOST: the driver reset it after a fault "
                                    "or a hang); the run stops, nothing after this point was computed");
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw Error(std::string(what) + ": out of " + (result == VK_ERROR_OUT_OF_DEVICE_MEMORY ? "device" : "host") +
                " memory");
  throw Error(std::string(what) + " failed (VkResult " + std::to_string(result) + ")");
}

VKAPI_ATTR VkBool32 VKAPI_CALL VulkanContext::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                         VkDebugUtilsMessageTypeFlagsEXT,
                                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void* self) {
  // Info and verbose messages are the loader describing itself; warnings and errors are findings.
  if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) return VK_FALSE;
  auto* ctx = static_cast<VulkanContext*>(self);
  ++ctx->messages_;
  std::lock_guard lock(g_message_mutex);
  std::fprintf(stderr, "vulkan validation: %s\n", data->pMessage);
  ctx->recent_.emplace_back(data->pMessage);
  if (ctx->recent_.size() > 8) ctx->recent_.erase(ctx->recent_.begin());
  return VK_FALSE;
}

std::vector<std::string> VulkanContext::last_messages() const {
  std::lock_guard lock(g_message_mutex);
  return recent_;
}

VulkanContext::VulkanContext(const Options& options)
    : budget_(options.budget_bytes), lose_device_after_(options.lose_device_after), validation_(options.validation) {
  instance_ = make_instance(options.validation, options.instance_extensions, options.sync_validation);
  try {
    if (options.validation) {
      VkDebugUtilsMessengerCreateInfoEXT mi{};
      mi.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
      mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
      mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
      mi.pfnUserCallback = &VulkanContext::on_message;
      mi.pUserData = this;
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      if (!create) throw Error("VK_EXT_debug_utils is not available");
      vk_check(create(instance_, &mi, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
    }

    if (options.make_surface) surface_ = options.make_surface(instance_);
    std::vector<VkPhysicalDevice> devices = physical_devices(instance_);
    if (devices.empty()) throw Error("no Vulkan device found (Debian: mesa-vulkan-drivers provides lavapipe)");
    std::vector<VkPhysicalDevice> usable;
    for (auto d : devices)
      if (has_device_extension(d, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME)) usable.push_back(d);
    auto name_of = [](VkPhysicalDevice d) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(d, &p);
      return std::string(p.deviceName);
    };
    if (options.device == "auto" || options.device.empty()) {
      std::stable_sort(usable.begin(), usable.end(), [](VkPhysicalDevice a, VkPhysicalDevice b) {
        VkPhysicalDeviceProperties pa, pb;
        vkGetPhysicalDeviceProperties(a, &pa);
        vkGetPhysicalDeviceProperties(b, &pb);
        return preference(pa.deviceType) < preference(pb.deviceType);
      });
      if (!usable.empty()) physical_ = usable.front();
    } else if (std::all_of(options.device.begin(), options.device.end(), ::isdigit)) {
      const std::size_t i = std::stoul(options.device);
      if (i < devices.size()) physical_ = devices[i];
    } else {
      for (auto d : devices)
        if (lower(name_of(d)).find(lower(options.device)) != std::string::npos) {
          physical_ = d;
          break;
        }
    }
    if (!physical_) {
      std::string all;
      for (std::size_t i = 0; i < devices.size(); ++i) all += (i ? ", " : "") + std::to_string(i) + ": " + name_of(devices[i]);
      throw Error("no usable Vulkan device matches '" + options.device + "' (devices: " + all +
                  "; a device needs compute and VK_KHR_push_descriptor)");
    }
    if (!has_device_extension(physical_, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME))
      throw Error("Vulkan device '" + name_of(physical_) + "' lacks VK_KHR_push_descriptor");

    VkPhysicalDeviceProperties2 props2{};

    props2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    driver_.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
    props2.pNext = &driver_;
    VkPhysicalDeviceMaintenance3Properties maintenance3{};
    maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
    VkPhysicalDeviceSubgroupProperties subgroup{};
    subgroup.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
    VkPhysicalDeviceSubgroupSizeControlPropertiesEXT size_control{};
    size_control.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_PROPERTIES_EXT;
    driver_.pNext = &maintenance3;
    maintenance3.pNext = &subgroup;
    const bool has_size_control = has_device_extension(physical_, VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME);
    if (has_size_control) subgroup.pNext = &size_control;
    vkGetPhysicalDeviceProperties2(physical_, &props2);
    driver_.pNext = nullptr;
    subgroup_size_ = subgroup.subgroupSize;
    // A device with subgroup size control may run a pipeline at any size in its range.
    min_subgroup_size_ = has_size_control && size_control.minSubgroupSize ? size_control.minSubgroupSize : subgroup.subgroupSize;
    max_subgroup_size_ = has_size_control && size_control.maxSubgroupSize ? size_control.maxSubgroupSize : subgroup.subgroupSize;
    const bool compute_sizes = has_size_control && (size_control.requiredSubgroupSizeStages & VK_SHADER_STAGE_COMPUTE_BIT);
    subgroup_shuffle_ = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                        (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT) &&
                        (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_BASIC_BIT);
    properties_ = props2.properties;
    if (options.binding_limit > 0 && options.binding_limit < properties_.limits.maxStorageBufferRange)
      properties_.limits.maxStorageBufferRange = static_cast<uint32_t>(options.binding_limit);
    max_allocation_ = maintenance3.maxMemoryAllocationSize;
    if (driver_.driverID == VK_DRIVER_ID_MESA_LLVMPIPE) loop_limit_ = 65535;
    vkGetPhysicalDeviceMemoryProperties(physical_, &memory_props_);
    memory_ = choose_memory_mode(memory_props_, options.memory);
    memory_budget_ = has_device_extension(physical_, VK_EXT_MEMORY_BUDGET_EXTENSION_NAME);

    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nq, nullptr);
    std::vector<VkQueueFamilyProperties> families(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nq, families.data());
    bool found = false;
    for (uint32_t i = 0; i < nq && !found; ++i) {
      VkBool32 present = VK_TRUE;
      if (surface_) vkGetPhysicalDeviceSurfaceSupportKHR(physical_, i, surface_, &present);
      if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && families[i].timestampValidBits > 0 && present) {
        queue_family_ = i, timestamp_bits_ = families[i].timestampValidBits;
        found = true;
      }
    }
    if (!found) throw Error("Vulkan device '" + name_of(physical_) + "' has no compute queue with timestamps");
    transfer_ = choose_transfer_queue(families, queue_family_);
    if (transfer_.separate_family()) sharing_families_ = {queue_family_, transfer_.family};

    VkPhysicalDeviceVulkan12Features f12{};

    f12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
    VkPhysicalDeviceVulkan11Features f11{};
    f11.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES;
    f12.pNext = &f11;
    VkPhysicalDeviceSubgroupSizeControlFeaturesEXT sizes{};
    sizes.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_FEATURES_EXT;
    if (has_size_control) f11.pNext = &sizes;
    VkPhysicalDeviceFeatures2 f2{};
    f2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
    f2.pNext = &f12;
    vkGetPhysicalDeviceFeatures2(physical_, &f2);
    float16_ = f12.shaderFloat16 && f11.storageBuffer16BitAccess;
    timeline_semaphores_ = f12.timelineSemaphore;
    int64_ = f2.features.shaderInt64, float64_ = f2.features.shaderFloat64;
    size_control_ = compute_sizes && sizes.subgroupSizeControl;
    full_subgroups_ = has_size_control && sizes.computeFullSubgroups;
    for (const std::string& f : options.withhold_features) {
      if (f == "shaderInt64") int64_ = false;
      else if (f == "shaderFloat64") float64_ = false;
      else if (f == "shaderFloat16") float16_ = false;
      else throw Error("internal: withhold_features names \"" + f + "\" (known: shaderInt64, shaderFloat64, shaderFloat16)");
    }

    VkPhysicalDeviceVulkan12Features want12{};

    want12.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
    VkPhysicalDeviceVulkan11Features want11{};
    want11.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES;
    want12.shaderFloat16 = float16_;
    want12.timelineSemaphore = timeline_semaphores_;
    want11.storageBuffer16BitAccess = float16_;
    want12.pNext = &want11;
    VkPhysicalDeviceSubgroupSizeControlFeaturesEXT want_sizes{};
    want_sizes.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_FEATURES_EXT;
    want_sizes.subgroupSizeControl = size_control_;
    want_sizes.computeFullSubgroups = full_subgroups_;
    if (size_control_ || full_subgroups_) want11.pNext = &want_sizes;
    VkPhysicalDeviceFeatures2 want{};
    want.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
    want.features.shaderInt64 = int64_;
    want.features.shaderFloat64 = float64_;
    want.pNext = &want12;
    const float priorities[2] = {1.0f, 1.0f};
    VkDeviceQueueCreateInfo qi[2]{};
    qi[0].sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    qi[0].queueFamilyIndex = queue_family_;
    qi[0].queueCount = transfer_.own_queue() && !transfer_.separate_family() ? 2 : 1;
    qi[0].pQueuePriorities = priorities;
    qi[1] = qi[0];
    qi[1].queueFamilyIndex = transfer_.family;
    qi[1].queueCount = 1;
    std::vector<const char*> ext = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
    if (surface_) ext.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
    if (memory_budget_) ext.push_back(VK_EXT_MEMORY_BUDGET_EXTENSION_NAME);
    if (size_control_ || full_subgroups_) ext.push_back(VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME);
    VkDeviceCreateInfo di{};
    di.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    di.pNext = &want;
    di.queueCreateInfoCount = transfer_.separate_family() ? 2 : 1;
    di.pQueueCreateInfos = qi;
    di.enabledExtensionCount = static_cast<uint32_t>(ext.size());
    di.ppEnabledExtensionNames = ext.data();
    vk_check(vkCreateDevice(physical_, &di, nullptr, &device_), "vkCreateDevice");
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
    vkGetDeviceQueue(device_, transfer_.family, transfer_.index, &transfer_queue_);
    push_descriptor_set_ =
        reinterpret_cast<PFN_vkCmdPushDescriptorSetKHR>(vkGetDeviceProcAddr(device_, "vkCmdPushDescriptorSetKHR"));

    VkCommandPoolCreateInfo pi{};

    pi.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT | VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
    pi.queueFamilyIndex = queue_family_;
    vk_check(vkCreateCommandPool(device_, &pi, nullptr, &pool_), "vkCreateCommandPool");
    VkFenceCreateInfo fi{};
    fi.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    vk_check(vkCreateFence(device_, &fi, nullptr, &fence_), "vkCreateFence");
    fill_new_buffers_ = options.fill_new_buffers;
    if (fill_new_buffers_) {
      vk_check(vkCreateCommandPool(device_, &pi, nullptr, &fill_pool_), "vkCreateCommandPool");
      vk_check(vkCreateFence(device_, &fi, nullptr, &fill_fence_), "vkCreateFence");
    }
  } catch (...) {
    release();
    throw;
  }
}

VulkanContext::~VulkanContext() { release(); }

void VulkanContext::release() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    staging_.reset();
    if (fence_) vkDestroyFence(device_, fence_, nullptr);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    if (fill_fence_) vkDestroyFence(device_, fill_fence_, nullptr);
    if (fill_pool_) vkDestroyCommandPool(device_, fill_pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (surface_) vkDestroySurfaceKHR(instance_, surface_, nullptr);
  surface_ = VK_NULL_HANDLE;
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
  fill_fence_ = VK_NULL_HANDLE, fill_pool_ = VK_NULL_HANDLE;
  fence_ = VK_NULL_HANDLE, pool_ = VK_NULL_HANDLE, device_ = VK_NULL_HANDLE, messenger_ = VK_NULL_HANDLE,
  instance_ = VK_NULL_HANDLE;
}

uint32_t VulkanContext::memory_type(uint32_t allowed, BufferRole role, const std::string& what) const {
  const int t = pick_memory_type(memory_props_, allowed, role, memory_.mode);
  if (t < 0)
    throw Error("the Vulkan device has no memory type for the " + what + " (" +
                (role == BufferRole::staging ? "host-visible, coherent" : memory_.mode == MemoryMode::mapped ? "host-visible, for mapped mode" : "device") +
                ")");
  return static_cast<uint32_t>(t);
}

std::string VulkanContext::heap_of(uint32_t type) const {
  const uint32_t h = memory_props_.memoryTypes[type].heapIndex;
  const nlohmann::json heaps = describe();
  const nlohmann::json& heap = heaps["memory"]["heaps"][h];
  char s[160];
  std::snprintf(s, sizeof s, "heap %u: %.1f MiB%s%s", h, double(memory_props_.memoryHeaps[h].size) / double(1 << 20),
                heap.value("device_local", false) ? ", device-local" : "", heap.value("host_visible", false) ? ", host-visible" : "");
  std::string out = s;
  if (heap.contains("budget_bytes"))
    out += ", budget " + std::to_string(heap["budget_bytes"].get<uint64_t>() >> 20) + " MiB of which " +
           std::to_string(heap["usage_bytes"].get<uint64_t>() >> 20) + " MiB in use";
  return out;
}

uint64_t VulkanContext::kernel_heap_available() const {
  const int t = pick_memory_type(memory_props_, UINT32_MAX, BufferRole::kernel, memory_.mode);
  if (t < 0) return 0;
  const uint32_t h = memory_props_.memoryTypes[t].heapIndex;
  uint64_t heap = memory_props_.memoryHeaps[h].size;
  if (memory_budget_) {
    VkPhysicalDeviceMemoryBudgetPropertiesEXT budget{};
    budget.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_BUDGET_PROPERTIES_EXT;
    VkPhysicalDeviceMemoryProperties2 p2{};
    p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_PROPERTIES_2;
    p2.pNext = &budget;
    vkGetPhysicalDeviceMemoryProperties2(physical_, &p2);
    heap = budget.heapBudget[h] > budget.heapUsage[h] ? budget.heapBudget[h] - budget.heapUsage[h] : 0;
  }
  if (!budget_) return heap;
  const uint64_t held = kernel_bytes_.load();
  return std::min(heap, budget_ > held ? budget_ - held : 0);
}

void VulkanContext::hold_kernel_bytes(uint64_t bytes, const std::string& what) const {
  const uint64_t held = kernel_bytes_.fetch_add(bytes) + bytes;
  if (budget_ && held > budget_) {
    kernel_bytes_.fetch_sub(bytes);
    auto mib = [](uint64_t b) {
      char s[32];
      std::snprintf(s, sizeof s, "%.1f MiB", double(b) / double(1 << 20));
      return std::string(s);
    };
    throw Error("the " + what + " needs " + mib(bytes) + ", but render.device_budget (" + mib(budget_) + ") has " +
                mib(budget_ - (held - bytes)) + " left beside the " + mib(held - bytes) +
                " the run's other device buffers hold; raise the budget, or render a smaller image or mesh");
  }
  uint64_t peak = kernel_bytes_peak_.load();
  while (held > peak && !kernel_bytes_peak_.compare_exchange_weak(peak, held)) {
  }
}

void VulkanContext::drop_kernel_bytes(uint64_t bytes) const { kernel_bytes_.fetch_sub(bytes); }

void VulkanContext::with_staging(std::size_t bytes, const std::function<void(const Buffer&)>& f) const {
  std::lock_guard lock(staging_mutex_);
  const std::size_t want = std::min(bytes, kStagingBytes);
  if (!staging_ || staging_->size() < want) {
    staging_.reset();
    staging_ = std::make_unique<Buffer>(*this, want, "staging buffer", BufferRole::staging);
  }
  f(*staging_);
}

WorkCounters VulkanContext::work() const {
  std::lock_guard lock(work_mutex_);
  return work_;
}

void VulkanContext::add_work(const WorkCounters& w) const {
  std::lock_guard lock(work_mutex_);
  work_ += w;
}

namespace {

// A primary command buffer of `pool`, recorded once by `record` for one submission, freed with this
// (an exception in `record` included).
class OneTimeCommands {
 public:
  OneTimeCommands(VkDevice device, VkCommandPool pool, const std::function<void(VkCommandBuffer)>& record) : device_(device), pool_(pool) {
    VkCommandBufferAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    ai.commandPool = pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    vk_check(vkAllocateCommandBuffers(device, &ai, &cmd_), "vkAllocateCommandBuffers");
    try {
      VkCommandBufferBeginInfo bi{};
      bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
      bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
      vk_check(vkBeginCommandBuffer(cmd_, &bi), "vkBeginCommandBuffer");
      record(cmd_);
      vk_check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");
    } catch (...) {
      vkFreeCommandBuffers(device_, pool_, 1, &cmd_);
      throw;
    }
  }
  ~OneTimeCommands() { vkFreeCommandBuffers(device_, pool_, 1, &cmd_); }
  OneTimeCommands(const OneTimeCommands&) = delete;
  OneTimeCommands& operator=(const OneTimeCommands&) = delete;
  VkCommandBuffer handle() const { return cmd_; }

 private:
  VkDevice device_;
  VkCommandPool pool_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
};

}  // namespace

void VulkanContext::run(const std::function<void(VkCommandBuffer)>& record) const {
  std::lock_guard run_lock(run_mutex_);
  const OneTimeCommands commands(device_, pool_, record);
  const VkCommandBuffer cmd = commands.handle();
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  std::vector<VkSemaphore> semaphores;
  std::vector<uint64_t> values;
  {
    std::lock_guard lock(queue_mutex_);
    for (const auto& [sem, value] : next_run_waits_) semaphores.push_back(sem), values.push_back(value);
    next_run_waits_.clear();
  }
  const std::vector<VkPipelineStageFlags> stages(semaphores.size(), VK_PIPELINE_STAGE_ALL_COMMANDS_BIT);
  VkTimelineSemaphoreSubmitInfo ti{};
  ti.sType = VK_STRUCTURE_TYPE_TIMELINE_SEMAPHORE_SUBMIT_INFO;
  ti.waitSemaphoreValueCount = static_cast<uint32_t>(values.size());
  ti.pWaitSemaphoreValues = values.data();
  if (!semaphores.empty()) {
    si.pNext = &ti;
    si.waitSemaphoreCount = static_cast<uint32_t>(semaphores.size());
    si.pWaitSemaphores = semaphores.data();
    si.pWaitDstStageMask = stages.data();
  }
  vk_check(vkResetFences(device_, 1, &fence_), "vkResetFences");
  submit(queue_, si, fence_, "vkQueueSubmit");
  if (!semaphores.empty()) ++semaphore_waits_;
  wait(fence_, "vkWaitForFences");
}

void VulkanContext::fill_with_ones(VkBuffer buffer) const {
  std::lock_guard fill_lock(fill_mutex_);
  const OneTimeCommands commands(device_, fill_pool_, [buffer](VkCommandBuffer cmd) {
    vkCmdFillBuffer(cmd, buffer, 0, VK_WHOLE_SIZE, 0xFFFFFFFFu);
    // Made visible to every later command and to the host, as a buffer's first use may be either.
    VkMemoryBarrier filled{};
    filled.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    filled.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    filled.dstAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT | VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT | VK_PIPELINE_STAGE_HOST_BIT, 0, 1,
                         &filled, 0, nullptr, 0, nullptr);
  });
  const VkCommandBuffer cmd = commands.handle();
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  vk_check(vkResetFences(device_, 1, &fill_fence_), "vkResetFences");
  {
    std::lock_guard lock(queue_mutex_);
    if (lost_) throw Error("the Vulkan device was lost earlier in this run (VK_ERROR_DEVICE_LOST); nothing more can run on it");
    const VkResult r = vkQueueSubmit(queue_, 1, &si, fill_fence_);
    if (r == VK_ERROR_DEVICE_LOST) lost_ = true;
    vk_check(r, "vkQueueSubmit (filling a new buffer)");
  }
  wait(fill_fence_, "vkWaitForFences");
}

void VulkanContext::submit(VkQueue queue, const VkSubmitInfo& si, VkFence fence, const char* what) const {
  std::lock_guard lock(queue == queue_ ? queue_mutex_ : transfer_mutex_);
  if (lost_) throw Error("the Vulkan device was lost earlier in this run (VK_ERROR_DEVICE_LOST); nothing more can run on it");
  if (++submissions_ == lose_device_after_) {
    lost_ = true;
    vk_check(VK_ERROR_DEVICE_LOST, ("vkQueueSubmit (submission " + std::to_string(lose_device_after_) + ", render.lose_device_after)").c_str());
  }
  const VkResult r = vkQueueSubmit(queue, 1, &si, fence);
  if (r == VK_ERROR_DEVICE_LOST) lost_ = true;
  vk_check(r, what);
}

void VulkanContext::wait(VkFence fence, const char* what) const {
  const VkResult r = vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX);
  if (r == VK_ERROR_DEVICE_LOST) lost_ = true;
  vk_check(r, what);
}

void VulkanContext::wait_idle(VkQueue queue) const {
  std::lock_guard lock(queue == queue_ ? queue_mutex_ : transfer_mutex_);
  vkQueueWaitIdle(queue);
}

std::vector<uint32_t> VulkanContext::required_subgroup_sizes() const {
  std::vector<uint32_t> out;
  if (size_control_)
    for (uint32_t n = min_subgroup_size_; n <= max_subgroup_size_ && n != 0; n *= 2) out.push_back(n);
  return out;
}

void VulkanContext::forget_waits(VkSemaphore semaphore) const {
  std::lock_guard lock(queue_mutex_);
  std::erase_if(next_run_waits_, [semaphore](const auto& w) { return w.first == semaphore; });
}

void VulkanContext::wait_in_next_run(VkSemaphore semaphore, uint64_t value) const {
  std::lock_guard lock(queue_mutex_);
  next_run_waits_.emplace_back(semaphore, value);
}

nlohmann::json VulkanContext::describe() const {
  const uint32_t v = properties_.apiVersion;
  VkPhysicalDeviceMemoryBudgetPropertiesEXT budget{};
  budget.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_BUDGET_PROPERTIES_EXT;
  if (memory_budget_) {
    VkPhysicalDeviceMemoryProperties2 p2{};
    p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_PROPERTIES_2;
    p2.pNext = &budget;
    vkGetPhysicalDeviceMemoryProperties2(physical_, &p2);
  }
  const nlohmann::json heaps = describe_heaps(memory_props_, memory_budget_ ? &budget : nullptr);
  return {{"name", properties_.deviceName},
          {"type", type_name(properties_.deviceType)},
          {"driver", std::string(driver_.driverName) + " " + driver_.driverInfo},
          {"api_version", std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) + "." +
                              std::to_string(VK_API_VERSION_PATCH(v))},
          {"validation", validation_},
          {"transfer_queue", {{"family", transfer_.family}, {"index", transfer_.index}, {"kind", transfer_.kind},
                              {"timeline_semaphores", timeline_semaphores_}}},
          {"subgroup", {{"size", subgroup_size_}, {"min_size", min_subgroup_size_}, {"max_size", max_subgroup_size_},
                        {"required_sizes", required_subgroup_sizes()}, {"full_subgroups", full_subgroups_}, {"shuffle", subgroup_shuffle_}}},
          {"max_compute_shared_memory", properties_.limits.maxComputeSharedMemorySize},
          {"max_loop_iterations", loop_limit_ == UINT64_MAX ? nlohmann::json(nullptr) : nlohmann::json(loop_limit_)},
          {"memory", {{"mode", to_string(memory_.mode)}, {"reason", memory_.reason}, {"heaps", heaps},
                      {"max_allocation_bytes", max_allocation_}, {"max_storage_buffer_range", properties_.limits.maxStorageBufferRange},
                      {"budget_bytes", budget_ ? nlohmann::json(budget_) : nlohmann::json(nullptr)},
                      {"kernel_bytes_peak", kernel_bytes_peak_.load()}}}};
}

std::vector<std::size_t> VulkanContext::preferred_devices() {
  VkInstance instance = make_instance(false);
  const std::vector<VkPhysicalDevice> devices = physical_devices(instance);
  std::vector<std::size_t> out;
  int best = INT_MAX;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    if (!has_device_extension(devices[i], VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME)) continue;
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(devices[i], &p);
    const int rank = preference(p.deviceType);
    if (rank < best) best = rank, out.clear();
    if (rank == best) out.push_back(i);
  }
  vkDestroyInstance(instance, nullptr);
  return out;
}

std::vector<std::string> VulkanContext::list_devices() {
  VkInstance instance = make_instance(false);
  std::vector<std::string> out;
  for (auto d : physical_devices(instance)) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(d, &p);
    out.push_back(std::string(p.deviceName) + " (" + type_name(p.deviceType) + ")");
  }
  vkDestroyInstance(instance, nullptr);
  return out;
}

}  // namespace strata
