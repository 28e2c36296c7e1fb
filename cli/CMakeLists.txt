# The front end links every module; modules register themselves, so the CLI names none of them.
add_executable(strata strata_main.cpp)
set_target_properties(strata PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(strata PRIVATE strata_distributed strata_modules strata_bench CLI11::CLI11)
