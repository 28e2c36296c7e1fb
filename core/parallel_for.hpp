#pragma once
#include <atomic>
#include <cstddef>
#include <functional>

#include "core/error.hpp"

namespace strata {

// Hardware threads of this machine (at least 1).
int hardware_threads();

// Calls body(begin, end) over [0, n) in chunks of `grain`, on `threads` threads (0: all cores). Chunks
// are handed out dynamically, so uneven work (long and short lists) still balances. The first exception
// thrown by a body is rethrown once all threads have stopped.
void parallel_for(std::size_t n, int threads, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body);

// Thrown by parallel_for, in place of running a chunk, once the flag of the CancelScope of the thread that
// called it is set: an interactive viewer abandons a frame its user no longer wants within one chunk, not
// at the end of the frame.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

// While it lives, parallel_for calls made on this thread watch `flag` (nested scopes: the innermost).
class CancelScope {
 public:
  explicit CancelScope(const std::atomic<bool>* flag);
  ~CancelScope();
  CancelScope(const CancelScope&) = delete;
  CancelScope& operator=(const CancelScope&) = delete;

 private:
  const std::atomic<bool>* previous_;
};

}  // namespace strata
