# One line per compositor (plus its shaders); each file registers itself by name.
add_library(strata_compositors OBJECT
  cpu_compositor.cpp
  exact_compositor.cpp
  piecewise_gpu.cpp
  preintegrated_compositor.cpp
  reference_compositor.cpp
  sampled_compositor.cpp)

strata_shader(strata_compositors sampled_composite.comp)
strata_shader(strata_compositors sampled_composite.comp NAME sampled_composite_fp16 DEFINES FP16)
strata_shader(strata_compositors exact_composite.comp)
strata_shader(strata_compositors preintegrated_composite.comp)

target_link_libraries(strata_compositors PUBLIC strata_core)
target_sources(strata_modules INTERFACE $<TARGET_OBJECTS:strata_compositors>)
target_link_libraries(strata_modules INTERFACE strata_compositors)
