// The condensing of the MPC problem (CondensedProblem::Impl,
// condensed_problem_impl.hpp): condense(), its forward pass (the
// linearisations, the free trajectory, the errors and weights both
// condensings start from), then the Riccati recursion of Frison's thesis
// (DTU 2015) and HPIPM for horizons longer than dense_max_steps: Lt's
// diagonal blocks, K_k and q by a backward pass, the blocks off the
// diagonal (form_factor()) only when a solver asks. The forward pass is
// compiled with the Riccati pass: in another file the pass's floating point
// came out different in its last bits (GCC optimises the two together;
// mpc_exactness: 220 of 1000 costs off by up to 3e-14), and the lockstep
// runs with it.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "cholesky.hpp"
#include "condensed_problem_impl.hpp"
#include "legged/model/so3.hpp"

namespace legged {

bool CondensedProblem::Impl::condense(const Reference& ref) {
  const double mm = forward_pass(ref);
  return riccati ? condense_riccati(mm) : condense_dense(mm);
}

double CondensedProblem::Impl::forward_pass(const Reference& ref) {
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
        // from 1.5 m/s (docs/design-notes.md, "MPC: the formulation").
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
    // 1 m/s command in a trot. See docs/design-notes.md, "MPC: the
    // formulation".) One input each:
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

  return mm;
}

bool CondensedProblem::Impl::condense_riccati(double mm) {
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
        if (E_.block<3, 3>(3 * rb, 3 * cb).cwiseAbs().maxCoeff() != 0.0 || !E_.block<3, 3>(3 * rb, 3 * cb).allFinite())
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

template <class In, class Out>
void CondensedProblem::Impl::add_times_e_blocks(const In& in, Out& out) const {
  const Eigen::Index r = out.rows();
  for (const auto& [rb, cb] : e_blocks_)
    for (int j = 0; j < 3; ++j) {
      double* o = out.col(3 * cb + j).data();
      const double e0 = E_(3 * rb, 3 * cb + j), e1 = E_(3 * rb + 1, 3 * cb + j), e2 = E_(3 * rb + 2, 3 * cb + j);
      for (Eigen::Index i = 0; i < r; ++i) o[i] += in(i, 3 * rb) * e0 + in(i, 3 * rb + 1) * e1 + in(i, 3 * rb + 2) * e2;
    }
}

template <class In, class Out>
void CondensedProblem::Impl::add_e_blocks_transposed_times(const In& in, Out& out) const {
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

void CondensedProblem::Impl::propagate(const LinearStep& lin, int first, int count) {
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

void CondensedProblem::Impl::form_factor() {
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

}  // namespace legged
