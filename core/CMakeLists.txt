# The shared types and interfaces every wing builds on (DESIGN.md "Code layout"). Includes are written from
# the repository root, so the root is the one include folder every target gets from here.
add_library(strata_core STATIC
  auto_modules.cpp
  batch.cpp
  camera.cpp
  config.cpp
  cpu_list_sort.cpp
  image.cpp
  list_shares.cpp
  memory.cpp
  module_params.cpp
  optical_model.cpp
  parallel_for.cpp
  scene.cpp
  segment_lists.cpp
  tile_layout.cpp
  transfer_function.cpp)
set_source_files_properties(cpu_list_sort.cpp PROPERTIES COMPILE_OPTIONS "-Wno-psabi")
target_include_directories(strata_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(strata_core
  PUBLIC strata_mesh glm::glm tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenEXR::OpenEXR PkgConfig::STB)
