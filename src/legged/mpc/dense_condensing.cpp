// The dense condensing of the MPC problem (CondensedProblem::Impl,
// condensed_problem_impl.hpp), for short horizons (up to dense_max_steps):
// H's sums by row group in register tiles, then its Cholesky factor.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "cholesky.hpp"
#include "condensed_problem_impl.hpp"
#include "simd.hpp"

namespace legged {

template <int R>
void CondensedProblem::Impl::xo_tile(int c, int i, int from) {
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

void CondensedProblem::Impl::set_xo_rows(int n) {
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

bool CondensedProblem::Impl::condense_dense(double mm) {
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

}  // namespace legged
