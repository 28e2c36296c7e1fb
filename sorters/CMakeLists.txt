# One line per sorter; each file registers itself by name.
target_sources(strata_modules PRIVATE
  cpu_sorter.cpp)
