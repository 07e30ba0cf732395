/// @file
/// What an MPC solve answers: a status (never a crash), the cost, the
/// predicted states and the inputs, whichever solver produced them.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/model/state.hpp"

namespace legged {

/// How a solve ended.
enum class MpcStatus {
  ok,             ///< converged (the QP: the exact optimum)
  not_converged,  ///< iteration limit: the plan is feasible but not optimal
  solver_failed,  ///< the solver reported a failure, or the problem is not positive definite
  invalid_input,  ///< NaN/inf in the state or reference, or a wrong size
};
/// The enumerator's name ("not_converged" for MpcStatus::not_converged).
const char* to_string(MpcStatus s);

/// What one solve answers (see mpc_solution.hpp).
struct MpcSolution {
  MpcStatus status = MpcStatus::invalid_input;  ///< how the solve ended
  std::string message;                          ///< why, when not ok
  double cost = 0;                              ///< J~ = sum_k of the weighted squared errors
  int iterations = 0;                           ///< solver iterations (active-set steps, Ceres iterations)
  std::chrono::nanoseconds solve_time{0};       ///< wall-clock time of the solve
  std::vector<BodyState> states;                ///< x_0 .. x_N (linear model prediction)
  std::vector<BodyInput> inputs;                ///< u_0 .. u_{N-1}
  std::vector<ContactMode> modes;               ///< the contact sequence solved for

  /// Whether the solution can be followed: ok, or not_converged (feasible, not optimal).
  [[nodiscard]] bool usable() const noexcept { return status == MpcStatus::ok || status == MpcStatus::not_converged; }
};

/// A starting guess for a solver that takes one (Ceres; the exact QP needs
/// none and ignores it): `previous` read `shift` steps on (its step k + shift
/// for step k, the last step repeated past its end), used where a leg's
/// contact is the same. `previous` may be the solution being written.
struct WarmStart {
  const MpcSolution* previous = nullptr;  ///< the solution to start from (null: none)
  int shift = 0;                          ///< steps to read it on
};

}  // namespace legged
