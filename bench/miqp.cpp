#include "miqp.hpp"

#include <BonBonminSetup.hpp>
#include <BonCbc.hpp>
#include <BonTMINLP.hpp>
#include <CoinError.hpp>

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

#include "legged/model/dynamics.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/model/so3.hpp"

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
    case Bonmin::TMINLP::SUCCESS: return "optimal";
    case Bonmin::TMINLP::INFEASIBLE: return "infeasible";
    case Bonmin::TMINLP::CONTINUOUS_UNBOUNDED: return "unbounded";
    case Bonmin::TMINLP::LIMIT_EXCEEDED: return "limit exceeded";
    case Bonmin::TMINLP::USER_INTERRUPT: return "interrupted";
    case Bonmin::TMINLP::MINLP_ERROR: return "error";
  }
  return "?";
}

}  // namespace

MiqpResult solve_miqp(const legged::RobotModel& robot, const legged::PlannerSettings& settings,
                      const legged::BodyState& state, const legged::SwingClock& clock,
                      const legged::VelocityCommand& command, const MiqpOptions& options) {
  using namespace legged;
  if (settings.mpc.linearization != Linearization::fixed)
    throw std::invalid_argument("solve_miqp: PlannerSettings::mpc.linearization must be fixed (the MIQP's dynamics)");
  if (settings.max_reach >= 0 || settings.min_stance_legs >= 0)
    throw std::invalid_argument("solve_miqp: the MIQP models no reach or support rule (set max_reach and "
                                "min_stance_legs < 0)");
  const auto t0 = std::chrono::steady_clock::now();
  const int N = settings.horizon, L = robot.leg_count();
  const double dt = settings.dt, mg = robot.weight();
  const SrbDynamics dynamics(robot);
  const StateLayout& layout = dynamics.layout();
  const int nx = layout.nx(), nu = layout.nu(), nU = N * nu;
  Reference ref;
  make_reference(robot, state, command, dt, N, settings.reference, ref);
  const MpcWeights& w = settings.mpc.weights;

  Problem P;
  P.n = nU + N * L;
  P.binaries_from = nU;
  P.Q = Eigen::MatrixXd::Zero(P.n, P.n);
  P.p = Eigen::VectorXd::Zero(P.n);
  auto u_index = [&](int k, int j) { return k * nu + j; };
  auto c_index = [&](int k, int i) { return nU + k * L + i; };

  // Condensed dynamics over all inputs: x_k = G U + h.
  Mat3 rotation = ref.steps[0].rotation;
  Eigen::VectorXd h(nx);
  dynamics.to_vector(state, rotation, h);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nx, nU);
  LinearStep lin;
  const int dense_rows = 12 + 2 * L;
  Eigen::MatrixXd S(dense_rows, nx);
  Eigen::VectorXd target(dense_rows);
  for (int k = 0; k < N; ++k) {
    const StepReference& rk = ref.steps[static_cast<std::size_t>(k)];
    const StepReference& rn = ref.steps[static_cast<std::size_t>(k + 1)];
    linearize_fixed(dynamics, rk, rotation, dt, lin);
    rotation = rotation * so3::exp(dt * rk.angular_velocity);
    Eigen::MatrixXd Gn = lin.A * G;
    Gn.middleCols(k * nu, nu) += lin.B;
    h = lin.A * h + lin.d;
    G = Gn;
    // Weighted errors of x_{k+1}: body against the reference, feet (x, y)
    // against their footholds. sum (S (G U + h) - target)^2 with S the
    // square roots of the weights.
    S.setZero();
    target.setZero();
    for (int a = 0; a < 3; ++a) {
      S(a, StateLayout::p + a) = std::sqrt(w.position[a]);
      S(3 + a, StateLayout::v + a) = std::sqrt(w.velocity[a]);
      S(6 + a, StateLayout::xi + a) = std::sqrt(w.orientation[a]);
      S(9 + a, StateLayout::omega + a) = std::sqrt(w.angular_velocity[a]);
      target[a] = std::sqrt(w.position[a]) * rn.position[a];
      target[3 + a] = std::sqrt(w.velocity[a]) * rn.velocity[a];
      target[9 + a] = std::sqrt(w.angular_velocity[a]) * rn.angular_velocity[a];
    }
    for (int i = 0; i < L; ++i)
      for (int a = 0; a < 2; ++a) {
        S(12 + 2 * i + a, layout.foot(i) + a) = std::sqrt(w.foot[a]);
        target[12 + 2 * i + a] = std::sqrt(w.foot[a]) * rn.feet(a, i);
      }
    const Eigen::MatrixXd M = S * G;
    const Eigen::VectorXd m = S * h - target;
    P.Q.topLeftCorner(nU, nU) += 2.0 * M.transpose() * M;
    P.p.head(nU) += 2.0 * M.transpose() * m;
    P.r += m.squaredNorm();
    for (int i = 0; i < L; ++i) {
      // Forces against mg / N_leg (a swing leg's zero force pays the constant).
      for (int a = 0; a < 3; ++a) {
        const double f_ref = a == 2 ? mg / L : 0.0;
        const int j = u_index(k, layout.force(i) + a);
        P.Q(j, j) += 2.0 * w.force[a];
        P.p[j] += -2.0 * w.force[a] * f_ref;
        P.r += w.force[a] * f_ref * f_ref;
      }
      // Swing foot velocity against the reference CoM velocity at t_k:
      // w (v - (1 - c) v_ref)^2, zero in stance (v = 0, c = 1).
      const int c = c_index(k, i);
      for (int a = 0; a < 2; ++a) {
        const int j = u_index(k, layout.foot_velocity(i) + a);
        const double wv = w.foot_velocity[a], vr = rk.velocity[a];
        P.Q(j, j) += 2.0 * wv;
        P.Q(c, c) += 2.0 * wv * vr * vr;
        P.Q(j, c) += 2.0 * wv * vr;
        P.Q(c, j) += 2.0 * wv * vr;
        P.p[j] += -2.0 * wv * vr;
        P.p[c] += -2.0 * wv * vr * vr;
        P.r += wv * vr * vr;
      }
      // The contact reward: R_c per leg in the air per step.
      P.p[c] += -settings.contact_cost;
      P.r += settings.contact_cost;
    }
  }

  // Bounds and constraints.
  constexpr double inf = 1e19;
  P.x_l.assign(static_cast<std::size_t>(P.n), -inf);
  P.x_u.assign(static_cast<std::size_t>(P.n), inf);
  P.start.assign(static_cast<std::size_t>(P.n), 0.0);
  const double mu = robot.friction, f_max = robot.max_normal_force, v_max = settings.mpc.max_foot_speed;
  const int min_steps = std::max(1, static_cast<int>(std::ceil(settings.min_swing_time / dt - 1e-9)));
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < L; ++i) {
      const int fx = u_index(k, layout.force(i)), fy = fx + 1, fz = fx + 2;
      const int vx = u_index(k, layout.foot_velocity(i)), vy = vx + 1;
      const int c = c_index(k, i);
      P.x_l[static_cast<std::size_t>(c)] = 0;
      P.x_u[static_cast<std::size_t>(c)] = 1;
      P.start[static_cast<std::size_t>(c)] = 1;
      P.start[static_cast<std::size_t>(fz)] = mg / L;
      P.x_l[static_cast<std::size_t>(fz)] = 0;
      int r = P.add_row(-inf, 0);  // fz <= f_max c
      P.A.push_back({r, fz, 1.0});
      P.A.push_back({r, c, -f_max});
      for (int t : {fx, fy})
        for (double sgn : {1.0, -1.0}) {  // +-f_t <= mu fz
          r = P.add_row(-inf, 0);
          P.A.push_back({r, t, sgn});
          P.A.push_back({r, fz, -mu});
        }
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
        P.x_u[static_cast<std::size_t>(c)] = 0;  // (then it is up at every step before k too)
        P.start[static_cast<std::size_t>(c)] = 0;  // and starts in the air, carrying nothing
        P.start[static_cast<std::size_t>(fz)] = 0;
      }
      for (int j = 1; j < min_steps && k + j < N; ++j) {
        // c_{k-1} - c_k + c_{k+j} <= 1, with c_{-1} the plan-time contact.
        if (k == 0) {
          if (in_air_now) continue;  // no lift at step 0
          r = P.add_row(-inf, 0);    // 1 - c_0 + c_j <= 1
          P.A.push_back({r, c, -1.0});
          P.A.push_back({r, c_index(j, i), 1.0});
        } else {
          r = P.add_row(-inf, 1);
          P.A.push_back({r, c_index(k - 1, i), 1.0});
          P.A.push_back({r, c, -1.0});
          P.A.push_back({r, c_index(k + j, i), 1.0});
        }
      }
    }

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
      if (P.solution[static_cast<std::size_t>(c_index(k, i))] > 0.5) bits = static_cast<std::uint8_t>(bits | (1u << i));
    out.best.push_back(ContactMode{bits, L});
  }
  return out;
}

}  // namespace bench
