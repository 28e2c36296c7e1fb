# The Vulkan context, buffers, compute kernels, timestamp queries and device-side lists.
add_library(strata_vulkan STATIC
  compute_kernel.cpp
  device_lists.cpp
  device_memory.cpp
  list_inversions.cpp
  list_plan.cpp
  run_merger.cpp
  segmented_sort.cpp
  timestamp_queries.cpp
  transfers.cpp
  vulkan_buffer.cpp
  vulkan_context.cpp)
target_link_libraries(strata_vulkan PUBLIC strata_core Vulkan::Vulkan)

# The device-side sorts every family may use: their tables built from the lists' offsets (list_plan), runs
# merged (chunked_merge), and the segmented sort by size
# class (sort_classes builds its tables on the device; sort_thread, sort_subgroup at the device's width and
# emulated ones for tests, sort_workgroup).
strata_shader(strata_vulkan chunked_merge.comp)
strata_shader(strata_vulkan list_inversions.comp)
strata_shader(strata_vulkan list_plan.comp)
strata_shader(strata_vulkan sort_classes.comp)
strata_shader(strata_vulkan sort_thread.comp)
strata_shader(strata_vulkan sort_subgroup.comp)
strata_shader(strata_vulkan sort_subgroup.comp NAME sort_subgroup_w16 DEFINES EMULATE_WIDTH=16u)
strata_shader(strata_vulkan sort_subgroup.comp NAME sort_subgroup_w32 DEFINES EMULATE_WIDTH=32u)
strata_shader(strata_vulkan sort_subgroup.comp NAME sort_subgroup_w64 DEFINES EMULATE_WIDTH=64u)
strata_shader(strata_vulkan sort_workgroup.comp)
