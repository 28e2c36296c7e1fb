# One line per compositor; each file registers itself by name.
target_sources(strata_modules PRIVATE
  reference_compositor.cpp)
