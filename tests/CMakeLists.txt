include(GoogleTest)

add_executable(strata_tests
  test_bench.cpp
  test_bitonic.cpp
  test_compositors.cpp
  test_config.cpp
  test_convert.cpp
  test_cpu_list_sort.cpp
  test_cell_order.cpp
  test_edge_lines.cpp
  test_exact_list.cpp
  test_gmsh_tetgen.cpp
  test_lattice.cpp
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
  STRATA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  STRATA_EXE="$<TARGET_FILE:strata>")
add_dependencies(strata_tests strata)
gtest_discover_tests(strata_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime")

# The dependency rules of DESIGN.md "Code layout": the checker on trees that break each rule, then on this one.
add_test(NAME layout.rules COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_layout_test.sh)

# The command line itself: exit status and one-line errors.
add_test(NAME cli.render_default COMMAND strata render ${PROJECT_SOURCE_DIR}/configs/default.toml
         -o ${CMAKE_BINARY_DIR}/test-out/default --set image.width=64 --set image.height=64)
add_test(NAME cli.info_elbow COMMAND strata info ${CMAKE_CURRENT_SOURCE_DIR}/data/elbow.vtk)
set_tests_properties(cli.info_elbow PROPERTIES PASS_REGULAR_EXPRESSION "tetrahedra: 8161\n")
add_test(NAME cli.list COMMAND strata list)
set_tests_properties(cli.list PROPERTIES PASS_REGULAR_EXPRESSION "sorters.*cpu \\(default\\).*threads")
add_test(NAME cli.bad_key COMMAND strata render ${PROJECT_SOURCE_DIR}/configs/default.toml --set image.widht=3)
set_tests_properties(cli.bad_key PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_key_message COMMAND sh -c "$<TARGET_FILE:strata> render ${PROJECT_SOURCE_DIR}/configs/default.toml --set image.widht=3 2>&1 | grep -q \"^strata: error: unknown key 'widht' in \\[image\\]\"")
add_test(NAME cli.missing_mesh COMMAND sh -c "$<TARGET_FILE:strata> info /nonexistent.vtk 2>&1; test $? -ne 0")
set_tests_properties(cli.missing_mesh PROPERTIES PASS_REGULAR_EXPRESSION "nonexistent.vtk: no such mesh file")
# Conversion: Gmsh to VTU and on to legacy VTK, then what `info` reads back must be the same mesh.
add_test(NAME cli.convert_chain COMMAND sh -c "set -e; d=${CMAKE_BINARY_DIR}/test-out/convert; mkdir -p $d; \
  $<TARGET_FILE:strata> convert ${CMAKE_CURRENT_SOURCE_DIR}/data/pulley.msh $d/pulley.vtu; \
  $<TARGET_FILE:strata> convert $d/pulley.vtu $d/pulley.vtk; \
  $<TARGET_FILE:strata> info ${CMAKE_CURRENT_SOURCE_DIR}/data/pulley.vtk | grep -v -E '^(file|format):' > $d/a.txt; \
  $<TARGET_FILE:strata> info $d/pulley.vtk | grep -v -E '^(file|format):' > $d/b.txt; \
  cmp $d/a.txt $d/b.txt && grep -q 'tetrahedra: 63767' $d/b.txt")
add_test(NAME cli.convert_bad_extension COMMAND sh -c "$<TARGET_FILE:strata> convert ${CMAKE_CURRENT_SOURCE_DIR}/data/elbow.vtk /tmp/x.stl 2>&1; test $? -ne 0")
set_tests_properties(cli.convert_bad_extension PROPERTIES PASS_REGULAR_EXPRESSION "unknown output format '.stl'")
set_tests_properties(cli.render_default cli.info_elbow cli.list cli.bad_key cli.bad_key_message cli.missing_mesh
                     cli.convert_chain cli.convert_bad_extension PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime")

# The MPI pipeline under mpirun --oversubscribe (as root: --allow-run-as-root).
foreach(case equivalence fault pipelining)
  add_test(NAME mpi.${case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_tests.sh $<TARGET_FILE:strata> ${PROJECT_SOURCE_DIR}
           ${CMAKE_BINARY_DIR}/test-out/mpi ${case})
  set_tests_properties(mpi.${case} PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime" TIMEOUT 600)
endforeach()

# The viewer in a virtual X server.
add_test(NAME viewer.scripted COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh $<TARGET_FILE:strata> $<TARGET_FILE:strata-view>
         ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test-out/viewer)
set_tests_properties(viewer.scripted PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_BINARY_DIR}/xdg-runtime" TIMEOUT 300)
