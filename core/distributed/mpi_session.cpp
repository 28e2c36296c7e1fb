#include "core/distributed/mpi_session.hpp"

#include <climits>
#include <cstdlib>
#include <vector>

namespace strata {

MpiSession::MpiSession(int* argc, char*** argv) {
  MPI_Init_thread(argc, argv, MPI_THREAD_MULTIPLE, &thread_level_);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

bool MpiSession::threads_concurrent() const { return thread_level_ >= MPI_THREAD_MULTIPLE; }

MpiSession::~MpiSession() { MPI_Finalize(); }

bool MpiSession::launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

std::string first_error(bool failed, const std::string& message, int* failing_rank) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int mine = failed ? rank : INT_MAX, lowest = INT_MAX;
  MPI_Allreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (failing_rank) *failing_rank = lowest;
  if (lowest == INT_MAX) return {};
  int length = lowest == rank ? static_cast<int>(message.size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, lowest, MPI_COMM_WORLD);
  std::string out(static_cast<std::size_t>(length), '\0');
  if (lowest == rank) out = message;
  MPI_Bcast(out.data(), length, MPI_CHAR, lowest, MPI_COMM_WORLD);
  return out;
}

}  // namespace strata
