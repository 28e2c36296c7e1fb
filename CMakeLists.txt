cmake_minimum_required(VERSION 3.25)
project(strata LANGUAGES CXX C VERSION 0.1)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(EXPAT REQUIRED)
find_package(ZLIB REQUIRED)
find_package(GTest REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(Vulkan REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# Compiles GLSL compute shaders to SPIR-V headers (uint32_t NAME_spv[]) for `target` to include.
# strata_shader(target source.comp [NAME name] [DEFINES A B])
function(strata_shader target source)
  cmake_parse_arguments(arg "" "NAME" "DEFINES" ${ARGN})
  get_filename_component(stem ${source} NAME_WE)
  if(NOT arg_NAME)
    set(arg_NAME ${stem})
  endif()
  set(out_dir ${PROJECT_BINARY_DIR}/shaders)
  set(out ${out_dir}/${arg_NAME}.spv.h)
  set(defines)
  foreach(d ${arg_DEFINES})
    list(APPEND defines -D${d})
  endforeach()
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${GLSLANG_VALIDATOR} --quiet --target-env vulkan1.2 ${defines} -I${PROJECT_SOURCE_DIR} --vn ${arg_NAME}_spv --depfile ${out}.d -o ${out}
            ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    DEPENDS ${source}
    DEPFILE ${out}.d
    COMMENT "glslang ${source} -> ${arg_NAME}.spv.h"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
  target_include_directories(${target} PRIVATE ${out_dir})
endfunction()

enable_testing()

# Where the tests and the benchmarks read configs/ and tests/data/ at run time (compiled in): the source
# tree, unless STRATA_DATA_ROOT names the folder a relocated copy will lie in (bench/gpu-check.sh bundle).
set(STRATA_DATA_ROOT "" CACHE PATH "folder holding configs/ and tests/data/ at run time (empty: the source tree)")
if(STRATA_DATA_ROOT)
  set(strata_data_root "${STRATA_DATA_ROOT}")
else()
  set(strata_data_root "${PROJECT_SOURCE_DIR}")
endif()

# The wings of DESIGN.md "Code layout", each folder one target; dependencies point one way.
add_subdirectory(core/mesh)
add_subdirectory(core)
add_subdirectory(core/vulkan)
add_subdirectory(core/pipeline)
add_subdirectory(core/distributed)
# Projectors, sorters and compositors register themselves from static initialisers, so each family is an
# object library (an archive would let the linker drop the very files nobody names); strata_modules
# carries their objects to every executable that links it.
add_library(strata_modules INTERFACE)
add_subdirectory(projectors)
add_subdirectory(sorters)
add_subdirectory(compositors)
add_subdirectory(bench)
add_subdirectory(cli)
add_subdirectory(viewer)
add_subdirectory(tests)
