#pragma once
// A model of the k-buffer of Callahan et al., "Hardware-Assisted Visibility Sorting for Unstructured
// Volume Rendering" (HAVS, 2005), one list at a time, written from that definition and not from the
// shader: the buffer holds up to k fragments; while fewer than k are held, an incoming fragment is
// stored; once k are held, the incoming one is compared with all k, and the one that leaves is chosen
// among those k + 1; when the list ends, the held ones leave in order. HAVS composites front to back and
// lets the nearest leave; strata composites back to front, so here the one that leaves is the backmost,
// i.e. the first in DESIGN.md's visibility order. The definition leaves ties open; this model (and the
// sorter) lets the earliest arrival leave first among segments the order calls equal (+0 and −0 depths,
// say), which makes it a stable sort when k ≥ n − 1.
//
// Deliberately naive: the candidates are an unordered pool and the leaver is found by a linear scan, so
// it shares no structure (sorted buffer, insertion shifts, windows) with kbuffer_sort.comp.
#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

#include "core/segment.hpp"

namespace strata::testing_support {

inline std::vector<Segment> havs_kbuffer(std::span<const Segment> incoming, std::size_t k) {
  struct Candidate {
    Segment s;
    std::size_t arrival;
  };
  // Whether `a` leaves before `b`: backmost first, then earliest arrival.
  auto leaves_before = [](const Candidate& a, const Candidate& b) {
    if (visibility_before(a.s, b.s)) return true;
    if (visibility_before(b.s, a.s)) return false;
    return a.arrival < b.arrival;
  };
  std::vector<Candidate> pool;
  std::vector<Segment> out;
  out.reserve(incoming.size());
  auto leave = [&] {
    auto it = std::min_element(pool.begin(), pool.end(), leaves_before);
    out.push_back(it->s);
    pool.erase(it);
  };
  for (std::size_t t = 0; t < incoming.size(); ++t) {
    pool.push_back({incoming[t], t});
    if (pool.size() == k + 1) leave();  // k held plus the incoming one
  }
  while (!pool.empty()) leave();
  return out;
}

}  // namespace strata::testing_support
