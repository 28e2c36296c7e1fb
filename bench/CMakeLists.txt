find_package(benchmark REQUIRED)

# Google Benchmark microbenchmarks; run them with `make bench-sorters`, `make bench-projectors`, `make bench-compositors`, `make bench-exact-list` (results under bench/results/).
add_executable(sorter_benchmark sorter_benchmark.cpp bench_scenes.cpp benchmark_main.cpp)
target_link_libraries(sorter_benchmark PRIVATE strata_pipeline strata_modules strata_bench benchmark::benchmark)
target_compile_definitions(sorter_benchmark PRIVATE STRATA_SOURCE_DIR="${strata_data_root}")

add_executable(projector_benchmark projector_benchmark.cpp benchmark_main.cpp)
target_link_libraries(projector_benchmark PRIVATE strata_pipeline strata_modules benchmark::benchmark)
target_compile_definitions(projector_benchmark PRIVATE STRATA_SOURCE_DIR="${strata_data_root}")

add_executable(compositor_benchmark compositor_benchmark.cpp bench_scenes.cpp benchmark_main.cpp)
target_link_libraries(compositor_benchmark PRIVATE strata_pipeline strata_modules strata_bench benchmark::benchmark)
target_compile_definitions(compositor_benchmark PRIVATE STRATA_SOURCE_DIR="${strata_data_root}")

add_executable(list_sort_benchmark list_sort_benchmark.cpp)
target_link_libraries(list_sort_benchmark PRIVATE strata_core benchmark::benchmark)

add_executable(exact_list_benchmark exact_list_benchmark.cpp benchmark_main.cpp)
target_link_libraries(exact_list_benchmark PRIVATE strata_pipeline strata_modules benchmark::benchmark)
target_compile_definitions(exact_list_benchmark PRIVATE STRATA_SOURCE_DIR="${strata_data_root}")

add_executable(mesh_read_benchmark mesh_read_benchmark.cpp)
target_link_libraries(mesh_read_benchmark PRIVATE strata_mesh)

# The harness behind `strata bench` (linked by the strata command and the tests).
add_library(strata_bench OBJECT bench_matrix.cpp bench_runner.cpp copy_bandwidth.cpp)
strata_shader(strata_bench copy_kernel.comp)
target_link_libraries(strata_bench PUBLIC strata_pipeline)
