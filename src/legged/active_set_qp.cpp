#include "legged/active_set_qp.hpp"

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
}  // namespace

void ActiveSetQp::reserve(int variables, int constraints) {
  if (J_.rows() < variables) {
    J_.resize(variables, variables);
    R_.resize(variables, variables);
    d_.resize(variables);
    z_.resize(variables);
    r_.resize(variables);
    u_.resize(variables + 1);
    scale_.resize(variables);
    Us_.resize(variables, variables);
  }
  scaled_.reserve(static_cast<std::size_t>(constraints));
  active_.reserve(static_cast<std::size_t>(variables));
  if (is_active_.size() < static_cast<std::size_t>(constraints)) is_active_.resize(static_cast<std::size_t>(constraints));
}

double ActiveSetQp::multiplier(int i) const {
  for (int j = 0; j < q_; ++j)
    if (active_[static_cast<std::size_t>(j)] == i) return u_[j];
  return 0.0;
}

// Remove active constraint l (position in the active set) and restore R to
// upper triangular with rotations, applied to J's columns alike.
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
      const double a = J_(k, j), b = J_(k, j + 1);
      J_(k, j) = c * a + s * b;
      J_(k, j + 1) = -s * a + c * b;
    }
  }
}

QpStatus ActiveSetQp::solve(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Ref<const Eigen::VectorXd>& g,
                            const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x,
                            int max_iterations) {
  const int n = static_cast<int>(U.rows());
  const int m = static_cast<int>(constraints.size());
  iterations_ = 0;
  q_ = 0;
  active_.clear();
  if (U.cols() != n || g.size() != n || x.size() != n) return QpStatus::invalid;
  reserve(n, m);
  if (max_iterations < 0) max_iterations = 10 * (n + m) + 10;
  for (int i = 0; i < m; ++i) is_active_[static_cast<std::size_t>(i)] = 0;

  // Jacobi scaling, x = D y with D_ii = 1 / sqrt(H_ii) (H_ii = |U e_i|^2):
  // the MPC mixes forces of ~100 N with speeds of ~1 m/s and weights from
  // 1e-3 to 3e4; unscaled, the rotations lose the orthogonality that keeps
  // the active constraints exact (measured: 0.4 N pyramid violations).
  auto D = scale_.head(n);
  for (int i = 0; i < n; ++i) {
    const double h = U.col(i).head(i + 1).squaredNorm();
    D[i] = h > 0 ? 1.0 / std::sqrt(h) : 1.0;
  }
  scaled_.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    QpConstraint c = constraints[static_cast<std::size_t>(i)];
    c.coefficient[0] *= D[c.index[0]];
    if (c.index[1] >= 0) c.coefficient[1] *= D[c.index[1]];
    scaled_[static_cast<std::size_t>(i)] = c;
  }
  // y = -(D H D)^-1 D g by two triangular solves with Us = U D. J = Us^-1
  // (so that J J' = (D H D)^-1) is formed only when a constraint is
  // violated: O(n^3), and on the control grid the unconstrained optimum is
  // often feasible already.
  auto J = J_.topLeftCorner(n, n);
  auto Us = Us_.topLeftCorner(n, n);
  Us.triangularView<Eigen::Upper>() = U * D.asDiagonal();
  auto d = d_.head(n);
  auto z = z_.head(n);
  d = D.cwiseProduct(g);
  Us.triangularView<Eigen::Upper>().transpose().solveInPlace(d);
  x = -d;
  Us.triangularView<Eigen::Upper>().solveInPlace(x);
  if (!x.allFinite()) return QpStatus::invalid;
  bool have_j = false;
  const std::vector<QpConstraint>& cs = scaled_;

  // Scale of the slack test: the largest bound.
  double scale = 1.0;
  for (const auto& c : constraints) scale = std::max(scale, std::abs(c.bound));
  const double tol = 1e-10 * scale;
  auto finish = [&](QpStatus st) {
    x.array() *= D.array();
    return st;
  };

  while (true) {
    // Step 1: the most violated constraint.
    int p = -1;
    double sp = -tol;
    for (int i = 0; i < m; ++i) {
      if (is_active_[static_cast<std::size_t>(i)]) continue;
      const auto& c = cs[static_cast<std::size_t>(i)];
      const double s = dot(c, x) - c.bound;
      if (s < sp) {
        sp = s;
        p = i;
      }
    }
    if (p < 0) return finish(QpStatus::optimal);
    if (!have_j) {
      // J = Us^-1, upper triangular: column j solves the leading (j+1)
      // block against e_j (vector solves: no heap, n^3/6 flops). One blocked
      // solve against the identity was tried for the rollout sizes: no
      // difference beyond this VM's noise in three A/B rounds.
      J.setZero();
      for (int j = 0; j < n; ++j) {
        J(j, j) = 1.0;
        Us.topLeftCorner(j + 1, j + 1).triangularView<Eigen::Upper>().solveInPlace(J.col(j).head(j + 1));
      }
      have_j = true;
    }
    const QpConstraint& np = cs[static_cast<std::size_t>(p)];
    u_[q_] = 0.0;

    // Step 2: move until p is satisfied, dropping constraints whose
    // multiplier would turn negative on the way.
    while (true) {
      if (++iterations_ > max_iterations) return finish(QpStatus::iteration_limit);
      // d = J' n_p (n_p has at most two entries).
      d = np.coefficient[0] * J.row(np.index[0]).transpose();
      if (np.index[1] >= 0) d += np.coefficient[1] * J.row(np.index[1]).transpose();
      z.noalias() = J.rightCols(n - q_) * d.tail(n - q_);
      auto r = r_.head(q_);
      r = d.head(q_);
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
      const double zn = d.tail(n - q_).squaredNorm();  // = z' n_p
      const double t2 = zn > 1e-14 * (1.0 + d.squaredNorm()) ? -sp / zn : inf;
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
        // Add p: rotate d's tail onto its entry q (J's columns alike), R gets d's head.
        for (int j = n - 1; j > q_; --j) {
          if (d[j] == 0.0) continue;  // nothing to rotate (and no sign flip of d[j - 1] without J's)
          double c, s;
          d[j - 1] = givens(d[j - 1], d[j], c, s);
          d[j] = 0.0;
          for (int k = 0; k < n; ++k) {
            const double a = J(k, j - 1), b = J(k, j);
            J(k, j - 1) = c * a + s * b;
            J(k, j) = -s * a + c * b;
          }
        }
        R_.col(q_).head(q_ + 1) = d.head(q_ + 1);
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
