// Work over a few threads with results that do not depend on how many (mocart-offline's; core/ itself knows no
// threads): independent pieces, each writing only its own slot, combined by the caller in index order
// (forEachIndex); and items made on one thread and taken on the caller's in the order made (makeAhead).
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <memory>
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

/// Items made on a thread of their own and taken on the caller's, in order, in batches (a handover per item would
/// cost more than the thread saves), at most kBatches ahead. Items are reused: a batch's go back to the maker to be
/// filled again, so the maker overwrites every field.
template <class Item>
class Batches {
 public:
  struct Batch {
    std::vector<Item> items;
    size_t n = 0;       ///< items in use
    bool last = false;  ///< the maker's end (or its error, after the items made before it)
    std::exception_ptr error;
  };
  /// 16 batches ahead: a log chunk (1,000-2,000 events) is unpacked at once, and the next stage runs on meanwhile
  /// (with 4, mocart-offline's estimation waited on its reader).
  static constexpr size_t kBatchItems = 256, kBatches = 16;

  Batches() {
    for (size_t i = 0; i < kBatches; ++i) empty_.push_back(std::make_unique<Batch>());
  }
  /// The maker's side: the next batch to fill (waits for one back from the caller), and a full one handed over.
  std::unique_ptr<Batch> toFill() { return take(empty_); }
  void filled(std::unique_ptr<Batch> b) { give(full_, std::move(b)); }
  /// The caller's side: the next full batch (waits for it), and one given back when done with.
  std::unique_ptr<Batch> next() { return take(full_); }
  void done(std::unique_ptr<Batch> b) {
    b->n = 0;
    give(empty_, std::move(b));
  }

 private:
  using Queue = std::deque<std::unique_ptr<Batch>>;
  std::unique_ptr<Batch> take(Queue& q) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return !q.empty(); });
    std::unique_ptr<Batch> b = std::move(q.front());
    q.pop_front();
    return b;
  }
  void give(Queue& q, std::unique_ptr<Batch> b) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      q.push_back(std::move(b));
    }
    ready_.notify_all();
  }
  std::mutex mutex_;
  std::condition_variable ready_;
  Queue empty_, full_;
};

/// make(slot, between) on a thread of its own, take(item) on the caller's for every item in the order made. make
/// fills each item in place in the Item& that slot() returns, and calls between() when the items so far may be handed
/// over. An exception from make is thrown here after the items made before it are taken; one from take stops make
/// at its next between() and is thrown here once make has stopped.
template <class Item, class Make, class Take>
void makeAhead(Make&& make, Take&& take) {
  Batches<Item> q;
  std::atomic<bool> abandon{false};
  struct Abandoned {};
  std::thread maker([&] {
    std::unique_ptr<typename Batches<Item>::Batch> b = q.toFill();
    try {
      make(
          [&]() -> Item& {
            if (b->items.size() <= b->n) b->items.emplace_back();
            return b->items[b->n++];
          },
          [&] {
            if (abandon.load(std::memory_order_relaxed)) throw Abandoned{};
            if (b->n < Batches<Item>::kBatchItems) return;
            q.filled(std::move(b));
            b = q.toFill();
          });
    } catch (...) {
      b->error = std::current_exception();
    }
    b->last = true;
    q.filled(std::move(b));
  });
  std::exception_ptr error;
  for (bool last = false; !last;) {
    std::unique_ptr<typename Batches<Item>::Batch> b = q.next();
    last = b->last;
    try {
      for (size_t i = 0; i < b->n; ++i) take(b->items[i]);
    } catch (...) {
      error = std::current_exception();
    }
    if (!error) error = b->error;
    q.done(std::move(b));
    if (error) {
      abandon = true;  // the maker stops at its next between(); its batches until then are dropped
      while (!last) {
        b = q.next();
        last = b->last;
        q.done(std::move(b));
      }
    }
  }
  maker.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace mocart::tools
