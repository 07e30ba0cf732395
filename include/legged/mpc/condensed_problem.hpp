/// @file
/// The MPC of the paper as one problem value, whatever solves it: the
/// single rigid body linearised about the reference step by step
/// (legged/model/dynamics.hpp), condensed (single shooting: the states are an
/// affine function of the inputs), so that the cost is a convex quadratic in
/// the inputs the contact sequence lets vary (stance forces, swing foot
/// velocities), in square-root form
///
/// @code
///   J(u) = ||U u + q||^2 + constant,   U upper triangular (H = U^T U),
/// @endcode
///
/// with the friction pyramid, the normal force limit and the foot speed box
/// as linear rows c^T u >= b. Over more than 7 steps u holds the last
/// step's inputs first (block() says where each is): in that order U is what
/// a Riccati recursion over the horizon gives, step by step, instead of H's
/// O(N^2) sums and O(N^3) factorisation; shorter horizons, where those cost
/// less, are condensed densely in time order (docs/design-notes.md, "MPC:
/// the solvers and their speed"). The exact QP and Ceres backends of legged::Mpc
/// solve it; the MIQP baseline (bench/miqp) builds its objective from it with
/// every input active (ActiveInputs::all), so the baselines and the MPC cannot
/// drift apart. See docs/design-notes.md, "MPC: the formulation" and "MPC:
/// the solvers and their speed".
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/model/dynamics.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/state.hpp"
#include "legged/mpc/active_set_qp.hpp"
#include "legged/mpc/mpc_solution.hpp"
#include "legged/mpc/reference.hpp"

namespace legged {

/// Diagonal weights of the squared errors (Table I of the paper, but the
/// velocity's: see `velocity`).
struct MpcWeights {
  Vec3 position{1e3, 1e3, 3e4};  ///< CoM position error, x, y, z
  /// CoM velocity error, x, y, z (world axes). The paper's (1e2, 1e1, 1e1)
  /// weighs the world's x ten times its y: right for a robot walking along
  /// x, but the planner then rates a gait that sways the body sideways (a
  /// pace, 0.05-0.11 m/s RMS lateral) as nearly free, and a robot that has
  /// turned 90 degrees tracks its forward speed with the weight of 10. 1e3
  /// both ways is the same at every heading and, with R_c 10, brings the
  /// tick-by-tick velocity error of MCTS gaits to the trot's: no worse in 21
  /// of the 24 cells of the model-error grid, within 0.003 m/s in the other
  /// three (docs/design-notes.md, "The velocity weights"; docs/results.md,
  /// "Model error").
  Vec3 velocity{1e3, 1e3, 1e1};
  Vec3 orientation{2e3, 2e3, 3e3};          ///< orientation error (xi), x, y, z
  Vec3 angular_velocity{1e1, 1e1, 1e1};     ///< angular velocity error (body frame), x, y, z
  Vec3 foot{1e3, 1e3, 0.0};                 ///< foot position error against its reference, x, y (z is not weighed)
  Vec3 force{1e-3, 1e-3, 1e-3};             ///< ground reaction force error, x, y, z (against 0, 0, mg / N_leg)
  Eigen::Vector2d foot_velocity{1e1, 1e1};  ///< swing foot velocity error against its reference, x, y
};

/// How each step is linearised. per_mode (default): about the reference pose
/// with the weight shared among that step's stance legs and swing feet at
/// their footholds. fixed: the same operating point whatever the contacts
/// (every foot at its foothold reference bearing mg / N_leg, every foot's
/// velocity an input): the dynamics no longer depend on the contact mode,
/// which is what a MIQP over the contacts needs; the exact baselines
/// (enumeration and the Bonmin MIQP) agree on it.
enum class Linearization { per_mode, fixed };

/// What the problem is, apart from its grid (steps, dt) and its solver.
struct MpcProblemSettings {
  MpcWeights weights;                                     ///< the weights of the squared errors
  double max_foot_speed = 5;                              ///< m/s, bound on a swing foot's horizontal speed
  Linearization linearization = Linearization::per_mode;  ///< how each step is linearised
  /// The friction pyramid is |f_x|, |f_y| <= friction_fraction x mu x f_z
  /// (mu: RobotModel::friction). 1/sqrt(2), the default, inscribes it in the
  /// Coulomb cone |f_t| <= mu f_z, so that no force it allows slips, whatever
  /// its direction; 1 is the paper's pyramid, whose corners pass the cone by
  /// sqrt(2). Measured (docs/design-notes.md, "MPC: the formulation"): on the
  /// hardest omnidirectional command a stance foot slid at the pyramid's
  /// corner and the robot fell.
  double friction_fraction = 0.70710678118654752;

  void validate() const;  ///< throws SettingsError
};

/// Which inputs vary. by_contact: the MPC's problem, stance forces and swing
/// foot velocities (the others are held at zero). all: every force and every
/// foot velocity, whatever the contacts (needs Linearization::fixed): the
/// problem a MIQP couples to its contact binaries.
enum class ActiveInputs { by_contact, all };

/// Step k, leg i's place in u: the first of its 3 force entries and of its 2
/// foot velocity entries, -1 where that input is not active.
struct InputBlock {
  int force = -1;     ///< the first of the leg's 3 force entries in u (-1: not active)
  int velocity = -1;  ///< the first of its 2 foot velocity entries in u (-1: not active)
};

/// The MPC problem (see condensed_problem.hpp), built for one initial state, contact sequence and reference.
class CondensedProblem {
 public:
  /// A problem of `steps` steps of `dt` s for `robot`; throws SettingsError for settings it cannot use.
  CondensedProblem(const RobotModel& robot, int steps, double dt, const MpcProblemSettings& settings,
                   ActiveInputs inputs = ActiveInputs::by_contact);
  ~CondensedProblem();
  /// Takes over a problem.
  CondensedProblem(CondensedProblem&&) noexcept;
  /// Takes over a problem.
  CondensedProblem& operator=(CondensedProblem&&) noexcept;

  /// Build from `x0` over `modes` (steps() of them; mode k holds over
  /// [t_k, t_k+1)) tracking `reference` (steps() + 1 entries or more). ok, or
  /// invalid_input / solver_failed with the reason in `why`. Allocates
  /// nothing once built once.
  MpcStatus build(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                  std::string& why);

  /// Steps of the horizon (N).
  [[nodiscard]] int steps() const noexcept;
  /// Step length, s.
  [[nodiscard]] double dt() const noexcept;
  /// The robot the problem is for.
  [[nodiscard]] const RobotModel& robot() const noexcept;
  /// The problem's settings, as validated.
  [[nodiscard]] const MpcProblemSettings& settings() const noexcept;
  /// The pyramid's coefficient: friction_fraction x the robot's mu.
  [[nodiscard]] double friction() const noexcept;
  /// Which inputs vary.
  [[nodiscard]] ActiveInputs active_inputs() const noexcept;
  [[nodiscard]] const std::vector<ContactMode>& modes() const noexcept;  ///< the contact modes of the last build

  /// The last build's quadratic over its active inputs u (variables() of them).
  [[nodiscard]] int variables() const noexcept;
  [[nodiscard]] int max_variables() const noexcept;  ///< the most any build of this size has
  /// U (upper triangular, variables() square), H = U^T U. Its blocks off
  /// the diagonal are formed at the first call after a build (the
  /// unconstrained minimum does not need them); like cost(), not for
  /// concurrent calls on one problem.
  [[nodiscard]] Eigen::Block<const Eigen::MatrixXd> factor() const;
  /// Whether factor() is at hand without more work: short horizons are
  /// condensed densely, the whole factor at once; the Riccati factor's
  /// blocks off the diagonal wait for the first factor() call.
  [[nodiscard]] bool factored() const noexcept;
  /// g = U^T q: J(u) = u^T H u + 2 g^T u + ||q||^2 + constant(). Formed (with the factor) at its first call after a
  /// build; the exact QP takes q instead.
  [[nodiscard]] Eigen::VectorBlock<const Eigen::VectorXd> gradient() const;
  [[nodiscard]] Eigen::VectorBlock<const Eigen::VectorXd> residual_offset() const;  ///< q
  /// The constant of J: J(u) = ||U u + q||^2 + constant().
  [[nodiscard]] double constant() const noexcept;
  /// Rows c^T u >= b: per stance force its four pyramid faces and f_z <= f_max,
  /// per swing foot velocity its box |v_x|, |v_y| <= max_foot_speed.
  [[nodiscard]] const std::vector<QpConstraint>& constraints() const noexcept;
  /// Where step `step`'s inputs of leg `leg` are in u.
  [[nodiscard]] InputBlock block(int step, int leg) const;
  /// The reference velocity a swing foot is weighed against at step k.
  [[nodiscard]] Eigen::Vector2d foot_velocity_reference(int step) const;
  /// With ActiveInputs::all: what a foot at rest pays at step k for its
  /// velocity term, sum_a w_a v_ref,a^2 (a by-contact problem charges a
  /// stance foot nothing for it; a MIQP subtracts it per contact binary).
  [[nodiscard]] double zero_velocity_cost(int step) const;

  /// J(u), from the prediction u makes (never below 0: rounding; NaN where u or the problem is not a number). Not for
  /// concurrent calls on one problem (it uses scratch).
  [[nodiscard]] double cost(const Eigen::Ref<const Eigen::VectorXd>& u) const;
  /// u = argmin J without the constraint rows: the Riccati feedback run
  /// forwards, O(N) (the factor's blocks off the diagonal are not needed).
  void unconstrained_minimum(Eigen::Ref<Eigen::VectorXd> u) const;
  /// The solution u stands for: cost, predicted states, all inputs, modes.
  /// Leaves status, message, iterations and solve_time to the caller.
  void extract(const Eigen::Ref<const Eigen::VectorXd>& u, MpcSolution& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One step of Linearization::fixed: about step `rk` of a reference (pose,
/// turn rate, footholds) with the body orientation `rotation_op`.
void linearize_fixed(const SrbDynamics& dynamics, const StepReference& rk, const Mat3& rotation_op, double dt,
                     LinearStep& out);

}  // namespace legged
