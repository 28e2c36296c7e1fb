#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <vulkan/vulkan.h>

#include "core/vulkan/device_memory.hpp"
#include "core/vulkan/work_counters.hpp"

namespace strata {

class Buffer;

// Throws Error naming `what` when a Vulkan call fails.
void vk_check(VkResult result, const char* what);

// The one Vulkan instance and device of a run: device selection, one compute queue, the validation
// layer with a debug-utils messenger, and a command pool. Everything else Vulkan is created from it and
// owned by the object that uses it (Buffer, ComputeKernel, TimestampQueries).
class VulkanContext {
 public:
  struct Options {
    // "auto": the first discrete GPU, else integrated, else any (lavapipe); otherwise a device index
    // ("0", "1", ...) or a case-insensitive part of the device name ("llvmpipe", "h100").
    std::string device = "auto";
    bool validation = false;
    // For a window: instance extensions the window system needs, and the surface to create once the
    // instance exists (the queue must then be able to present to it, and the device gets swapchains).
    std::vector<std::string> instance_extensions;
    std::function<VkSurfaceKHR(VkInstance)> make_surface;
    // render.memory: "auto", "mapped" or "staged" (device_memory.hpp).
    std::string memory = "auto";
    // With `validation`: the layer's synchronisation checks too (hazards between copies and kernels).
    bool sync_validation = false;
    // render.device_budget: the most bytes the kernels' buffers may hold at once (0: what the heap has).
    // Batches shrink to fit it, and a buffer that cannot fit is an error naming it.
    uint64_t budget_bytes = 0;
    // render.lose_device_after, for tests: the Nth submission reports VK_ERROR_DEVICE_LOST instead of
    // running (0: never), so the way a lost device ends a run can be checked on any driver.
    uint64_t lose_device_after = 0;
    // For tests: shader features left off as a device without them would have them ("shaderInt64",
    // "shaderFloat64", "shaderFloat16"), so the errors that name a missing feature run on any driver.
    std::vector<std::string> withhold_features = {};
    // For tests: a storage-buffer range (maxStorageBufferRange) smaller than the device's (0: the
    // device's), so that what a small range cuts into parts runs on any driver.
    uint64_t binding_limit = 0;
    // For tests (and runs with `validation`): every new kernel buffer starts as 0xFF bytes (NaN floats,
    // all-ones counters), since a discrete GPU's fresh allocation holds whatever was there before, where
    // lavapipe's is often zero; a kernel that reads what nothing wrote then shows it here.
    bool fill_new_buffers = false;
  };

  explicit VulkanContext(const Options& options);
  ~VulkanContext();
  VulkanContext(const VulkanContext&) = delete;
  VulkanContext& operator=(const VulkanContext&) = delete;

  VkDevice device() const { return device_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  VkInstance instance() const { return instance_; }
  // The window's surface (owned here, destroyed before the instance), or null.
  VkSurfaceKHR surface() const { return surface_; }
  // Every submission to the compute queue holds this: a viewer presents from one thread while another renders.
  std::mutex& queue_mutex() const { return queue_mutex_; }
  // The queue overlapped uploads copy on (device_memory.hpp, choose_transfer_queue), and its family.
  VkQueue transfer_queue() const { return transfer_queue_; }
  const TransferQueueChoice& transfer() const { return transfer_; }
  // Where the transfer queue is of another family, every kernel's and staging buffer is shared by both
  // (VK_SHARING_MODE_CONCURRENT), so no ownership moves between the queues: these families; else empty.
  const std::vector<uint32_t>& sharing_families() const { return sharing_families_; }
  // Timeline semaphores (Vulkan 1.2): how a kernel waits on the transfer queue's copies.
  bool timeline_semaphores() const { return timeline_semaphores_; }
  // Submits to `queue` (this context's compute or transfer queue) under that queue's lock, counting the
  // submission for render.lose_device_after; a lost device is an Error, as in run().
  void submit(VkQueue queue, const VkSubmitInfo& submit, VkFence fence, const char* what) const;
  // Waits for `fence`; a lost device is an Error.
  void wait(VkFence fence, const char* what) const;
  // Waits, under that queue's lock, until `queue` (the compute or transfer queue) has nothing left to do.
  void wait_idle(VkQueue queue) const;
  // The next run() waits for `semaphore` to reach `value` before any of its commands (compute or copy)
  // start: a batch's kernels wait on its copies on the transfer queue.
  void wait_in_next_run(VkSemaphore semaphore, uint64_t value) const;
  // Drops the waits on `semaphore` no run() has taken yet (a frame that ended in an error), before it goes.
  void forget_waits(VkSemaphore semaphore) const;
  // Submissions to either queue so far (what render.lose_device_after counts).
  uint64_t submissions() const { return submissions_.load(); }
  // The submissions of run() that waited on such a semaphore, so far.
  uint64_t semaphore_waits() const { return semaphore_waits_.load(); }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  const VkPhysicalDeviceLimits& limits() const { return properties_.limits; }
  double timestamp_period_ns() const { return properties_.limits.timestampPeriod; }
  // The bits of a timestamp the compute queue writes (36 to 64; the rest are undefined).
  uint32_t timestamp_bits() const { return timestamp_bits_; }
  bool float16() const { return float16_; }
  // 64-bit integers and doubles in shaders (the vulkan projector's exact coverage needs both).
  bool int64() const { return int64_; }
  bool float64() const { return float64_; }
  // Compute subgroups: the size the device runs them at, the least and most it may run them at (subgroup
  // size control), and whether compute shaders may shuffle across them.
  uint32_t subgroup_size() const { return subgroup_size_; }
  uint32_t min_subgroup_size() const { return min_subgroup_size_; }
  uint32_t max_subgroup_size() const { return max_subgroup_size_; }
  // The sizes a compute pipeline may require (VK_EXT_subgroup_size_control: the powers of two from the
  // least to the most; none without it), and whether it may require full subgroups.
  std::vector<uint32_t> required_subgroup_sizes() const;
  bool full_subgroups() const { return full_subgroups_; }
  bool subgroup_shuffle() const { return subgroup_shuffle_; }
  bool validation() const { return validation_; }
  PFN_vkCmdPushDescriptorSetKHR push_descriptor_set() const { return push_descriptor_set_; }

  // Loop iterations one shader invocation may plan to run, all its loops together. llvmpipe (lavapipe)
  // cuts loops off silently past 65535 (Mesa's LP_MAX_TGSI_LOOP_ITERATIONS), so shaders that loop over a
  // list must split long ones; elsewhere there is no such limit. A plan gets half of that limit, since
  // llvmpipe also counts each loop's exit test and its SIMD lanes advance together, so a plan's count is
  // not its exact cost.
  uint64_t loop_budget() const { return loop_limit_ == UINT64_MAX ? UINT64_MAX : loop_limit_ / 2; }

  // How the kernels' buffers meet the host, and why (device_memory.hpp).
  MemoryMode memory_mode() const { return memory_.mode; }
  const std::string& memory_reason() const { return memory_.reason; }
  // The memory type for a buffer of `role` among `allowed_types`; throws Error naming `what` if none fits.
  uint32_t memory_type(uint32_t allowed_types, BufferRole role, const std::string& what) const;
  // The heap a memory type lives in, with its size and budget, for an allocation's error message.
  std::string heap_of(uint32_t memory_type) const;
  // The largest single allocation (maxMemoryAllocationSize), and what the kernels' heap has left now
  // (its budget less its usage with VK_EXT_memory_budget, else its size).
  uint64_t max_allocation() const { return max_allocation_; }
  uint64_t kernel_heap_available() const;
  // The run's budget for the kernels' buffers (0: none) and the bytes they hold now and at most so far.
  uint64_t budget() const { return budget_; }
  uint64_t kernel_bytes() const { return kernel_bytes_.load(); }
  uint64_t kernel_bytes_peak() const { return kernel_bytes_peak_.load(); }
  // A kernel's buffer of `bytes` comes into being (Error naming `what` when it would pass the budget)
  // or goes.
  void hold_kernel_bytes(uint64_t bytes, const std::string& what) const;
  void drop_kernel_bytes(uint64_t bytes) const;

  // The staging buffer the transfers (transfers.hpp) copy through, grown up to kStagingBytes and kept for
  // the context's life; `f` runs with it held, so one thread copies through it at a time.
  static constexpr std::size_t kStagingBytes = std::size_t{64} << 20;
  void with_staging(std::size_t bytes, const std::function<void(const Buffer&)>& f) const;

  // The work counters every dispatch, copy and timestamp query adds to (work_counters.hpp).
  WorkCounters work() const;
  void add_work(const WorkCounters& w) const;

  // Records commands into a fresh command buffer, submits it and waits for it to finish. A lost device
  // (VK_ERROR_DEVICE_LOST) is an Error saying so, and so is every later run() on this context.
  void run(const std::function<void(VkCommandBuffer)>& record) const;
  bool lost() const { return lost_.load(); }

  // Options::fill_new_buffers, and the fill itself: `buffer`'s every byte 0xFF, by a copy command of its
  // own (not one of run()'s, nor counted for render.lose_device_after), waited for.
  bool fills_new_buffers() const { return fill_new_buffers_; }
  void fill_with_ones(VkBuffer buffer) const;

  // Validation messages seen by this context (tests require zero) and the last few of them (for the
  // failure a test reports).
  std::size_t validation_messages() const { return messages_.load(); }
  std::vector<std::string> last_messages() const;

  // Device name, type, driver and API version for run records.
  nlohmann::json describe() const;
  // Every Vulkan device the loader sees, for `strata devices` and error messages.
  static std::vector<std::string> list_devices();
  // The indices (as Options::device takes them) of the usable devices of the kind "auto" would pick (the
  // discrete GPUs where there are any, ...), in order: what ranks sharing a node deal among themselves.
  static std::vector<std::size_t> preferred_devices();

 private:
  void release();
  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT types,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data, void* self);

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  mutable std::mutex queue_mutex_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE, transfer_queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0, timestamp_bits_ = 64;
  TransferQueueChoice transfer_;
  std::vector<uint32_t> sharing_families_;
  bool timeline_semaphores_ = false;
  // run() is one thread's at a time (its pool and fence); queue_mutex_ guards only the submission, so that
  // an upload thread may submit copies while a kernel runs. transfer_mutex_ guards a transfer queue of
  // its own.
  mutable std::mutex run_mutex_, transfer_mutex_;
  mutable std::vector<std::pair<VkSemaphore, uint64_t>> next_run_waits_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  // fill_with_ones()'s own pool and fence, so a buffer made while a run() records needs neither of run()'s.
  bool fill_new_buffers_ = false;
  mutable std::mutex fill_mutex_;
  VkCommandPool fill_pool_ = VK_NULL_HANDLE;
  VkFence fill_fence_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_props_{};
  MemoryChoice memory_{MemoryMode::mapped, ""};
  bool memory_budget_ = false;
  uint64_t max_allocation_ = UINT64_MAX;
  uint64_t budget_ = 0, lose_device_after_ = 0;
  mutable std::atomic<uint64_t> kernel_bytes_{0}, kernel_bytes_peak_{0}, submissions_{0}, semaphore_waits_{0};
  mutable std::atomic<bool> lost_{false};
  mutable std::mutex work_mutex_, staging_mutex_;
  mutable std::unique_ptr<Buffer> staging_;
  mutable WorkCounters work_;
  VkPhysicalDeviceDriverProperties driver_{};
  PFN_vkCmdPushDescriptorSetKHR push_descriptor_set_ = nullptr;
  bool float16_ = false, int64_ = false, float64_ = false;
  uint32_t subgroup_size_ = 1, min_subgroup_size_ = 1, max_subgroup_size_ = 1;
  bool subgroup_shuffle_ = false, size_control_ = false, full_subgroups_ = false;
  uint64_t loop_limit_ = UINT64_MAX;
  bool validation_ = false;
  std::atomic<std::size_t> messages_{0};
  mutable std::vector<std::string> recent_;
};

}  // namespace strata
