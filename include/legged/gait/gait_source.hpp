/// @file
/// What the controller asks for a contact schedule: legged::GaitSource. The
/// fixed gaits (FixedGaitSource), the MCTS planner (MctsGaitSource) and a
/// user's own source implement it; the controller knows none of them by name.
#pragma once

#include <chrono>
#include <memory>
#include <stop_token>
#include <string>

#include "legged/gait/fixed_gait.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/state.hpp"
#include "legged/mpc/reference.hpp"

namespace legged {

/// One question: the schedule from `time` on.
struct GaitRequest {
  double time = 0;              ///< s, controller time at which the schedule starts
  BodyState state;              ///< the body at `time`
  SwingClock clock;             ///< the contact clock at `time`
  VelocityCommand command;      ///< the command being tracked
  ReferenceSettings reference;  ///< the references the executing MPC tracks
  /// When the answer is needed (wall clock; max: no deadline) and a stop
  /// request (the controller shutting down): a source that computes for long
  /// must answer by the one and return promptly on the other.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::stop_token stop{};  ///< requested when the controller shuts down
};

/// What a source says of its answer (a fixed gait: only ok).
struct GaitOutcome {
  bool ok = false;    ///< the schedule is usable
  std::string error;  ///< why, when not ok
  double cost = 0;    ///< what the source scored the schedule at (0 if it does not score)
  PlanStats stats;    ///< a planner's statistics (zero for a fixed gait)
};

/// What the controller asks for contact schedules; implement it for a gait source of your own.
class GaitSource {
 public:
  virtual ~GaitSource() = default;
  /// Seconds between questions: the controller asks at the first MPC cycle
  /// of every period (a multiple of the MPC's dt).
  [[nodiscard]] virtual double period() const = 0;
  /// Seconds every answer covers from its start (at least one period plus
  /// the MPC's horizon, so that the MPC never runs past a schedule).
  [[nodiscard]] virtual double horizon() const = 0;
  /// The schedule from request.time on into `out` (its grid out.dt, at least
  /// horizon() long), reusing its storage. A source that cannot answer says
  /// so in the outcome (or throws): the controller then follows the rest of
  /// its last schedule and reports it.
  virtual GaitOutcome plan(const GaitRequest& request, ContactSchedule& out) = 0;
  /// True for a source that answers in bounded microseconds (a function of
  /// time, like a fixed gait): the controller then asks it inside the tick,
  /// its answer taking effect at once in every timing mode, instead of
  /// running it as a job with a latency.
  [[nodiscard]] virtual bool answers_at_once() const { return false; }
};

/// A fixed gait, sampled on a grid of `dt` seconds (the MPC's, so that each
/// MPC step sees the gait's mode at its own start), asked every dt, each
/// answer covering `horizon` seconds.
class FixedGaitSource final : public GaitSource {
 public:
  /// `gait` sampled every `dt` seconds, each answer `horizon` seconds long.
  FixedGaitSource(FixedGait gait, double dt, double horizon);
  [[nodiscard]] double period() const override { return dt_; }
  [[nodiscard]] double horizon() const override { return static_cast<double>(steps_) * dt_; }
  GaitOutcome plan(const GaitRequest& request, ContactSchedule& out) override;
  [[nodiscard]] bool answers_at_once() const override { return true; }
  /// The gait it samples.
  [[nodiscard]] const FixedGait& gait() const noexcept { return gait_; }

 private:
  FixedGait gait_;
  double dt_;
  std::size_t steps_;
};

/// The MCTS gait planner, asked every tree step (PlannerSettings::dt) for a
/// plan of its horizon.
class MctsGaitSource final : public GaitSource {
 public:
  /// A planner for `robot` with `settings` (PlannerSettings::for_robot resolves its defaults).
  MctsGaitSource(const RobotModel& robot, const PlannerSettings& settings);
  [[nodiscard]] double period() const override { return planner_.settings().dt; }
  [[nodiscard]] double horizon() const override {
    return planner_.settings().dt * static_cast<double>(planner_.settings().horizon);
  }
  GaitOutcome plan(const GaitRequest& request, ContactSchedule& out) override;
  /// The planner it asks.
  [[nodiscard]] GaitPlanner& planner() noexcept { return planner_; }

 private:
  GaitPlanner planner_;
  Plan plan_;  ///< storage reused
};

}  // namespace legged
