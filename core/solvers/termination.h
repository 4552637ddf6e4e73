// SPDX-License-Identifier: Apache-2.0
// When a solve must stop (after OMPL's PlannerTerminationCondition): an
// expansion cap, a steady_clock deadline and an atomic cancel flag, combined.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>

namespace gkplan {

class Termination {
 public:
  using Clock = std::chrono::steady_clock;

  Termination() = default;
  /// Stop after `max_expansions` belief-state expansions (0 = no cap).
  Termination& WithMaxExpansions(std::uint64_t max_expansions) {
    max_expansions_ = max_expansions == 0 ? kNoCap : max_expansions;
    return *this;
  }
  Termination& WithDeadline(Clock::time_point deadline) {
    deadline_ = deadline;
    has_deadline_ = true;
    return *this;
  }
  /// `cancel` must outlive the solve; set it from any thread to stop.
  Termination& WithCancelFlag(const std::atomic<bool>* cancel) {
    cancel_ = cancel;
    return *this;
  }

  std::uint64_t max_expansions() const { return max_expansions_; }
  bool ExpansionsExhausted(std::uint64_t expansions) const { return expansions >= max_expansions_; }
  bool DeadlinePassed() const { return has_deadline_ && Clock::now() >= deadline_; }
  bool Cancelled() const { return cancel_ != nullptr && cancel_->load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint64_t kNoCap = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t max_expansions_ = kNoCap;
  Clock::time_point deadline_{};
  bool has_deadline_ = false;
  const std::atomic<bool>* cancel_ = nullptr;
};

}  // namespace gkplan
