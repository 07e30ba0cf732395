#include "legged/mpc/condensed_problem.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "condensed_problem_impl.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"

namespace legged {

const char* to_string(MpcStatus s) {
  switch (s) {
    case MpcStatus::ok:
      return "ok";
    case MpcStatus::not_converged:
      return "not_converged";
    case MpcStatus::solver_failed:
      return "solver_failed";
    case MpcStatus::invalid_input:
      return "invalid_input";
  }
  return "unknown";
}

void MpcProblemSettings::validate() const {
  const MpcWeights& w = weights;
  auto ok = [](const auto& v) { return v.allFinite() && (v.array() >= 0).all(); };
  require(ok(w.position) && ok(w.velocity) && ok(w.orientation) && ok(w.angular_velocity) && ok(w.foot) &&
              ok(w.foot_velocity),
          "MpcProblemSettings::weights", "every weight must be finite and >= 0");
  // The forces' and swing velocities' weights make H positive definite.
  require(w.force.allFinite() && (w.force.array() > 0).all(), "MpcProblemSettings::weights.force",
          "must be finite and > 0");
  require(w.foot_velocity.allFinite() && (w.foot_velocity.array() > 0).all(),
          "MpcProblemSettings::weights.foot_velocity", "must be finite and > 0");
  require(std::isfinite(max_foot_speed) && max_foot_speed > 0, "MpcProblemSettings::max_foot_speed",
          "must be a finite number of m/s > 0");
  require(std::isfinite(friction_fraction) && friction_fraction > 0 && friction_fraction <= 1,
          "MpcProblemSettings::friction_fraction",
          "must be a number in (0, 1] (1/sqrt(2): the pyramid inside the cone)");
}

CondensedProblem::Impl::Impl(const RobotModel& r, int n_steps, double step_dt, const MpcProblemSettings& s,
                             ActiveInputs a)
    : robot(r), settings(s), inputs(a), dynamics(r), layout(dynamics.layout()) {
  require(n_steps >= 1, "MpcSettings::steps", "must be >= 1 (got " + std::to_string(n_steps) + ")");
  require(std::isfinite(step_dt) && step_dt > 0, "MpcSettings::dt", "must be a finite number of seconds > 0");
  settings.validate();
  require(a == ActiveInputs::by_contact || s.linearization == Linearization::fixed, "MpcProblemSettings::linearization",
          "ActiveInputs::all needs the fixed linearisation");
  N = n_steps;
  dt = step_dt;
  L = r.leg_count();
  nx = layout.nx();
  nu = layout.nu();
  capacity = N * (a == ActiveInputs::all ? 5 : 3) * L;
  const int per_step = 5 * L;
  blocks.assign(static_cast<std::size_t>(N * L), InputBlock{});
  active_column.reserve(static_cast<std::size_t>(capacity));
  step_count.assign(static_cast<std::size_t>(N), 0);
  step_offset.assign(static_cast<std::size_t>(N), 0);
  velocity_reference.assign(static_cast<std::size_t>(N), Eigen::Vector2d::Zero());
  error.assign(static_cast<std::size_t>(N + 1), Eigen::VectorXd::Zero(nx));
  weight.assign(static_cast<std::size_t>(N + 1), Eigen::VectorXd::Zero(nx));
  input_weight.setZero(capacity);
  input_linear.setZero(capacity);
  require(nx <= max_nx && per_step <= max_step, "RobotModel::legs", "at most " + std::to_string(max_legs) + " legs");
  riccati = N > dense_max_steps;
  if (!riccati) {
    H.setZero(capacity, capacity);
    dense.setZero(capacity, 6 * N);
    input_step.assign(static_cast<std::size_t>(capacity), 0);
    foot_columns.assign(static_cast<std::size_t>(3 * L), {});
    for (auto& cols : foot_columns) cols.reserve(static_cast<std::size_t>(2 * N));
    for (auto& t : trans_h) t.setZero(N, N);
    trans_g.setZero(N, 3);
  }
  Ph_.setZero(nx, nx);
  Y_.setZero(nx, nx);
  e_blocks_.reserve(static_cast<std::size_t>(4 * (nx / 3)));
  E_.setZero(12, nx);
  sh_.setZero(nx);
  s_.setZero(nx);
  Kt.setZero(capacity, nx);
  foot_row.assign(static_cast<std::size_t>(capacity), -1);
  foot_coef.assign(static_cast<std::size_t>(capacity), 0.0);
  G.setZero(12, capacity);
  Lt.setZero(capacity, capacity);  // its strictly lower part is never written
  q.setZero(capacity);
  g.setZero(capacity);
  full_u.setZero(N * nu);
  x_scratch.setZero(nx);
  residual.setZero(capacity);
  xn_scratch.setZero(nx);
  steps.resize(static_cast<std::size_t>(N));
  rotation_op.resize(static_cast<std::size_t>(N + 1));
  h.setZero(nx);
  h_next.setZero(nx);
  x0_vec.setZero(nx);
  modes.reserve(static_cast<std::size_t>(N));
  constraints.reserve(static_cast<std::size_t>(N * L * 9));
}

void CondensedProblem::Impl::select_active() {
  active = 0;
  for (int k = 0; k < N; ++k) {
    const ContactMode& mode = modes[static_cast<std::size_t>(k)];
    int count = 0;
    for (int i = 0; i < L; ++i) {
      const bool force = inputs == ActiveInputs::all || mode.stance(i);
      const bool velocity = inputs == ActiveInputs::all || !mode.stance(i);
      count += (force ? 3 : 0) + (velocity ? 2 : 0);
    }
    step_count[static_cast<std::size_t>(k)] = count;
    active += count;
  }
  active_column.resize(static_cast<std::size_t>(active));
  int offset = riccati ? active : 0;
  for (int k = 0; k < N; ++k) {
    if (riccati) offset -= step_count[static_cast<std::size_t>(k)];
    step_offset[static_cast<std::size_t>(k)] = offset;
    if (!riccati) offset += step_count[static_cast<std::size_t>(k)];
    const ContactMode& mode = modes[static_cast<std::size_t>(k)];
    int c = step_offset[static_cast<std::size_t>(k)];
    for (int i = 0; i < L; ++i) {
      InputBlock& b = blocks[static_cast<std::size_t>(k * L + i)];
      const bool force = inputs == ActiveInputs::all || mode.stance(i);
      const bool velocity = inputs == ActiveInputs::all || !mode.stance(i);
      b = {};
      if (force) {
        b.force = c;
        for (int a = 0; a < 3; ++a) {
          foot_row[static_cast<std::size_t>(c)] = -1;
          active_column[static_cast<std::size_t>(c++)] = k * nu + layout.force(i) + a;
        }
      }
      if (velocity) {
        b.velocity = c;
        for (int a = 0; a < 2; ++a) {
          foot_row[static_cast<std::size_t>(c)] = layout.foot(i) + a;
          active_column[static_cast<std::size_t>(c++)] = k * nu + layout.foot_velocity(i) + a;
        }
      }
    }
  }
}

void CondensedProblem::Impl::form_gradient() {
  form_factor();
  if (gradient_ready || active == 0) return;
  gradient_ready = true;
  const auto Lt_active = Lt.topLeftCorner(active, active);
  g.head(active).noalias() = Lt_active.triangularView<Eigen::Upper>().transpose() * q.head(active);
}

void CondensedProblem::Impl::unconstrained_minimum(Eigen::Ref<Eigen::VectorXd> u) const {
  if (active == 0) return;  // no problem built
  if (!riccati) {
    // Dense: one triangular solve, Lt u = -q.
    u = -q.head(active);
    Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>().solveInPlace(u);
    return;
  }
  Eigen::VectorXd& dx = x_scratch;
  Eigen::VectorXd& dn = xn_scratch;
  dx.setZero();
  for (int k = 0; k < N; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const int m = step_count[ku], o = step_offset[ku];
    auto uk = u.segment(o, m);
    uk = -q.segment(o, m);
    uk.noalias() -= Kt.middleRows(o, m) * dx;
    Lt.block(o, o, m, m).triangularView<Eigen::Upper>().solveInPlace(uk);
    advance(k, u, dx, dn);
  }
}

void CondensedProblem::Impl::advance(int k, const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::VectorXd& dx,
                                     Eigen::VectorXd& dn) const {
  const auto ku = static_cast<std::size_t>(k);
  const LinearStep& lin = steps[ku];
  const int m = step_count[ku], o = step_offset[ku];
  dn.noalias() = lin.A * dx;
  for (int c = 0; c < m; ++c) dn += lin.B.col(active_column[static_cast<std::size_t>(o + c)] - k * nu) * u[o + c];
  dx.swap(dn);
}

double CondensedProblem::Impl::cost(const Eigen::Ref<const Eigen::VectorXd>& u) const {
  if (active == 0) return std::numeric_limits<double>::quiet_NaN();  // no problem built
  if (!riccati) {
    // Dense: the factor is at hand, ||Lt u + q||^2 + constant (n^2 / 2).
    auto r = residual.head(active);
    r.noalias() = Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>() * u.head(active);
    r += q.head(active);
    return r.squaredNorm() + cost_offset;
  }
  Eigen::VectorXd& dx = x_scratch;
  Eigen::VectorXd& dn = xn_scratch;
  dx.setZero();
  double J = cost_at_zero;
  for (int k = 0; k < N; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    advance(k, u, dx, dn);
    J += (weight[ku + 1].cwiseProduct(2.0 * error[ku + 1] + dx)).dot(dx);
    const int m = step_count[ku], o = step_offset[ku];
    const auto uk = u.segment(o, m);
    J += (input_weight.segment(o, m).cwiseProduct(uk) + 2.0 * input_linear.segment(o, m)).dot(uk);
  }
  return J;
}

CondensedProblem::CondensedProblem(const RobotModel& robot, int steps, double dt, const MpcProblemSettings& settings,
                                   ActiveInputs inputs)
    : impl_(std::make_unique<Impl>(robot, steps, dt, settings, inputs)) {}
CondensedProblem::~CondensedProblem() = default;
CondensedProblem::CondensedProblem(CondensedProblem&&) noexcept = default;
CondensedProblem& CondensedProblem::operator=(CondensedProblem&&) noexcept = default;

MpcStatus CondensedProblem::build(const BodyState& x0, const std::vector<ContactMode>& modes,
                                  const Reference& reference, std::string& why) {
  Impl& s = *impl_;
  s.active = 0;
  if (static_cast<int>(modes.size()) != s.N) {
    why = "expected " + std::to_string(s.N) + " contact modes, got " + std::to_string(modes.size());
    return MpcStatus::invalid_input;
  }
  for (const auto& md : modes)
    if (md.legs() != s.L) {
      why = "a contact mode has " + std::to_string(md.legs()) + " legs, the robot " + std::to_string(s.L);
      return MpcStatus::invalid_input;
    }
  if (static_cast<int>(reference.steps.size()) < s.N + 1) {
    why = "the reference has " + std::to_string(reference.steps.size()) + " steps, need " + std::to_string(s.N + 1);
    return MpcStatus::invalid_input;
  }
  if (!x0.finite()) {
    why = "the initial state is not finite";
    return MpcStatus::invalid_input;
  }
  for (std::size_t k = 0; k <= static_cast<std::size_t>(s.N); ++k) {
    const auto& r = reference.steps[k];
    if (!(r.position.allFinite() && r.velocity.allFinite() && r.rotation.allFinite() &&
          r.angular_velocity.allFinite() && r.feet.allFinite())) {
      why = "reference step " + std::to_string(k) + " is not finite";
      return MpcStatus::invalid_input;
    }
  }
  s.modes = modes;
  s.x0 = x0;
  if (!s.condense(reference)) {
    s.active = 0;
    why = "the condensed problem is not finite or not positive definite";
    return MpcStatus::solver_failed;
  }
  s.build_constraints();
  return MpcStatus::ok;
}

int CondensedProblem::steps() const noexcept { return impl_->N; }
double CondensedProblem::dt() const noexcept { return impl_->dt; }
const RobotModel& CondensedProblem::robot() const noexcept { return impl_->robot; }
const MpcProblemSettings& CondensedProblem::settings() const noexcept { return impl_->settings; }
double CondensedProblem::friction() const noexcept { return impl_->robot.friction * impl_->settings.friction_fraction; }
ActiveInputs CondensedProblem::active_inputs() const noexcept { return impl_->inputs; }
const std::vector<ContactMode>& CondensedProblem::modes() const noexcept { return impl_->modes; }
int CondensedProblem::variables() const noexcept { return impl_->active; }
int CondensedProblem::max_variables() const noexcept { return impl_->capacity; }
bool CondensedProblem::factored() const noexcept { return impl_->factor_ready; }
Eigen::Block<const Eigen::MatrixXd> CondensedProblem::factor() const {
  impl_->form_factor();
  const Impl& s = *impl_;
  return std::as_const(s.Lt).topLeftCorner(s.active, s.active);
}
Eigen::VectorBlock<const Eigen::VectorXd> CondensedProblem::gradient() const {
  impl_->form_gradient();
  return std::as_const(impl_->g).head(impl_->active);
}
Eigen::VectorBlock<const Eigen::VectorXd> CondensedProblem::residual_offset() const {
  return std::as_const(impl_->q).head(impl_->active);
}
double CondensedProblem::constant() const noexcept { return impl_->cost_offset; }
const std::vector<QpConstraint>& CondensedProblem::constraints() const noexcept { return impl_->constraints; }
InputBlock CondensedProblem::block(int step, int leg) const {
  return impl_->blocks[static_cast<std::size_t>(step * impl_->L + leg)];
}
Eigen::Vector2d CondensedProblem::foot_velocity_reference(int step) const {
  return impl_->velocity_reference[static_cast<std::size_t>(step)];
}
double CondensedProblem::zero_velocity_cost(int step) const {
  const Eigen::Vector2d v = foot_velocity_reference(step);
  return impl_->settings.weights.foot_velocity.dot(v.cwiseAbs2());
}
double CondensedProblem::cost(const Eigen::Ref<const Eigen::VectorXd>& u) const {
  // The square-root form loses ~1e-10 to rounding; a cost is never
  // negative. (Not std::max(0.0, j): that turns a NaN into 0.)
  const double j = impl_->cost(u);
  return j < 0.0 ? 0.0 : j;
}

void CondensedProblem::unconstrained_minimum(Eigen::Ref<Eigen::VectorXd> u) const {
  impl_->unconstrained_minimum(u.head(impl_->active));
}

void CondensedProblem::extract(const Eigen::Ref<const Eigen::VectorXd>& u, MpcSolution& out) const {
  const Impl& s = *impl_;
  out.cost = cost(u);
  // All inputs: the active ones, zero elsewhere.
  Eigen::VectorXd& U = s.full_u;
  U.setZero();
  for (int c = 0; c < s.active; ++c) U[s.active_column[static_cast<std::size_t>(c)]] = u[c];
  out.states.resize(static_cast<std::size_t>(s.N + 1));
  out.inputs.resize(static_cast<std::size_t>(s.N));
  out.states[0] = s.x0;
  Eigen::VectorXd& x = s.x_scratch;
  Eigen::VectorXd& xn = s.xn_scratch;
  x = s.x0_vec;
  for (int k = 0; k < s.N; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const LinearStep& lin = s.steps[ku];
    xn.noalias() = lin.A * x + lin.B * U.segment(k * s.nu, s.nu);
    xn += lin.d;
    x.swap(xn);
    out.states[ku + 1] = s.dynamics.from_vector(x, s.rotation_op[ku + 1]);
    BodyInput& in = out.inputs[ku];
    in.forces.setZero();
    in.foot_velocities.setZero();
    for (int i = 0; i < s.L; ++i) {
      in.forces.col(i) = U.segment<3>(k * s.nu + s.layout.force(i));
      in.foot_velocities.col(i) = U.segment<2>(k * s.nu + s.layout.foot_velocity(i));
    }
  }
  out.modes = s.modes;
}

void linearize_fixed(const SrbDynamics& dynamics, const StepReference& rk, const Mat3& rotation_op, double dt,
                     LinearStep& out) {
  const RobotModel& robot = dynamics.robot();
  const int L = robot.leg_count();
  OperatingPoint op;
  op.position = rk.position;
  op.rotation = rotation_op;
  op.angular_velocity = rk.angular_velocity;
  op.feet = rk.feet;
  for (int i = 0; i < L; ++i) op.forces.col(i) = Vec3(0, 0, robot.weight() / L);
  dynamics.linearize(op, ContactMode::all_stance(L), dt, out);
  const StateLayout& layout = dynamics.layout();
  for (int i = 0; i < L; ++i)
    out.B.block<2, 2>(layout.foot(i), layout.foot_velocity(i)) = dt * Eigen::Matrix2d::Identity();
}

}  // namespace legged
