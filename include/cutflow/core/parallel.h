#pragma once
/// \file parallel.h
/// \brief parallel_for over independent tasks on all cores, with exceptions carried back.

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace cutflow {

/// \brief Runs task(i) for i in [0, count) on up to `max_threads` threads (0: one per core),
/// handing out indices in increasing order as threads become free; the calling thread works too.
/// Tasks must be independent. The first exception a task throws is rethrown after all threads
/// have stopped; the remaining tasks still run.
template <class Task>
void parallel_for(int count, const Task& task, int max_threads = 0) {
  if (count <= 0) return;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = std::min(count, max_threads > 0 ? std::min(max_threads, cores) : cores);
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (int i = next++; i < count; i = next++) {
      try {
        task(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace cutflow
