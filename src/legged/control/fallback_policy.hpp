// The fallback policy (private to the controller): what the robot does when
// an MPC solve fails. It keeps the last good solution; a failed solve is
// bridged with that solution's step for the present instant, up to
// max_failures failures in a row; past that (or with none to bridge with)
// the robot enters a safe stance for safe_stance_time seconds: every leg
// down, the balance law holding the body, no plans taken. Each decision is
// written into a ControllerEvent (an enum and a fixed buffer: a failing
// tick allocates nothing).
#pragma once

#include <cstddef>
#include <string_view>

#include "legged/control/controller_event.hpp"
#include "legged/model/contact.hpp"
#include "legged/mpc/mpc_solution.hpp"

namespace legged::detail {

struct AppliedInputs;  // jobs.hpp

// Why a solve is unusable.
struct MpcFailure {
  EventCause cause = EventCause::mpc_failed;  // mpc_failed, mpc_threw or no_solution
  MpcStatus status = MpcStatus::solver_failed;
  std::string_view detail;  // the solver's message or the job's exception
};

class FallbackPolicy {
 public:
  static constexpr double eps = 1e-6;  // s
  enum class Action {
    bridge,       // follow the last good solution's step for now
    safe_stance,  // stand on every leg, the balance law holding the body
  };

  FallbackPolicy(int max_failures, double safe_stance_time)
      : max_failures_(max_failures), safe_stance_time_(safe_stance_time) {}

  // A usable solution, computed for `effect`, was taken up.
  void succeeded(const MpcSolution& solution, double effect);
  // A solve failed at controller time t.
  Action failed(double t, const MpcFailure& why, ControllerEvent& event);
  // Enters the safe stance at t (no-op, false, when already in it).
  bool enter_safe_stance(double t, const MpcFailure& why, ControllerEvent& event);
  // Leaves the safe stance once its time is over: true when it left at t.
  bool leave_if_over(double t, ControllerEvent& event);

  [[nodiscard]] bool safe_stance() const noexcept { return safe_; }
  [[nodiscard]] double safe_until() const noexcept { return safe_until_; }
  [[nodiscard]] int failures_in_a_row() const noexcept { return failures_; }
  [[nodiscard]] bool has_good() const noexcept { return have_good_; }
  [[nodiscard]] const MpcSolution& good() const noexcept { return good_; }
  [[nodiscard]] double good_effect() const noexcept { return good_effect_; }
  // The last good solution's step that covers t (on its grid of dt: the
  // step k with effect + k dt <= t < effect + (k + 1) dt, to 1 us), or -1
  // without one; a value >= its size is past its horizon. The one rule for
  // "which step covers an instant" (good_index and applied() use it).
  [[nodiscard]] double good_step(double t, double dt) const;
  // good_step(t, dt) within the solution's steps (its first before it, its
  // last past it). Needs has_good() and a solution with steps.
  [[nodiscard]] std::size_t good_index(double t, double dt) const;
  // What the jobs' predictions apply over [from, to): the last good
  // solution's steps there, and only those (the snapshot crosses to another
  // core, and every cache line of it costs the tick); `a.valid` false
  // without a good solution.
  void applied(double from, double to, double dt, AppliedInputs& a) const;
  // A leg in the air carries nothing; the stance legs share `weight`
  // equally where nothing else covers them (a zero force).
  static void share_weight(const ContactMode& mode, int legs, double weight, Feet& forces);

 private:
  int max_failures_;
  double safe_stance_time_;
  MpcSolution good_;
  double good_effect_ = 0;
  bool have_good_ = false;
  int failures_ = 0;
  bool safe_ = false;
  double safe_until_ = 0;
};

}  // namespace legged::detail
