#include "legged/mpc/mpc.hpp"

#include <cmath>

#include "backends.hpp"
#include "legged/model/settings_error.hpp"

namespace legged {

void MpcSettings::validate() const {
  require(steps >= 1, "MpcSettings::steps", "must be >= 1 (got " + std::to_string(steps) + ")");
  require(std::isfinite(dt) && dt > 0, "MpcSettings::dt", "must be a finite number of seconds > 0");
  problem.validate();
  std::visit([](const auto& s) { s.validate(); }, solver);
}

struct Mpc::Impl {
  MpcSettings settings;
  CondensedProblem problem;
  std::unique_ptr<detail::MpcBackend> backend;
  Eigen::VectorXd u;

  Impl(const RobotModel& robot, const MpcSettings& s) : settings(s), problem(robot, s.steps, s.dt, s.problem) {
    settings.validate();
    backend = std::visit(
        [&](const auto& solver) -> std::unique_ptr<detail::MpcBackend> {
          if constexpr (std::is_same_v<std::decay_t<decltype(solver)>, CeresSettings>)
            return detail::make_ceres_backend(solver, problem);
          else
            return detail::make_active_set_backend(solver, problem);
        },
        settings.solver);
    u.setZero(problem.max_variables());
  }

  // One solve; `whole`: the solution's states, inputs and modes too.
  void run(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
           const WarmStart& warm, MpcSolution& out, bool whole);
};

Mpc::Mpc(const RobotModel& robot, const MpcSettings& settings) : impl_(std::make_unique<Impl>(robot, settings)) {}
Mpc::~Mpc() = default;
Mpc::Mpc(Mpc&&) noexcept = default;
Mpc& Mpc::operator=(Mpc&&) noexcept = default;
const MpcSettings& Mpc::settings() const noexcept { return impl_->settings; }
const RobotModel& Mpc::robot() const noexcept { return impl_->problem.robot(); }
const CondensedProblem& Mpc::problem() const noexcept { return impl_->problem; }

MpcSolution Mpc::solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                       const WarmStart& warm) {
  MpcSolution out;
  solve(x0, modes, reference, warm, out);
  return out;
}

void Mpc::solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                const WarmStart& warm, MpcSolution& out) {
  impl_->run(x0, modes, reference, warm, out, true);
}

void Mpc::solve_cost(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                     const WarmStart& warm, MpcSolution& out) {
  impl_->run(x0, modes, reference, warm, out, false);
}

void Mpc::Impl::run(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                    const WarmStart& warm, MpcSolution& out, bool whole) {
  Impl& s = *this;
  const auto start = std::chrono::steady_clock::now();
  out.iterations = 0;
  out.message.clear();
  auto finish = [&](MpcStatus st) {
    out.status = st;
    out.solve_time = std::chrono::steady_clock::now() - start;
    if (!whole) {
      // Whatever the status (and only now: `warm` may be `out`).
      out.states.clear();
      out.inputs.clear();
      out.modes.clear();
    }
  };
  const MpcStatus built = s.problem.build(x0, modes, reference, out.message);
  if (built != MpcStatus::ok) return finish(built);
  // The backend reads `warm` before anything is written to `out` (they may
  // be the same solution).
  const MpcStatus st = s.backend->solve(s.problem, warm, s.u, out.iterations, out.message);
  if (st == MpcStatus::solver_failed || st == MpcStatus::invalid_input) return finish(st);
  if (whole) {
    s.problem.extract(s.u, out);
  } else {
    out.cost = s.problem.cost(s.u.head(s.problem.variables()));
  }
  if (!std::isfinite(out.cost)) {
    out.message = "the solution is not finite";
    return finish(MpcStatus::solver_failed);
  }
  finish(st);
}

}  // namespace legged
