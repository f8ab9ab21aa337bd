#pragma once
// The one way demcal runs independent jobs in parallel: worker threads that each take the next
// job index until none is left, so every index runs exactly once whatever the thread count.
#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

namespace demcal {

// How a study spreads its simulations: `threads` runs at once in this process (<= 0: as many as
// fill the cores, runs_at_once), each on `threads_per_run` engine threads (Model::threads).
// Neither changes any result.
struct Parallelism {
  int threads = 0;
  int threads_per_run = 1;
};

// threads <= 0 means all cores.
inline int resolve_threads(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Runs at once: the given count, or (<= 0) as many as fill the cores with their engine threads.
inline int runs_at_once(const Parallelism& p) {
  return p.threads > 0 ? p.threads : std::max(1, resolve_threads(0) / std::max(1, p.threads_per_run));
}

// Starts min(threads, jobs) workers calling job(k) for k in [0, jobs); the caller joins them.
inline std::vector<std::thread> start_workers(size_t jobs, int threads, std::function<void(size_t)> job) {
  auto next = std::make_shared<std::atomic<size_t>>(0);
  auto shared_job = std::make_shared<std::function<void(size_t)>>(std::move(job));
  std::vector<std::thread> pool;
  const int n = std::min<int>(resolve_threads(threads), static_cast<int>(jobs));
  for (int t = 0; t < n; ++t)
    pool.emplace_back([next, shared_job, jobs] {
      for (size_t k; (k = next->fetch_add(1)) < jobs;) (*shared_job)(k);
    });
  return pool;
}

}  // namespace demcal
