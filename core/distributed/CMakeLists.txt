# The N + P pipeline on MPI; the one target that links MPI.
add_library(strata_distributed STATIC
  distributed_pipeline.cpp
  mesh_partition.cpp
  mpi_session.cpp
  tile_exchange.cpp)
target_link_libraries(strata_distributed PUBLIC strata_pipeline MPI::MPI_CXX)
