#pragma once
#include <string>

#include <mpi.h>

namespace strata {

// MPI for the life of one run (RAII): initialised once, finalised at exit. A run started without mpirun is
// a world of one rank (MPI's singleton init).
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  // Whether threads may call MPI at once (MPI_THREAD_MULTIPLE): the tile exchange's thread needs it.
  bool threads_concurrent() const;

  // Whether this process was started by mpirun (so that the distributed pipeline is meant).
  static bool launched_by_mpirun();

 private:
  int rank_ = 0, size_ = 1, thread_level_ = 0;
};

// Startup stages every rank goes through together: `failed` and `message` from this rank; returns the
// lowest failing rank's message on every rank (empty when all succeeded). Printing it on that rank alone
// reports the first error once.
std::string first_error(bool failed, const std::string& message, int* failing_rank);

}  // namespace strata
