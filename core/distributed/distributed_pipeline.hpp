#pragma once
#include <filesystem>

#include "core/scene.hpp"

namespace strata {

class MpiSession;

// The paper's distributed pipeline (§3) on MPI: ranks 0..N−1 project their part of the mesh, ranks
// N..N+P−1 sort and composite the tiles the shuffled tile layout deals them, compositor 0 assembles and
// writes the image(s) and the run record. With one process, that process plays both roles. Projection
// ranks project frame i while compositors work on frame i−1: the exchange of frame i is the only point
// where they meet. Any rank failing stops every rank within seconds, the first error printed once.
// Returns the process's exit status.
int run_distributed(const Scene& scene, const std::filesystem::path& prefix, MpiSession& mpi);

}  // namespace strata
