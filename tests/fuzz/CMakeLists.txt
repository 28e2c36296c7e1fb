# The mesh readers under libFuzzer with ASan and UBSan: a project of its own, built with clang by
# `make fuzz` (Debian: clang, libclang-rt-14-dev), so the main build keeps its compiler.
cmake_minimum_required(VERSION 3.25)
project(strata_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(EXPAT REQUIRED)
find_package(ZLIB REQUIRED)
find_package(glm REQUIRED)
find_package(tomlplusplus REQUIRED)

set(core ${CMAKE_CURRENT_SOURCE_DIR}/../../core)
add_library(mesh_io STATIC
  ${core}/cell_split.cpp ${core}/mapped_file.cpp ${core}/mesh.cpp ${core}/mesh_reader.cpp ${core}/vtk_legacy_reader.cpp
  ${core}/vtu_reader.cpp ${core}/gmsh_reader.cpp ${core}/tetgen_reader.cpp)
target_include_directories(mesh_io PUBLIC ${core})
target_link_libraries(mesh_io PUBLIC EXPAT::EXPAT ZLIB::ZLIB glm::glm)
set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_compile_options(mesh_io PUBLIC ${sanitize} -fsanitize=fuzzer-no-link -g -O1)
target_link_options(mesh_io PUBLIC ${sanitize})

foreach(format vtk vtu msh node)
  add_executable(fuzz_${format} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE STRATA_FUZZ_EXT=".${format}")
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${format} PRIVATE mesh_io)
endforeach()

# Scene files: TOML syntax, then every key, type and range the scene accepts.
add_library(scene_io STATIC ${core}/scene.cpp ${core}/config.cpp ${core}/transfer_function.cpp ${core}/camera.cpp
  ${core}/lattice_generator.cpp)
target_include_directories(scene_io PUBLIC ${core})
target_link_libraries(scene_io PUBLIC tomlplusplus::tomlplusplus mesh_io)
add_executable(fuzz_scene fuzz_scene.cpp)
target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_scene PRIVATE scene_io)
