// The exact QP backend: the condensed problem is min ||U u + q||^2 over the
// pyramid and box rows, solved to its optimum by the dual active-set method.
#include "backends.hpp"
#include "legged/model/settings_error.hpp"

namespace legged {

void ActiveSetSettings::validate() const {
  require(max_iterations != 0, "ActiveSetSettings::max_iterations", "must be >= 1 (or < 0: automatic)");
}

namespace detail {
namespace {

class ActiveSetBackend final : public MpcBackend {
 public:
  ActiveSetBackend(const ActiveSetSettings& settings, const CondensedProblem& problem) : settings_(settings) {
    settings_.validate();
    const int per_block = problem.active_inputs() == ActiveInputs::all ? 9 : 5;
    qp_.reserve(problem.max_variables(), problem.steps() * problem.robot().leg_count() * per_block);
  }

  MpcStatus solve(const CondensedProblem& problem, const WarmStart&, Eigen::VectorXd& u, int& iterations,
                  std::string& message) override {
    auto ua = u.head(problem.variables());
    // Where the unconstrained minimum (the Riccati feedback, O(N)) violates
    // no row, it is the optimum, and the factor's blocks off the diagonal
    // are not formed. (A factor already whole: the QP starts there anyway.)
    if (!problem.factored()) {
      problem.unconstrained_minimum(ua);
      if (ActiveSetQp::satisfies(problem.constraints(), ua)) {
        iterations = 0;
        return MpcStatus::ok;
      }
    }
    const QpStatus st = qp_.solve_least_squares(problem.factor(), problem.residual_offset(), problem.constraints(), ua,
                                                settings_.max_iterations);
    iterations = qp_.iterations();
    switch (st) {
      case QpStatus::optimal:
        return MpcStatus::ok;
      case QpStatus::infeasible:
        message = "active-set QP: infeasible";
        break;
      case QpStatus::iteration_limit:
        message = "active-set QP: iteration limit";
        break;
      case QpStatus::invalid:
        message = "active-set QP: not finite";
        break;
    }
    return MpcStatus::solver_failed;
  }

 private:
  ActiveSetSettings settings_;
  ActiveSetQp qp_;
};

}  // namespace

std::unique_ptr<MpcBackend> make_active_set_backend(const ActiveSetSettings& settings,
                                                    const CondensedProblem& problem) {
  return std::make_unique<ActiveSetBackend>(settings, problem);
}

}  // namespace detail
}  // namespace legged
