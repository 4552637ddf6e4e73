// SPDX-License-Identifier: Apache-2.0
#include "server/executor.h"

#include <algorithm>

namespace gkplan::server {

WorkerPool::WorkerPool(unsigned workers, std::size_t max_queue) : max_queue_(max_queue) {
  threads_.reserve(std::max(1u, workers));
  for (unsigned i = 0; i < std::max(1u, workers); ++i) {
    threads_.emplace_back([this](std::stop_token stop) { Loop(stop); });
  }
}

WorkerPool::~WorkerPool() {
  for (auto& thread : threads_) thread.request_stop();
  cv_.notify_all();
  threads_.clear();
}

bool WorkerPool::TrySubmit(std::function<void()> job) {
  {
    std::lock_guard lock(mu_);
    if (pending_ >= threads_.size() + max_queue_) return false;
    ++pending_;
    queue_.push_back(std::move(job));
  }
  cv_.notify_one();
  return true;
}

std::size_t WorkerPool::pending() const {
  std::lock_guard lock(mu_);
  return pending_;
}

bool WorkerPool::TryRunInline(const std::function<void()>& job) {
  {
    std::lock_guard lock(mu_);
    if (!queue_.empty() || running_ >= threads_.size() || pending_ >= threads_.size() + max_queue_) return false;
    ++pending_;
    ++running_;
  }
  job();
  bool queued = false;
  {
    std::lock_guard lock(mu_);
    --pending_;
    --running_;
    queued = !queue_.empty();
  }
  // A job queued meanwhile may have found every slot taken: it can start now.
  if (queued) cv_.notify_one();
  return true;
}

void WorkerPool::Loop(std::stop_token stop) {
  const auto ready = [this] { return !queue_.empty() && running_ < threads_.size(); };
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mu_);
      if (!cv_.wait(lock, stop, ready)) {
        // Stopping: every accepted job still runs, once a slot is free.
        cv_.wait(lock, [&] { return ready() || queue_.empty(); });
        if (queue_.empty()) return;
      }
      job = std::move(queue_.front());
      queue_.pop_front();
      ++running_;
    }
    job();
    std::lock_guard lock(mu_);
    --pending_;
    --running_;
    // Stopping: a thread waiting for a slot, or for the queue to drain, looks again.
    if (stop.stop_requested()) cv_.notify_all();
  }
}

std::chrono::steady_clock::time_point SolverDeadline(std::chrono::steady_clock::time_point now,
                                                     std::chrono::steady_clock::time_point deadline,
                                                     std::chrono::steady_clock::duration max_margin) {
  if (deadline <= now) return deadline;
  return deadline - std::min<std::chrono::steady_clock::duration>((deadline - now) / 10, max_margin);
}

CancelWatcher::CancelWatcher(std::chrono::milliseconds interval)
    : interval_(interval), thread_([this](std::stop_token stop) { Loop(stop); }) {}

CancelWatcher::~CancelWatcher() {
  thread_.request_stop();
  cv_.notify_all();
}

void CancelWatcher::Add(std::shared_ptr<WatchedCall> call) {
  {
    std::lock_guard lock(mu_);
    calls_.push_back(std::move(call));
  }
  cv_.notify_one();
}

void CancelWatcher::Remove(const WatchedCall* call) {
  std::lock_guard lock(mu_);
  std::erase_if(calls_, [call](const auto& watched) { return watched.get() == call; });
}

void CancelWatcher::Loop(std::stop_token stop) {
  std::unique_lock lock(mu_);
  while (!stop.stop_requested()) {
    if (!cv_.wait(lock, stop, [this] { return !calls_.empty(); })) return;
    for (const auto& call : calls_) {
      if (!call->cancel.load(std::memory_order_relaxed) && call->context->IsCancelled()) {
        call->cancel.store(true, std::memory_order_relaxed);
      }
    }
    // Sleeps with the lock released; Add and Remove go ahead meanwhile.
    cv_.wait_for(lock, stop, interval_, [] { return false; });
  }
}

}  // namespace gkplan::server
