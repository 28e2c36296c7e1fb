#pragma once
#include <cstddef>
#include <functional>

namespace strata {

// Hardware threads of this machine (at least 1).
int hardware_threads();

// Calls body(begin, end) over [0, n) in chunks of `grain`, on `threads` threads (0: all cores). Chunks
// are handed out dynamically, so uneven work (long and short lists) still balances. The first exception
// thrown by a body is rethrown once all threads have stopped.
void parallel_for(std::size_t n, int threads, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body);

}  // namespace strata
