# The Vulkan context, buffers, compute kernels, timestamp queries and device-side lists.
add_library(strata_vulkan STATIC
  compute_kernel.cpp
  device_lists.cpp
  device_memory.cpp
  timestamp_queries.cpp
  transfers.cpp
  vulkan_buffer.cpp
  vulkan_context.cpp)
target_link_libraries(strata_vulkan PUBLIC strata_core Vulkan::Vulkan)
