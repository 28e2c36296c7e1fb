include(GoogleTest)

add_executable(strata_tests
  test_bench.cpp
  test_bitonic.cpp
  test_compositors.cpp
  test_device_frame.cpp
  test_device_faults.cpp
  test_device_floats.cpp
  keep_validation_layer.cpp
  test_config.cpp
  test_convert.cpp
  test_cpu_list_sort.cpp
  test_div_rn.cpp
  test_cell_order.cpp
  test_class_sort.cpp
  test_edge_lines.cpp
  test_exact_list.cpp
  test_gmsh_tetgen.cpp
  test_lattice.cpp
  test_list_plan.cpp
  test_list_shares.cpp
  test_memory_modes.cpp
  test_memory.cpp
  test_mesh_tables.cpp
  test_optical_model.cpp
  test_pipeline.cpp
  test_projector.cpp
  test_simd_projectors.cpp
  test_sampled.cpp
  test_sorter_limits.cpp
  test_sorters.cpp
  test_tile_layout.cpp
  test_vtk_legacy.cpp
  test_vtu.cpp)
target_link_libraries(strata_tests PRIVATE strata_pipeline strata_modules strata_bench GTest::gtest GTest::gtest_main ZLIB::ZLIB)
target_compile_definitions(strata_tests PRIVATE
  STRATA_TEST_DATA_DIR="${strata_data_root}/tests/data"
  STRATA_SOURCE_DIR="${strata_data_root}"
  STRATA_EXE="$<TARGET_FILE:strata>")
strata_shader(strata_tests div_rn_check.comp)
strata_shader(strata_tests subnormal_probe.comp)
add_dependencies(strata_tests strata)
gtest_discover_tests(strata_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime")

# The dependency rules of DESIGN.md "Code layout": the checker on trees that break each rule, then on this one.
add_test(NAME layout.rules COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_layout_test.sh)

# The command line itself: exit status and one-line errors. A test of a command's output checks its exit
# status too (expect_output.sh STATUS PATTERN... -- COMMAND): PASS_REGULAR_EXPRESSION alone ignores it.
set(expect ${CMAKE_CURRENT_SOURCE_DIR}/expect_output.sh)
add_test(NAME cli.render_default COMMAND strata render ${PROJECT_SOURCE_DIR}/configs/default.toml
         -o ${CMAKE_BINARY_DIR}/test-out/default --set image.width=64 --set image.height=64)
add_test(NAME cli.info_elbow COMMAND ${expect} 0 "^tetrahedra: 8161$" -- $<TARGET_FILE:strata> info ${CMAKE_CURRENT_SOURCE_DIR}/data/elbow.vtk)
# Each kind's default is `auto`, with what it picks on this machine and why; the pick is marked in the list.
add_test(NAME cli.list COMMAND ${expect} 0
         "^projectors \\(render\\.projector\\):$" "^  auto \\(default\\) — here (halfspace8|avx2|sse|scalar): the first of the ranking "
         "^  [a-z0-9]+ \\(auto's pick here\\) — "
         "^sorters \\(render\\.sorter\\):$" "^  auto \\(default\\) — here cpu: .*; bypassed where auto also picks the compositor"
         "^  cpu \\(auto's pick here\\) " "^ +threads +integer "
         "^compositors \\(render\\.compositor\\):$" "^  auto \\(default\\) — here cpu, method = exact, fused = true: "
         "^  cpu \\(auto's pick here\\) "
         -- $<TARGET_FILE:strata> list)
add_test(NAME cli.bad_key COMMAND strata render ${PROJECT_SOURCE_DIR}/configs/default.toml --set image.widht=3)
set_tests_properties(cli.bad_key PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_key_message COMMAND ${expect} 1 "^strata: error: unknown key 'widht' in \\[image\\]"
         -- $<TARGET_FILE:strata> render ${PROJECT_SOURCE_DIR}/configs/default.toml --set image.widht=3)
add_test(NAME cli.missing_mesh COMMAND ${expect} 1 "^strata: error: /nonexistent\\.vtk: no such mesh file$"
         -- $<TARGET_FILE:strata> info /nonexistent.vtk)
# Conversion: Gmsh to VTU and on to legacy VTK, then what `info` reads back must be the same mesh.
add_test(NAME cli.convert_chain COMMAND sh -c "set -e; d=${CMAKE_BINARY_DIR}/test-out/convert; mkdir -p $d; \
  $<TARGET_FILE:strata> convert ${CMAKE_CURRENT_SOURCE_DIR}/data/pulley.msh $d/pulley.vtu; \
  $<TARGET_FILE:strata> convert $d/pulley.vtu $d/pulley.vtk; \
  $<TARGET_FILE:strata> info ${CMAKE_CURRENT_SOURCE_DIR}/data/pulley.vtk | grep -v -E '^(file|format):' > $d/a.txt; \
  $<TARGET_FILE:strata> info $d/pulley.vtk | grep -v -E '^(file|format):' > $d/b.txt; \
  cmp $d/a.txt $d/b.txt && grep -q 'tetrahedra: 63767' $d/b.txt")
add_test(NAME cli.convert_bad_extension COMMAND ${expect} 1 "^strata: error: .*/x\\.stl: unknown output format '\\.stl'"
         -- $<TARGET_FILE:strata> convert ${CMAKE_CURRENT_SOURCE_DIR}/data/elbow.vtk ${CMAKE_BINARY_DIR}/test-out/x.stl)
# The device's limits from the command line: a mesh over render.device_budget and a lost device (injected)
# are one-line errors with status 1.
add_test(NAME cli.device_budget COMMAND ${expect} 1
         "^strata: error: the mesh [a-z]+ needs [0-9.]+ MiB, but render\\.device_budget \\(1\\.0 MiB\\) has [0-9.]+ MiB left"
         -- $<TARGET_FILE:strata> render ${PROJECT_SOURCE_DIR}/configs/default.toml --set render.projector=vulkan
         --set render.sorter=bitonic --set render.compositor=sampled --set render.device_budget=1
         --set image.width=64 --set image.height=64 -o ${CMAKE_BINARY_DIR}/test-out/device-budget)
add_test(NAME cli.device_lost COMMAND ${expect} 1
         "^strata: error: vkQueueSubmit \\(submission 4, render\\.lose_device_after\\): the Vulkan device was lost"
         -- $<TARGET_FILE:strata> render ${PROJECT_SOURCE_DIR}/configs/default.toml --set render.sorter=bitonic
         --set render.compositor=sampled --set render.lose_device_after=4
         --set image.width=64 --set image.height=64 -o ${CMAKE_BINARY_DIR}/test-out/device-lost)
set_tests_properties(cli.render_default cli.info_elbow cli.list cli.bad_key cli.bad_key_message cli.missing_mesh
                     cli.convert_chain cli.convert_bad_extension cli.device_budget cli.device_lost PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime")

# A frame too large for memory, under an address-space limit of 5.7 GiB (ulimit -v): an error naming the
# buffer, its size and the machine's memory, not std::bad_alloc; the per-pixel buffers are sized before any
# work, so it fails within a second. CPU modules only (a GPU driver may reserve address space of its own).
# The sanitizer build cannot run it (ASan's shadow needs the address space): `make test-asan` leaves out
# every 'memory.' test.
add_test(NAME memory.frame_too_large COMMAND ${expect} 1
         "^strata: error: cannot allocate the [a-z -]+ of a 32768x32768 frame: [0-9.]+ GiB asked \\([0-9]+ bytes\\); the machine has [0-9.]+ [KMGT]iB of memory, [0-9.]+ [KMGT]iB available \\(MemTotal, MemAvailable in /proc/meminfo\\), and this process may use 5\\.7 GiB of address space in all \\(RLIMIT_AS, ulimit -v\\)$"
         "!bad_alloc"
         -- sh -c "ulimit -v 6000000 && exec \"$0\" \"$@\"" $<TARGET_FILE:strata> render ${PROJECT_SOURCE_DIR}/configs/default.toml
         --set image.width=32768 --set image.height=32768 --set render.sorter=cpu --set render.compositor=cpu
         -o ${CMAKE_BINARY_DIR}/test-out/memory/frame)
# Any other allocation that fails (here the lattice generator's, under 293 MiB) still says it ran out of
# memory and how much the machine has (the CLI's last resort), or names its buffer.
add_test(NAME memory.mesh_too_large COMMAND ${expect} 1
         "^strata: error: (out of memory \\(std::bad_alloc\\)|cannot allocate .*); the machine has [0-9.]+ [KMGT]iB of memory, .*and this process may use 293\\.0 MiB of address space in all \\(RLIMIT_AS, ulimit -v\\)$"
         -- sh -c "ulimit -v 300000 && exec \"$0\" \"$@\"" $<TARGET_FILE:strata> render ${PROJECT_SOURCE_DIR}/configs/default.toml
         --set mesh.cells=400 --set render.sorter=cpu --set render.compositor=cpu -o ${CMAKE_BINARY_DIR}/test-out/memory/mesh)
set_tests_properties(memory.frame_too_large memory.mesh_too_large PROPERTIES TIMEOUT 60
                     ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime")

# bench/cluster_model.py's arithmetic against closed forms (Debian's python3, as the benchmarks use).
add_test(NAME bench.cluster_model COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster_model_test.py ${PROJECT_SOURCE_DIR}/bench)

# The MPI pipeline under mpirun --oversubscribe (as root: --allow-run-as-root).
foreach(case equivalence fault devices pipelining device_frames)
  add_test(NAME mpi.${case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_tests.sh $<TARGET_FILE:strata> ${PROJECT_SOURCE_DIR}
           ${CMAKE_BINARY_DIR}/test-out/mpi ${case})
  set_tests_properties(mpi.${case} PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime" TIMEOUT 600)
endforeach()

# The viewer in a virtual X server.
add_test(NAME viewer.scripted COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh $<TARGET_FILE:strata> $<TARGET_FILE:strata-view>
         ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test-out/viewer)
set_tests_properties(viewer.scripted PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime" TIMEOUT 300)
