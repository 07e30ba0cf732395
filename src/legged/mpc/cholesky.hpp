// In-place Cholesky factorisation H = L L^T of the lower triangle: the steps
// of Eigen 3.4's own factorisation, written with Eigen's public API only
// (unblocked, or blocked with its block sizes and kernels: a matrix factored
// by either is bit-identical to what that path of Eigen::LLT gives), and a
// left-looking one in register tiles, faster where the target has AVX
// (cholesky_lower_panels). All of them without
// what Eigen::LLT adds around it: the L1 norm of H for an rcond() nobody
// asks for, 8 % of the MPC's condensing (perf on plan_bench).
#pragma once

#include <Eigen/Core>

#include "simd.hpp"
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

namespace panel {
// Rows [i, i + R) of the four columns k0.. of a panel, brought up to date
// from the k0 columns left of them, in registers; stored from row `from`
// on, on or below the diagonal (rows before `from` belong to a tile
// already stored).
template <int R>
inline void update(double* a, Eigen::Index ld, Eigen::Index k0, Eigen::Index i, Eigen::Index from) {
  typename simd::Vec<R>::type c[4], l;
  for (int q = 0; q < 4; ++q) __builtin_memcpy(&c[q], a + i + (k0 + q) * ld, sizeof l);
  for (Eigen::Index j = 0; j < k0; ++j) {
    __builtin_memcpy(&l, a + i + j * ld, sizeof l);
    const double* b = a + k0 + j * ld;
    c[0] -= l * b[0];
    c[1] -= l * b[1];
    c[2] -= l * b[2];
    c[3] -= l * b[3];
  }
  simd::store_lower_tile<R>(a, ld, k0, i, from, c);
}

// Rows [k0, n) of the panel's four columns, in tiles of R rows. n - k0 >= R.
template <int R>
inline void update_rows(double* a, Eigen::Index ld, Eigen::Index k0, Eigen::Index n) {
  simd::for_row_tiles<R>(k0, n, [&](Eigen::Index i, Eigen::Index from) { update<R>(a, ld, k0, i, from); });
}
}  // namespace panel

// Left-looking in panels of four columns: each panel is first brought up
// to date from the columns left of it, eight rows by four columns at a time
// in registers (one load of L(i, j) serves four multiply-adds, and the
// panel is stored once), then factored among its own four columns. The
// same arithmetic as the unblocked path, summed in another order: the factor
// agrees with Eigen's to rounding, not to the bit. Only the lower triangle
// is written; the first tile of a panel also reads the few entries above the
// diagonal in its rows and discards them. m: column-major, unit inner stride
// (a block of a MatrixXd).
template <class M>
Eigen::Index cholesky_lower_panels(M& m) {
  static_assert(!(M::Flags & Eigen::RowMajorBit) && M::InnerStrideAtCompileTime == 1,
                "cholesky_lower_panels: column-major storage with unit inner stride");
  const Eigen::Index n = m.rows(), ld = m.outerStride();
  double* a = m.data();
  auto at = [&](Eigen::Index i, Eigen::Index j) -> double& { return a[i + j * ld]; };
  for (Eigen::Index k0 = 0; k0 < n; k0 += 4) {
    const Eigen::Index w = std::min<Eigen::Index>(4, n - k0);
    if (k0 > 0) {
      // P(i, c) = A(i, k0 + c) - sum_{j < k0} L(i, j) L(k0 + c, j), i >= k0 + c.
      if (w == 4 && n - k0 >= simd::tile_rows) {
        panel::update_rows<simd::tile_rows>(a, ld, k0, n);
      } else if (w == 4) {
        panel::update_rows<4>(a, ld, k0, n);
      } else {
        for (Eigen::Index i = k0; i < n; ++i)
          for (Eigen::Index c = 0; c < w && k0 + c <= i; ++c) {
            double s = at(i, k0 + c);
            for (Eigen::Index j = 0; j < k0; ++j) s -= at(i, j) * at(k0 + c, j);
            at(i, k0 + c) = s;
          }
      }
    }
    // The panel among its own columns, right-looking: column k scaled, then
    // taken from the panel's columns right of it.
    for (Eigen::Index c = 0; c < w; ++c) {
      const Eigen::Index k = k0 + c;
      const double x = at(k, k);
      if (!(x > 0.0)) return k;
      const double d = std::sqrt(x), inv = 1.0 / d;
      at(k, k) = d;
      double* lk = a + k * ld;
      for (Eigen::Index i = k + 1; i < n; ++i) lk[i] *= inv;
      for (Eigen::Index cc = k + 1; cc < k0 + w; ++cc) {
        const double f = lk[cc];
        double* lc = a + cc * ld;
        for (Eigen::Index i = cc; i < n; ++i) lc[i] -= lk[i] * f;
      }
    }
  }
  return -1;
}

// x <- L^-1 x for the factor L of any of the above (lower, in place in m):
// forward substitution four columns at a time, one pass over the rows below
// them per four, the four pivots' inverses taken before the chain that uses
// them (a division's latency in that chain is what Eigen's triangular solve
// spends most on at the MPC's sizes): 0.24 vs 0.52 us at 60 variables,
// 0.42 vs 0.78 at 90 (-O3 -march=native, one core).
template <class M, class V>
void cholesky_lower_solve(const M& m, V& x) {
  static_assert(
      !(M::Flags & Eigen::RowMajorBit) && M::InnerStrideAtCompileTime == 1 && V::InnerStrideAtCompileTime == 1,
      "cholesky_lower_solve: a column-major factor and a contiguous vector");
  const Eigen::Index n = m.rows(), ld = m.outerStride();
  const double* a = m.data();
  double* b = x.data();
  Eigen::Index j = 0;
  for (; j + 4 <= n; j += 4) {
    const double *c0 = a + j * ld, *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld;
    const double i0 = 1.0 / c0[j], i1 = 1.0 / c1[j + 1], i2 = 1.0 / c2[j + 2], i3 = 1.0 / c3[j + 3];
    const double x0 = b[j] *= i0;
    b[j + 1] -= x0 * c0[j + 1];
    const double x1 = b[j + 1] *= i1;
    b[j + 2] -= x0 * c0[j + 2] + x1 * c1[j + 2];
    const double x2 = b[j + 2] *= i2;
    b[j + 3] -= x0 * c0[j + 3] + x1 * c1[j + 3] + x2 * c2[j + 3];
    const double x3 = b[j + 3] *= i3;
    for (Eigen::Index i = j + 4; i < n; ++i) b[i] -= x0 * c0[i] + x1 * c1[i] + x2 * c2[i] + x3 * c3[i];
  }
  for (; j < n; ++j) {
    const double* c = a + j * ld;
    const double xj = b[j] /= c[j];
    for (Eigen::Index i = j + 1; i < n; ++i) b[i] -= xj * c[i];
  }
}

// The fastest for the size and the target. Measured here (-O3, one core,
// n x n, what each path costs):
//  - with AVX (-march=native on this AVX-512 machine), the panels win up
//    to ~400: 2.0 vs 3.9 us (unblocked) at 60, 24 vs 46 (blocked) at 150,
//    88 vs 126 at 240, even at 400;
//  - on plain x86-64 (SSE2: the portable preset) the panels lose (9.2 vs
//    6.2 us at 60) and Eigen's paths stay: unblocked is faster up to ~150
//    (4.7 vs 6.3 us at 60, 13.0 vs 16.4 at 90, 32.5 vs 34.6 at 130, 78 vs
//    63 at 170, measured with -march=native before the panels).
template <class M>
Eigen::Index cholesky_lower_in_place(M& m) {
#if defined(__AVX__)
  constexpr Eigen::Index panels_below = 400;
  return m.rows() < panels_below ? cholesky_lower_panels(m) : cholesky_lower_blocked(m);
#else
  constexpr Eigen::Index unblocked_below = 150;
  return m.rows() < unblocked_below ? cholesky_lower_unblocked(m) : cholesky_lower_blocked(m);
#endif
}

}  // namespace legged::detail
