# One line per projector; each file registers itself by name. What they share (the cell driver, coverage,
# cell order, statistics) sits beside them.
add_library(strata_projectors OBJECT
  avx2_projector.cpp
  cell_order.cpp
  coverage.cpp
  halfspace_projector.cpp
  projection_stats.cpp
  scalar_projector.cpp
  sse_projector.cpp
  vulkan_projector.cpp)
strata_shader(strata_projectors project_vertices.comp)
strata_shader(strata_projectors project_cells.comp)
strata_shader(strata_projectors project_bin.comp)
strata_shader(strata_projectors project_gather.comp)
strata_shader(strata_projectors project_offsets.comp)

# The SIMD projectors mark only their lane functions for SSE4.1 / AVX2 / AVX-512 (gnu::target, checked
# against the CPU at run time), so the folder needs no instruction-set flag. No contraction into FMAs
# anywhere here, so scalar and SIMD code round alike and every projector's lists equal `scalar`'s.
target_compile_options(strata_projectors PRIVATE -ffp-contract=off)
target_link_libraries(strata_projectors PUBLIC strata_core strata_vulkan)
target_sources(strata_modules INTERFACE $<TARGET_OBJECTS:strata_projectors>)
target_link_libraries(strata_modules INTERFACE strata_projectors)
