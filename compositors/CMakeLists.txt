# One line per compositor (plus its shaders); each file registers itself by name.
add_library(strata_compositors OBJECT
  cpu_compositor.cpp
  exact_compositor.cpp
  exact_list.cpp
  piecewise_gpu.cpp
  preintegrated_compositor.cpp
  reference_compositor.cpp
  sampled_compositor.cpp)

strata_shader(strata_compositors sampled_composite.comp)
strata_shader(strata_compositors sampled_composite.comp NAME sampled_composite_fp16 DEFINES FP16)
strata_shader(strata_compositors exact_composite.comp)
strata_shader(strata_compositors preintegrated_composite.comp)

# The exact list kernel is cloned per instruction set; without contraction every clone rounds alike.
set_source_files_properties(exact_list.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
target_link_libraries(strata_compositors PUBLIC strata_core strata_vulkan)
target_sources(strata_modules INTERFACE $<TARGET_OBJECTS:strata_compositors>)
target_link_libraries(strata_modules INTERFACE strata_compositors)
