# Build facts for run records: regenerated on every build, rewritten only when they change.
add_custom_target(strata_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
          -DBUILD_TYPE=${CMAKE_BUILD_TYPE} -DCOMPILER_ID=${CMAKE_CXX_COMPILER_ID} -DCOMPILER_VERSION=${CMAKE_CXX_COMPILER_VERSION}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)

# One frame in one process: the pipeline, its image stage, the run record and its provenance.
add_library(strata_pipeline STATIC
  image_stage.cpp
  pipeline.cpp
  provenance.cpp
  run_record.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
add_dependencies(strata_pipeline strata_build_info)
target_link_libraries(strata_pipeline PUBLIC strata_core strata_vulkan)
