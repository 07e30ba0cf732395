// The job runner (private to the controller): where a job runs and when its
// result takes effect. A job is a function of a snapshot (In) into a result
// (Out); both carry t_effect, the controller time the result is computed
// for, and Out carries compute, the wall time its computation took.
//
//   immediate: computed inside the tick that starts it, taken up at once
//              (Timing::instant, and a gait source that answers at once);
//   lockstep:  computed inside the tick that starts it, taken up at its
//              t_effect (or, measured, at the later of t_effect and the
//              start plus the computation's wall time);
//   threaded:  computed on its own thread (detail::Worker); a finished
//              result is collected by a later tick and taken up at its
//              t_effect, or at once if that has passed (it came late).
//
// One result at a time: a runner that is computing, or holds a result not
// taken up yet, is busy and starts nothing.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>
#include <stop_token>

#include "worker.hpp"

namespace legged::detail {

enum class RunMode { immediate, lockstep, threaded };

// The thread of a threaded runner.
struct JobThread {
  int cpu = -1;                          // pinned to this CPU (-1: none)
  int priority = 0;                      // SCHED_FIFO priority (0: the default scheduler)
  std::chrono::microseconds poll{1000};  // how often an idle thread looks for an input
};

template <class In, class Out>
class JobRunner {
 public:
  using Compute = std::function<void(const In&, Out&, std::stop_token)>;
  static constexpr double eps = 1e-6;  // s: instants closer than this are the same tick

  JobRunner(RunMode mode, bool measured, Compute compute, const JobThread& thread = {})
      : mode_(mode), measured_(measured), compute_(std::move(compute)) {
    if (mode_ == RunMode::threaded) worker_.emplace(compute_, thread.cpu, thread.poll, thread.priority);
  }
  ~JobRunner() { stop(); }
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  [[nodiscard]] RunMode mode() const noexcept { return mode_; }
  // Computing, or holding a result not taken up yet.
  [[nodiscard]] bool busy() const noexcept { return running_ || waiting_; }
  // A result waits for its instant.
  [[nodiscard]] bool waiting() const noexcept { return waiting_; }
  // The result waiting, or the last one taken up (its storage is reused).
  [[nodiscard]] Out& result() noexcept { return out_; }
  [[nodiscard]] const Out& result() const noexcept { return out_; }
  // A result waits and its instant has come (at tick time t).
  [[nodiscard]] bool due(double t) const noexcept { return waiting_ && t + eps >= take_at_; }

  // Starts the job on `in` at tick time t. Inline modes compute now. False:
  // the thread did not take it (busy): nothing started.
  bool start(const In& in, double t) {
    if (busy()) return false;
    if (worker_) {
      if (!worker_->try_post(in)) return false;
      running_ = true;
      return true;
    }
    compute_(in, out_, std::stop_token{});
    waiting_ = true;
    take_at_ = mode_ == RunMode::immediate ? t : measured_ ? std::max(in.t_effect, t + out_.compute) : in.t_effect;
    return true;
  }

  // Threaded: a finished result into the slot, to be taken up at its
  // t_effect or now if that has passed. True when one came. Never waits.
  bool collect(double t) {
    if (!worker_ || !running_ || !worker_->try_take(out_)) return false;
    running_ = false;
    waiting_ = true;
    take_at_ = std::max(out_.t_effect, t);
    return true;
  }

  // The waiting result is taken up (result() keeps it until the next).
  void taken() noexcept { waiting_ = false; }

  // Asks a computation in progress to stop, and joins the thread.
  void stop() { worker_.reset(); }

 private:
  RunMode mode_;
  bool measured_;
  Compute compute_;
  Out out_;
  bool running_ = false;  // threaded: posted, its result not collected yet
  bool waiting_ = false;
  double take_at_ = 0;
  std::optional<Worker<In, Out>> worker_;  // last: it calls compute_
};

}  // namespace legged::detail
