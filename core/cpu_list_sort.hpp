#pragma once
#include <algorithm>
#include <span>

#include "segment.hpp"

namespace strata {

// Sorts one list into visibility order on the CPU: insertion sort while it is short (lists arrive
// nearly ordered more often than not, and short lists dominate), std::sort beyond.
inline void sort_list_cpu(std::span<Segment> l, std::size_t insertion_limit = 32) {
  if (l.size() <= insertion_limit) {
    for (std::size_t k = 1; k < l.size(); ++k) {
      const Segment v = l[k];
      std::size_t j = k;
      for (; j > 0 && visibility_before(v, l[j - 1]); --j) l[j] = l[j - 1];
      l[j] = v;
    }
    return;
  }
  std::sort(l.begin(), l.end(), visibility_before);
}

}  // namespace strata
