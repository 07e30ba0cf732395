// The single-rigid-body MPC of the paper, solved as a bounded nonlinear least
// squares problem with Ceres. One type serves the gait planner's rollout grid
// (6 x 0.1 s) and the controller's grid (20 x 0.02 s).
//
// Formulation (docs/design-notes.md, "The MPC"):
//  - dynamics: the variation-based linearisation of legged/model/dynamics.hpp about
//    the reference, condensed (single shooting): states are an affine function
//    of the inputs, built once per solve;
//  - decision variables per step and leg: a stance force as f = f_z (mu a, mu b, 1)
//    with 0 <= f_z <= f_max and a, b in [-1, 1] (the friction pyramid, exact,
//    as box bounds), a swing foot's horizontal velocity; swing forces and
//    stance foot velocities are held at zero (constant parameter blocks);
//  - cost: the paper's weighted squared errors (Table I weights).
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/model/dynamics.hpp"
#include "legged/mpc/reference.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

// Diagonal weights of the squared errors (Table I of the paper).
struct MpcWeights {
  Vec3 position{1e3, 1e3, 3e4};
  Vec3 velocity{1e2, 1e1, 1e1};
  Vec3 orientation{2e3, 2e3, 3e3};
  Vec3 angular_velocity{1e1, 1e1, 1e1};
  Vec3 foot{1e3, 1e3, 0.0};
  Vec3 force{1e-3, 1e-3, 1e-3};
  Eigen::Vector2d foot_velocity{1e1, 1e1};
};

// How the friction pyramid |f_x|, |f_y| <= mu f_z, 0 <= f_z <= f_max (and the
// foot speed limit) become a problem Ceres can solve exactly:
//  box:    f = f_z (mu a, mu b, 1), v = v; with Ceres bounds on f_z, a, b, v;
//  smooth: f_z = f_max sigmoid(s), a = tanh(alpha), b = tanh(beta),
//          v = v_max tanh(w): unbounded variables, so Ceres' bounded path
//          (projected steps) is never taken; the constraints still hold
//          exactly, the boundary is approached asymptotically.
enum class FrictionParameterization { box, smooth };

// How the condensed problem is solved:
//  active_set: it is a convex QP in the direct forces (the pyramid is
//              linear): the exact optimum by a dual active-set method
//              (legged/mpc/active_set_qp.hpp); no warm start needed, none used;
//  ceres:      bounded nonlinear least squares over the friction
//              parameterisation above, warm-startable (the original solver).
enum class MpcSolver { active_set, ceres };

// How each step is linearised. per_mode (default): about the reference pose
// with the weight shared among that step's stance legs and swing feet at
// their footholds. fixed: the same operating point whatever the contacts
// (every foot at its foothold reference bearing mg / N_leg, every foot's
// velocity an input): the dynamics no longer depend on the contact mode,
// which is what a MIQP over the contacts needs; the exact baselines
// (enumeration and the Bonmin MIQP) agree on it.
enum class Linearization { per_mode, fixed };

struct MpcSettings {
  int steps = 20;             // horizon length N
  double dt = 0.02;           // s
  MpcWeights weights;
  int max_iterations = 50;    // Ceres iterations (cold smooth solves need ~30, warm ~1-20)
  double max_foot_speed = 5;  // m/s, bound on a swing foot's horizontal speed
  FrictionParameterization friction = FrictionParameterization::smooth;
  double function_tolerance = 1e-6;  // Ceres: stop when |delta cost| / cost falls below
  MpcSolver solver = MpcSolver::active_set;
  Linearization linearization = Linearization::per_mode;

  static MpcSettings control() { return {}; }  // 20 x 0.02 s
  static MpcSettings rollout() {               // 6 x 0.1 s (the tree grid)
    MpcSettings s;
    s.steps = 6;
    s.dt = 0.1;
    return s;
  }
};

enum class MpcStatus {
  ok,              // converged
  not_converged,   // iteration limit: the plan is feasible but not optimal
  solver_failed,   // Ceres reported a failure
  invalid_input,   // NaN/inf in the state or reference, or a wrong size
};
const char* to_string(MpcStatus s);

struct MpcSolution {
  MpcStatus status = MpcStatus::invalid_input;
  std::string message;                // why, when not ok
  double cost = 0;                    // J~ = sum_k of the weighted squared errors
  int iterations = 0;                 // Ceres iterations, or active-set steps
  std::chrono::nanoseconds solve_time{0};
  std::vector<BodyState> states;      // x_0 .. x_N (linear model prediction)
  std::vector<BodyInput> inputs;      // u_0 .. u_{N-1}
  std::vector<ContactMode> modes;     // the contact sequence solved for
  std::vector<double> parameters;     // the solver's variables, for warm starts

  [[nodiscard]] bool usable() const noexcept { return status == MpcStatus::ok || status == MpcStatus::not_converged; }
};

// A warm start for the next control cycle: `sol` moved `steps` steps earlier
// (the last step's variables repeat at the end). Writes into `out`.
void shift_warm_start(const MpcSolution& sol, int steps, MpcSolution& out);

// One step of Linearization::fixed: about step `rk` of a reference (pose,
// turn rate, footholds) with the body orientation `rotation_op`.
void linearize_fixed(const SrbDynamics& dynamics, const StepReference& rk, const Mat3& rotation_op, double dt,
                     LinearStep& out);

class Mpc {
 public:
  Mpc(const RobotModel& robot, const MpcSettings& settings);
  ~Mpc();
  Mpc(const Mpc&) = delete;
  Mpc& operator=(const Mpc&) = delete;
  Mpc(Mpc&&) noexcept;
  Mpc& operator=(Mpc&&) noexcept;

  // Solve from `x0` over `modes` (settings().steps of them; mode k holds
  // over [t_k, t_k+1)) tracking `reference` (steps + 1 entries). `warm` (may
  // be null) seeds the variables: a previous solution of the same size, of
  // which blocks whose contact changed are re-initialised. Never throws for
  // bad numbers: they come back as a status.
  void solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
             const MpcSolution* warm, MpcSolution& out);
  MpcSolution solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                    const MpcSolution* warm = nullptr);

  [[nodiscard]] const MpcSettings& settings() const noexcept;
  [[nodiscard]] const RobotModel& robot() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool debug_ = false;
};

}  // namespace legged
