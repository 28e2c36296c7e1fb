# Build facts for run records: regenerated on every build, rewritten only when they change.
add_custom_target(strata_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
          -DBUILD_TYPE=${CMAKE_BUILD_TYPE} -DCOMPILER_ID=${CMAKE_CXX_COMPILER_ID} -DCOMPILER_VERSION=${CMAKE_CXX_COMPILER_VERSION}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)

add_library(strata_core OBJECT
  avx2_projector.cpp
  batch.cpp
  camera.cpp
  cell_order.cpp
  cell_split.cpp
  compute_kernel.cpp
  config.cpp
  coverage.cpp
  device_lists.cpp
  distributed_pipeline.cpp
  gmsh_reader.cpp
  halfspace_projector.cpp
  image.cpp
  image_stage.cpp
  lattice_generator.cpp
  mesh.cpp
  mesh_partition.cpp
  mesh_reader.cpp
  mesh_source.cpp
  mpi_session.cpp
  module_params.cpp
  optical_model.cpp
  parallel_for.cpp
  pipeline.cpp
  projection_stats.cpp
  provenance.cpp
  run_record.cpp
  scalar_projector.cpp
  scene.cpp
  segment_lists.cpp
  sse_projector.cpp
  tile_layout.cpp
  timestamp_queries.cpp
  tetgen_reader.cpp
  transfer_function.cpp
  vtk_legacy_reader.cpp
  vtk_legacy_writer.cpp
  vulkan_buffer.cpp
  vulkan_context.cpp
  vtu_reader.cpp
  vtu_writer.cpp
  buffered_output.cpp
  mapped_file.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
add_dependencies(strata_core strata_build_info)
# The SIMD projectors mark only their lane functions for SSE4.1 / AVX2 (gnu::target; avx2 checks the CPU
# at run time); no contraction into FMAs anywhere in the projectors, so scalar and SIMD code round alike.
set_source_files_properties(sse_projector.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(avx2_projector.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(halfspace_projector.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(scalar_projector.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
target_include_directories(strata_core PUBLIC ${PROJECT_SOURCE_DIR}/core ${PROJECT_SOURCE_DIR})
target_link_libraries(strata_core
  PUBLIC glm::glm Vulkan::Vulkan MPI::MPI_CXX tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenEXR::OpenEXR PkgConfig::STB EXPAT::EXPAT ZLIB::ZLIB)
