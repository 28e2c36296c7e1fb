# The mesh, its readers and writers, cell splitting, the lattice generator: nothing of Vulkan, MPI or the
# pipeline, so the fuzz build (tests/fuzz) takes this folder as it is.
add_library(strata_mesh STATIC
  buffered_output.cpp
  cell_split.cpp
  gmsh_reader.cpp
  lattice_generator.cpp
  mapped_file.cpp
  mesh.cpp
  mesh_reader.cpp
  mesh_source.cpp
  tetgen_reader.cpp
  vtk_cell_types.cpp
  vtk_legacy_reader.cpp
  vtk_legacy_writer.cpp
  vtu_reader.cpp
  vtu_writer.cpp)
target_include_directories(strata_mesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(strata_mesh PUBLIC glm::glm PRIVATE EXPAT::EXPAT ZLIB::ZLIB)
