/// @file
/// legged::Mpc: the paper's single-rigid-body MPC on one time grid, a thin
/// facade over the condensed problem (legged/mpc/condensed_problem.hpp) and
/// the solver chosen in MpcSettings::solver (legged/mpc/mpc_solvers.hpp): the
/// exact active-set QP by default, or Ceres. One type serves the gait
/// planner's rollout grid (6 x 0.1 s) and the controller's (20 x 0.02 s).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"
#include "legged/mpc/condensed_problem.hpp"
#include "legged/mpc/mpc_solution.hpp"
#include "legged/mpc/mpc_solvers.hpp"
#include "legged/mpc/reference.hpp"

namespace legged {

/// The MPC's grid (steps of dt), its problem and its solver.
struct MpcSettings {
  int steps = 20;                                  ///< horizon length N
  double dt = 0.02;                                ///< s
  MpcProblemSettings problem;                      ///< what the problem is (weights, limits, linearisation)
  MpcSolverSettings solver = ActiveSetSettings{};  ///< the solver and its settings (the exact QP by default)

  void validate() const;                       ///< throws SettingsError naming the field
  static MpcSettings control() { return {}; }  ///< 20 x 0.02 s
  /// 6 x 0.1 s (the tree grid).
  static MpcSettings rollout() {
    MpcSettings s;
    s.steps = 6;
    s.dt = 0.1;
    return s;
  }
};

/// The paper's MPC (see mpc.hpp): solves one horizon from a state for a contact sequence and a reference.
class Mpc {
 public:
  /// Throws SettingsError for settings it cannot use.
  Mpc(const RobotModel& robot, const MpcSettings& settings);
  ~Mpc();
  Mpc(const Mpc&) = delete;
  Mpc& operator=(const Mpc&) = delete;
  /// Takes over an MPC.
  Mpc(Mpc&&) noexcept;
  /// Takes over an MPC.
  Mpc& operator=(Mpc&&) noexcept;

  /// Solve from `x0` over `modes` (settings().steps of them; mode k holds
  /// over [t_k, t_k+1)) tracking `reference` (steps + 1 entries). `warm` seeds
  /// a solver that takes a start (Ceres); the QP ignores it. Never throws
  /// for bad numbers: they come back as a status. Allocates nothing once warm.
  void solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
             const WarmStart& warm, MpcSolution& out);
  /// The same solve answering only status, message, cost, iterations and
  /// solve_time (states, inputs and modes come back empty, whatever the
  /// status): what a search
  /// that scores sequences needs, without the prediction's states (their
  /// rotations) and inputs. The gait planner's rollouts.
  void solve_cost(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                  const WarmStart& warm, MpcSolution& out);
  /// The same as solve(), returning a new solution.
  MpcSolution solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                    const WarmStart& warm = {});

  /// The settings, as validated.
  [[nodiscard]] const MpcSettings& settings() const noexcept;
  /// The robot the MPC is for.
  [[nodiscard]] const RobotModel& robot() const noexcept;
  /// The problem of the last solve (its quadratic, its constraint rows).
  [[nodiscard]] const CondensedProblem& problem() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace legged
