/// @file
/// The MCTS gait planner: mcts::Search over contact sequences on the tree
/// grid, every rollout a random feasible completion scored with the MPC plus
/// R_c per leg in the air (the paper's node episode cost), with the paper's
/// Table I defaults; and the exhaustive enumeration that gives the true
/// discrete optimum on short horizons.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <stop_token>
#include <vector>

#include <mcts/options.hpp>

#include "legged/model/contact.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"
#include "legged/mpc/condensed_problem.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/mpc/mpc_solvers.hpp"
#include "legged/mpc/reference.hpp"

namespace legged {

/// The longest horizon a plan may have (PlannerSettings::horizon), in tree steps.
inline constexpr int max_horizon = 10;

/// The gait planner's settings, with the paper's Table I defaults where it gives them.
struct PlannerSettings {
  int horizon = 6;  ///< tree steps (paper: 6)
  /// s per tree step; the rollouts' MPC grid is horizon x dt. 0: the robot's
  /// (RobotModel::gait_timing(): 0.1 for the paper's robot, Table I).
  double dt = 0;
  /// s; 0: the robot's in tree steps (with dt 0 too, the robot's: 0.2 for the
  /// paper's robot, Table I; with dt set, 2 steps of it for the paper's robot).
  double min_swing_time = 0;
  /// R_c, per leg in the air per step (the paper gives no value; ours, see
  /// docs/design-notes.md, "The contact cost R_c"; 30 before the velocity
  /// weights were made 1e3 both ways).
  double contact_cost = 10.0;
  MpcProblemSettings mpc;                              ///< the rollouts' MPC problem (weights, linearisation)
  MpcSolverSettings mpc_solver = ActiveSetSettings{};  ///< the rollouts' MPC solver
  /// The paper's search: c = 1.5 and n_sim = 9 as Table I; c scales with the
  /// spread of the costs seen (mcts::Options::normalize_exploration): the
  /// paper's raw c = 1.5 against costs of hundreds is greedy (measured: at
  /// 0 m/s it never found standing still, J 213 instead of 0).
  mcts::Options search{
      .exploration = 1.5, .rollouts_per_node = 9, .seed = 0, .threads = 1, .normalize_exploration = true};
  /// 20 expansions, and the paper's stop when selection reaches the horizon:
  /// on plan_bench's 50 cases at the paper's horizon (6) the same plans as 50
  /// (mean cost ratio 0.99994, none worse) with 384 MPC solves a plan
  /// instead of 623; in the closed loop at 0.5 m/s, where the tree is
  /// widest, 80-90 ms a plan instead of 160-240 (docs/design-notes.md,
  /// "Planner").
  mcts::Budget budget{.max_iterations = 20, .stop_at_full_depth = true};
  /// Rollouts of one expansion at most (mcts::Options::rollouts_per_expansion,
  /// which stays 0 here: this field sets it): a node opening k children gives
  /// each max(1, min(n_sim, this / k)). 0: from the robot, n_sim x 16 for up
  /// to 4 legs (never binds: 2^4 modes) and 16 for more (about one rollout a
  /// child: a hexapod's nodes open up to 57 children). Measured on plan_bench
  /// (20 hexapod cases, horizon 6): 16 costs +0.35 % on average against the
  /// uncapped search (worst +1.6 %) with 299 instead of 1,379 MPC solves a
  /// plan; on the quadruped 16 would cost +14 % on one case of 50, so the
  /// quadruped keeps Table I's search. Negative: no cap.
  int rollouts_per_expansion = 0;
  /// New children per expansion at most (mcts::ExpandBatch: a wide node is
  /// opened over several expansions, the modes that change the fewest legs
  /// first, then those with the most legs down). 0: from the robot, all at
  /// once up to 4 legs (the paper's rule) and 6 beyond; negative: all at
  /// once. Measured on the hexapod with the cap above (plan_bench, 2 x 20
  /// cases against the uncapped search): all at once +0.35 / +0.87 % on
  /// average, 6 +0.12 / +0.80 %, with 250 instead of 300 solves a plan; in the
  /// closed loop at 0.5 m/s 246 instead of 515 (docs/results.md, "The
  /// hexapod"; the 515: docs/history.md, 2026-12-17).
  int expansion_batch = 0;
  bool cache = true;  ///< remember the cost of every full sequence solved in a plan
  /// Keep the subtree under the step just executed for the next plan (its
  /// statistics, from the previous state, act as a prior), when the measured
  /// contact mode is the one that plan's first step commanded.
  bool reuse_tree = true;
  /// Reuse only while the robot moves as planned: when >= 0, the tree is
  /// dropped if the measured CoM velocity differs by more than this (m/s)
  /// from the one the last plan's MPC predicted for now (a push, a slip).
  /// Negative: off (reuse whenever the contact mode matches). 0: the
  /// robot's GaitTiming::surprise_velocity (0.2 m/s for the paper's robot).
  /// Measured on the quadruped (docs/design-notes.md, "Planner"): at 1.5 m/s
  /// under three 50 N pushes reuse 32 of 60 runs fell, a fresh tree every
  /// plan 7 of 60; with 0.2 m/s at 0.5 m/s under 150 N pushes 72 of 100
  /// instead of 93, and no fall on the omnidirectional grid (7 of 180 with
  /// reuse always).
  double reuse_max_velocity_error = 0.0;
  /// The plan returned: the cheapest full sequence any rollout evaluated
  /// (true: mcts::Result::best_evaluated), or the tree's recommended path
  /// (false: the paper's answer). Rollouts are deterministic MPC solves, so
  /// the cheapest one seen is a real, feasible, exactly-costed sequence; the
  /// tree path's mean cost is diluted by the exploration below it.
  bool answer_best_evaluated = true;
  double failed_solve_cost = 1e7;  ///< J of a sequence whose MPC failed (it must lose, not crash)
  /// Leg reach: a stance foot must stay within this horizontal distance (m)
  /// of its hip, at the end of every step (hips from the reference pose; a
  /// foot that lands goes to its reference foothold). The rigid-body model
  /// knows no leg workspace: without this the planner kept feet in stance
  /// 0.6 m behind their hips at 1 m/s (for the contact reward), and the robot
  /// fell. 0: 0.8 x the horizontal reach at the nominal height,
  /// sqrt((l1 + l2)^2 - (h - r)^2) (0.26 m for examples/config/quadruped.ini);
  /// negative: no reach rule (the paper's planner).
  double max_reach = 0.0;
  /// Added to J for each step a stance foot stays beyond max_reach (per leg).
  /// The reach rule gives way where it would leave fewer legs down than the
  /// support rule asks (the minimum swing holding the others up); a sequence
  /// that runs into that corner is then scored, so that the search lifts the
  /// lagging leg earlier instead (the tripod under a changing command fell
  /// in 22 of 60 runs without it, 3 with it: docs/design-notes.md,
  /// "Planner"). 0: no penalty.
  double reach_cost = 1e3;
  /// Support: at least this many legs in stance at every step. 0: 2 for
  /// robots of 3 or more legs, 1 for a biped; negative: no rule (the
  /// paper's planner, which allows flight). The rigid-body MPC rates a body
  /// on one leg as merely expensive; our whole-body controller cannot hold it
  /// (measured: on one leg at 1 m/s the foot lost contact under the 250 N the
  /// MPC asked for, and the robot fell within 0.2 s).
  int min_stance_legs = 0;

  /// Throws SettingsError naming the field.
  void validate() const;
  /// These settings with what is "from the robot" (dt, min_swing_time: 0)
  /// set from `robot` (the planner and the exact baselines plan on these),
  /// the tree step on the control MPC's grid of `grid` s.
  [[nodiscard]] PlannerSettings for_robot(const RobotModel& robot, double grid = GaitTiming::mpc_grid) const;
  /// The cap on one expansion's rollouts for `robot` (see rollouts_per_expansion; 0: none).
  [[nodiscard]] std::size_t expansion_rollouts(const RobotModel& robot) const;
  /// The new children of one expansion at most for `robot` (0: all).
  [[nodiscard]] std::size_t expansion_children(const RobotModel& robot) const noexcept {
    if (expansion_batch != 0) return expansion_batch > 0 ? static_cast<std::size_t>(expansion_batch) : 0;
    return robot.leg_count() <= 4 ? 0 : 6;
  }
  /// The rollouts' MPC: horizon steps of dt (of for_robot()'s settings: dt 0 has no grid).
  [[nodiscard]] MpcSettings mpc_settings() const { return {horizon, dt, mpc, mpc_solver}; }
  /// The paper's planner as written: raw c = 1.5, the tree path as the answer.
  void use_paper_search() {
    search.normalize_exploration = false;
    answer_best_evaluated = false;
  }
};

/// What a plan cost: the search's work and the MPC solves behind it.
struct PlanStats {
  std::uint64_t iterations = 0;      ///< search iterations (mcts::Result::iterations)
  std::uint64_t rollouts = 0;        ///< rollouts (mcts::Result::evaluations)
  std::uint64_t mpc_solves = 0;      ///< MPC solves (a cache hit is not one)
  std::uint64_t cache_hits = 0;      ///< sequences whose cost came from the cache
  std::uint64_t failed_solves = 0;   ///< MPC solves that failed (each scored PlannerSettings::failed_solve_cost)
  double tree_path_cost = 0;         ///< J of the tree's recommended path (the paper's answer)
  bool reused_tree = false;          ///< the search went on from the previous plan's subtree
  std::chrono::nanoseconds time{0};  ///< wall-clock time of the plan
  mcts::StopReason stop = mcts::StopReason::not_run;  ///< why the search stopped
};

/// A plan: the contact schedule, its cost and what it took.
struct Plan {
  ContactSchedule schedule;  ///< on the tree grid, `horizon` modes
  double cost = 0;           ///< J of the schedule
  PlanStats stats;           ///< what the plan took
};

/// Limits on one plan beyond PlannerSettings::budget: a wall-clock deadline
/// (the search stops there, anytime: at most one expansion late) and a stop
/// request (the plan ends at once, with the best sequence found so far).
struct PlanLimits {
  /// The search stops at this instant (max: no deadline).
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  std::stop_token stop{};  ///< a stop requested ends the plan at once
};

/// The MCTS gait planner (see gait_planner.hpp).
class GaitPlanner {
 public:
  /// Throws SettingsError for settings it cannot use.
  GaitPlanner(const RobotModel& robot, const PlannerSettings& settings);
  ~GaitPlanner();
  /// Takes over a planner.
  GaitPlanner(GaitPlanner&&) noexcept;
  /// Takes over a planner.
  GaitPlanner& operator=(GaitPlanner&&) noexcept;

  /// Plan from the measured state and contact clock for the command, scoring
  /// each sequence against the references `reference` makes (the ones the
  /// MPC that executes the plan will track).
  Plan plan(const BodyState& state, const SwingClock& clock, const VelocityCommand& command,
            const ReferenceSettings& reference = {});
  /// The same into `out`, reusing its storage: once the planner's tables and
  /// `out` have grown to a plan's size, a plan allocates nothing.
  void plan_into(const BodyState& state, const SwingClock& clock, const VelocityCommand& command,
                 const ReferenceSettings& reference, Plan& out, const PlanLimits& limits = {});

  /// The settings plans are made on (for_robot()'s, validated).
  [[nodiscard]] const PlannerSettings& settings() const noexcept;
  /// The cost J of any full sequence from the last plan's state (same MPC).
  double evaluate(const std::vector<ContactMode>& sequence);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The true discrete optimum: every feasible sequence of the planner's horizon
/// from `clock`, each solved with the same MPC and cost. Exponential: for
/// short horizons (a quadruped has up to 16^horizon sequences).
struct EnumerationResult {
  std::vector<ContactMode> best;     ///< the cheapest sequence
  double cost = 0;                   ///< its J
  std::uint64_t sequences = 0;       ///< sequences solved
  std::chrono::nanoseconds time{0};  ///< wall-clock time of the enumeration
};
/// Solves every feasible sequence of the horizon from `state` and `clock` and returns the cheapest.
EnumerationResult enumerate_optimum(const RobotModel& robot, const PlannerSettings& settings, const BodyState& state,
                                    const SwingClock& clock, const VelocityCommand& command,
                                    const ReferenceSettings& reference = {});

}  // namespace legged
