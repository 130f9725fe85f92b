// The process-wide stop token and the per-point wall-clock cap (docs/CONTRACTS.md "Stopping").
//
// A run that gets SIGINT/SIGTERM must stop within about a second even when one point takes
// minutes. The signal handler calls RequestStop (an atomic store, async-signal-safe); every
// long loop polls `Poll()` between its steps and, when it answers other than kOk, ends with
// that outcome as its status:
//  - the hybrid engine every kPollSteps accepted steps (hybrid/engine.hpp, sensitivity.hpp);
//  - the closed-loop runner and the foothold analysis between steps, the robustness
//    bracketing between trials, the NLopt objectives (forced_stop), IPOPT's intermediate
//    callback.
// What a cut computation returned is never stored: the point evaluator (jobs/point_eval.cpp)
// answers kCancelled for a point that saw the stop (the sweep drops it, so it stays pending
// and a resume recomputes it) and kWallTimeLimit, fields NaN, for a point its own deadline
// cut.
//
// The deadline is per thread: a point runs on one worker thread from start to end (no
// analysis spawns nested tasks), so a thread-local deadline is the point's.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

#include "common/status.hpp"

namespace hopstab::cancel {

// The engine polls every this many accepted steps (a Dormand-Prince step of the models here
// takes 0.1-10 us, so the stop is seen within milliseconds; a poll costs one relaxed load,
// plus one steady_clock read when a deadline is set).
inline constexpr int kPollSteps = 1024;

namespace detail {
inline std::atomic<int> g_stop{0};  // the signal number that asked to stop, 0 = none
static_assert(std::atomic<int>::is_always_lock_free, "RequestStop must be async-signal-safe");
using Clock = std::chrono::steady_clock;
inline thread_local Clock::rep t_deadline = std::numeric_limits<Clock::rep>::max();
inline thread_local bool t_deadline_hit = false;  // a Poll on this thread saw the deadline
inline thread_local bool t_stop_seen = false;     // a Poll on this thread saw the stop
}  // namespace detail

// Asks every running computation to stop (async-signal-safe). `why` is the signal number (or
// any non-zero value); the first request is kept.
inline void RequestStop(int why) {
  int none = 0;
  detail::g_stop.compare_exchange_strong(none, why == 0 ? -1 : why);
}
inline bool StopRequested() { return detail::g_stop.load(std::memory_order_relaxed) != 0; }
// The signal that asked to stop (0 = none).
inline int StopSignal() { return detail::g_stop.load(); }
// Tests only: forget a stop request.
inline void ClearStopForTest() { detail::g_stop.store(0); }

// What a long loop checks between steps: kOk to go on, kCancelled when a stop was requested,
// kWallTimeLimit when this thread's point deadline has passed.
inline Outcome Poll() {
  if (StopRequested()) {
    detail::t_stop_seen = true;
    return Outcome::kCancelled;
  }
  if (detail::t_deadline != std::numeric_limits<detail::Clock::rep>::max() &&
      detail::Clock::now().time_since_epoch().count() >= detail::t_deadline) {
    detail::t_deadline_hit = true;
    return Outcome::kWallTimeLimit;
  }
  return Outcome::kOk;
}

// The wall-clock budget of one point on this thread, from construction to destruction
// (`seconds` = inf: none). Not nestable.
class PointDeadline {
 public:
  explicit PointDeadline(double seconds) {
    detail::t_deadline_hit = false;
    detail::t_stop_seen = false;
    if (std::isfinite(seconds)) {
      const auto d = std::chrono::duration_cast<detail::Clock::duration>(
          std::chrono::duration<double>(std::max(0.0, seconds)));
      detail::t_deadline = (detail::Clock::now() + d).time_since_epoch().count();
    }
  }
  ~PointDeadline() { detail::t_deadline = std::numeric_limits<detail::Clock::rep>::max(); }
  PointDeadline(const PointDeadline&) = delete;
  PointDeadline& operator=(const PointDeadline&) = delete;
  // Did a Poll during this point see the deadline (so some result was cut short)?
  bool Hit() const { return detail::t_deadline_hit; }
  // Did a Poll during this point see the stop request?
  bool StopSeen() const { return detail::t_stop_seen; }
};

}  // namespace hopstab::cancel
