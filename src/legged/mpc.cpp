#include "legged/mpc.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>

#include "legged/so3.hpp"

namespace legged {

const char* to_string(MpcStatus s) {
  switch (s) {
    case MpcStatus::ok: return "ok";
    case MpcStatus::not_converged: return "not_converged";
    case MpcStatus::solver_failed: return "solver_failed";
    case MpcStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

namespace {
constexpr int force_block = 3;     // f_z, a, b
constexpr int velocity_block = 2;  // v_x, v_y
constexpr int block_stride = force_block + velocity_block;
}  // namespace

struct Mpc::Impl {
  RobotModel robot;
  MpcSettings settings;
  SrbDynamics dynamics;
  StateLayout layout;
  int N, L, nx, nu, rows_per_step, rows;

  // Condensed problem: residuals r = M U + m, U = all inputs in order.
  Eigen::MatrixXd M;
  Eigen::VectorXd m;

  std::vector<double> theta;  // N x L x (3 + 2)
  std::vector<LinearStep> steps;
  std::vector<Mat3> rotation_op;
  Eigen::MatrixXd G, G_next;
  Eigen::VectorXd h, h_next, x0_vec, U;
  std::vector<ContactMode> modes;

  class Cost : public ceres::CostFunction {
   public:
    explicit Cost(const Impl& impl) : impl_(impl), scratch_u_(Eigen::VectorXd::Zero(impl.N * impl.nu)) {
      set_num_residuals(impl.rows);
      for (int k = 0; k < impl.N; ++k)
        for (int i = 0; i < impl.L; ++i) {
          mutable_parameter_block_sizes()->push_back(force_block);
          mutable_parameter_block_sizes()->push_back(velocity_block);
        }
    }
    bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
      const Impl& s = impl_;
      const double mu = s.robot.friction;
      Eigen::Map<Eigen::VectorXd> r(residuals, s.rows);
      // U from the parameters.
      Eigen::VectorXd& U = scratch_u_;
      for (int k = 0; k < s.N; ++k)
        for (int i = 0; i < s.L; ++i) {
          const double* f = parameters[2 * (k * s.L + i)];
          const double* v = parameters[2 * (k * s.L + i) + 1];
          const int base = k * s.nu;
          U[base + s.layout.force(i) + 0] = mu * f[1] * f[0];
          U[base + s.layout.force(i) + 1] = mu * f[2] * f[0];
          U[base + s.layout.force(i) + 2] = f[0];
          U[base + s.layout.foot_velocity(i) + 0] = v[0];
          U[base + s.layout.foot_velocity(i) + 1] = v[1];
        }
      r.noalias() = s.M * U;
      r += s.m;
      if (!jacobians) return r.allFinite();
      for (int k = 0; k < s.N; ++k) {
        const int first_row = k * s.rows_per_step;
        const int n_rows = s.rows - first_row;
        for (int i = 0; i < s.L; ++i) {
          const int jf = 2 * (k * s.L + i);
          const int col_f = k * s.nu + s.layout.force(i);
          if (double* J = jacobians[jf]) {
            const double* f = parameters[jf];
            Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, force_block, Eigen::RowMajor>> Jm(J, s.rows, force_block);
            Jm.topRows(first_row).setZero();
            const auto Mx = s.M.col(col_f).tail(n_rows);
            const auto My = s.M.col(col_f + 1).tail(n_rows);
            const auto Mz = s.M.col(col_f + 2).tail(n_rows);
            Jm.col(0).tail(n_rows) = mu * f[1] * Mx + mu * f[2] * My + Mz;
            Jm.col(1).tail(n_rows) = mu * f[0] * Mx;
            Jm.col(2).tail(n_rows) = mu * f[0] * My;
          }
          if (double* J = jacobians[jf + 1]) {
            const int col_v = k * s.nu + s.layout.foot_velocity(i);
            Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, velocity_block, Eigen::RowMajor>> Jm(J, s.rows,
                                                                                                velocity_block);
            Jm.topRows(first_row).setZero();
            Jm.col(0).tail(n_rows) = s.M.col(col_v).tail(n_rows);
            Jm.col(1).tail(n_rows) = s.M.col(col_v + 1).tail(n_rows);
          }
        }
      }
      return r.allFinite();
    }

   private:
    const Impl& impl_;
    mutable Eigen::VectorXd scratch_u_;  // Ceres evaluates on one thread (num_threads = 1)
  };

  std::unique_ptr<Cost> cost;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<bool> block_constant;  // per parameter block
  ceres::Solver::Options options;

  Impl(const RobotModel& r, const MpcSettings& s)
      : robot(r), settings(s), dynamics(r), layout(dynamics.layout()) {
    if (s.steps < 1) throw std::invalid_argument("MpcSettings::steps must be >= 1");
    if (!(s.dt > 0)) throw std::invalid_argument("MpcSettings::dt must be > 0");
    if (s.max_iterations < 1) throw std::invalid_argument("MpcSettings::max_iterations must be >= 1");
    N = s.steps;
    L = r.leg_count();
    nx = layout.nx();
    nu = layout.nu();
    rows_per_step = 12 + 2 * L + 3 * L + 2 * L;
    rows = N * rows_per_step;
    M.setZero(rows, N * nu);
    m.setZero(rows);
    theta.assign(static_cast<std::size_t>(N * L * block_stride), 0.0);
    steps.resize(static_cast<std::size_t>(N));
    rotation_op.resize(static_cast<std::size_t>(N + 1));
    G.setZero(nx, N * nu);
    G_next.setZero(nx, N * nu);
    h.setZero(nx);
    h_next.setZero(nx);
    x0_vec.setZero(nx);
    U.setZero(N * nu);

    cost = std::make_unique<Cost>(*this);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    std::vector<double*> blocks;
    for (int b = 0; b < N * L; ++b) {
      blocks.push_back(&theta[static_cast<std::size_t>(b * block_stride)]);
      blocks.push_back(&theta[static_cast<std::size_t>(b * block_stride + force_block)]);
    }
    problem->AddResidualBlock(cost.get(), nullptr, blocks);
    for (int b = 0; b < N * L; ++b) {
      double* f = blocks[static_cast<std::size_t>(2 * b)];
      double* v = blocks[static_cast<std::size_t>(2 * b + 1)];
      problem->SetParameterLowerBound(f, 0, 0.0);
      problem->SetParameterUpperBound(f, 0, robot.max_normal_force);
      for (int j = 1; j < 3; ++j) {
        problem->SetParameterLowerBound(f, j, -1.0);
        problem->SetParameterUpperBound(f, j, 1.0);
      }
      for (int j = 0; j < 2; ++j) {
        problem->SetParameterLowerBound(v, j, -s.max_foot_speed);
        problem->SetParameterUpperBound(v, j, s.max_foot_speed);
      }
    }
    block_constant.assign(static_cast<std::size_t>(2 * N * L), false);

    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.minimizer_type = ceres::TRUST_REGION;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.max_num_iterations = s.max_iterations;
    options.function_tolerance = 1e-8;
    options.gradient_tolerance = 1e-10;
    options.parameter_tolerance = 1e-8;
    options.num_threads = 1;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
  }

  double* force_ptr(int k, int i) { return &theta[static_cast<std::size_t>((k * L + i) * block_stride)]; }
  double* velocity_ptr(int k, int i) { return force_ptr(k, i) + force_block; }

  void set_constant(int block, double* ptr, bool constant) {
    auto b = static_cast<std::size_t>(block);
    if (block_constant[b] == constant) return;
    if (constant) problem->SetParameterBlockConstant(ptr);
    else problem->SetParameterBlockVariable(ptr);
    block_constant[b] = constant;
  }

  // Build M, m (and the per-step linearisations) for this solve.
  void condense(const BodyState& x0, const Reference& ref) {
    const double mg = robot.weight();
    const MpcWeights& w = settings.weights;
    const Vec3 sq_p = w.position.cwiseSqrt(), sq_v = w.velocity.cwiseSqrt(), sq_xi = w.orientation.cwiseSqrt(),
               sq_w = w.angular_velocity.cwiseSqrt(), sq_foot = w.foot.cwiseSqrt(), sq_f = w.force.cwiseSqrt();
    const Eigen::Vector2d sq_fv = w.foot_velocity.cwiseSqrt();

    // Operating points: the reference pose and turn rate, feet where they are
    // (stance) or where they are headed (after a swing), forces sharing the
    // weight among the stance legs.
    rotation_op[0] = ref.steps[0].rotation;
    Feet nominal_feet = x0.feet;
    OperatingPoint op;
    dynamics.to_vector(x0, rotation_op[0], x0_vec);
    G.setZero();
    h = x0_vec;
    M.setZero();
    m.setZero();
    for (int k = 0; k < N; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const StepReference& rk = ref.steps[ku];
      const StepReference& rn = ref.steps[ku + 1];
      const ContactMode& mode = modes[ku];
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
      dynamics.linearize(op, mode, settings.dt, lin);
      rotation_op[ku + 1] = rotation_op[ku] * so3::exp(settings.dt * op.angular_velocity);

      // x_{k+1} = A x_k + B u_k + d, as G_next U + h_next.
      // Only the first k blocks of G (x_k) are live: u_k, u_k+1, ... do not act yet.
      const int past = k * nu, cols = (k + 1) * nu;
      G_next.leftCols(past).noalias() = lin.A * G.leftCols(past);
      G_next.middleCols(past, nu) = lin.B;
      h_next.noalias() = lin.A * h;
      h_next += lin.d;

      const int row = k * rows_per_step;
      // Body: p, v, xi, omega of x_{k+1} against the reference at t_{k+1}.
      Eigen::Matrix<double, 12, 1> sq_body, ref_body;
      sq_body << sq_p, sq_v, sq_xi, sq_w;
      ref_body << rn.position, rn.velocity, Vec3::Zero(), rn.angular_velocity;
      M.block(row, 0, 12, cols) = sq_body.asDiagonal() * G_next.topRows(12).leftCols(cols);
      m.segment<12>(row) = sq_body.cwiseProduct(h_next.head<12>() - ref_body);
      int r = row + 12;
      // Feet (x, y) against the foothold references.
      for (int i = 0; i < L; ++i) {
        for (int a = 0; a < 2; ++a, ++r) {
          const int xr = layout.foot(i) + a;
          M.block(r, 0, 1, cols) = sq_foot[a] * G_next.row(xr).leftCols(cols);
          m[r] = sq_foot[a] * (h_next[xr] - rn.feet(a, i));
        }
      }
      // Forces against mg / N_leg (all legs, as the paper's cost).
      for (int i = 0; i < L; ++i) {
        for (int a = 0; a < 3; ++a, ++r) {
          M(r, k * nu + layout.force(i) + a) = sq_f[a];
          m[r] = -sq_f[a] * (a == 2 ? mg / L : 0.0);
        }
      }
      // Swing foot velocity against the reference CoM velocity at t_k. (Against
      // the predicted CoM velocity, as the paper's text can be read, the term
      // pulls the body towards its fast swing feet: 1.13 m/s planned for a
      // 1 m/s command in a trot. See docs/design-notes.md.)
      for (int i = 0; i < L; ++i) {
        for (int a = 0; a < 2; ++a, ++r) {
          if (mode.stance(i)) continue;  // a stance foot's velocity is zero by constraint: no term
          M(r, k * nu + layout.foot_velocity(i) + a) = sq_fv[a];
          m[r] = -sq_fv[a] * rk.velocity[a];
        }
      }
      G.swap(G_next);
      h.swap(h_next);
    }
  }

  void initialize(const Reference& ref, const MpcSolution* warm) {
    const double mg = robot.weight();
    const bool use_warm = warm && warm->parameters.size() == theta.size() && warm->modes.size() == modes.size();
    for (int k = 0; k < N; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      for (int i = 0; i < L; ++i) {
        double* f = force_ptr(k, i);
        double* v = velocity_ptr(k, i);
        const auto off = static_cast<std::size_t>((k * L + i) * block_stride);
        const bool same = use_warm && warm->modes[static_cast<std::size_t>(k)].stance(i) == mode.stance(i);
        if (mode.stance(i)) {
          if (same) {
            f[0] = std::clamp(warm->parameters[off], 0.0, robot.max_normal_force);
            f[1] = std::clamp(warm->parameters[off + 1], -1.0, 1.0);
            f[2] = std::clamp(warm->parameters[off + 2], -1.0, 1.0);
          } else {
            f[0] = std::min(mg / mode.stance_count(), robot.max_normal_force);
            f[1] = f[2] = 0.0;
          }
          v[0] = v[1] = 0.0;
        } else {
          f[0] = f[1] = f[2] = 0.0;
          if (same) {
            v[0] = std::clamp(warm->parameters[off + 3], -settings.max_foot_speed, settings.max_foot_speed);
            v[1] = std::clamp(warm->parameters[off + 4], -settings.max_foot_speed, settings.max_foot_speed);
          } else {
            v[0] = ref.steps[static_cast<std::size_t>(k)].velocity.x();
            v[1] = ref.steps[static_cast<std::size_t>(k)].velocity.y();
          }
        }
        set_constant(2 * (k * L + i), f, !mode.stance(i));
        set_constant(2 * (k * L + i) + 1, v, mode.stance(i));
      }
    }
  }

  void extract(const BodyState& x0, MpcSolution& out) {
    const double mu = robot.friction;
    for (int k = 0; k < N; ++k)
      for (int i = 0; i < L; ++i) {
        const double* f = force_ptr(k, i);
        const double* v = velocity_ptr(k, i);
        const int base = k * nu;
        U[base + layout.force(i)] = mu * f[1] * f[0];
        U[base + layout.force(i) + 1] = mu * f[2] * f[0];
        U[base + layout.force(i) + 2] = f[0];
        U[base + layout.foot_velocity(i)] = v[0];
        U[base + layout.foot_velocity(i) + 1] = v[1];
      }
    out.cost = (M * U + m).squaredNorm();
    out.states.resize(static_cast<std::size_t>(N + 1));
    out.inputs.resize(static_cast<std::size_t>(N));
    out.states[0] = x0;
    Eigen::VectorXd x = x0_vec, xn(nx);
    for (int k = 0; k < N; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const LinearStep& lin = steps[ku];
      xn.noalias() = lin.A * x + lin.B * U.segment(k * nu, nu);
      xn += lin.d;
      x.swap(xn);
      out.states[ku + 1] = dynamics.from_vector(x, rotation_op[ku + 1]);
      BodyInput& in = out.inputs[ku];
      in.forces.setZero();
      in.foot_velocities.setZero();
      for (int i = 0; i < L; ++i) {
        in.forces.col(i) = U.segment<3>(k * nu + layout.force(i));
        in.foot_velocities.col(i) = U.segment<2>(k * nu + layout.foot_velocity(i));
      }
    }
    out.parameters = theta;
    out.modes = modes;
  }
};

Mpc::Mpc(const RobotModel& robot, const MpcSettings& settings) : impl_(std::make_unique<Impl>(robot, settings)) {}
Mpc::~Mpc() = default;
Mpc::Mpc(Mpc&&) noexcept = default;
Mpc& Mpc::operator=(Mpc&&) noexcept = default;
const MpcSettings& Mpc::settings() const noexcept { return impl_->settings; }
const RobotModel& Mpc::robot() const noexcept { return impl_->robot; }

MpcSolution Mpc::solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                       const MpcSolution* warm) {
  MpcSolution out;
  solve(x0, modes, reference, warm, out);
  return out;
}

void Mpc::solve(const BodyState& x0, const std::vector<ContactMode>& modes, const Reference& reference,
                const MpcSolution* warm, MpcSolution& out) {
  Impl& s = *impl_;
  const auto start = std::chrono::steady_clock::now();
  out.iterations = 0;
  out.message.clear();
  auto fail = [&](MpcStatus st, std::string why) {
    out.status = st;
    out.message = std::move(why);
    out.solve_time = std::chrono::steady_clock::now() - start;
  };
  if (static_cast<int>(modes.size()) != s.N)
    return fail(MpcStatus::invalid_input, "expected " + std::to_string(s.N) + " contact modes, got " + std::to_string(modes.size()));
  for (const auto& md : modes)
    if (md.legs() != s.L) return fail(MpcStatus::invalid_input, "a contact mode has " + std::to_string(md.legs()) + " legs, the robot " + std::to_string(s.L));
  if (static_cast<int>(reference.steps.size()) < s.N + 1)
    return fail(MpcStatus::invalid_input, "the reference has " + std::to_string(reference.steps.size()) + " steps, need " + std::to_string(s.N + 1));
  if (!x0.finite()) return fail(MpcStatus::invalid_input, "the initial state is not finite");
  for (std::size_t k = 0; k <= static_cast<std::size_t>(s.N); ++k) {
    const auto& r = reference.steps[k];
    if (!(r.position.allFinite() && r.velocity.allFinite() && r.rotation.allFinite() && r.angular_velocity.allFinite() &&
          r.feet.allFinite()))
      return fail(MpcStatus::invalid_input, "reference step " + std::to_string(k) + " is not finite");
  }
  s.modes = modes;
  s.condense(x0, reference);
  if (!s.M.allFinite() || !s.m.allFinite()) return fail(MpcStatus::invalid_input, "the linearised problem is not finite");
  s.initialize(reference, warm);

  ceres::Solver::Summary summary;
  ceres::Solve(s.options, s.problem.get(), &summary);
  if (std::getenv("MCTS_GAIT_MPC_DEBUG")) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
  out.iterations = static_cast<int>(summary.iterations.size());
  s.extract(x0, out);
  const bool finite = std::isfinite(out.cost) && std::all_of(s.theta.begin(), s.theta.end(), [](double v) { return std::isfinite(v); });
  if (!finite) {
    fail(MpcStatus::solver_failed, "the solution is not finite");
  } else if (summary.termination_type == ceres::CONVERGENCE) {
    out.status = MpcStatus::ok;
  } else if (summary.termination_type == ceres::NO_CONVERGENCE) {
    out.status = MpcStatus::not_converged;
    out.message = summary.message;
  } else {
    out.status = MpcStatus::solver_failed;
    out.message = summary.message;
  }
  out.solve_time = std::chrono::steady_clock::now() - start;
}

}  // namespace legged
