#pragma once
#include <string>

#include <toml++/toml.h>

namespace strata {

// The fastest exact methods this machine runs: the projector by a fixed ranking of CPU features
// (halfspace8 > avx2 > halfspace > sse > scalar, as bench/results/projectors-cpu.md measures them, fixed so
// that the choice does not flip between runs on a noisy host) and the fused exact CPU compositor, which
// sorts each list itself in cache. The viewer starts on these whatever the scene names.
struct FastMethods {
  toml::table render;  // projector, sorter and compositor keys of a [render] table
  std::string reason;  // why these, for the panel
};
FastMethods fastest_exact_methods();

}  // namespace strata
