#pragma once
// A small thread pool with a deterministic parallel_for: the range is cut into fixed chunks that
// do not depend on the thread count, so any per-chunk result (and any reduction over chunks in
// chunk order) is the same for 1 or 16 threads.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace stipple {

class ThreadPool {
 public:
  // threads <= 0: std::thread::hardware_concurrency().
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return int(workers_.size()) + 1; }

  // Calls fn(begin, end, chunk) for the chunks [c*chunk_size, min(n, (c+1)*chunk_size)).
  // Blocks until all are done. Exceptions from fn are rethrown (the first one).
  void parallel_for(int64_t n, int64_t chunk_size,
                    const std::function<void(int64_t, int64_t, int64_t)>& fn);

  static int64_t num_chunks(int64_t n, int64_t chunk_size) {
    return n <= 0 ? 0 : (n + chunk_size - 1) / chunk_size;
  }

 private:
  void worker_loop();
  void run_chunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  uint64_t generation_ = 0;
  int busy_ = 0;
  bool stop_ = false;
  // The current job.
  const std::function<void(int64_t, int64_t, int64_t)>* fn_ = nullptr;
  int64_t n_ = 0, chunk_size_ = 1, chunks_ = 0;
  std::atomic<int64_t> next_{0};
  std::exception_ptr error_;
  std::mutex error_mutex_;
};

}  // namespace stipple
