#pragma once
// A segmented sort on the device by size class, as the field sorts many short segments (CUB's
// DeviceSegmentedSort, HotSort, bb_segsort): each list goes to the class that holds it,
//   thread:    one invocation, insertion sort in place within a shift budget (sort_thread.comp), so short
//              lists and long nearly ordered ones; a list past its budget goes on to its length's class;
//   subgroup:  one subgroup, a bitonic network in registers across its lanes (sort_subgroup.comp), for
//              lists of up to min subgroup size × 8;
//   workgroup: one workgroup, a bitonic network in 16 KiB of shared memory (sort_workgroup.comp), up to
//              1024 segments;
//   global:    longer lists, in chunks of 1024 by the workgroup class, then merged (RunMerger).
// Every class compares by the whole visibility order, so the result is exact. Where one class ends and
// the next begins is measured on the device (measure()), since the classes a CPU emulation favours
// (cheap invocations, slow barriers: lavapipe) are not a GPU's.
#include <array>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <nlohmann/json.hpp>
#include <vulkan/vulkan.h>

#include "core/batch.hpp"
#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/timestamp_queries.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/gpu_sort_stats.hpp"
#include "core/vulkan/list_plan.hpp"
#include "core/vulkan/run_merger.hpp"

namespace strata {

class DeviceLists;
class VulkanContext;

// The longest list each class takes (a list goes to the first class that holds it); 0 turns a class off.
struct ClassBounds {
  uint32_t thread = 0, subgroup = 0, workgroup = 0;
};

enum SortClass { kThreadClass, kSubgroupClass, kWorkgroupClass, kGlobalClass, kClassCount };

// What a device offers the subgroup class: the size it runs subgroups at, the least and most it may, the
// sizes a pipeline may require (ascending; none without VK_EXT_subgroup_size_control), whether it may
// require full subgroups, and whether compute subgroups shuffle.
struct SubgroupOffer {
  uint32_t size = 0, min_size = 0, max_size = 0;
  std::vector<uint32_t> requirable;
  bool full = false, shuffle = false;
};
// How the subgroup class's pipeline is built on it: the width its network runs at (0: no class), the
// size it requires (0: the driver's choice), full subgroups or not, and the width its capacity follows
// (the least a driver's choice may give). `asked`: a size the caller requires (tests), or 0.
struct SubgroupPlan {
  uint32_t width = 0, required = 0, capacity_width = 0;
  bool full = false;
};
SubgroupPlan plan_subgroup_class(const SubgroupOffer& offer, uint32_t asked);

class SegmentedSort {
 public:
  static constexpr uint32_t kWorkgroupCapacity = 1024;  // sort_workgroup.comp's kCapacity
  static constexpr uint32_t kPerLane = 8;               // sort_subgroup.comp's kPerLane

  // `emulate_width` (tests): run the subgroup class as subgroups of that width in shared memory.
  // `subgroup_size` (tests): run it at that size, one of VulkanContext::required_subgroup_sizes(), as
  // VK_EXT_subgroup_size_control lets a pipeline require; 0: the driver's choice.
  explicit SegmentedSort(const VulkanContext& ctx, uint32_t emulate_width = 0, uint32_t subgroup_size = 0);
  ~SegmentedSort();

  // The most the subgroup class can hold on this device (0: no compute subgroup shuffles), and the
  // thread class (lavapipe's loop budget bounds an insertion sort).
  uint32_t subgroup_capacity() const { return subgroup_capacity_; }
  uint32_t thread_capacity() const;

  // Bounds given (each clamped to what its class can hold), or measured on this device: each class timed
  // on synthetic lists of lengths 16 … 1024, the bound set where the next class gets faster.
  void set_bounds(const ClassBounds& b);
  void measure();  // on random lists, once a device a process; later calls take the first one's bounds
  // The same on the lists of `sample` (a batch, on the host) where it has lists of a rung's lengths: the
  // classes' costs depend on how ordered the lists come, which random lists do not show.
  void measure_on(const Batch& sample);
  const ClassBounds& bounds() const { return bounds_; }
  SortClass class_of(std::size_t n) const;

  // Sorts every list of `batch` on the device (its DeviceLists) in visibility order.
  void sort(const Batch& batch, GpuSortStats& stats);

  // Bounds, whether measured (and the timings), lists per class since the last reset.
  nlohmann::json report() const;
  void reset_counts() { counts_ = {}, handed_on_ = 0; }

 private:
  void measure_now(const Batch* sample);
  SortClass class_without_thread(std::size_t n) const;
  // Entries of each class table (thread, subgroup, workgroup: the global class's chunks in the last) and
  // the segments each sorts.
  struct ClassLoad {
    uint64_t runs[3] = {0, 0, 0}, segments[3] = {0, 0, 0};
  };
  uint32_t chunk_length() const;  // the global class's chunks, sorted by the workgroup class
  // The three classes' dispatches over their tables as they stand, then a barrier.
  void record_classes(VkCommandBuffer cmd, const ClassLoad& load, const DeviceLists& dev, GpuSortStats& stats);
  // After a submission: its timings and counts, then the global class's chunks merged (`global`: the
  // plan's long lists).
  void finish(const ClassLoad& load, const ListPlanShape& global, const DeviceLists& dev, GpuSortStats& stats);
  // The lists the thread class handed back (first segment, count), in their length's classes.
  void submit_again(const std::vector<glm::uvec2>& handed_back, const DeviceLists& dev, GpuSortStats& stats);

  const VulkanContext& ctx_;
  uint32_t subgroup_capacity_ = 0, emulated_width_ = 0, required_width_ = 0, width_ = 1;
  std::unique_ptr<ComputeKernel> thread_, subgroup_, workgroup_, classes_;
  ListPlan plan_;
  RunMerger merger_;
  TimestampQueries timer_;
  Buffer thread_runs_, subgroup_runs_, workgroup_runs_, filled_, failed_, load_;
  uint64_t handed_on_ = 0;
  ClassBounds bounds_;
  nlohmann::json measured_ = nullptr;
  std::array<uint64_t, kClassCount> counts_{};
};

}  // namespace strata
