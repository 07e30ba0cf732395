#include "legged/mpc/condensed_problem.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cholesky.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"

namespace legged {

const char* to_string(MpcStatus s) {
  switch (s) {
    case MpcStatus::ok: return "ok";
    case MpcStatus::not_converged: return "not_converged";
    case MpcStatus::solver_failed: return "solver_failed";
    case MpcStatus::invalid_input: return "invalid_input";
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
          "MpcProblemSettings::friction_fraction", "must be a number in (0, 1] (1/sqrt(2): the pyramid inside the cone)");
}

struct CondensedProblem::Impl {
  RobotModel robot;
  MpcProblemSettings settings;
  ActiveInputs inputs;
  SrbDynamics dynamics;
  StateLayout layout;
  int N, L, nx, nu;
  double dt;

  std::vector<LinearStep> steps;
  std::vector<Mat3> rotation_op;
  Eigen::MatrixXd G, G_next;
  Eigen::VectorXd h, h_next, x0_vec;
  std::vector<ContactMode> modes;
  BodyState x0;

  int capacity = 0;                   // the most active inputs a horizon can have
  int active = 0;                     // active inputs this build
  std::vector<InputBlock> blocks;     // per (k, i)
  std::vector<int> active_column;     // u column -> column of the full input vector
  std::vector<int> step_active_end;   // per step: end of its inputs in u
  std::vector<Eigen::Vector2d> velocity_reference;  // per step
  Eigen::MatrixXd H, Lt, dense;
  Eigen::VectorXd dense_m;
  std::vector<int> foot_nz;           // nonzero columns of one foot row of G
  Eigen::VectorXd q, g;
  double cost_offset = 0;             // J = ||Lt u + q||^2 + cost_offset
  std::vector<QpConstraint> constraints;
  mutable Eigen::VectorXd residual, full_u, x_scratch, xn_scratch;

  Impl(const RobotModel& r, int n_steps, double step_dt, const MpcProblemSettings& s, ActiveInputs a)
      : robot(r), settings(s), inputs(a), dynamics(r), layout(dynamics.layout()) {
    require(n_steps >= 1, "MpcSettings::steps", "must be >= 1 (got " + std::to_string(n_steps) + ")");
    require(std::isfinite(step_dt) && step_dt > 0, "MpcSettings::dt", "must be a finite number of seconds > 0");
    settings.validate();
    require(a == ActiveInputs::by_contact || s.linearization == Linearization::fixed,
            "MpcProblemSettings::linearization", "ActiveInputs::all needs the fixed linearisation");
    N = n_steps;
    dt = step_dt;
    L = r.leg_count();
    nx = layout.nx();
    nu = layout.nu();
    capacity = N * (a == ActiveInputs::all ? 5 : 3) * L;
    blocks.assign(static_cast<std::size_t>(N * L), InputBlock{});
    active_column.reserve(static_cast<std::size_t>(capacity));
    step_active_end.assign(static_cast<std::size_t>(N), 0);
    velocity_reference.assign(static_cast<std::size_t>(N), Eigen::Vector2d::Zero());
    dense.setZero(12, capacity);
    dense_m.setZero(12);
    foot_nz.reserve(static_cast<std::size_t>(capacity));
    H.setZero(capacity, capacity);
    Lt.setZero(capacity, capacity);
    q.setZero(capacity);
    g.setZero(capacity);
    residual.setZero(capacity);
    full_u.setZero(N * nu);
    x_scratch.setZero(nx);
    xn_scratch.setZero(nx);
    steps.resize(static_cast<std::size_t>(N));
    rotation_op.resize(static_cast<std::size_t>(N + 1));
    G.setZero(nx, capacity);
    G_next.setZero(nx, capacity);
    h.setZero(nx);
    h_next.setZero(nx);
    x0_vec.setZero(nx);
    modes.reserve(static_cast<std::size_t>(N));
    constraints.reserve(static_cast<std::size_t>(N * L * 9));
  }

  // Which inputs vary, in step order; per leg its force (3) before its foot
  // velocity (2).
  void select_active() {
    active_column.clear();
    for (int k = 0; k < N; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      for (int i = 0; i < L; ++i) {
        InputBlock& b = blocks[static_cast<std::size_t>(k * L + i)];
        const bool force = inputs == ActiveInputs::all || mode.stance(i);
        const bool velocity = inputs == ActiveInputs::all || !mode.stance(i);
        b = {};
        if (force) {
          b.force = static_cast<int>(active_column.size());
          for (int c = 0; c < 3; ++c) active_column.push_back(k * nu + layout.force(i) + c);
        }
        if (velocity) {
          b.velocity = static_cast<int>(active_column.size());
          for (int c = 0; c < 2; ++c) active_column.push_back(k * nu + layout.foot_velocity(i) + c);
        }
      }
      step_active_end[static_cast<std::size_t>(k)] = static_cast<int>(active_column.size());
    }
    active = static_cast<int>(active_column.size());
  }

  // Condense the horizon into the cost ||Lt u + q||^2 + cost_offset.
  //  - the states are affine in the inputs: x_k = G_k u + h_k (G_k has
  //    columns only for inputs before step k);
  //  - the residuals of step k are the weighted errors of x_{k+1} (body and
  //    feet) and of u_k (forces, foot velocities: one input each, so they
  //    only add to the diagonal);
  //  - H = sum of those rows' outer products (the body rows dense, the feet
  //    rows sparse) + diagonal, = Lt^T Lt.
  bool condense(const Reference& ref) {
    const double mg = robot.weight();
    const MpcWeights& w = settings.weights;
    // Square roots of the body rows' weights (p, v, xi, omega) and the feet's.
    Eigen::Matrix<double, 12, 1> sq_body, ref_body;
    sq_body << w.position.cwiseSqrt(), w.velocity.cwiseSqrt(), w.orientation.cwiseSqrt(), w.angular_velocity.cwiseSqrt();
    const Eigen::Vector2d sq_foot = w.foot.head<2>().cwiseSqrt();
    const Eigen::Vector2d sq_fv = w.foot_velocity.cwiseSqrt();
    const Vec3 sq_f = w.force.cwiseSqrt();

    select_active();
    // Operating points: the reference pose and turn rate, feet where they are
    // (stance) or where they are headed (after a swing), forces sharing the
    // weight among the stance legs.
    rotation_op[0] = ref.steps[0].rotation;
    Feet nominal_feet = x0.feet;
    OperatingPoint op;
    dynamics.to_vector(x0, rotation_op[0], x0_vec);
    h = x0_vec;
    auto Hs = H.topLeftCorner(active, active);
    Hs.setZero();
    g.head(active).setZero();
    double mm = 0;  // m^T m
    int past = 0;   // active inputs before step k
    for (int k = 0; k < N; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const StepReference& rk = ref.steps[ku];
      const StepReference& rn = ref.steps[ku + 1];
      const ContactMode& mode = modes[ku];
      velocity_reference[ku] = rk.velocity.head<2>();
      op.position = rk.position;
      op.rotation = rotation_op[ku];
      op.angular_velocity = rk.angular_velocity;
      const int n_stance = mode.stance_count();
      for (int i = 0; i < L; ++i) {
        if (!mode.stance(i)) nominal_feet.col(i) = rn.feet.col(i);
        op.forces.col(i) = mode.stance(i) ? Vec3(0, 0, mg / n_stance) : Vec3::Zero();
      }
      op.feet = nominal_feet;
      LinearStep& lin = steps[ku];
      if (settings.linearization == Linearization::fixed) linearize_fixed(dynamics, rk, op.rotation, dt, lin);
      else dynamics.linearize(op, mode, dt, lin);
      rotation_op[ku + 1] = rotation_op[ku] * so3::exp(dt * op.angular_velocity);

      // x_{k+1} = A x_k + B u_k + d.
      const int now = step_active_end[ku];
      {
        // A is the identity in the velocity and feet rows and sparse in the
        // position and orientation rows (SrbDynamics::linearize): 93 instead
        // of 576 flops per column for a quadruped (the dense product was
        // 11 % of a rollout solve).
        auto Gn = G_next.leftCols(past);
        const auto Gc = G.leftCols(past);
        Gn = Gc;
        Gn.middleRows<3>(StateLayout::p).noalias() =
            lin.A.block<3, 6>(StateLayout::p, StateLayout::p) * Gc.middleRows<6>(StateLayout::p);
        Gn.middleRows<3>(StateLayout::xi).noalias() =
            lin.A.block<3, 6>(StateLayout::xi, StateLayout::xi) * Gc.middleRows<6>(StateLayout::xi);
        Gn.middleRows<3>(StateLayout::omega).noalias() = lin.A.middleRows<3>(StateLayout::omega) * Gc;
      }
      for (int c = past; c < now; ++c) G_next.col(c) = lin.B.col(active_column[static_cast<std::size_t>(c)] - k * nu);
      h_next.noalias() = lin.A * h;
      h_next += lin.d;

      // Dense rows: p, v, xi, omega of x_{k+1} against the reference at
      // t_{k+1}, and the feet (x, y) against their foothold references.
      ref_body << rn.position, rn.velocity, Vec3::Zero(), rn.angular_velocity;
      // The body rows are dense; a foot row of G has entries only in that
      // foot's own velocity columns (its x, y integrate its swing velocity),
      // so its outer product is added entry by entry: 12 instead of 20
      // rows in the dense update for a quadruped.
      auto Md = dense.topLeftCorner(12, now);
      auto md = dense_m.head(12);
      Md = sq_body.asDiagonal() * G_next.topRows(12).leftCols(now);
      md = sq_body.cwiseProduct(h_next.head<12>() - ref_body);
      H.topLeftCorner(now, now).selfadjointView<Eigen::Lower>().rankUpdate(Md.transpose());
      g.head(now).noalias() += Md.transpose() * md;
      mm += md.squaredNorm();
      for (int i = 0; i < L; ++i)
        for (int a = 0; a < 2; ++a) {
          const int xr = layout.foot(i) + a;
          const double sw = sq_foot[a];
          // A foot that swings in step k is held to its foothold at t_{k+1}
          // (the touchdown row included); one that stands, to the point
          // under its hip. Against the foothold in stance too, the stance
          // rows pulled every touchdown a second Raibert offset ahead:
          // measured in the closed loop, 0.12 m ahead of the hip at 0.5 m/s
          // for an offset of 0.06, and the leg straight (knee through zero)
          // from 1.5 m/s (docs/design-notes.md).
          const double foot_ref = rn.feet(a, i) - (mode.stance(i) ? rn.foot_offset[a] : 0.0);
          const double m_row = sw * (h_next[xr] - foot_ref);
          mm += m_row * m_row;
          foot_nz.clear();
          for (int c = 0; c < now; ++c)
            if (G_next(xr, c) != 0.0) foot_nz.push_back(c);
          for (std::size_t u = 0; u < foot_nz.size(); ++u) {
            const int cu = foot_nz[u];
            const double gu = sw * G_next(xr, cu);
            g[cu] += gu * m_row;
            for (std::size_t v = 0; v <= u; ++v) H(cu, foot_nz[v]) += gu * sw * G_next(xr, foot_nz[v]);  // lower: cu >= cv
          }
        }

      // Diagonal rows: forces against mg / N_leg (all legs, as the paper's
      // cost: a leg without a force input pays the constant), and foot
      // velocities against the reference CoM velocity at t_k. (Against the
      // predicted CoM velocity, as the paper's text can be read, the term
      // pulls the body towards its fast swing feet: 1.13 m/s planned for a
      // 1 m/s command in a trot. See docs/design-notes.md.)
      for (int i = 0; i < L; ++i) {
        const InputBlock& b = blocks[static_cast<std::size_t>(k * L + i)];
        for (int a = 0; a < 3; ++a) {
          const double target = a == 2 ? mg / L : 0.0;
          const double mr = -sq_f[a] * target;
          mm += mr * mr;
          if (b.force >= 0) {
            H(b.force + a, b.force + a) += sq_f[a] * sq_f[a];
            g[b.force + a] += sq_f[a] * mr;
          }
        }
        if (b.velocity >= 0) {
          for (int a = 0; a < 2; ++a) {
            const double mr = -sq_fv[a] * rk.velocity[a];
            mm += mr * mr;
            H(b.velocity + a, b.velocity + a) += sq_fv[a] * sq_fv[a];
            g[b.velocity + a] += sq_fv[a] * mr;
          }
        }
      }
      G.swap(G_next);
      h.swap(h_next);
      past = now;
    }
    // H = L L^T (in place, lower), Lt = L^T, q = L^-1 g. A NaN or inf
    // anywhere in the lower triangle reaches the diagonal of L (every L(i,i)
    // is a square root of H(i,i) less the squares of row i), so the diagonal
    // and q are checked.
    auto F = H.topLeftCorner(active, active);
    if (detail::cholesky_lower_in_place(F) != -1 || !F.diagonal().allFinite()) return false;
    Lt.topLeftCorner(active, active) = Hs.triangularView<Eigen::Lower>().transpose();
    q.head(active) = g.head(active);
    Hs.triangularView<Eigen::Lower>().solveInPlace(q.head(active));
    if (!q.head(active).allFinite()) return false;
    cost_offset = mm - q.head(active).squaredNorm();
    return std::isfinite(cost_offset);
  }

  void build_constraints() {
    constraints.clear();
    const double mu = robot.friction * settings.friction_fraction, f_max = robot.max_normal_force, v_max = settings.max_foot_speed;
    for (const InputBlock& b : blocks) {
      if (b.force >= 0) {
        const int o = b.force;
        constraints.push_back({{o + 2, o}, {mu, -1.0}, 0.0});      // mu fz - fx >= 0
        constraints.push_back({{o + 2, o}, {mu, 1.0}, 0.0});       // mu fz + fx >= 0
        constraints.push_back({{o + 2, o + 1}, {mu, -1.0}, 0.0});
        constraints.push_back({{o + 2, o + 1}, {mu, 1.0}, 0.0});
        constraints.push_back({{o + 2, -1}, {-1.0, 0.0}, -f_max});  // fz <= f_max
      }
      if (b.velocity >= 0) {
        for (int a = 0; a < 2; ++a) {
          constraints.push_back({{b.velocity + a, -1}, {1.0, 0.0}, -v_max});
          constraints.push_back({{b.velocity + a, -1}, {-1.0, 0.0}, -v_max});
        }
      }
    }
  }

  double cost(const Eigen::Ref<const Eigen::VectorXd>& u) const {
    auto r = residual.head(active);
    r.noalias() = Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>() * u.head(active);
    r += q.head(active);
    return r.squaredNorm() + cost_offset;
  }
};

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
    if (!(r.position.allFinite() && r.velocity.allFinite() && r.rotation.allFinite() && r.angular_velocity.allFinite() &&
          r.feet.allFinite())) {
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
Eigen::Block<const Eigen::MatrixXd> CondensedProblem::factor() const {
  const Impl& s = *impl_;
  return std::as_const(s.Lt).topLeftCorner(s.active, s.active);
}
Eigen::VectorBlock<const Eigen::VectorXd> CondensedProblem::gradient() const {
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
double CondensedProblem::cost(const Eigen::Ref<const Eigen::VectorXd>& u) const { return impl_->cost(u); }

void CondensedProblem::unconstrained_minimum(Eigen::Ref<Eigen::VectorXd> u) const {
  const Impl& s = *impl_;
  auto ua = u.head(s.active);
  ua = -s.q.head(s.active);
  s.Lt.topLeftCorner(s.active, s.active).triangularView<Eigen::Upper>().solveInPlace(ua);
}

void CondensedProblem::extract(const Eigen::Ref<const Eigen::VectorXd>& u, MpcSolution& out) const {
  const Impl& s = *impl_;
  // The square-root form loses ~1e-10 to rounding; a cost is never negative.
  out.cost = std::max(0.0, s.cost(u));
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
