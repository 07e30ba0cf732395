#include "legged/mpc/condensed_problem.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "cholesky.hpp"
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
  std::vector<ContactMode> modes;
  BodyState x0;

  int capacity = 0;                                 // the most active inputs a horizon can have
  int active = 0;                                   // active inputs this build
  std::vector<InputBlock> blocks;                   // per (k, i)
  std::vector<int> active_column;                   // u column -> column of the full input vector
  std::vector<int> step_count;                      // per step: its active inputs
  std::vector<int> step_offset;                     // per step: where its inputs start in u
  std::vector<Eigen::Vector2d> velocity_reference;  // per step
  // Forward pass: the free trajectory h, per state x_k its weighed error and
  // the weights; per input its weight and linear term.
  Eigen::VectorXd h, h_next, x0_vec;
  std::vector<Eigen::VectorXd> error, weight;
  Eigen::VectorXd input_weight, input_linear;
  // Riccati workspace, of fixed capacity (nx <= 30, a step's inputs <= 30):
  // no heap, and Eigen's small-product kernels.
  static constexpr int max_nx = 12 + 3 * max_legs, max_step = 5 * max_legs;
  using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_nx, max_nx>;
  using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_nx, 1>;
  SmallMat Ph_, Y_, PB_, M_, K_;
  Eigen::Matrix<double, 12, Eigen::Dynamic, 0, 12, max_nx> E_;     // A - I, the body's rows
  Eigen::Matrix<double, 12, Eigen::Dynamic, 0, 12, max_step> Bb_;  // B_k's body rows
  SmallVec sh_, s_;
  Eigen::MatrixXd Kt;  // per input (row of u): K_k's row
  // B's structure (SrbDynamics::linearize): a force moves the body only; a
  // foot velocity moves its own foot only, one entry (its foot_row, of
  // value foot_coef), which stays in G_k as A is the identity in the feet.
  std::vector<int> foot_row;      // per u column: that row of x, or -1 (a force)
  std::vector<double> foot_coef;  // per u column: B's entry there
  Eigen::MatrixXd G;              // body rows of the deviation of x_k per input
  Eigen::MatrixXd Lt;
  Eigen::VectorXd q, g;
  double cost_offset = 0;       // J = ||Lt u + q||^2 + cost_offset
  double cost_at_zero = 0;      // J(0)
  bool factor_ready = false;    // Lt off the diagonal formed (form_factor())
  bool gradient_ready = false;  // g formed (form_gradient())
  // The dense condensing for short horizons: H's sums and its Cholesky
  // factor cost less than the Riccati pass there (measured: plan_bench,
  // tree horizons 3-7 faster dense, 8 and longer faster by Riccati).
  static constexpr int dense_max_steps = 7;    // (condense_dense's per-step arrays are this long)
  bool riccati = true;                         // the factor by the Riccati recursion (else dense)
  std::vector<std::pair<int, int>> e_blocks_;  // Riccati: E's non-zero 3 x 3 blocks (row, column block)
  Eigen::MatrixXd H,
      dense;  // dense condensing: H (lower); per step k, columns 6k..6k+5: its weighed xi, omega rows, transposed
  std::vector<int> input_step;                 // dense: the step of each u column
  std::vector<std::vector<int>> foot_columns;  // dense: per foot row of x, the u columns moving it
  // Dense: the translational rows' share of H and g by step (see
  // condense_dense()): per axis a, S_a(j1, j2) and t(j, a).
  std::array<Eigen::MatrixXd, 3> trans_h;
  Eigen::MatrixXd trans_g;
  std::vector<QpConstraint> constraints;
  mutable Eigen::VectorXd full_u, x_scratch, xn_scratch, residual;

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

  // Which inputs vary. With the Riccati factor u holds the steps last first
  // (step N-1's inputs at the front, step 0's at the back): in that order
  // the Cholesky factor of the condensed Hessian is what a Riccati
  // recursion gives (condense()); with the dense condensing, in time order.
  // Per step leg by leg, a leg's force (3) before its foot velocity (2).
  void select_active() {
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

  // Condense the horizon into the cost ||Lt u + q||^2 + cost_offset, Lt
  // upper triangular, by a Riccati recursion (the structure-exploiting
  // condensing of Frison's thesis, DTU 2015, and HPIPM):
  //  - forwards, the linearisation x_{k+1} = A_k x_k + B_k u_k + d_k about
  //    the reference, the free trajectory h_k (all u = 0) and the errors
  //    e_{k+1} = h_{k+1} - r_{k+1} the cost weighs (W_{k+1}, diagonal);
  //  - backwards, the cost-to-go of a deviation dx_k from h_k, dx' P_k dx +
  //    2 s_k' dx. Step k's terms in u_k (its inputs' own diagonal R_k, rho_k
  //    and what they do to x_{k+1}, weighed by Ph = W_{k+1} + P_{k+1}) are
  //    the square ||Lambda_k' u_k + K_k dx_k + q_k||^2 less a quadratic in
  //    dx_k, with Lambda_k Lambda_k' = R_k + B_k' Ph B_k, K_k = Lambda_k^-1
  //    B_k' Ph A_k and q_k = Lambda_k^-1 (B_k' sh + rho_k);
  //  - forwards again, dx_k = G_k u (the inputs before step k), so step k's
  //    rows of Lt are [Lambda_k', K_k G_k]: upper triangular because u holds
  //    the later steps first.
  // That is the Cholesky factor of H = Lt' Lt, block by block, in O(N)
  // small products (and the N^2 / 2 blocks K_k G_k) instead of H's O(N^2)
  // outer products and its O(N^3) factorisation.
  bool condense(const Reference& ref) {
    const double mg = robot.weight();
    const MpcWeights& w = settings.weights;
    // The body rows' weights (p, v, xi, omega) and the feet's.
    Eigen::Matrix<double, 12, 1> w_body, ref_body;
    w_body << w.position, w.velocity, w.orientation, w.angular_velocity;
    const Vec3& w_f = w.force;
    const Eigen::Vector2d& w_fv = w.foot_velocity;

    select_active();
    // Operating points: the reference pose and turn rate, feet where they are
    // (stance) or where they are headed (after a swing), forces sharing the
    // weight among the stance legs.
    rotation_op[0] = ref.steps[0].rotation;
    Feet nominal_feet = x0.feet;
    OperatingPoint op;
    dynamics.to_vector(x0, rotation_op[0], x0_vec);
    h = x0_vec;
    double mm = 0;  // the cost at u = 0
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
      if (settings.linearization == Linearization::fixed)
        linearize_fixed(dynamics, rk, op.rotation, dt, lin);
      else
        dynamics.linearize(op, mode, dt, lin);
      rotation_op[ku + 1] = rotation_op[ku] * so3::exp(dt * op.angular_velocity);
      h_next.noalias() = lin.A * h;
      h_next += lin.d;
      h.swap(h_next);

      // The weighed rows of x_{k+1}: p, v, xi, omega against the reference
      // at t_{k+1}, and the feet (x, y) against their foothold references.
      Eigen::VectorXd& e = error[ku + 1];
      Eigen::VectorXd& wk = weight[ku + 1];
      ref_body << rn.position, rn.velocity, Vec3::Zero(), rn.angular_velocity;
      e.head<12>() = h.head<12>() - ref_body;
      wk.head<12>() = w_body;
      for (int i = 0; i < L; ++i) {
        const int xr = layout.foot(i);
        for (int a = 0; a < 2; ++a) {
          // A foot that swings in step k is held to its foothold at t_{k+1}
          // (the touchdown row included); one that stands, to the point
          // under its hip. Against the foothold in stance too, the stance
          // rows pulled every touchdown a second Raibert offset ahead:
          // measured in the closed loop, 0.12 m ahead of the hip at 0.5 m/s
          // for an offset of 0.06, and the leg straight (knee through zero)
          // from 1.5 m/s (docs/design-notes.md).
          const double foot_ref = rn.feet(a, i) - (mode.stance(i) ? rn.foot_offset[a] : 0.0);
          e[xr + a] = h[xr + a] - foot_ref;
          wk[xr + a] = w.foot[a];
        }
        e[xr + 2] = 0.0;  // the foot's height is not weighed
        wk[xr + 2] = 0.0;
      }
      mm += e.dot(wk.cwiseProduct(e));

      // Step k's own inputs: forces against mg / N_leg (all legs, as the
      // paper's cost: a leg without a force input pays the constant), foot
      // velocities against the reference CoM velocity at t_k. (Against the
      // predicted CoM velocity, as the paper's text can be read, the term
      // pulls the body towards its fast swing feet: 1.13 m/s planned for a
      // 1 m/s command in a trot. See docs/design-notes.md.) One input each:
      // r_c (u_c - target)^2 = r_c u_c^2 + 2 rho_c u_c + r_c target^2.
      for (int i = 0; i < L; ++i) {
        const InputBlock& b = blocks[static_cast<std::size_t>(k * L + i)];
        for (int a = 0; a < 3; ++a) {
          const double target = a == 2 ? mg / L : 0.0;
          mm += w_f[a] * target * target;
          if (b.force >= 0) {
            input_weight[b.force + a] = w_f[a];
            input_linear[b.force + a] = -w_f[a] * target;
          }
        }
        if (b.velocity >= 0)
          for (int a = 0; a < 2; ++a) {
            mm += w_fv[a] * rk.velocity[a] * rk.velocity[a];
            input_weight[b.velocity + a] = w_fv[a];
            input_linear[b.velocity + a] = -w_fv[a] * rk.velocity[a];
          }
      }
    }

    if (!riccati) return condense_dense(mm);

    // Backwards: the cost-to-go and, step by step, the factor's diagonal
    // blocks, K_k and q_k. A = I + E with E nonzero only in the body's 12
    // rows (SrbDynamics::linearize: the identity in the feet), so Ph A = Ph
    // + Ph E and A' Y = Y + E' Y take 12 of nx rows (one product each; the
    // 9 rows E has were two, slower); B_k takes its 12 body rows and one
    // foot entry per foot velocity.
    Ph_.setZero(nx, nx);
    Ph_.diagonal() = weight[static_cast<std::size_t>(N)];
    sh_ = weight[static_cast<std::size_t>(N)].cwiseProduct(error[static_cast<std::size_t>(N)]);
    auto Lt_active = Lt.topLeftCorner(active, active);
    for (int k = N - 1; k >= 0; --k) {
      const auto ku = static_cast<std::size_t>(k);
      const LinearStep& lin = steps[ku];
      const int m = step_count[ku], o = step_offset[ku];
      E_ = lin.A.topRows<12>();
      E_.leftCols<12>().diagonal().array() -= 1.0;
      Bb_.resize(12, m);
      for (int c = 0; c < m; ++c) {
        const auto uc = static_cast<std::size_t>(o + c);
        const int col = active_column[uc] - k * nu;
        Bb_.col(c) = lin.B.col(col).head<12>();
        foot_coef[uc] = foot_row[uc] >= 0 ? lin.B(foot_row[uc], col) : 0.0;
      }
      // E's 3 x 3 blocks that are not zero (read off this step's matrix,
      // not assumed): at most 6 + L of 4 (4 + L) (p from v; xi from xi, omega;
      // omega from p, xi, omega and the stance feet), so the products with
      // E below go block by block, in plain loops (measured: mpc_bench
      // BM_ControlSolve*; Eigen's products of nx x 3 by 3 x 3 blocks were
      // slower than the whole 12-row product).
      e_blocks_.clear();
      for (int rb = 0; rb < 4; ++rb)
        for (int cb = 0; cb < nx / 3; ++cb)
          if (E_.block<3, 3>(3 * rb, 3 * cb).cwiseAbs().maxCoeff() != 0.0 ||
              !E_.block<3, 3>(3 * rb, 3 * cb).allFinite())
            e_blocks_.push_back({rb, cb});
      // PB = Ph B_k; M = R_k + B_k' Ph B_k = Lambda Lambda'.
      PB_.resize(nx, m);
      PB_.noalias() = Ph_.leftCols<12>() * Bb_;
      for (int c = 0; c < m; ++c) {
        const auto uc = static_cast<std::size_t>(o + c);
        if (foot_row[uc] < 0) continue;
        PB_.col(c) += foot_coef[uc] * Ph_.col(foot_row[uc]);
      }
      M_.resize(m, m);
      M_.noalias() = Bb_.transpose() * PB_.topRows<12>();
      for (int c = 0; c < m; ++c) {
        const auto uc = static_cast<std::size_t>(o + c);
        if (foot_row[uc] < 0) continue;
        M_.row(c) += foot_coef[uc] * PB_.row(foot_row[uc]);
      }
      M_.diagonal() += input_weight.segment(o, m);
      if (detail::cholesky_lower_unblocked(M_) != -1) return false;
      const auto Lambda = M_.triangularView<Eigen::Lower>();
      // K = Lambda^-1 PB' A = Lambda^-1 (PB' + PB9' E); q_k = Lambda^-1 (B_k' sh + rho_k).
      K_ = PB_.transpose();
      add_times_e_blocks(PB_.transpose(), K_);
      Lambda.solveInPlace(K_);
      auto qk = q.segment(o, m);
      qk.noalias() = Bb_.transpose() * sh_.head<12>();
      for (int c = 0; c < m; ++c) {
        const auto uc = static_cast<std::size_t>(o + c);
        if (foot_row[uc] >= 0) qk[c] += foot_coef[uc] * sh_[foot_row[uc]];
      }
      qk += input_linear.segment(o, m);
      Lambda.solveInPlace(qk);
      // Lt's diagonal block (upper; its lower part stays zero) and K's rows.
      Lt_active.block(o, o, m, m).triangularView<Eigen::Upper>() = M_.transpose();
      Kt.middleRows(o, m) = K_;
      if (k == 0) break;
      // Ph_k = W_k + A' Ph A - K' K, sh_k = W_k e_k + A' sh - K' q_k.
      Y_ = Ph_;
      add_times_e_blocks(Ph_, Y_);
      s_ = sh_;
      s_.noalias() += E_.transpose() * sh_.head<12>();
      s_.noalias() -= K_.transpose() * qk;
      Ph_ = Y_;
      add_e_blocks_transposed_times(Y_, Ph_);
      Ph_.noalias() -= K_.transpose() * K_;
      Ph_.diagonal() += weight[ku];
      sh_ = s_ + weight[ku].cwiseProduct(error[ku]);
    }

    // q and the cost's constant; Lt's blocks off the diagonal and g wait
    // until a solver asks for them (form_factor()).
    const auto qa = q.head(active);
    if (!qa.allFinite()) return false;
    cost_at_zero = mm;
    cost_offset = mm - qa.squaredNorm();
    factor_ready = false;
    gradient_ready = false;
    return std::isfinite(cost_offset);
  }

  // out += in E on E's non-zero blocks (in: r x 12 or more columns, out:
  // r x nx): out's column 3 cb + j gains in's columns 3 rb + q times
  // E(3 rb + q, 3 cb + j), column by column.
  template <class In, class Out>
  void add_times_e_blocks(const In& in, Out& out) const {
    const Eigen::Index r = out.rows();
    for (const auto& [rb, cb] : e_blocks_)
      for (int j = 0; j < 3; ++j) {
        double* o = out.col(3 * cb + j).data();
        const double e0 = E_(3 * rb, 3 * cb + j), e1 = E_(3 * rb + 1, 3 * cb + j), e2 = E_(3 * rb + 2, 3 * cb + j);
        for (Eigen::Index i = 0; i < r; ++i)
          o[i] += in(i, 3 * rb) * e0 + in(i, 3 * rb + 1) * e1 + in(i, 3 * rb + 2) * e2;
      }
  }
  // out += E' in on E's non-zero blocks (in, out: nx x c): out's row
  // 3 cb + j gains in's rows 3 rb + q times E(3 rb + q, 3 cb + j).
  template <class In, class Out>
  void add_e_blocks_transposed_times(const In& in, Out& out) const {
    const Eigen::Index c = out.cols();
    for (const auto& [rb, cb] : e_blocks_) {
      const Eigen::Matrix3d e = E_.block<3, 3>(3 * rb, 3 * cb);
      for (Eigen::Index i = 0; i < c; ++i) {
        const double* a = in.col(i).data() + 3 * rb;
        double* o = out.col(i).data() + 3 * cb;
        for (int j = 0; j < 3; ++j) o[j] += e(0, j) * a[0] + e(1, j) * a[1] + e(2, j) * a[2];
      }
    }
  }

  // G_{k+1} = A_k G_k on the u columns [first, first + count): the body rows
  // from the body's and, for a foot velocity, its foot's one entry (A is the
  // identity in the feet, so that entry stays foot_coef). Column by column
  // in A's 3 x 3 blocks (SrbDynamics::linearize): p' = p + dt v, v' = v, xi'
  // from xi and omega, omega' from p, xi, omega and the moving foot: 48 of
  // the 12 x 12 product's 144 multiplications, measured 2.6x faster than
  // that product (mpc_bench BM_RolloutBuild*).
  void propagate(const LinearStep& lin, int first, int count) {
    constexpr int p = StateLayout::p, v = StateLayout::v, xi = StateLayout::xi, om = StateLayout::omega;
    const auto& A = lin.A;
    const Vec3 dt_pv = A.block<3, 3>(p, v).diagonal();
    const Mat3 a_xx = A.block<3, 3>(xi, xi), a_xo = A.block<3, 3>(xi, om);
    const Mat3 a_op = A.block<3, 3>(om, p), a_ox = A.block<3, 3>(om, xi), a_oo = A.block<3, 3>(om, om);
    for (int c = 0; c < count; ++c) {
      const auto uc = static_cast<std::size_t>(first + c);
      double* column = G.col(first + c).data();
      Eigen::Map<Vec3> gp(column + p), gx(column + xi), go(column + om);
      const Eigen::Map<const Vec3> gv(column + v);
      Vec3 o = a_op * gp + a_ox * gx + a_oo * go;
      if (foot_row[uc] >= 0) o += foot_coef[uc] * A.block<3, 1>(om, foot_row[uc]);
      const Vec3 x = a_xx * gx + a_xo * go;
      gx = x;
      go = o;
      gp += dt_pv.cwiseProduct(gv);
    }
  }

  // H's lower triangle, its first n rows and columns, set to the sum over
  // steps k of D_k' D_k: D_k the weighed xi and omega rows of x_{k+1}
  // (`dense`'s columns 6k..6k+5, transposed; zero in the columns of later
  // steps' inputs), so H(i, c) = sum_{k >= step(i)} sum_r D_k(r, i) D_k(r,
  // c), i >= c. The first of H's sums: written, not added, so H needs no
  // zeroing. Four columns at a time in register tiles of rows
  // (detail::simd, as the Cholesky's), summed over every step before H is
  // stored: one load of D_k(r, i) serves four columns, and H is written
  // once, not read and written once a step. Measured (mpc_bench
  // BM_RolloutBuild*) faster than one rank-6 update a step, itself 2x
  // faster than Eigen's rankUpdate at the rollout's sizes, whose panel
  // packing costs more than the products there.
  template <int R>
  void xo_tile(int c, int i, int from) {
    using V = typename detail::simd::Vec<R>::type;
    const int ld = static_cast<int>(dense.outerStride());
    const double* d = dense.data();
    V acc[4] = {}, l;
    for (int col = 6 * input_step[static_cast<std::size_t>(i)]; col < 6 * N; ++col) {
      const double* dc = d + col * ld;
      __builtin_memcpy(&l, dc + i, sizeof l);
      acc[0] += l * dc[c];
      acc[1] += l * dc[c + 1];
      acc[2] += l * dc[c + 2];
      acc[3] += l * dc[c + 3];
    }
    detail::simd::store_lower_tile<R>(H.data(), H.outerStride(), c, i, from, acc);
  }
  void set_xo_rows(int n) {
    constexpr int R = detail::simd::tile_rows;
    int c = 0;
    for (; c + 4 <= n && n - c >= R; c += 4)
      detail::simd::for_row_tiles<R>(c, n, [&](std::ptrdiff_t i, std::ptrdiff_t from) {
        xo_tile<R>(c, static_cast<int>(i), static_cast<int>(from));
      });
    for (; c < n; ++c) {
      double* h = H.col(c).data();
      for (int i = c; i < n; ++i) {
        double sum = 0;
        for (int col = 6 * input_step[static_cast<std::size_t>(i)]; col < 6 * N; ++col)
          sum += dense(i, col) * dense(c, col);
        h[i] = sum;
      }
    }
  }

  // The dense condensing (short horizons, u in time order): H = sum over
  // steps of the weighed rows' outer products, x_{k+1}'s deviation G_{k+1}
  // u, plus the inputs' own diagonal; g alike; then H = L L', Lt = L', q =
  // L^-1 g. The steps' linearisations, errors and weights are condense()'s
  // first pass. By row group of x_{k+1} (SrbDynamics::linearize):
  //  - xi and omega: dense in u, summed into H in one pass at the end
  //    (set_xo_rows);
  //  - p and v: a force moves them through v' = v + dt/m f (the same for
  //    every leg, axis by axis) and p' = p + dt v, a foot velocity not at
  //    all, so their rows of G_{k+1} are, per axis a, one number per step j
  //    for all of step j's forces along a (gamma_a(j), read off any of them).
  //    Their share of H is S_a(j1, j2) = sum_k w gamma gamma' on the
  //    same-axis force pairs, formed per pair of steps and spread at the end
  //    (half the rank-12 update's work: mpc_bench BM_RolloutBuild*);
  //  - the feet: one entry foot_coef per velocity input of that foot and axis
  //    up to step k (foot_columns).
  bool condense_dense(double mm) {
    constexpr int p = StateLayout::p, v = StateLayout::v, xi = StateLayout::xi;
    for (auto& cols : foot_columns) cols.clear();
    for (auto& t : trans_h) t.setZero();
    trans_g.setZero();
    auto Hs = H.topLeftCorner(active, active);  // its lower triangle written whole by set_xo_rows()
    auto ga = g.head(active);
    ga.setZero();
    auto Gb = G.leftCols(active);
    // Per step, the u column of its first force (-1: no force), whose p and
    // v rows stand for all of that step's forces.
    auto first_force = [&](int k) {
      for (int i = 0; i < L; ++i) {
        const int f = blocks[static_cast<std::size_t>(k * L + i)].force;
        if (f >= 0) return f;
      }
      return -1;
    };
    for (int k = 0; k < N; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const int m = step_count[ku], o = step_offset[ku], now = o + m;
      const LinearStep& lin = steps[ku];
      if (o > 0) propagate(lin, 0, o);  // the inputs before step k: the first o columns
      for (int c = o; c < now; ++c) {
        const auto uc = static_cast<std::size_t>(c);
        const int col = active_column[uc] - k * nu;
        Gb.col(c) = lin.B.col(col).head<12>();
        foot_coef[uc] = foot_row[uc] >= 0 ? lin.B(foot_row[uc], col) : 0.0;
        if (foot_row[uc] >= 0) foot_columns[static_cast<std::size_t>(foot_row[uc] - StateLayout::feet)].push_back(c);
      }
      const Eigen::VectorXd& e = error[ku + 1];
      const Eigen::VectorXd& w = weight[ku + 1];
      // xi and omega rows of x_{k+1}.
      // (8 doubles behind the 6: GCC's -Warray-bounds reads the AVX-512
      // kernels' loads as past a 6-vector's end.)
      std::array<double, 8> se_data{};
      Eigen::Map<Eigen::Matrix<double, 6, 1>> se(se_data.data());
      auto dk = dense.middleCols(6 * k, 6);
      for (int r = 0; r < 6; ++r) {
        const double sw = std::sqrt(w[xi + r]);
        dk.col(r).head(now) = sw * Gb.row(xi + r).head(now).transpose();
        dk.col(r).segment(now, active - now).setZero();
        se[r] = sw * e[xi + r];
      }
      for (int c = o; c < now; ++c) input_step[static_cast<std::size_t>(c)] = k;
      ga.head(now).noalias() += dk.topRows(now) * se;
      // p and v rows: per pair of steps up to k with forces, per axis.
      for (int j1 = 0; j1 <= k; ++j1) {
        const int f1 = first_force(j1);
        if (f1 < 0) continue;
        for (int a = 0; a < 3; ++a) {
          const double p1 = w[p + a] * G(p + a, f1 + a), v1 = w[v + a] * G(v + a, f1 + a);
          trans_g(j1, a) += p1 * e[p + a] + v1 * e[v + a];
          for (int j2 = 0; j2 <= j1; ++j2) {
            const int f2 = first_force(j2);
            if (f2 >= 0) trans_h[static_cast<std::size_t>(a)](j1, j2) += p1 * G(p + a, f2 + a) + v1 * G(v + a, f2 + a);
          }
        }
      }
    }
    set_xo_rows(active);
    // The inputs' own weights.
    for (int c = 0; c < active; ++c) {
      H(c, c) += input_weight[c];
      ga[c] += input_linear[c];
    }
    // The feet rows: a foot row of G_{k+1} is foot_coef on the velocity
    // inputs of that foot and axis up to step k (foot_columns, ascending),
    // so a pair of them, c1 >= c2, shares the foot rows of every step from
    // c1's on: their weights summed from the end (steps whose weight is 0
    // left out, as a row that costs nothing).
    std::array<double, dense_max_steps> w_from{}, we_from{};
    for (std::size_t fr = 0; fr < foot_columns.size(); ++fr) {
      const auto& cols = foot_columns[fr];
      if (cols.empty()) continue;
      const int r = StateLayout::feet + static_cast<int>(fr);
      double sw = 0, swe = 0;
      for (int k = N - 1; k >= 0; --k) {
        const double wk = weight[static_cast<std::size_t>(k + 1)][r];
        if (wk != 0.0) {
          sw += wk;
          swe += wk * error[static_cast<std::size_t>(k + 1)][r];
        }
        w_from[static_cast<std::size_t>(k)] = sw;
        we_from[static_cast<std::size_t>(k)] = swe;
      }
      for (std::size_t i1 = 0; i1 < cols.size(); ++i1) {
        const int c1 = cols[i1];
        const auto k1 = static_cast<std::size_t>(input_step[static_cast<std::size_t>(c1)]);
        const double f1 = foot_coef[static_cast<std::size_t>(c1)];
        ga[c1] += f1 * we_from[k1];
        const double a1 = f1 * w_from[k1];
        for (std::size_t i2 = 0; i2 <= i1; ++i2) H(c1, cols[i2]) += a1 * foot_coef[static_cast<std::size_t>(cols[i2])];
      }
    }
    // The p and v rows' share, spread over the same-axis force pairs (H's
    // lower triangle: step j1 >= j2, and within a step leg i1 >= i2).
    for (int j1 = 0; j1 < N; ++j1)
      for (int i1 = 0; i1 < L; ++i1) {
        const int c1 = blocks[static_cast<std::size_t>(j1 * L + i1)].force;
        if (c1 < 0) continue;
        for (int a = 0; a < 3; ++a) ga[c1 + a] += trans_g(j1, a);
        for (int j2 = 0; j2 <= j1; ++j2)
          for (int i2 = 0; i2 < (j2 == j1 ? i1 + 1 : L); ++i2) {
            const int c2 = blocks[static_cast<std::size_t>(j2 * L + i2)].force;
            if (c2 < 0) continue;
            for (int a = 0; a < 3; ++a) H(c1 + a, c2 + a) += trans_h[static_cast<std::size_t>(a)](j1, j2);
          }
      }
    // H = L L' (in place, lower), Lt = L', q = L^-1 g. A NaN or inf
    // anywhere in the lower triangle reaches L's diagonal.
    if (detail::cholesky_lower_in_place(Hs) != -1 || !Hs.diagonal().allFinite()) return false;
    Lt.topLeftCorner(active, active).triangularView<Eigen::Upper>() = Hs.transpose();  // (its lower part stays 0)
    auto qa = q.head(active);
    qa = ga;
    detail::cholesky_lower_solve(Hs, qa);
    if (!qa.allFinite()) return false;
    cost_at_zero = mm;
    cost_offset = mm - qa.squaredNorm();
    factor_ready = true;
    gradient_ready = true;  // g is ga
    return std::isfinite(cost_offset);
  }

  // Lt's blocks off the diagonal, K_k G_k. The unconstrained
  // minimum does not need them (unconstrained_minimum() runs the Riccati
  // feedback forwards): the exact QP forms them only when a constraint is
  // violated there.
  void form_factor() {
    if (factor_ready || active == 0 || !riccati) return;  // formed (dense: at build), or no problem built
    factor_ready = true;
    auto Lt_active = Lt.topLeftCorner(active, active);
    // Forwards again: G_k, the body rows of x_k's deviation per input before
    // step k (their columns at the back of u; a foot velocity's foot entry
    // is its foot_coef), and step k's rows K_k G_k.
    auto Gb = G.leftCols(active);
    int past = 0;  // inputs before step k: the last `past` columns of u
    for (int k = 0; k < N; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const int m = step_count[ku], o = step_offset[ku];
      const LinearStep& lin = steps[ku];
      if (past > 0) {
        const int first = active - past;
        auto Gc = Gb.rightCols(past);
        const auto Kk = Kt.middleRows(o, m);
        auto Ub = Lt_active.block(o, first, m, past);
        Ub.noalias() = Kk.leftCols<12>() * Gc;
        for (int c = 0; c < past; ++c) {
          const auto uc = static_cast<std::size_t>(first + c);
          if (foot_row[uc] >= 0) Ub.col(c) += foot_coef[uc] * Kk.col(foot_row[uc]);
        }
        propagate(lin, first, past);
      }
      for (int c = 0; c < m; ++c) {
        const auto uc = static_cast<std::size_t>(o + c);
        Gb.col(o + c) = lin.B.col(active_column[uc] - k * nu).head<12>();
      }
      past += m;
    }
  }

  // g = Lt' q (J = u'Hu + 2 g'u + ...): for the solvers that take the
  // gradient form (Ceres, the MIQP); the exact QP takes q.
  void form_gradient() {
    form_factor();
    if (gradient_ready || active == 0) return;
    gradient_ready = true;
    const auto Lt_active = Lt.topLeftCorner(active, active);
    g.head(active).noalias() = Lt_active.triangularView<Eigen::Upper>().transpose() * q.head(active);
  }

  // u = argmin J without the constraint rows: the Riccati feedback, forwards
  // (Lambda_k' u_k = -(K_k dx_k + q_k), dx_{k+1} = A_k dx_k + B_k u_k).
  void unconstrained_minimum(Eigen::Ref<Eigen::VectorXd> u) const {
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

  // dx <- A_k dx + B_k u_k.
  void advance(int k, const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::VectorXd& dx, Eigen::VectorXd& dn) const {
    const auto ku = static_cast<std::size_t>(k);
    const LinearStep& lin = steps[ku];
    const int m = step_count[ku], o = step_offset[ku];
    dn.noalias() = lin.A * dx;
    for (int c = 0; c < m; ++c) dn += lin.B.col(active_column[static_cast<std::size_t>(o + c)] - k * nu) * u[o + c];
    dx.swap(dn);
  }

  // J(u) from the prediction: J(0) plus what u changes (dx_k, the deviation
  // from the free trajectory, against W_k and e_k; the inputs' own terms).
  double cost(const Eigen::Ref<const Eigen::VectorXd>& u) const {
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

  void build_constraints() {
    constraints.clear();
    const double mu = robot.friction * settings.friction_fraction, f_max = robot.max_normal_force,
                 v_max = settings.max_foot_speed;
    for (const InputBlock& b : blocks) {
      if (b.force >= 0) {
        const int o = b.force;
        constraints.push_back({{o + 2, o}, {mu, -1.0}, 0.0});  // mu fz - fx >= 0
        constraints.push_back({{o + 2, o}, {mu, 1.0}, 0.0});   // mu fz + fx >= 0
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
