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
find_package(GTest REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

enable_testing()

add_subdirectory(core)
# Sorters and compositors register themselves from static initialisers, so both libraries are object
# libraries: an archive would let the linker drop the very files that nobody names.
add_library(strata_modules OBJECT)
target_link_libraries(strata_modules PUBLIC strata_core)
add_subdirectory(sorters)
add_subdirectory(compositors)
add_subdirectory(tests)

# The front end links every module; modules register themselves, so the CLI names none of them.
add_executable(strata core/strata_main.cpp)
target_link_libraries(strata PRIVATE strata_core strata_modules CLI11::CLI11)
