#pragma once
#include <filesystem>
#include <string>

#include "bench/bench_matrix.hpp"

namespace strata::bench {

struct BenchOptions {
  std::filesystem::path out = "out/bench";
  bool force = false;       // repeat runs already in the results file
  bool retry_failed = false;  // repeat the runs that failed
  std::string only;         // run only entries whose id contains this
  bool progress = true;     // the progress bar on stderr
};

// Runs every entry of the matrix not yet in OUT/results.json: per scene the truth (reference compositor)
// with its picture, depth complexity and mesh; per entry `warmup` untimed and `repetitions` timed frames,
// phases as median and spread, accuracy against the truth, an error map. Results are rewritten after each
// entry (JSON and CSV), so an interrupted run resumes where it stopped.
void run_bench(const Matrix& matrix, const BenchOptions& options);

}  // namespace strata::bench
