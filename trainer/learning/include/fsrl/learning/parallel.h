#pragma once
/// @file
/// The trainer's one thread pool: independent jobs (trials, evaluations) on up to N threads.
/// Not real-time.

#include <functional>

namespace fsrl::trainer {

/// Runs body(0) ... body(n - 1) on up to `jobs` threads (at least one), each index once. After
/// the first exception no new index starts; that exception is rethrown once every thread has
/// stopped. `body` must be safe to call from several threads for different indices. Returns
/// the number of threads it ran on: min(jobs, n), at least one.
int parallel_for(int n, int jobs, const std::function<void(int)>& body);

}  // namespace fsrl::trainer
