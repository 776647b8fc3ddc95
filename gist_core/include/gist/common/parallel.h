// Index-parallel loops over a few worker threads, with errors as values.
//
//   std::vector<Row> rows(frames.size());
//   GIST_RETURN_IF_ERROR(ParallelFor(n, /*threads=*/0, [&](int worker, int i) {
//     GIST_ASSIGN_OR_RETURN(rows[i], Score(frames[i], labelers[worker]));
//     return Ok();
//   }));
//
// Each index runs once, on whichever worker takes it next; `worker` in
// [0, WorkerCount(threads, n)) names the thread, so per-thread state (a
// labeller that is not thread-safe, scratch space) can be indexed by it.
// Results written by index are the same on any thread count. After a
// failure the workers take no further indices, and the error returned is
// that of the lowest failing index, so a run reports the same error as a
// serial loop would.
#pragma once

#include <functional>

#include "gist/common/status.h"

namespace gist {

// `requested` threads, or the hardware concurrency when it is 0 (at least 1).
int ThreadCount(int requested);

// The workers ParallelFor starts for n indices: ThreadCount(requested)
// clamped to [1, max(n, 1)].
int WorkerCount(int requested, int n);

// Runs fn(worker, i) for every i in [0, n) on WorkerCount(threads, n)
// threads (the calling thread only, when that is 1).
Status ParallelFor(int n,
                   int threads,
                   const std::function<Status(int worker, int i)>& fn);

}  // namespace gist
