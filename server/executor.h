// SPDX-License-Identifier: Apache-2.0
// Where requests run: a fixed pool of planning threads with a bounded queue,
// and a watcher that turns a client's cancellation into the solver's cancel
// flag.
#pragma once

#include <grpcpp/server_context.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace gkplan::server {

/// `workers` threads run submitted jobs in FIFO order. At most `workers +
/// max_queue` jobs are accepted at once (running or waiting); TrySubmit refuses
/// the next one at once instead of letting latency grow without bound.
///
/// `workers` is also the number of jobs that run at once: a job run inline
/// (TryRunInline, on the caller's thread) takes one of the `workers` slots
/// for as long as it runs, so a pool thread waits meanwhile.
class WorkerPool {
 public:
  /// @param workers threads, at least 1.
  /// @param max_queue jobs that may wait for a free thread.
  WorkerPool(unsigned workers, std::size_t max_queue);
  /// Runs every accepted job, then joins the threads.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues `job`; false (and `job` is dropped) when the pool is full.
  bool TrySubmit(std::function<void()> job);
  /// Runs `job` on the calling thread, in a free slot, when one is free and
  /// nothing waits in the queue (inline work never overtakes queued work);
  /// false, without running it, otherwise.
  bool TryRunInline(const std::function<void()>& job);
  /// Jobs accepted and not yet finished.
  std::size_t pending() const;
  unsigned workers() const { return static_cast<unsigned>(threads_.size()); }
  std::size_t max_queue() const { return max_queue_; }

 private:
  void Loop(std::stop_token stop);

  const std::size_t max_queue_;
  mutable std::mutex mu_;
  std::condition_variable_any cv_;
  std::deque<std::function<void()>> queue_;
  std::size_t pending_ = 0;  ///< accepted, not finished (queued + running)
  std::size_t running_ = 0;  ///< running, on pool threads or inline; at most threads_.size()
  std::vector<std::jthread> threads_;
};

/// When the solver must stop so that its BUDGET_EXHAUSTED answer reaches a
/// client whose deadline is `deadline`: a margin before it of 10 % of the time
/// left at `now`, at most `max_margin` (ServerConfig::answer_margin; room for the last expansion and for
/// building, serialising and sending the policy; short deadlines keep 90 % for
/// planning). A deadline already passed is returned unchanged.
std::chrono::steady_clock::time_point SolverDeadline(
    std::chrono::steady_clock::time_point now, std::chrono::steady_clock::time_point deadline,
    std::chrono::steady_clock::duration max_margin);

/// What the watcher knows of one in-flight call.
struct WatchedCall {
  explicit WatchedCall(grpc::CallbackServerContext* context) : context(context) {}
  grpc::CallbackServerContext* context;  ///< valid while the call is watched
  std::atomic<bool> cancel{false};       ///< the solver's cancel flag
};

/// Polls every watched call's `IsCancelled()` (safe with the callback API)
/// every `interval` and sets its cancel flag; sleeps when nothing is watched.
class CancelWatcher {
 public:
  explicit CancelWatcher(std::chrono::milliseconds interval);
  ~CancelWatcher();
  CancelWatcher(const CancelWatcher&) = delete;
  CancelWatcher& operator=(const CancelWatcher&) = delete;

  void Add(std::shared_ptr<WatchedCall> call);
  /// After Remove returns the watcher no longer touches `call->context`, so
  /// the call may be finished.
  void Remove(const WatchedCall* call);

 private:
  void Loop(std::stop_token stop);

  const std::chrono::milliseconds interval_;
  std::mutex mu_;
  std::condition_variable_any cv_;
  std::vector<std::shared_ptr<WatchedCall>> calls_;
  std::jthread thread_;
};

}  // namespace gkplan::server
