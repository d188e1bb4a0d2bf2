// Independent pieces of work over a few threads, with results that do not depend on how many: each piece writes only
// its own slot, and the caller combines the slots in index order. mocart-offline's (core/ itself knows no threads).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace mocart::tools {

/// fn(i) for every i in [0, n), on up to `threads` threads (the caller's one of them; 1 or less: all on the caller's,
/// in order). Pieces are taken in index order as threads come free. The first exception thrown by a piece is thrown
/// here once every thread has stopped (the pieces not yet started are not run).
template <class Fn>
void forEachIndex(size_t n, int threads, Fn&& fn) {
  const size_t t = std::min(n, static_cast<size_t>(std::max(1, threads)));
  if (t <= 1) {
    for (size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    for (size_t i; !failed.load() && (i = next.fetch_add(1)) < n;) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(t - 1);
  for (size_t k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace mocart::tools
