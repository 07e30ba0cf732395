// In-place Cholesky factorisation H = L L^T of the lower triangle, written
// with Eigen's public API only: the steps of Eigen 3.4's own factorisation
// (unblocked, or blocked with its block sizes and kernels: a matrix factored
// by either is bit-identical to what that path of Eigen::LLT gives), without
// what Eigen::LLT adds around it: the L1 norm of H for an rcond() nobody
// asks for, 8 % of the MPC's condensing (perf on plan_bench).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace legged::detail {

// Unblocked, column by column. Returns -1, or the first column whose pivot
// is not positive (H is not positive definite there, or not finite).
template <class M>
Eigen::Index cholesky_lower_unblocked(M& m) {
  const Eigen::Index size = m.rows();
  for (Eigen::Index k = 0; k < size; ++k) {
    const Eigen::Index rs = size - k - 1;
    // Compile-time vector blocks, as Eigen's: the products below then take
    // the matrix-vector kernels.
    Eigen::Block<M, Eigen::Dynamic, 1> a21(m, k + 1, k, rs, 1);
    Eigen::Block<M, 1, Eigen::Dynamic> a10(m, k, 0, 1, k);
    Eigen::Block<M, Eigen::Dynamic, Eigen::Dynamic> a20(m, k + 1, 0, rs, k);
    double x = m.coeff(k, k);
    if (k > 0) x -= a10.squaredNorm();
    if (!(x > 0.0)) return k;
    m.coeffRef(k, k) = x = std::sqrt(x);
    if (k > 0 && rs > 0) a21.noalias() -= a20 * a10.adjoint();
    if (rs > 0) a21 /= x;
  }
  return -1;
}

// Blocked: factor a diagonal block, solve the panel below it, update the
// trailing matrix (the rank update is where the time goes).
template <class M>
Eigen::Index cholesky_lower_blocked(M& m) {
  const Eigen::Index size = m.rows();
  if (size < 32) return cholesky_lower_unblocked(m);
  Eigen::Index block = size / 8;
  block = (block / 16) * 16;
  block = std::min(std::max(block, Eigen::Index(8)), Eigen::Index(128));
  for (Eigen::Index k = 0; k < size; k += block) {
    const Eigen::Index bs = std::min(block, size - k);
    const Eigen::Index rs = size - k - bs;
    Eigen::Block<M, Eigen::Dynamic, Eigen::Dynamic> a11(m, k, k, bs, bs);
    Eigen::Block<M, Eigen::Dynamic, Eigen::Dynamic> a21(m, k + bs, k, rs, bs);
    Eigen::Block<M, Eigen::Dynamic, Eigen::Dynamic> a22(m, k + bs, k + bs, rs, rs);
    const Eigen::Index ret = cholesky_lower_unblocked(a11);
    if (ret >= 0) return k + ret;
    if (rs > 0) a11.adjoint().template triangularView<Eigen::Upper>().template solveInPlace<Eigen::OnTheRight>(a21);
    if (rs > 0) a22.template selfadjointView<Eigen::Lower>().rankUpdate(a21, -1.0);
  }
  return -1;
}

// The faster of the two for the size. Eigen blocks from 32 on; measured
// here (-O3 -march=native, one core, the MPC's sizes), unblocked is faster
// up to ~150: 4.7 vs 6.3 us at 60, 13.0 vs 16.4 at 90, 32.5 vs 34.6 at 130,
// 78 vs 63 at 170.
template <class M>
Eigen::Index cholesky_lower_in_place(M& m) {
  constexpr Eigen::Index unblocked_below = 150;
  return m.rows() < unblocked_below ? cholesky_lower_unblocked(m) : cholesky_lower_blocked(m);
}

}  // namespace legged::detail
