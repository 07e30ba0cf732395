// The solvers behind legged::Mpc, each a backend of the condensed problem
// (private: the installed API chooses one through MpcSolverSettings).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "legged/mpc/condensed_problem.hpp"
#include "legged/mpc/mpc_solvers.hpp"

namespace legged::detail {

class MpcBackend {
 public:
  virtual ~MpcBackend() = default;
  // Solve the built `problem`: its active inputs into u (problem.variables()
  // entries), the solver's iterations into `iterations`, why into `message`
  // when the answer is not ok.
  virtual MpcStatus solve(const CondensedProblem& problem, const WarmStart& warm, Eigen::VectorXd& u, int& iterations,
                          std::string& message) = 0;
};

std::unique_ptr<MpcBackend> make_active_set_backend(const ActiveSetSettings& settings, const CondensedProblem& problem);
std::unique_ptr<MpcBackend> make_ceres_backend(const CeresSettings& settings, const CondensedProblem& problem);

}  // namespace legged::detail
