// The condensed MPC problem's data and the steps of its build (private to
// the MPC): CondensedProblem::Impl. condensed_problem.cpp builds the
// problem (its inputs) and evaluates it; riccati_condensing.cpp condenses it
// into its square-root form, ||Lt u + q||^2 + constant (the forward pass,
// then the Riccati recursion), dense_condensing.cpp the dense alternative
// for short horizons; constraints.cpp writes its constraint rows.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "legged/mpc/condensed_problem.hpp"

namespace legged {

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

  Impl(const RobotModel& r, int n_steps, double step_dt, const MpcProblemSettings& s, ActiveInputs a);

  // Which inputs vary. With the Riccati factor u holds the steps last first
  // (step N-1's inputs at the front, step 0's at the back): in that order
  // the Cholesky factor of the condensed Hessian is what a Riccati
  // recursion gives (condense()); with the dense condensing, in time order.
  // Per step leg by leg, a leg's force (3) before its foot velocity (2).
  void select_active();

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
  bool condense(const Reference& ref);

  // The pass both condensings start with, forwards: the active inputs, each
  // step's linearisation about the reference, the free trajectory h_k (all
  // u = 0), the errors e_{k+1} and weights W_{k+1} the cost weighs, the
  // inputs' own weights and linear terms. Returns J(0).
  double forward_pass(const Reference& ref);

  // The backward and forward passes of the Riccati condensing (condense()'s
  // comment), from the forward pass's J(0), `mm`.
  bool condense_riccati(double mm);

  // out += in E on E's non-zero blocks (in: r x 12 or more columns, out:
  // r x nx): out's column 3 cb + j gains in's columns 3 rb + q times
  // E(3 rb + q, 3 cb + j), column by column.
  template <class In, class Out>
  void add_times_e_blocks(const In& in, Out& out) const;

  // out += E' in on E's non-zero blocks (in, out: nx x c): out's row
  // 3 cb + j gains in's rows 3 rb + q times E(3 rb + q, 3 cb + j).
  template <class In, class Out>
  void add_e_blocks_transposed_times(const In& in, Out& out) const;

  // G_{k+1} = A_k G_k on the u columns [first, first + count): the body rows
  // from the body's and, for a foot velocity, its foot's one entry (A is the
  // identity in the feet, so that entry stays foot_coef). Column by column
  // in A's 3 x 3 blocks (SrbDynamics::linearize): p' = p + dt v, v' = v, xi'
  // from xi and omega, omega' from p, xi, omega and the moving foot: 48 of
  // the 12 x 12 product's 144 multiplications, measured 2.6x faster than
  // that product (mpc_bench BM_RolloutBuild*).
  void propagate(const LinearStep& lin, int first, int count);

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
  void xo_tile(int c, int i, int from);

  void set_xo_rows(int n);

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
  bool condense_dense(double mm);

  // Lt's blocks off the diagonal, K_k G_k. The unconstrained
  // minimum does not need them (unconstrained_minimum() runs the Riccati
  // feedback forwards): the exact QP forms them only when a constraint is
  // violated there.
  void form_factor();

  // g = Lt' q (J = u'Hu + 2 g'u + ...): for the solvers that take the
  // gradient form (Ceres, the MIQP); the exact QP takes q.
  void form_gradient();

  // u = argmin J without the constraint rows: the Riccati feedback, forwards
  // (Lambda_k' u_k = -(K_k dx_k + q_k), dx_{k+1} = A_k dx_k + B_k u_k).
  void unconstrained_minimum(Eigen::Ref<Eigen::VectorXd> u) const;

  // dx <- A_k dx + B_k u_k.
  void advance(int k, const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::VectorXd& dx, Eigen::VectorXd& dn) const;

  // J(u) from the prediction: J(0) plus what u changes (dx_k, the deviation
  // from the free trajectory, against W_k and e_k; the inputs' own terms).
  double cost(const Eigen::Ref<const Eigen::VectorXd>& u) const;

  void build_constraints();
};

}  // namespace legged
