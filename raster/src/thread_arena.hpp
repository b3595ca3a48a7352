#pragma once
// Internal: the TBB arena a rasterizer runs its parallel phases in, kept across frames so that a
// frame after the first creates no threads. threads == 1 runs inline (no TBB at all); 0 means
// TBB's default concurrency; the arena is rebuilt only when the requested count changes.
#include <tbb/task_arena.h>

#include <optional>

namespace cullkit::detail {

/// Owns the arena; run(threads, f) calls f(parallel) inside it (parallel == false: run serially).
class ThreadArena {
 public:
  /// Calls f(false) inline for threads == 1, else f(true) inside an arena of `threads` workers.
  template <class F>
  void run(int threads, F&& f) {
    if (threads == 1) {
      f(false);
      return;
    }
    if (threads_ != threads) {
      if (threads > 0) {
        arena_.emplace(threads);
      } else {
        arena_.emplace();
      }
      threads_ = threads;
    }
    arena_->execute([&] { f(true); });
  }

 private:
  std::optional<tbb::task_arena> arena_;
  int threads_{-1};
};

}  // namespace cullkit::detail
