#include "legged/mpc/active_set_qp.hpp"

#include "simd.hpp"

#include <cmath>
#include <limits>

namespace legged {
namespace {
constexpr double inf = std::numeric_limits<double>::infinity();

// Givens rotation (c, s) with [c s; -s c] [a; b] = [h; 0]; returns h.
double givens(double a, double b, double& c, double& s) {
  const double h = std::hypot(a, b);
  if (h == 0.0) {
    c = 1.0;
    s = 0.0;
    return 0.0;
  }
  c = a / h;
  s = b / h;
  return h;
}
// x <- U^-1 x for the n x n upper triangular U (column-major, column stride
// `stride`; inv_diag: its diagonal's inverses): back substitution four
// columns at a time, one pass over the rows above them per four. Measured
// 1.5x faster than Eigen's triangular solve at the MPC's sizes (0.39 vs
// 0.60 us at 60 variables, 1.02 vs 1.58 at 130, dividing by the diagonal
// then), which this QP does once per step.
void upper_solve(const double* U, Eigen::Index stride, const double* inv_diag, Eigen::Index n, double* x) {
  auto col = [&](Eigen::Index j) { return U + j * stride; };
  Eigen::Index j = n - 1;
  for (; j >= 3; j -= 4) {
    const double *c0 = col(j), *c1 = col(j - 1), *c2 = col(j - 2), *c3 = col(j - 3);
    const double x0 = x[j] *= inv_diag[j];
    x[j - 1] -= x0 * c0[j - 1];
    const double x1 = x[j - 1] *= inv_diag[j - 1];
    x[j - 2] -= x0 * c0[j - 2] + x1 * c1[j - 2];
    const double x2 = x[j - 2] *= inv_diag[j - 2];
    x[j - 3] -= x0 * c0[j - 3] + x1 * c1[j - 3] + x2 * c2[j - 3];
    const double x3 = x[j - 3] *= inv_diag[j - 3];
    for (Eigen::Index i = 0; i < j - 3; ++i) x[i] -= x0 * c0[i] + x1 * c1[i] + x2 * c2[i] + x3 * c3[i];
  }
  for (; j >= 0; --j) {
    const double* c = col(j);
    const double xj = x[j] *= inv_diag[j];
    for (Eigen::Index i = 0; i < j; ++i) x[i] -= xj * c[i];
  }
}

// x <- U^-T x on the rows [i0, n), x zero above i0 (the QP's w = Us^-T n_p:
// n_p's first entry is at i0): forward substitution four rows at a time,
// row i's sum over the rows above it a dot product with U's column i (four
// columns against one load of x). Measured faster than Eigen's triangular
// solve of the transposed view at the MPC's sizes (mpc_bench, the
// rollouts' QP).
void upper_transposed_solve(const double* U, Eigen::Index stride, const double* inv_diag, Eigen::Index i0,
                            Eigen::Index n, double* x) {
  using V = detail::simd::Vec<4>::type;
  auto col = [&](Eigen::Index j) { return U + j * stride; };
  auto sum = [](const V& v) { return (v[0] + v[1]) + (v[2] + v[3]); };
  Eigen::Index i = i0;
  for (; i + 4 <= n; i += 4) {
    const double *c0 = col(i), *c1 = col(i + 1), *c2 = col(i + 2), *c3 = col(i + 3);
    V a0 = {0, 0, 0, 0}, a1 = a0, a2 = a0, a3 = a0, xv, u;
    Eigen::Index k = i0;
    for (; k + 4 <= i; k += 4) {
      __builtin_memcpy(&xv, x + k, sizeof xv);
      __builtin_memcpy(&u, c0 + k, sizeof u);
      a0 += u * xv;
      __builtin_memcpy(&u, c1 + k, sizeof u);
      a1 += u * xv;
      __builtin_memcpy(&u, c2 + k, sizeof u);
      a2 += u * xv;
      __builtin_memcpy(&u, c3 + k, sizeof u);
      a3 += u * xv;
    }
    double s0 = sum(a0), s1 = sum(a1), s2 = sum(a2), s3 = sum(a3);
    for (; k < i; ++k) {
      s0 += c0[k] * x[k];
      s1 += c1[k] * x[k];
      s2 += c2[k] * x[k];
      s3 += c3[k] * x[k];
    }
    const double x0 = x[i] = (x[i] - s0) * inv_diag[i];
    const double x1 = x[i + 1] = (x[i + 1] - s1 - c1[i] * x0) * inv_diag[i + 1];
    const double x2 = x[i + 2] = (x[i + 2] - s2 - c2[i] * x0 - c2[i + 1] * x1) * inv_diag[i + 2];
    x[i + 3] = (x[i + 3] - s3 - c3[i] * x0 - c3[i + 1] * x1 - c3[i + 2] * x2) * inv_diag[i + 3];
  }
  for (; i < n; ++i) {
    const double* c = col(i);
    double s = 0;
    for (Eigen::Index k = i0; k < i; ++k) s += c[k] * x[k];
    x[i] = (x[i] - s) * inv_diag[i];
  }
}
}  // namespace

void ActiveSetQp::reserve(int variables, int constraints) {
  if (Q_.rows() < variables) {
    Q_.resize(variables, variables);
    R_.resize(variables, variables);
    w_.resize(variables);
    v_.resize(variables);
    z_.resize(variables);
    d1_.resize(variables);
    r_.resize(variables);
    u_.resize(variables + 1);
    scale_.resize(variables);
    inv_diag_.resize(variables);
    Us_.resize(variables, variables);
  }
  scaled_.reserve(static_cast<std::size_t>(constraints));
  active_.reserve(static_cast<std::size_t>(variables));
  if (is_active_.size() < static_cast<std::size_t>(constraints))
    is_active_.resize(static_cast<std::size_t>(constraints));
}

double ActiveSetQp::tolerance(const std::vector<QpConstraint>& constraints) {
  double scale = 1.0;
  for (const auto& c : constraints) scale = std::max(scale, std::abs(c.bound));
  return 1e-10 * scale;
}

bool ActiveSetQp::satisfies(const std::vector<QpConstraint>& constraints, const Eigen::Ref<const Eigen::VectorXd>& x) {
  if (!x.allFinite()) return false;
  const double tol = tolerance(constraints);
  for (const auto& c : constraints) {
    double s = c.coefficient[0] * x[c.index[0]];
    if (c.index[1] >= 0) s += c.coefficient[1] * x[c.index[1]];
    if (s - c.bound < -tol) return false;
  }
  return true;
}

double ActiveSetQp::multiplier(int i) const {
  for (int j = 0; j < q_; ++j)
    if (active_[static_cast<std::size_t>(j)] == i) return u_[j];
  return 0.0;
}

// Remove active constraint l (position in the active set): R loses column l
// and is made upper triangular again by rotations of rows (j, j+1), applied
// to Q's columns alike so that Q R stays U^-T N_active.
void ActiveSetQp::drop(int l, int n) {
  for (int j = l; j < q_ - 1; ++j) {
    active_[static_cast<std::size_t>(j)] = active_[static_cast<std::size_t>(j + 1)];
    u_[j] = u_[j + 1];
    R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
  }
  u_[q_ - 1] = u_[q_];  // the multiplier of the constraint being added moves down
  active_.pop_back();
  --q_;
  for (int j = l; j < q_; ++j) {
    double c, s;
    R_(j, j) = givens(R_(j, j), R_(j + 1, j), c, s);
    R_(j + 1, j) = 0.0;
    for (int k = j + 1; k < q_; ++k) {
      const double a = R_(j, k), b = R_(j + 1, k);
      R_(j, k) = c * a + s * b;
      R_(j + 1, k) = -s * a + c * b;
    }
    for (int k = 0; k < n; ++k) {
      const double a = Q_(k, j), b = Q_(k, j + 1);
      Q_(k, j) = c * a + s * b;
      Q_(k, j + 1) = -s * a + c * b;
    }
  }
}

QpStatus ActiveSetQp::solve(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Ref<const Eigen::VectorXd>& g,
                            const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x,
                            int max_iterations) {
  return run(U, g, false, constraints, x, max_iterations);
}

QpStatus ActiveSetQp::solve_least_squares(const Eigen::Ref<const Eigen::MatrixXd>& U,
                                          const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x,
                                          int max_iterations) {
  return run(U, q, true, constraints, x, max_iterations);
}

// `linear` is g (1/2 x'Hx + g'x), or with square_root q (||U x + q||^2).
QpStatus ActiveSetQp::run(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Ref<const Eigen::VectorXd>& linear,
                          bool square_root, const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x,
                          int max_iterations) {
  const int n = static_cast<int>(U.rows());
  const int m = static_cast<int>(constraints.size());
  iterations_ = 0;
  q_ = 0;
  active_.clear();
  if (U.cols() != n || linear.size() != n || x.size() != n) return QpStatus::invalid;
  reserve(n, m);
  if (max_iterations < 0) max_iterations = 10 * (n + m) + 10;
  for (int i = 0; i < m; ++i) is_active_[static_cast<std::size_t>(i)] = 0;

  // Jacobi scaling, x = D y with D_ii = 1 / sqrt(H_ii) (H_ii = |U e_i|^2):
  // the MPC mixes forces of ~100 N with speeds of ~1 m/s and weights from
  // 1e-3 to 3e4; unscaled, the factors lose the orthogonality that keeps
  // the active constraints exact (measured: 0.4 N pyramid violations).
  // One pass over U: column i's norm, then the column scaled into Us = U D.
  auto D = scale_.head(n);
  auto Us = Us_.topLeftCorner(n, n);
  for (int i = 0; i < n; ++i) {
    const double h = U.col(i).head(i + 1).squaredNorm();
    D[i] = h > 0 ? 1.0 / std::sqrt(h) : 1.0;
    Us.col(i).head(i + 1) = U.col(i).head(i + 1) * D[i];
  }
  // The scaled rows; a one-variable row's second entry is its first
  // variable with coefficient 0, so that every row is two products (the
  // scan of step 1 then has no branch on the row's kind).
  scaled_.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    QpConstraint c = constraints[static_cast<std::size_t>(i)];
    c.coefficient[0] *= D[c.index[0]];
    if (c.index[1] >= 0) {
      c.coefficient[1] *= D[c.index[1]];
    } else {
      c.index[1] = c.index[0];
      c.coefficient[1] = 0.0;
    }
    scaled_[static_cast<std::size_t>(i)] = c;
  }
  // y = -(D H D)^-1 D g = -Us^-1 Us^-T D g with Us = U D, where Us^-T D g
  // = U^-T g is q of the square-root form.
  // The solves multiply by the diagonal's inverses: a division's latency in
  // their chain of dependent rows was most of a back substitution's time
  // (perf: 14 of its 17 % of a rollout at 60 variables).
  inv_diag_.head(n) = Us.diagonal().cwiseInverse();
  auto w = w_.head(n);
  auto v = v_.head(n);
  auto z = z_.head(n);
  if (square_root) {
    w = linear;
  } else {
    w = D.cwiseProduct(linear);
    upper_transposed_solve(Us.data(), Us.outerStride(), inv_diag_.data(), 0, n, w.data());
  }
  x = -w;
  upper_solve(Us.data(), Us.outerStride(), inv_diag_.data(), n, x.data());
  if (!x.allFinite()) return QpStatus::invalid;
  const std::vector<QpConstraint>& cs = scaled_;

  // Scale of the slack test: the largest bound.
  const double tol = tolerance(constraints);
  auto finish = [&](QpStatus st) {
    x.array() *= D.array();
    return st;
  };

  while (true) {
    // Step 1: the most violated constraint.
    int p = -1;
    double sp = -tol;
    for (int i = 0; i < m; ++i) {
      const auto& c = cs[static_cast<std::size_t>(i)];
      double s = c.coefficient[0] * x[c.index[0]] + c.coefficient[1] * x[c.index[1]] - c.bound;
      s = is_active_[static_cast<std::size_t>(i)] ? inf : s;
      p = s < sp ? i : p;
      sp = s < sp ? s : sp;
    }
    if (p < 0) return finish(QpStatus::optimal);
    const QpConstraint& np = cs[static_cast<std::size_t>(p)];
    u_[q_] = 0.0;
    // w = Us^-T n_p: n_p has at most two entries, so w is zero above the
    // first of them and only the trailing block of Us takes part. It does
    // not change while p is being added.
    const int i0 = np.index[1] >= 0 ? std::min(np.index[0], np.index[1]) : np.index[0];
    w.setZero();
    w[np.index[0]] = np.coefficient[0];
    if (np.index[1] >= 0) w[np.index[1]] += np.coefficient[1];
    upper_transposed_solve(Us.data(), Us.outerStride(), inv_diag_.data(), i0, n, w.data());

    // Step 2: move until p is satisfied, dropping constraints whose
    // multiplier would turn negative on the way.
    while (true) {
      if (++iterations_ > max_iterations) return finish(QpStatus::iteration_limit);
      // With Q R = Us^-T N_active (Q: n x q, orthonormal columns):
      // d1 = Q' w, v = w - Q d1 (twice, for orthogonality), the primal step
      // z = Us^-1 v and the dual step r = R^-1 d1.
      auto Q = Q_.topLeftCorner(n, q_);
      auto d1 = d1_.head(q_);
      d1.noalias() = Q.transpose() * w;
      v = w;
      v.noalias() -= Q * d1;
      {
        auto e = r_.head(q_);
        e.noalias() = Q.transpose() * v;
        v.noalias() -= Q * e;
        d1 += e;
      }
      z = v;
      upper_solve(Us.data(), Us.outerStride(), inv_diag_.data(), n, z.data());
      auto r = r_.head(q_);
      r = d1;
      R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r);
      // Partial step: the first active multiplier to reach zero.
      double t1 = inf;
      int l = -1;
      for (int j = 0; j < q_; ++j)
        if (r[j] > 0 && u_[j] / r[j] < t1) {
          t1 = u_[j] / r[j];
          l = j;
        }
      // Full step: p becomes active.
      const double zn = v.squaredNorm();  // = z' n_p
      const double t2 = zn > 1e-14 * (1.0 + w.squaredNorm()) ? -sp / zn : inf;
      const double t = std::min(t1, t2);
      if (t == inf) return finish(QpStatus::infeasible);
      if (t2 == inf) {
        // n_p depends on the active normals: shift weight onto it, drop l.
        for (int j = 0; j < q_; ++j) u_[j] -= t * r[j];
        u_[q_] += t;
        is_active_[static_cast<std::size_t>(active_[static_cast<std::size_t>(l)])] = 0;
        drop(l, n);
        continue;
      }
      x += t * z;
      for (int j = 0; j < q_; ++j) u_[j] -= t * r[j];
      u_[q_] += t;
      if (t == t2) {
        // Add p: Q gains v / |v|, R the column (d1, |v|).
        const double vn = std::sqrt(zn);
        Q_.col(q_).head(n) = v / vn;
        R_.col(q_).head(q_) = d1;
        R_(q_, q_) = vn;
        active_.push_back(p);
        is_active_[static_cast<std::size_t>(p)] = 1;
        ++q_;
        break;
      }
      is_active_[static_cast<std::size_t>(active_[static_cast<std::size_t>(l)])] = 0;
      drop(l, n);
      sp = dot(np, x) - np.bound;
      if (sp >= -tol) {
        // Satisfied after the partial step (rounding): keep it out, go on.
        break;
      }
    }
  }
}

}  // namespace legged
