// SPDX-License-Identifier: Apache-2.0
// A small deterministic parallel-for: [0, n) is cut into chunks that depend on n only (never on the thread
// count), and per-chunk results are merged by the caller in chunk order, so a stage gives the same bytes on
// 1, 2 or 16 threads. No work stealing, no pool: threads are started per call, which costs tens of
// microseconds, fine for the O(n) stages over a whole mesh it is meant for.
#ifndef MESHADAPT_CORE_PARALLEL_H_
#define MESHADAPT_CORE_PARALLEL_H_

#include <algorithm>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace meshadapt::core {

// Items per chunk: large enough that starting a thread pays, small enough to balance 2-16 threads over a
// 100k-cell array.
inline constexpr int64_t kParallelChunk = 16384;

// The number of chunks of [0, n): ceil(n / chunk), 0 for n <= 0.
int64_t NumChunks(int64_t n, int64_t chunk = kParallelChunk);

// Calls body(chunk, begin, end) exactly once for every chunk [begin, end) of [0, n) (chunk k is
// [k * chunk_size, min(n, (k + 1) * chunk_size))), on up to `threads` threads, the calling one included.
// Chunks run in any order and concurrently: body must only write what belongs to its chunk, and must not
// throw (core reports errors by absl::Status: collect them per chunk). threads <= 1, or a single chunk, runs
// everything on the calling thread in chunk order. Returns when every chunk is done.
void ParallelForChunks(int64_t n, int threads,
                       const std::function<void(int64_t chunk, int64_t begin, int64_t end)>& body,
                       int64_t chunk_size = kParallelChunk);

// body(i) for every i in [0, n): the per-item form of ParallelForChunks.
template <typename Body>
void ParallelFor(int64_t n, int threads, const Body& body, int64_t chunk_size = kParallelChunk) {
  ParallelForChunks(
      n, threads,
      [&body](int64_t, int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; ++i) body(i);
      },
      chunk_size);
}

// Sorts *v with operator<: chunks sorted on up to `threads` threads, then merged pairwise, each round's
// merges in parallel. The result is std::sort's for elements that are all distinct (any total order); equal
// elements end in an order that depends only on the input, never on the thread count.
template <typename T>
void ParallelSort(std::vector<T>* v, int threads) {
  const int64_t n = static_cast<int64_t>(v->size());
  if (threads <= 1 || n <= kParallelChunk) {
    std::sort(v->begin(), v->end());
    return;
  }
  ParallelForChunks(n, threads,
                    [v](int64_t, int64_t begin, int64_t end) { std::sort(v->begin() + begin, v->begin() + end); });
  std::vector<T> buffer(v->size());
  std::vector<T>* from = v;
  std::vector<T>* to = &buffer;
  for (int64_t width = kParallelChunk; width < n; width *= 2) {
    ParallelForChunks(
        n, threads,
        [&](int64_t, int64_t begin, int64_t end) {
          const int64_t mid = std::min(begin + width, end);
          std::merge(from->begin() + begin, from->begin() + mid, from->begin() + mid, from->begin() + end,
                     to->begin() + begin);
        },
        2 * width);
    std::swap(from, to);
  }
  if (from != v) *v = std::move(*from);
}

// A thread count from a user's option: 0 means one per hardware thread; otherwise at least 1.
int ResolveThreads(int threads);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_PARALLEL_H_
