// SPDX-License-Identifier: Apache-2.0
#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <system_error>
#include <thread>
#include <vector>

namespace meshadapt::core {

int64_t NumChunks(int64_t n, int64_t chunk) {
  if (n <= 0) return 0;
  chunk = std::max<int64_t>(1, chunk);
  return (n + chunk - 1) / chunk;
}

void ParallelForChunks(int64_t n, int threads, const std::function<void(int64_t, int64_t, int64_t)>& body,
                       int64_t chunk_size) {
  chunk_size = std::max<int64_t>(1, chunk_size);
  const int64_t chunks = NumChunks(n, chunk_size);
  if (chunks == 0) return;
  const auto run = [&](int64_t k) { body(k, k * chunk_size, std::min(n, (k + 1) * chunk_size)); };
  const int64_t helpers = std::min<int64_t>(std::max(threads, 1), chunks) - 1;
  if (helpers <= 0) {
    for (int64_t k = 0; k < chunks; ++k) run(k);
    return;
  }
  // Chunks are taken in index order from one counter; which thread runs a chunk does not matter, as each
  // writes only its own part.
  std::atomic<int64_t> next{0};
  const auto loop = [&] {
    for (int64_t k = next.fetch_add(1, std::memory_order_relaxed); k < chunks;
         k = next.fetch_add(1, std::memory_order_relaxed)) {
      run(k);
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(helpers));
  for (int64_t t = 0; t < helpers; ++t) {
    try {
      pool.emplace_back(loop);
    } catch (const std::system_error&) {
      break;  // no more threads available: the ones started (and this one) do the rest
    }
  }
  loop();
  for (std::thread& t : pool) t.join();
}

int ResolveThreads(int threads) {
  if (threads == 0) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(threads, 1);
}

}  // namespace meshadapt::core
