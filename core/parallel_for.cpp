#include "core/parallel_for.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace strata {

namespace {
thread_local const std::atomic<bool>* t_cancel = nullptr;
}  // namespace

int hardware_threads() { return std::max(1u, std::thread::hardware_concurrency()); }

CancelScope::CancelScope(const std::atomic<bool>* flag) : previous_(t_cancel) { t_cancel = flag; }
CancelScope::~CancelScope() { t_cancel = previous_; }

void parallel_for(std::size_t n, int threads, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body) {
  if (n == 0) return;
  // The caller's flag, read here: the pool's threads have none of their own.
  const std::atomic<bool>* cancel = t_cancel;
  auto check = [cancel] {
    if (cancel && cancel->load(std::memory_order_relaxed)) throw Cancelled();
  };
  grain = std::max<std::size_t>(grain, 1);
  const std::size_t chunks = (n + grain - 1) / grain;
  const int t = static_cast<int>(std::min<std::size_t>(threads > 0 ? threads : hardware_threads(), chunks));
  if (t <= 1) {
    check();
    body(0, n);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const std::size_t c = next.fetch_add(1);
      if (c >= chunks) return;
      try {
        check();
        body(c * grain, std::min(n, (c + 1) * grain));
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = chunks;
      }
    }
  };
  std::vector<std::jthread> pool;
  for (int i = 1; i < t; ++i) pool.emplace_back(worker);
  worker();
  pool.clear();
  if (error) std::rethrow_exception(error);
}

}  // namespace strata
