#include "miqp.hpp"

#include <BonBonminSetup.hpp>
#include <BonCbc.hpp>
#include <BonTMINLP.hpp>
#include <CoinError.hpp>

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

#include "legged/mpc/condensed_problem.hpp"

namespace bench {
namespace {

using Ipopt::Index;
using Ipopt::Number;

struct Triplet {
  int row, col;
  double value;
};

// min 0.5 x'Qx + p'x + r  s.t.  g_l <= A x <= g_u,  x_l <= x <= x_u,  some x binary.
struct Problem {
  int n = 0, binaries_from = 0;
  int legs = 0;  // the binaries: one per leg and step, step by step
  // The binary of leg i at step k (1: in stance).
  [[nodiscard]] int binary(int k, int i) const { return binaries_from + k * legs + i; }
  Eigen::MatrixXd Q;
  Eigen::VectorXd p;
  double r = 0;
  std::vector<Triplet> A;
  std::vector<double> g_l, g_u, x_l, x_u, start;
  std::vector<double> solution;
  double objective = 0;
  Bonmin::TMINLP::SolverReturn status = Bonmin::TMINLP::MINLP_ERROR;
  bool finalized = false;

  int add_row(double lo, double hi) {
    g_l.push_back(lo);
    g_u.push_back(hi);
    return static_cast<int>(g_l.size()) - 1;
  }
};

class QpTminlp : public Bonmin::TMINLP {
 public:
  explicit QpTminlp(Problem& p) : p_(p) {
    for (int i = 0; i < p_.n; ++i)
      for (int j = 0; j <= i; ++j)
        if (p_.Q(i, j) != 0.0) hess_.push_back({i, j, 0.0});
  }
  bool get_variables_types(Index n, VariableType* t) override {
    for (Index i = 0; i < n; ++i) t[i] = i >= p_.binaries_from ? BINARY : CONTINUOUS;
    return true;
  }
  bool get_variables_linearity(Index n, Ipopt::TNLP::LinearityType* t) override {
    for (Index i = 0; i < n; ++i) t[i] = Ipopt::TNLP::NON_LINEAR;
    return true;
  }
  bool get_constraints_linearity(Index m, Ipopt::TNLP::LinearityType* t) override {
    for (Index i = 0; i < m; ++i) t[i] = Ipopt::TNLP::LINEAR;
    return true;
  }
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, Ipopt::TNLP::IndexStyleEnum& style) override {
    n = p_.n;
    m = static_cast<Index>(p_.g_l.size());
    nnz_jac = static_cast<Index>(p_.A.size());
    nnz_h = static_cast<Index>(hess_.size());
    style = Ipopt::TNLP::C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = p_.x_l[static_cast<std::size_t>(i)];
      xu[i] = p_.x_u[static_cast<std::size_t>(i)];
    }
    for (Index i = 0; i < m; ++i) {
      gl[i] = p_.g_l[static_cast<std::size_t>(i)];
      gu[i] = p_.g_u[static_cast<std::size_t>(i)];
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool init_lambda,
                          Number*) override {
    if (init_lambda) return false;
    if (init_x)
      for (Index i = 0; i < n; ++i) x[i] = p_.start[static_cast<std::size_t>(i)];
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    const Eigen::Map<const Eigen::VectorXd> v(x, n);
    f = 0.5 * v.dot(p_.Q * v) + p_.p.dot(v) + p_.r;
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> v(x, n);
    Eigen::Map<Eigen::VectorXd>(g, n) = p_.Q * v + p_.p;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    for (Index i = 0; i < m; ++i) g[i] = 0;
    for (const auto& t : p_.A) {
      if (t.col >= n) return false;
      g[t.row] += t.value * x[t.col];
    }
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index, Index nele, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < nele; ++k) {
        iRow[k] = p_.A[static_cast<std::size_t>(k)].row;
        jCol[k] = p_.A[static_cast<std::size_t>(k)].col;
      }
    } else {
      for (Index k = 0; k < nele; ++k) values[k] = p_.A[static_cast<std::size_t>(k)].value;
    }
    return true;
  }
  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index nele, Index* iRow,
              Index* jCol, Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < nele; ++k) {
        iRow[k] = hess_[static_cast<std::size_t>(k)].row;
        jCol[k] = hess_[static_cast<std::size_t>(k)].col;
      }
    } else {
      for (Index k = 0; k < nele; ++k) {
        const auto& h = hess_[static_cast<std::size_t>(k)];
        values[k] = obj_factor * p_.Q(h.row, h.col);
      }
    }
    return true;
  }
  void finalize_solution(SolverReturn status, Index n, const Number* x, Number obj) override {
    p_.status = status;
    p_.objective = obj;
    p_.finalized = true;
    if (x) p_.solution.assign(x, x + n);
  }
  const BranchingInfo* branchingInfo() const override { return nullptr; }
  const SosInfo* sosConstraints() const override { return nullptr; }

 private:
  Problem& p_;
  std::vector<Triplet> hess_;
};

const char* to_string(Bonmin::TMINLP::SolverReturn s) {
  switch (s) {
    case Bonmin::TMINLP::SUCCESS:
      return "optimal";
    case Bonmin::TMINLP::INFEASIBLE:
      return "infeasible";
    case Bonmin::TMINLP::CONTINUOUS_UNBOUNDED:
      return "unbounded";
    case Bonmin::TMINLP::LIMIT_EXCEEDED:
      return "limit exceeded";
    case Bonmin::TMINLP::USER_INTERRUPT:
      return "interrupted";
    case Bonmin::TMINLP::MINLP_ERROR:
      return "error";
  }
  return "?";
}

// The MIQP's objective over [u, c] (c: a binary per leg and step, 1 in
// stance): the MPC problem's quadratic with every input active, the contact
// reward, and the terms that make it the MPC's cost of the sequence c picks.
Problem objective(const legged::CondensedProblem& problem, const legged::PlannerSettings& settings,
                  const legged::Reference& ref, const legged::BodyState& state) {
  using namespace legged;
  const int N = problem.steps(), L = problem.robot().leg_count(), nU = problem.variables();
  const double dt = problem.dt();
  Problem P;
  P.n = nU + N * L;
  P.binaries_from = nU;
  P.legs = L;
  P.Q = Eigen::MatrixXd::Zero(P.n, P.n);
  P.p = Eigen::VectorXd::Zero(P.n);
  const auto U = problem.factor();
  P.Q.topLeftCorner(nU, nU).triangularView<Eigen::Lower>() = 2.0 * (U.transpose() * U);
  P.Q.topLeftCorner(nU, nU).triangularView<Eigen::StrictlyUpper>() =
      P.Q.topLeftCorner(nU, nU).triangularView<Eigen::StrictlyLower>().transpose();
  P.p.head(nU) = 2.0 * problem.gradient();
  P.r = problem.residual_offset().squaredNorm() + problem.constant();
  const Eigen::Vector2d wv = settings.mpc.weights.foot_velocity;
  for (int k = 0; k < N; ++k) {
    const Eigen::Vector2d vr = problem.foot_velocity_reference(k);
    for (int i = 0; i < L; ++i) {
      const int c = P.binary(k, i), v = problem.block(k, i).velocity;
      // The contact reward, R_c per leg in the air per step: R_c (1 - c).
      P.p[c] += -settings.contact_cost;
      P.r += settings.contact_cost;
      // w (v - vr + c vr)^2 - w (v - vr)^2 = w (2 c vr (v - vr) + c^2 vr^2).
      for (int a = 0; a < 2; ++a) {
        P.Q(c, c) += 2.0 * wv[a] * vr[a] * vr[a];
        P.Q(c, v + a) += 2.0 * wv[a] * vr[a];
        P.Q(v + a, c) += 2.0 * wv[a] * vr[a];
        P.p[c] += -2.0 * wv[a] * vr[a] * vr[a];
      }
      // The foot row of x_{k+1}: the all-stance problem holds every foot to
      // the point under its hip, the residual e + o (e = foot - foothold, o
      // the foothold's offset from the hip); the MPC holds a foot that swings
      // in step k to its foothold, e + c o. The difference, w ((e + c o)^2 -
      // (e + o)^2) = w (2 o (c - 1) e + o^2 (c^2 - 1)), with e = e0 + dt
      // sum_{j <= k} v_j (the fixed linearisation: feet integrate their
      // velocities, e0 = the foot at t_0 - the foothold at t_{k+1}).
      const StepReference& rn = ref.steps[static_cast<std::size_t>(k + 1)];
      for (int a = 0; a < 2; ++a) {
        const double w = settings.mpc.weights.foot[a], o = rn.foot_offset[a];
        const double e0 = state.feet(a, i) - rn.feet(a, i);
        P.Q(c, c) += 2.0 * w * o * o;
        P.p[c] += 2.0 * w * o * e0;
        P.r += -2.0 * w * o * e0 - w * o * o;
        for (int j = 0; j <= k; ++j) {
          const int vj = problem.block(j, i).velocity + a;
          P.Q(c, vj) += 2.0 * w * o * dt;
          P.Q(vj, c) += 2.0 * w * o * dt;
          P.p[vj] += -2.0 * w * o * dt;
        }
      }
    }
  }

  return P;
}

// The MIQP's bounds and rows: the problem's friction pyramid, the big-M
// coupling of each leg's force and foot speed to its binary, and the
// minimum swing on the binaries from the plan-time clock.
void add_constraints(Problem& P, const legged::CondensedProblem& problem, const legged::RobotModel& robot,
                     const legged::PlannerSettings& settings, const legged::SwingClock& clock) {
  using namespace legged;
  const int N = problem.steps(), L = robot.leg_count();
  const double dt = problem.dt(), mg = robot.weight();
  // Bounds and constraints: the problem's friction pyramid (its two-variable
  // rows; its one-variable rows, f_z <= f_max and the foot speed box, are the
  // big-M rows below at c = 1 and c = 0, not repeated) and the big-M
  // coupling to the binaries. Measured on plan_bench --horizon 3 --cases 10
  // --miqp, interleaved with the binary from before the shared problem:
  // Bonmin's median 4.75-4.87 s against 4.74-4.80 s.
  constexpr double inf = 1e19;
  P.x_l.assign(static_cast<std::size_t>(P.n), -inf);
  P.x_u.assign(static_cast<std::size_t>(P.n), inf);
  P.start.assign(static_cast<std::size_t>(P.n), 0.0);
  for (const QpConstraint& row : problem.constraints()) {
    if (row.index[1] < 0) continue;
    const int r = P.add_row(row.bound, inf);  // c' u >= b
    P.A.push_back({r, row.index[0], row.coefficient[0]});
    if (row.index[1] >= 0) P.A.push_back({r, row.index[1], row.coefficient[1]});
  }
  const double f_max = robot.max_normal_force, v_max = settings.mpc.max_foot_speed;
  const int min_steps = std::max(1, static_cast<int>(std::ceil(settings.min_swing_time / dt - 1e-9)));
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < L; ++i) {
      const InputBlock b = problem.block(k, i);
      const int fz = b.force + 2, vx = b.velocity, vy = vx + 1;
      const int c = P.binary(k, i);
      P.x_l[static_cast<std::size_t>(c)] = 0;
      P.x_u[static_cast<std::size_t>(c)] = 1;
      P.start[static_cast<std::size_t>(c)] = 1;
      P.start[static_cast<std::size_t>(fz)] = mg / L;
      P.x_l[static_cast<std::size_t>(fz)] = 0;
      int r = P.add_row(-inf, 0);  // fz <= f_max c
      P.A.push_back({r, fz, 1.0});
      P.A.push_back({r, c, -f_max});
      for (int v : {vx, vy})
        for (double sgn : {1.0, -1.0}) {  // +-v <= v_max (1 - c)
          r = P.add_row(-inf, v_max);
          P.A.push_back({r, v, sgn});
          P.A.push_back({r, c, v_max});
        }
      // Minimum swing: a leg that lifts at k (in stance at k - 1) stays up
      // through k + min_steps - 1; a leg in the air at plan time stays up
      // until its air time reaches the minimum.
      const auto ui = static_cast<std::size_t>(i);
      const bool in_air_now = !clock.mode.stance(i);
      if (in_air_now && clock.air_time[ui] + k * dt + 1e-9 < settings.min_swing_time) {
        P.x_u[static_cast<std::size_t>(c)] = 0;    // (then it is up at every step before k too)
        P.start[static_cast<std::size_t>(c)] = 0;  // and starts in the air, carrying nothing
        P.start[static_cast<std::size_t>(fz)] = 0;
      }
      for (int j = 1; j < min_steps && k + j < N; ++j) {
        // c_{k-1} - c_k + c_{k+j} <= 1, with c_{-1} the plan-time contact.
        if (k == 0) {
          if (in_air_now) continue;  // no lift at step 0
          r = P.add_row(-inf, 0);    // 1 - c_0 + c_j <= 1
          P.A.push_back({r, c, -1.0});
          P.A.push_back({r, P.binary(j, i), 1.0});
        } else {
          r = P.add_row(-inf, 1);
          P.A.push_back({r, P.binary(k - 1, i), 1.0});
          P.A.push_back({r, c, -1.0});
          P.A.push_back({r, P.binary(k + j, i), 1.0});
        }
      }
    }
}

// P solved by Bonmin's branch and bound; the contact sequence of its
// binaries (N steps of L legs), the time since t0.
MiqpResult solve_with_bonmin(Problem& P, const MiqpOptions& options, std::chrono::steady_clock::time_point t0, int N,
                             int L) {
  using namespace legged;
  MiqpResult out;
  try {
    Bonmin::BonminSetup bonmin;
    bonmin.initializeOptionsAndJournalist();
    auto opt = bonmin.options();
    opt->SetStringValue("bonmin.algorithm", options.algorithm);
    opt->SetStringValue("bonmin.variable_selection", "most-fractional");
    opt->SetNumericValue("bonmin.time_limit", options.time_limit);
    opt->SetNumericValue("bonmin.allowable_gap", 0.0);
    opt->SetNumericValue("bonmin.allowable_fraction_gap", 0.0);
    opt->SetIntegerValue("bonmin.bb_log_level", options.log_level);
    if (options.cutoff > 0) opt->SetNumericValue("bonmin.cutoff", options.cutoff);
    opt->SetIntegerValue("bonmin.nlp_log_level", 0);
    opt->SetIntegerValue("bonmin.lp_log_level", 0);
    opt->SetIntegerValue("bonmin.milp_log_level", 0);
    opt->SetIntegerValue("print_level", 0);
    opt->SetStringValue("sb", "yes");
    opt->SetNumericValue("tol", 1e-9);
    Ipopt::SmartPtr<Bonmin::TMINLP> tminlp = new QpTminlp(P);
    bonmin.initialize(tminlp);
    Bonmin::Bab bb;
    bb(bonmin);
  } catch (Bonmin::TNLPSolver::UnsolvedError* e) {
    out.status = "Ipopt could not solve a node";
    delete e;
  } catch (CoinError& e) {
    out.status = "Bonmin: " + e.message();
  } catch (const std::exception& e) {
    out.status = std::string("Bonmin: ") + e.what();
  }
  out.time = std::chrono::steady_clock::now() - t0;
  if (!P.finalized) {
    if (out.status.empty()) out.status = "Bonmin returned no solution";
    return out;
  }
  out.status = to_string(P.status);
  out.solved = P.status == Bonmin::TMINLP::SUCCESS && P.solution.size() == static_cast<std::size_t>(P.n);
  if (!out.solved) return out;
  out.cost = P.objective;
  for (int k = 0; k < N; ++k) {
    std::uint8_t bits = 0;
    for (int i = 0; i < L; ++i)
      if (P.solution[static_cast<std::size_t>(P.binary(k, i))] > 0.5)
        bits = static_cast<std::uint8_t>(bits | (1u << i));
    out.best.push_back(ContactMode{bits, L});
  }
  return out;
}

}  // namespace

MiqpResult solve_miqp(const legged::RobotModel& robot, const legged::PlannerSettings& given,
                      const legged::BodyState& state, const legged::SwingClock& clock,
                      const legged::VelocityCommand& command, const MiqpOptions& options,
                      const legged::ReferenceSettings& reference) {
  using namespace legged;
  const PlannerSettings settings = given.for_robot(robot);
  if (settings.mpc.linearization != Linearization::fixed)
    throw std::invalid_argument("solve_miqp: PlannerSettings::mpc.linearization must be fixed (the MIQP's dynamics)");
  if (settings.max_reach >= 0 || settings.min_stance_legs >= 0)
    throw std::invalid_argument(
        "solve_miqp: the MIQP models no reach or support rule (set max_reach and "
        "min_stance_legs < 0)");
  const auto t0 = std::chrono::steady_clock::now();
  const int N = settings.horizon, L = robot.leg_count();
  const double dt = settings.dt;
  Reference ref;
  make_reference(robot, state, command, dt, N, reference, ref);

  // The MPC's own problem with every force and foot velocity an input: its
  // quadratic J(u) = ||U u + q||^2 + constant is the MPC cost of any
  // contact sequence once the binaries force the unused inputs to zero,
  // except that it charges a stance foot's zero velocity against the
  // reference, which the MPC does not. The binaries' own terms below take
  // that back: w (v - v_ref)^2 becomes w (v - (1 - c) v_ref)^2, which is 0 in
  // stance (v = 0, c = 1) and the same in swing (the form the baseline had
  // before it took its cost from the shared problem; a term linear in c,
  // - c zero_velocity_cost, is the same at integer points).
  CondensedProblem problem(robot, N, dt, settings.mpc, ActiveInputs::all);
  std::string why;
  if (problem.build(state, std::vector<ContactMode>(static_cast<std::size_t>(N), ContactMode::all_stance(L)), ref,
                    why) != MpcStatus::ok)
    throw std::invalid_argument("solve_miqp: the MPC problem: " + why);
  Problem P = objective(problem, settings, ref, state);
  add_constraints(P, problem, robot, settings, clock);
  return solve_with_bonmin(P, options, t0, N, L);
}

}  // namespace bench
