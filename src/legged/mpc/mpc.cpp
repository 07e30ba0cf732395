#include "legged/mpc/mpc.hpp"
#include "legged/mpc/active_set_qp.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>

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

namespace {
constexpr int force_block = 3;     // f_z, a, b
constexpr int velocity_block = 2;  // v_x, v_y
constexpr int block_stride = force_block + velocity_block;
}  // namespace

// The map from a leg's solver variables to its force (and foot velocity),
// with its Jacobian, for either parameterisation.
struct VariableMap {
  bool smooth;
  double mu, f_max, v_max;

  static double sigmoid(double s) { return 1.0 / (1.0 + std::exp(-s)); }

  // f = J-able map of theta (3); dfdt(r, c) = d f_r / d theta_c.
  void force(const double* t, Vec3& f, Mat3* dfdt) const {
    double fz, a, b, dfz, da, db;
    if (smooth) {
      const double sg = sigmoid(t[0]);
      fz = f_max * sg;
      dfz = f_max * sg * (1.0 - sg);
      a = std::tanh(t[1]);
      b = std::tanh(t[2]);
      da = 1.0 - a * a;
      db = 1.0 - b * b;
    } else {
      fz = t[0];
      a = t[1];
      b = t[2];
      dfz = da = db = 1.0;
    }
    f = Vec3(mu * a * fz, mu * b * fz, fz);
    if (dfdt) {
      dfdt->col(0) = dfz * Vec3(mu * a, mu * b, 1.0);
      dfdt->col(1) = Vec3(mu * fz * da, 0.0, 0.0);
      dfdt->col(2) = Vec3(0.0, mu * fz * db, 0.0);
    }
  }
  void velocity(const double* t, Eigen::Vector2d& v, Eigen::Vector2d* dvdt) const {
    if (smooth) {
      v = Eigen::Vector2d(v_max * std::tanh(t[0]), v_max * std::tanh(t[1]));
      if (dvdt) *dvdt = Eigen::Vector2d(v_max - v[0] * v[0] / v_max, v_max - v[1] * v[1] / v_max);
    } else {
      v = Eigen::Vector2d(t[0], t[1]);
      if (dvdt) *dvdt = Eigen::Vector2d::Ones();
    }
  }
  // Variables for a force with f_z and friction fractions a, b (clipped inside).
  void force_variables(double fz, double a, double b, double* t) const {
    if (smooth) {
      const double x = std::clamp(fz / f_max, 1e-6, 1.0 - 1e-6);
      t[0] = std::log(x / (1.0 - x));
      t[1] = std::atanh(std::clamp(a, -0.999999, 0.999999));
      t[2] = std::atanh(std::clamp(b, -0.999999, 0.999999));
    } else {
      t[0] = std::clamp(fz, 0.0, f_max);
      t[1] = std::clamp(a, -1.0, 1.0);
      t[2] = std::clamp(b, -1.0, 1.0);
    }
  }
  void velocity_variables(double vx, double vy, double* t) const {
    if (smooth) {
      t[0] = std::atanh(std::clamp(vx / v_max, -0.999999, 0.999999));
      t[1] = std::atanh(std::clamp(vy / v_max, -0.999999, 0.999999));
    } else {
      t[0] = std::clamp(vx, -v_max, v_max);
      t[1] = std::clamp(vy, -v_max, v_max);
    }
  }
};

struct Mpc::Impl {
  RobotModel robot;
  MpcSettings settings;
  SrbDynamics dynamics;
  StateLayout layout;
  int N, L, nx, nu;

  std::vector<double> theta;  // N x L x (3 + 2)
  std::vector<LinearStep> steps;
  std::vector<Mat3> rotation_op;
  Eigen::MatrixXd G, G_next;
  Eigen::VectorXd h, h_next, x0_vec, U;
  std::vector<ContactMode> modes;
  VariableMap map;

  // Square-root form of the condensed cost over the active inputs.
  int sqrt_rows = 0;                  // N * 3L: the most active inputs a horizon can have
  int active = 0;                     // active inputs this solve
  std::vector<int> active_offset;     // per leg block (k, i): its first column in U_a
  std::vector<int> active_column;     // U_a column -> U column
  std::vector<char> block_is_force;   // per leg block: stance (force active) or swing
  std::vector<int> step_active_end;   // per step: end of its inputs in U_a
  Eigen::MatrixXd H, Lt, dense;
  Eigen::VectorXd dense_m;
  std::vector<int> foot_nz;  // nonzero columns of one foot row of G (condense)
  Eigen::VectorXd q, g;
  double cost_offset = 0;             // ||M U + m||^2 = ||Lt U_a + q||^2 + cost_offset
  bool factor_ok = false;
  std::vector<double> candidate;
  std::vector<QpConstraint> constraints;
  ActiveSetQp qp;
  Eigen::VectorXd unconstrained, residual_scratch;
  Eigen::VectorXd x_scratch, xn_scratch;  // extract()'s rollout, sized once

  class Cost : public ceres::CostFunction {
   public:
    explicit Cost(const Impl& impl)
        : impl_(impl),
          scratch_u_(Eigen::VectorXd::Zero(impl.sqrt_rows)),
          dforce_(static_cast<std::size_t>(impl.N * impl.L), Mat3::Zero()),
          dvel_(static_cast<std::size_t>(impl.N * impl.L), Eigen::Vector2d::Zero()) {
      set_num_residuals(impl.sqrt_rows);
      for (int k = 0; k < impl.N; ++k)
        for (int i = 0; i < impl.L; ++i) {
          mutable_parameter_block_sizes()->push_back(force_block);
          mutable_parameter_block_sizes()->push_back(velocity_block);
        }
    }
    // r = Lt U_a + q (padded with zero rows), U_a the active inputs (stance
    // forces, swing foot velocities): the condensed cost less a constant,
    // with one row per active input (see condense()).
    bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
      const Impl& s = impl_;
      const int na = s.active;
      Eigen::Map<Eigen::VectorXd> r(residuals, s.sqrt_rows);
      Eigen::VectorXd& Ua = scratch_u_;
      s.active_inputs([&](std::size_t b) { return parameters[2 * b]; },
                      [&](std::size_t b) { return parameters[2 * b + 1]; }, Ua, &dforce_, &dvel_);
      r.head(na).noalias() = s.Lt.topLeftCorner(na, na).triangularView<Eigen::Upper>() * Ua.head(na);
      r.head(na) += s.q.head(na);
      r.tail(s.sqrt_rows - na).setZero();
      if (!jacobians) return r.allFinite();
      for (std::size_t b = 0; b < s.active_offset.size(); ++b) {
        const int off = s.active_offset[b];
        if (s.block_is_force[b]) {
          if (double* J = jacobians[2 * b]) {
            Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, force_block, Eigen::RowMajor>> Jm(J, s.sqrt_rows, force_block);
            Jm.setZero();
            // Lt is upper triangular: rows below off + 3 of these columns are zero.
            Jm.topRows(off + 3).noalias() = s.Lt.block(0, off, off + 3, 3) * dforce_[b];
          }
        } else if (double* J = jacobians[2 * b + 1]) {
          Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, velocity_block, Eigen::RowMajor>> Jm(J, s.sqrt_rows, velocity_block);
          Jm.setZero();
          Jm.topRows(off + 2).noalias() = s.Lt.block(0, off, off + 2, 2) * dvel_[b].asDiagonal();
        }
      }
      return r.allFinite();
    }

   private:
    const Impl& impl_;
    // Scratch; Ceres evaluates on one thread (num_threads = 1).
    mutable Eigen::VectorXd scratch_u_;
    mutable std::vector<Mat3> dforce_;
    mutable std::vector<Eigen::Vector2d> dvel_;
  };

  std::unique_ptr<Cost> cost;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<bool> block_constant;  // per parameter block
  ceres::Solver::Options options;

  Impl(const RobotModel& r, const MpcSettings& s)
      : robot(r),
        settings(s),
        dynamics(r),
        layout(dynamics.layout()),
        map{s.friction == FrictionParameterization::smooth, r.friction, r.max_normal_force, s.max_foot_speed} {
    if (s.steps < 1) throw std::invalid_argument("MpcSettings::steps must be >= 1");
    if (!(s.dt > 0)) throw std::invalid_argument("MpcSettings::dt must be > 0");
    if (s.max_iterations < 1) throw std::invalid_argument("MpcSettings::max_iterations must be >= 1");
    N = s.steps;
    L = r.leg_count();
    nx = layout.nx();
    nu = layout.nu();
    sqrt_rows = N * 3 * L;
    active_offset.assign(static_cast<std::size_t>(N * L), 0);
    block_is_force.assign(static_cast<std::size_t>(N * L), 0);
    active_column.reserve(static_cast<std::size_t>(sqrt_rows));
    step_active_end.assign(static_cast<std::size_t>(N), 0);
    dense.setZero(12, sqrt_rows);
    dense_m.setZero(12);
    foot_nz.reserve(static_cast<std::size_t>(sqrt_rows));
    H.setZero(sqrt_rows, sqrt_rows);
    Lt.setZero(sqrt_rows, sqrt_rows);
    q.setZero(sqrt_rows);
    g.setZero(sqrt_rows);
    unconstrained.setZero(sqrt_rows);
    residual_scratch.setZero(sqrt_rows);
    x_scratch.setZero(nx);
    xn_scratch.setZero(nx);
    theta.assign(static_cast<std::size_t>(N * L * block_stride), 0.0);
    steps.resize(static_cast<std::size_t>(N));
    rotation_op.resize(static_cast<std::size_t>(N + 1));
    G.setZero(nx, sqrt_rows);
    G_next.setZero(nx, sqrt_rows);
    h.setZero(nx);
    h_next.setZero(nx);
    x0_vec.setZero(nx);
    U.setZero(N * nu);
    constraints.reserve(static_cast<std::size_t>(N * L * 5));
    qp.reserve(sqrt_rows, N * L * 5);

    cost = std::make_unique<Cost>(*this);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    std::vector<double*> blocks;
    for (int b = 0; b < N * L; ++b) {
      blocks.push_back(&theta[static_cast<std::size_t>(b * block_stride)]);
      blocks.push_back(&theta[static_cast<std::size_t>(b * block_stride + force_block)]);
    }
    problem->AddResidualBlock(cost.get(), nullptr, blocks);
    for (int b = 0; b < N * L && !map.smooth; ++b) {
      double* f = blocks[static_cast<std::size_t>(2 * b)];
      double* v = blocks[static_cast<std::size_t>(2 * b + 1)];
      problem->SetParameterLowerBound(f, 0, 0.0);
      problem->SetParameterUpperBound(f, 0, robot.max_normal_force);
      for (int j = 1; j < 3; ++j) {
        problem->SetParameterLowerBound(f, j, -1.0);
        problem->SetParameterUpperBound(f, j, 1.0);
      }
      for (int j = 0; j < 2; ++j) {
        problem->SetParameterLowerBound(v, j, -s.max_foot_speed);
        problem->SetParameterUpperBound(v, j, s.max_foot_speed);
      }
    }
    block_constant.assign(static_cast<std::size_t>(2 * N * L), false);

    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.minimizer_type = ceres::TRUST_REGION;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.max_num_iterations = s.max_iterations;
    options.function_tolerance = s.function_tolerance;
    options.gradient_tolerance = 1e-10;
    options.parameter_tolerance = 1e-8;
    options.num_threads = 1;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
  }

  double* force_ptr(int k, int i) { return &theta[static_cast<std::size_t>((k * L + i) * block_stride)]; }
  double* velocity_ptr(int k, int i) { return force_ptr(k, i) + force_block; }

  void set_constant(int block, double* ptr, bool constant) {
    auto b = static_cast<std::size_t>(block);
    if (block_constant[b] == constant) return;
    if (constant) problem->SetParameterBlockConstant(ptr);
    else problem->SetParameterBlockVariable(ptr);
    block_constant[b] = constant;
  }

  // Build M, m (and the per-step linearisations) for this solve.
  // Which inputs the solver varies: stance forces (3 each) and swing foot
  // velocities (2 each), in step order. U_a is the vector of them.
  void select_active() {
    active_column.clear();
    for (int k = 0; k < N; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      for (int i = 0; i < L; ++i) {
        const auto b = static_cast<std::size_t>(k * L + i);
        active_offset[b] = static_cast<int>(active_column.size());
        block_is_force[b] = mode.stance(i);
        const int first = k * nu + (mode.stance(i) ? layout.force(i) : layout.foot_velocity(i));
        for (int c = 0; c < (mode.stance(i) ? 3 : 2); ++c) active_column.push_back(first + c);
      }
      step_active_end[static_cast<std::size_t>(k)] = static_cast<int>(active_column.size());
    }
    active = static_cast<int>(active_column.size());
  }

  // Condense the horizon into the cost ||Lt U_a + q||^2 + cost_offset.
  //  - the states are affine in the inputs: x_k = G_k U_a + h_k (G_k has
  //    columns only for inputs before step k);
  //  - the residuals of step k are the weighted errors of x_{k+1} (body and
  //    feet) and of u_k (forces, swing foot velocities: one input each, so
  //    they only add to the diagonal);
  //  - H = sum of those rows' outer products (the body rows dense, the feet
  //    rows sparse) + diagonal, = Lt^T Lt.
  void condense(const BodyState& x0, const Reference& ref) {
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
      if (settings.linearization == Linearization::fixed) linearize_fixed(dynamics, rk, op.rotation, settings.dt, lin);
      else dynamics.linearize(op, mode, settings.dt, lin);
      rotation_op[ku + 1] = rotation_op[ku] * so3::exp(settings.dt * op.angular_velocity);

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
          const double m_row = sw * (h_next[xr] - rn.feet(a, i));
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
      // cost: a swing leg's zero force pays a constant), and swing foot
      // velocities against the reference CoM velocity at t_k. (Against the
      // predicted CoM velocity, as the paper's text can be read, the term
      // pulls the body towards its fast swing feet: 1.13 m/s planned for a
      // 1 m/s command in a trot. See docs/design-notes.md.)
      for (int i = 0; i < L; ++i) {
        const int off = active_offset[static_cast<std::size_t>(k * L + i)];
        for (int a = 0; a < 3; ++a) {
          const double target = a == 2 ? mg / L : 0.0;
          const double mr = -sq_f[a] * target;
          mm += mr * mr;
          if (mode.stance(i)) {
            H(off + a, off + a) += sq_f[a] * sq_f[a];
            g[off + a] += sq_f[a] * mr;
          }
        }
        if (!mode.stance(i)) {
          for (int a = 0; a < 2; ++a) {
            const double mr = -sq_fv[a] * rk.velocity[a];
            mm += mr * mr;
            H(off + a, off + a) += sq_fv[a] * sq_fv[a];
            g[off + a] += sq_fv[a] * mr;
          }
        }
      }
      G.swap(G_next);
      h.swap(h_next);
      past = now;
    }
    // H = L L^T (in place, lower), Lt = L^T, q = L^-1 g.
    // Eigen's blocked in-place factorisation itself: Eigen::LLT would also
    // sum |H| column by column for an rcond() never asked for (8 % of the
    // condensing, perf on plan_bench). A NaN or inf anywhere in the lower
    // triangle reaches the diagonal of L (every L(i,i) is a square root of
    // H(i,i) less the squares of row i), so the diagonal and q are checked.
    using Factor = Eigen::Block<Eigen::MatrixXd, Eigen::Dynamic, Eigen::Dynamic>;
    Factor F = H.topLeftCorner(active, active);
    factor_ok = Eigen::internal::llt_inplace<double, Eigen::Lower>::blocked(F) == -1 && F.diagonal().allFinite();
    if (!factor_ok) return;
    Lt.topLeftCorner(active, active) = Hs.triangularView<Eigen::Lower>().transpose();
    q.head(active) = g.head(active);
    Hs.triangularView<Eigen::Lower>().solveInPlace(q.head(active));
    factor_ok = q.head(active).allFinite();
    if (!factor_ok) return;
    cost_offset = mm - q.head(active).squaredNorm();
  }

  void initialize(const Reference& ref, const MpcSolution* warm) {
    const double mg = robot.weight();
    const bool use_warm = warm && warm->parameters.size() == theta.size() && warm->modes.size() == modes.size();
    for (int k = 0; k < N; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      for (int i = 0; i < L; ++i) {
        double* f = force_ptr(k, i);
        double* v = velocity_ptr(k, i);
        const auto off = static_cast<std::size_t>((k * L + i) * block_stride);
        const bool same = use_warm && warm->modes[static_cast<std::size_t>(k)].stance(i) == mode.stance(i);
        if (mode.stance(i)) {
          if (same) {
            std::copy_n(warm->parameters.begin() + static_cast<std::ptrdiff_t>(off), force_block, f);
          } else {
            map.force_variables(mg / mode.stance_count(), 0.0, 0.0, f);
          }
          map.velocity_variables(0.0, 0.0, v);  // held constant, unused
        } else {
          map.force_variables(0.0, 0.0, 0.0, f);  // held constant, unused
          if (same) {
            std::copy_n(warm->parameters.begin() + static_cast<std::ptrdiff_t>(off + force_block), velocity_block, v);
          } else {
            const auto& rv = ref.steps[static_cast<std::size_t>(k)].velocity;
            map.velocity_variables(rv.x(), rv.y(), v);
          }
        }
        set_constant(2 * (k * L + i), f, !mode.stance(i));
        set_constant(2 * (k * L + i) + 1, v, mode.stance(i));
      }
    }
    // A second start: the optimum without the pyramid (one triangular solve,
    // the factor is at hand), pulled inside it. Where the pyramid is not
    // active this is the answer; elsewhere it is usually close. Keep the
    // better of the two starts.
    candidate = theta;
    Eigen::VectorXd& ua = unconstrained;
    ua.head(active) = -q.head(active);
    Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>().solveInPlace(ua.head(active));
    for (int k = 0; k < N; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      for (int i = 0; i < L; ++i) {
        const auto b = static_cast<std::size_t>(k * L + i);
        const int off = active_offset[b];
        double* t = &candidate[b * block_stride];
        if (mode.stance(i)) {
          // Pulled well inside: a start deep in the saturation of the smooth
          // map has no gradient to leave it by.
          const double floor = 0.1 * mg / mode.stance_count();
          const double fz = std::clamp(ua[off + 2], floor, 0.9 * robot.max_normal_force);
          map.force_variables(fz, std::clamp(ua[off] / (robot.friction * fz), -0.9, 0.9),
                              std::clamp(ua[off + 1] / (robot.friction * fz), -0.9, 0.9), t);
        } else {
          map.velocity_variables(ua[off], ua[off + 1], t + force_block);
        }
      }
    }
    if (cost_of(candidate) < cost_of(theta)) theta = candidate;
  }

  // U_a from the solver's variables: block b's force variables at
  // force_vars(b), its velocity variables at velocity_vars(b); the map's
  // Jacobians go to dforce / dvel when given.
  template <class ForceVars, class VelocityVars>
  void active_inputs(ForceVars force_vars, VelocityVars velocity_vars, Eigen::VectorXd& ua, std::vector<Mat3>* dforce,
                     std::vector<Eigen::Vector2d>* dvel) const {
    for (std::size_t b = 0; b < active_offset.size(); ++b) {
      const int off = active_offset[b];
      if (block_is_force[b]) {
        Vec3 f;
        map.force(force_vars(b), f, dforce ? &(*dforce)[b] : nullptr);
        ua.segment<3>(off) = f;
      } else {
        Eigen::Vector2d v;
        map.velocity(velocity_vars(b), v, dvel ? &(*dvel)[b] : nullptr);
        ua.segment<2>(off) = v;
      }
    }
  }

  // ||Lt U_a + q||^2 at the variables `t`.
  // Leaves U_a in `unconstrained` and the residual in `residual_scratch`.
  double cost_of(const std::vector<double>& t) {
    Eigen::VectorXd& ua = unconstrained;
    active_inputs([&](std::size_t b) { return &t[b * block_stride]; },
                  [&](std::size_t b) { return &t[b * block_stride + force_block]; }, ua, nullptr, nullptr);
    Eigen::VectorXd& r = residual_scratch;
    r.head(active).noalias() = Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>() * ua.head(active);
    r.head(active) += q.head(active);
    return r.head(active).squaredNorm();
  }

  // The QP over U_a directly: stance forces in the pyramid with f_z <= f_max,
  // swing foot speeds in their box. Leaves U_a in `unconstrained`, theta
  // set to match (for warm starts of the Ceres path).
  QpStatus solve_qp() {
    constraints.clear();
    const double mu = robot.friction, f_max = robot.max_normal_force, v_max = settings.max_foot_speed;
    for (std::size_t b = 0; b < active_offset.size(); ++b) {
      const int o = active_offset[b];
      if (block_is_force[b]) {
        constraints.push_back({{o + 2, o}, {mu, -1.0}, 0.0});      // mu fz - fx >= 0
        constraints.push_back({{o + 2, o}, {mu, 1.0}, 0.0});       // mu fz + fx >= 0
        constraints.push_back({{o + 2, o + 1}, {mu, -1.0}, 0.0});
        constraints.push_back({{o + 2, o + 1}, {mu, 1.0}, 0.0});
        constraints.push_back({{o + 2, -1}, {-1.0, 0.0}, -f_max});  // fz <= f_max
      } else {
        for (int a = 0; a < 2; ++a) {
          constraints.push_back({{o + a, -1}, {1.0, 0.0}, -v_max});
          constraints.push_back({{o + a, -1}, {-1.0, 0.0}, -v_max});
        }
      }
    }
    auto ua = unconstrained.head(active);
    const QpStatus st = qp.solve(Lt.topLeftCorner(active, active), g.head(active), constraints, ua);
    for (std::size_t b = 0; b < active_offset.size(); ++b) {
      const int o = active_offset[b];
      double* t = &theta[b * block_stride];
      if (block_is_force[b]) {
        const double fz = ua[o + 2];
        const double a = fz > 1e-12 ? ua[o] / (mu * fz) : 0.0, bb = fz > 1e-12 ? ua[o + 1] / (mu * fz) : 0.0;
        map.force_variables(fz, a, bb, t);
        map.velocity_variables(0.0, 0.0, t + force_block);
      } else {
        map.force_variables(0.0, 0.0, 0.0, t);
        map.velocity_variables(ua[o], ua[o + 1], t + force_block);
      }
    }
    return st;
  }

  // ||Lt U_a + q||^2 for U_a in `unconstrained`.
  double cost_of_inputs() {
    Eigen::VectorXd& r = residual_scratch;
    r.head(active).noalias() = Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>() * unconstrained.head(active);
    r.head(active) += q.head(active);
    return r.head(active).squaredNorm();
  }

  // The solution from U_a in `unconstrained` (and the variables theta).
  void extract(const BodyState& x0, MpcSolution& out) {
    // The square-root form loses ~1e-10 to rounding; a cost is never negative.
    out.cost = std::max(0.0, cost_of_inputs() + cost_offset);
    // All inputs: the active ones, zero elsewhere.
    U.setZero();
    for (int c = 0; c < active; ++c) U[active_column[static_cast<std::size_t>(c)]] = unconstrained[c];
    out.states.resize(static_cast<std::size_t>(N + 1));
    out.inputs.resize(static_cast<std::size_t>(N));
    out.states[0] = x0;
    Eigen::VectorXd& x = x_scratch;
    Eigen::VectorXd& xn = xn_scratch;
    x = x0_vec;
    for (int k = 0; k < N; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const LinearStep& lin = steps[ku];
      xn.noalias() = lin.A * x + lin.B * U.segment(k * nu, nu);
      xn += lin.d;
      x.swap(xn);
      out.states[ku + 1] = dynamics.from_vector(x, rotation_op[ku + 1]);
      BodyInput& in = out.inputs[ku];
      in.forces.setZero();
      in.foot_velocities.setZero();
      for (int i = 0; i < L; ++i) {
        in.forces.col(i) = U.segment<3>(k * nu + layout.force(i));
        in.foot_velocities.col(i) = U.segment<2>(k * nu + layout.foot_velocity(i));
      }
    }
    out.parameters = theta;
    out.modes = modes;
  }
};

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

void shift_warm_start(const MpcSolution& sol, int steps, MpcSolution& out) {
  const auto n = sol.modes.size();
  out.modes.resize(n);
  out.parameters.resize(sol.parameters.size());
  if (n == 0) return;
  const std::size_t per_step = sol.parameters.size() / n;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t from = std::min(k + static_cast<std::size_t>(std::max(steps, 0)), n - 1);
    out.modes[k] = sol.modes[from];
    std::copy_n(sol.parameters.begin() + static_cast<std::ptrdiff_t>(from * per_step), per_step,
                out.parameters.begin() + static_cast<std::ptrdiff_t>(k * per_step));
  }
}

Mpc::Mpc(const RobotModel& robot, const MpcSettings& settings)
    : impl_(std::make_unique<Impl>(robot, settings)), debug_(std::getenv("MCTS_GAIT_MPC_DEBUG") != nullptr) {}
Mpc::~Mpc() = default;
Mpc::Mpc(Mpc&&) noexcept = default;
Mpc& Mpc::operator=(Mpc&&) noexcept = default;
const MpcSettings& Mpc::settings() const noexcept { return impl_->settings; }
const RobotModel& Mpc::robot() const noexcept { return impl_->robot; }

MpcSolution Mpc::solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                       const MpcSolution* warm) {
  MpcSolution out;
  solve(x0, modes, reference, warm, out);
  return out;
}

void Mpc::solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                const MpcSolution* warm, MpcSolution& out) {
  Impl& s = *impl_;
  const auto start = std::chrono::steady_clock::now();
  out.iterations = 0;
  out.message.clear();
  auto fail = [&](MpcStatus st, std::string why) {
    out.status = st;
    out.message = std::move(why);
    out.solve_time = std::chrono::steady_clock::now() - start;
  };
  if (static_cast<int>(modes.size()) != s.N)
    return fail(MpcStatus::invalid_input, "expected " + std::to_string(s.N) + " contact modes, got " + std::to_string(modes.size()));
  for (const auto& md : modes)
    if (md.legs() != s.L) return fail(MpcStatus::invalid_input, "a contact mode has " + std::to_string(md.legs()) + " legs, the robot " + std::to_string(s.L));
  if (static_cast<int>(reference.steps.size()) < s.N + 1)
    return fail(MpcStatus::invalid_input, "the reference has " + std::to_string(reference.steps.size()) + " steps, need " + std::to_string(s.N + 1));
  if (!x0.finite()) return fail(MpcStatus::invalid_input, "the initial state is not finite");
  for (std::size_t k = 0; k <= static_cast<std::size_t>(s.N); ++k) {
    const auto& r = reference.steps[k];
    if (!(r.position.allFinite() && r.velocity.allFinite() && r.rotation.allFinite() && r.angular_velocity.allFinite() &&
          r.feet.allFinite()))
      return fail(MpcStatus::invalid_input, "reference step " + std::to_string(k) + " is not finite");
  }
  s.modes = modes;
  s.condense(x0, reference);
  if (!s.factor_ok) return fail(MpcStatus::solver_failed, "the condensed problem is not finite or not positive definite");
  if (s.settings.solver == MpcSolver::active_set) {
    const QpStatus st = s.solve_qp();
    out.iterations = s.qp.iterations();
    if (st != QpStatus::optimal)
      return fail(MpcStatus::solver_failed, st == QpStatus::infeasible        ? "active-set QP: infeasible"
                                            : st == QpStatus::iteration_limit ? "active-set QP: iteration limit"
                                                                              : "active-set QP: not finite");
    s.extract(x0, out);
    if (!std::isfinite(out.cost)) return fail(MpcStatus::solver_failed, "the solution is not finite");
    out.status = MpcStatus::ok;
    out.solve_time = std::chrono::steady_clock::now() - start;
    return;
  }
  s.initialize(reference, warm);

  ceres::Solver::Summary summary;
  ceres::Solve(s.options, s.problem.get(), &summary);
  // MCTS_GAIT_MPC_DEBUG=1 prints Ceres' report of every solve (for tuning).
  if (debug_) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
  out.iterations = static_cast<int>(summary.iterations.size());
  s.cost_of(s.theta);  // U_a of the solver's variables into `unconstrained`
  s.extract(x0, out);
  const bool finite = std::isfinite(out.cost) && std::all_of(s.theta.begin(), s.theta.end(), [](double v) { return std::isfinite(v); });
  if (!finite) {
    fail(MpcStatus::solver_failed, "the solution is not finite");
  } else if (summary.termination_type == ceres::CONVERGENCE) {
    out.status = MpcStatus::ok;
  } else if (summary.termination_type == ceres::NO_CONVERGENCE) {
    out.status = MpcStatus::not_converged;
    out.message = summary.message;
  } else {
    out.status = MpcStatus::solver_failed;
    out.message = summary.message;
  }
  out.solve_time = std::chrono::steady_clock::now() - start;
}

}  // namespace legged
