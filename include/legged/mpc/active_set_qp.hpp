/// @file
/// A dense strictly convex QP solver, the dual active-set method of Goldfarb
/// and Idnani (Math.\ Programming 27, 1983), for the MPC's condensed problem:
///
/// @code
///   min 1/2 x' H x + g' x   s.t.   c_i' x >= b_i,  i = 1..m,
/// @endcode
///
/// with H = U' U given by its upper Cholesky factor U (the MPC forms it by a Riccati recursion)
/// and each constraint touching at most two variables (a friction-pyramid
/// face, a force or speed bound), stored sparsely. It starts from the
/// unconstrained minimum and adds violated constraints one at a time, keeping
/// the thin QR factors of the active normals in the metric of H (Q R =
/// U^-T N_active, the range-space form: no n x n inverse factor is formed),
/// so every step costs O(n^2) and the answer is the exact optimum (not an
/// interior point approximation). Workspace is sized once by reserve(); solve() then
/// allocates nothing.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace legged {

/// One constraint c' x >= bound on at most two variables.
struct QpConstraint {
  int index[2] = {0, -1};              ///< variables (index[1] = -1: a one-variable constraint)
  double coefficient[2] = {1.0, 0.0};  ///< the entries of c for index[0] and index[1]
  double bound = 0.0;                  ///< c' x >= bound
};

/// How a solve ended. optimal: no constraint is violated, x is the exact optimum; infeasible: a violated constraint
/// cannot be satisfied with the active ones (the constraints contradict each other); iteration_limit: max_iterations
/// steps did not reach the optimum; invalid: the sizes do not match, or the unconstrained minimum is not finite.
enum class QpStatus { optimal, infeasible, iteration_limit, invalid };

/// The dual active-set QP solver (see active_set_qp.hpp), with its workspace.
class ActiveSetQp {
 public:
  /// Sizes the workspace for `variables` variables and `constraints` constraints (solve() grows it if needed).
  void reserve(int variables, int constraints);

  /// x: in/out (out: the optimum). U: n x n upper triangular with H = U'U.
  QpStatus solve(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Ref<const Eigen::VectorXd>& g,
                 const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x, int max_iterations = -1);
  /// The same problem in square-root form, min ||U x + q||^2 over the
  /// constraints (g = U'q): what the MPC's condensing gives. One triangular
  /// solve fewer than solve() (the unconstrained minimum is -U^-1 q).
  QpStatus solve_least_squares(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Ref<const Eigen::VectorXd>& q,
                               const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x,
                               int max_iterations = -1);

  /// Whether x satisfies every constraint to the solver's tolerance (a
  /// slack of -1e-10 x the largest |bound|, at least 1): where the
  /// unconstrained minimum does, it is the optimum. False for a non-finite x.
  [[nodiscard]] static bool satisfies(const std::vector<QpConstraint>& constraints,
                                      const Eigen::Ref<const Eigen::VectorXd>& x);

  /// Steps of the last solve.
  [[nodiscard]] int iterations() const noexcept { return iterations_; }
  /// Constraints active at the end of the last solve.
  [[nodiscard]] int active_count() const noexcept { return q_; }
  /// Multiplier of constraint i at the optimum (0 if inactive), of the
  /// 1/2 x'Hx + g'x form (after solve_least_squares: half those of ||U x + q||^2).
  [[nodiscard]] double multiplier(int i) const;

 private:
  [[nodiscard]] double dot(const QpConstraint& c, const Eigen::Ref<const Eigen::VectorXd>& x) const {
    double s = c.coefficient[0] * x[c.index[0]];
    if (c.index[1] >= 0) s += c.coefficient[1] * x[c.index[1]];
    return s;
  }
  void drop(int l, int n);
  QpStatus run(const Eigen::Ref<const Eigen::MatrixXd>& U, const Eigen::Ref<const Eigen::VectorXd>& linear,
               bool square_root, const std::vector<QpConstraint>& constraints, Eigen::Ref<Eigen::VectorXd> x,
               int max_iterations);
  [[nodiscard]] static double tolerance(const std::vector<QpConstraint>& constraints);

  Eigen::MatrixXd Q_, R_, Us_;
  Eigen::VectorXd w_, v_, z_, d1_, r_, u_, scale_, inv_diag_;
  std::vector<QpConstraint> scaled_;
  std::vector<int> active_;
  std::vector<char> is_active_;
  int q_ = 0, iterations_ = 0;
};

}  // namespace legged
