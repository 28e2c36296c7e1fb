# The mesh readers and the scene parser under libFuzzer with ASan and UBSan: a project of its own, built
# with clang by `make fuzz` (Debian: clang, libclang-rt-14-dev), so the main build keeps its compiler. It
# builds the mesh and core folders from their own CMake lists, so it names no source file of theirs.
cmake_minimum_required(VERSION 3.25)
project(strata_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(EXPAT REQUIRED)
find_package(ZLIB REQUIRED)
find_package(glm REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenEXR REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(${sanitize} -fsanitize=fuzzer-no-link -g -O1)
add_link_options(${sanitize})
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_subdirectory(${root}/core/mesh mesh)
add_subdirectory(${root}/core core)

foreach(format vtk vtu msh node)
  add_executable(fuzz_${format} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE STRATA_FUZZ_EXT=".${format}")
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${format} PRIVATE strata_mesh)
endforeach()

# Scene files: TOML syntax, then every key, type and range the scene accepts.
add_executable(fuzz_scene fuzz_scene.cpp)
target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_scene PRIVATE strata_core)
