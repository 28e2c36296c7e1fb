# One line per sorter (plus its shaders); each file registers itself by name.
add_library(strata_sorters OBJECT
  bitonic_network.cpp
  bitonic_sorter.cpp
  bucketed_sorter.cpp
  chunked_bitonic_sorter.cpp
  cpu_sorter.cpp
  kbuffer_sorter.cpp
  radix_sorter.cpp)

strata_shader(strata_sorters bitonic_fill.comp)
strata_shader(strata_sorters bitonic_step.comp)
strata_shader(strata_sorters bitonic_compact.comp)
strata_shader(strata_sorters bitonic_plan.comp)
strata_shader(strata_sorters kbuffer_sort.comp)
strata_shader(strata_sorters radix_sort.comp)

target_link_libraries(strata_sorters PUBLIC strata_core strata_vulkan)
target_sources(strata_modules INTERFACE $<TARGET_OBJECTS:strata_sorters>)
target_link_libraries(strata_modules INTERFACE strata_sorters)
