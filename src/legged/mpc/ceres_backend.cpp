// The Ceres backend: the condensed cost ||U u + q||^2 as bounded nonlinear
// least squares over a parameterisation of each stance force (and swing
// foot velocity) that keeps the friction pyramid exact (CeresSettings).
// One residual per active input (the square-root form), one parameter
// block per leg and step for its force and one for its velocity; blocks a
// contact sequence does not use are held constant.
#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "backends.hpp"
#include "legged/model/settings_error.hpp"

namespace legged {

void CeresSettings::validate() const {
  require(max_iterations >= 1, "CeresSettings::max_iterations", "must be >= 1");
  require(std::isfinite(function_tolerance) && function_tolerance > 0, "CeresSettings::function_tolerance",
          "must be a finite number > 0");
}

const char* solver_name(const MpcSolverSettings& s) {
  return std::holds_alternative<CeresSettings>(s) ? "ceres" : "active_set";
}

namespace detail {
namespace {

constexpr int force_block = 3;     // f_z, a, b
constexpr int velocity_block = 2;  // v_x, v_y
constexpr int block_stride = force_block + velocity_block;

// The map from a leg's solver variables to its force (and foot velocity),
// with its Jacobian, for either parameterisation.
struct VariableMap {
  bool smooth;
  double mu, f_max, v_max;

  static double sigmoid(double s) { return 1.0 / (1.0 + std::exp(-s)); }

  // f of theta (3); dfdt(r, c) = d f_r / d theta_c.
  void force(const double* t, Vec3& f, Mat3* dfdt) const {
    double fz, a, b, dfz, da, db;
    if (smooth) {
      const double sg = sigmoid(t[0]);
      fz = f_max * sg;
      dfz = f_max * sg * (1.0 - sg);
      a = std::tanh(t[1]);
      b = std::tanh(t[2]);
      da = 1.0 - a * a;
      db = 1.0 - b * b;
    } else {
      fz = t[0];
      a = t[1];
      b = t[2];
      dfz = da = db = 1.0;
    }
    f = Vec3(mu * a * fz, mu * b * fz, fz);
    if (dfdt) {
      dfdt->col(0) = dfz * Vec3(mu * a, mu * b, 1.0);
      dfdt->col(1) = Vec3(mu * fz * da, 0.0, 0.0);
      dfdt->col(2) = Vec3(0.0, mu * fz * db, 0.0);
    }
  }
  void velocity(const double* t, Eigen::Vector2d& v, Eigen::Vector2d* dvdt) const {
    if (smooth) {
      v = Eigen::Vector2d(v_max * std::tanh(t[0]), v_max * std::tanh(t[1]));
      if (dvdt) *dvdt = Eigen::Vector2d(v_max - v[0] * v[0] / v_max, v_max - v[1] * v[1] / v_max);
    } else {
      v = Eigen::Vector2d(t[0], t[1]);
      if (dvdt) *dvdt = Eigen::Vector2d::Ones();
    }
  }
  // Variables for a force with f_z and friction fractions a, b, clipped
  // `margin` inside the smooth map's range: a fresh start well inside (a
  // start deep in the saturation has no gradient to leave it by), a warm
  // start from a converged solution as close to it as doubles allow
  // (measured on mpc_bench's random rollouts warm from a parent: 19.8
  // iterations a solve with 1e-15, 24.8 with 1e-13, 33.9 with 1e-9).
  static constexpr double fresh = 1e-6, exact = 1e-15;
  void force_variables(double fz, double a, double b, double* t, double margin = fresh) const {
    if (smooth) {
      const double x = std::clamp(fz / f_max, margin, 1.0 - margin);
      t[0] = std::log(x / (1.0 - x));
      t[1] = std::atanh(std::clamp(a, -1.0 + margin, 1.0 - margin));
      t[2] = std::atanh(std::clamp(b, -1.0 + margin, 1.0 - margin));
    } else {
      t[0] = std::clamp(fz, 0.0, f_max);
      t[1] = std::clamp(a, -1.0, 1.0);
      t[2] = std::clamp(b, -1.0, 1.0);
    }
  }
  // The variables of a converged force f (its friction fractions from its direction).
  void force_variables(const Vec3& f, double* t) const {
    const double fz = f.z();
    force_variables(fz, fz > 1e-300 ? f.x() / (mu * fz) : 0.0, fz > 1e-300 ? f.y() / (mu * fz) : 0.0, t, exact);
  }
  void velocity_variables(double vx, double vy, double* t, double margin = fresh) const {
    if (smooth) {
      t[0] = std::atanh(std::clamp(vx / v_max, -1.0 + margin, 1.0 - margin));
      t[1] = std::atanh(std::clamp(vy / v_max, -1.0 + margin, 1.0 - margin));
    } else {
      t[0] = std::clamp(vx, -v_max, v_max);
      t[1] = std::clamp(vy, -v_max, v_max);
    }
  }
};

class CeresBackend final : public MpcBackend {
 public:
  CeresBackend(const CeresSettings& settings, const CondensedProblem& problem)
      : settings_(settings),
        N_(problem.steps()),
        L_(problem.robot().leg_count()),
        rows_(problem.max_variables()),
        map_{settings.friction == FrictionParameterization::smooth, problem.friction(),
             problem.robot().max_normal_force, problem.settings().max_foot_speed} {
    settings_.validate();
    if (problem.active_inputs() != ActiveInputs::by_contact)
      throw SettingsError("MpcSettings::solver", "the Ceres backend solves by-contact problems only");
    const auto blocks = static_cast<std::size_t>(N_ * L_);
    theta_.assign(blocks * block_stride, 0.0);
    candidate_ = theta_;
    ua_.setZero(rows_);
    cost_ = std::make_unique<Cost>(*this);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres_ = std::make_unique<ceres::Problem>(po);
    std::vector<double*> ptrs;
    for (std::size_t b = 0; b < blocks; ++b) {
      ptrs.push_back(&theta_[b * block_stride]);
      ptrs.push_back(&theta_[b * block_stride + force_block]);
    }
    ceres_->AddResidualBlock(cost_.get(), nullptr, ptrs);
    for (std::size_t b = 0; b < blocks && !map_.smooth; ++b) {
      double* f = ptrs[2 * b];
      double* v = ptrs[2 * b + 1];
      ceres_->SetParameterLowerBound(f, 0, 0.0);
      ceres_->SetParameterUpperBound(f, 0, map_.f_max);
      for (int j = 1; j < 3; ++j) {
        ceres_->SetParameterLowerBound(f, j, -1.0);
        ceres_->SetParameterUpperBound(f, j, 1.0);
      }
      for (int j = 0; j < 2; ++j) {
        ceres_->SetParameterLowerBound(v, j, -map_.v_max);
        ceres_->SetParameterUpperBound(v, j, map_.v_max);
      }
    }
    constant_.assign(2 * blocks, false);
    options_.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options_.minimizer_type = ceres::TRUST_REGION;
    options_.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options_.max_num_iterations = settings.max_iterations;
    options_.function_tolerance = settings.function_tolerance;
    options_.gradient_tolerance = 1e-10;
    options_.parameter_tolerance = 1e-8;
    options_.num_threads = 1;
    options_.logging_type = ceres::SILENT;
    options_.minimizer_progress_to_stdout = false;
  }

  MpcStatus solve(const CondensedProblem& problem, const WarmStart& warm, Eigen::VectorXd& u, int& iterations,
                  std::string& message) override {
    problem_ = &problem;
    initialize(warm);
    ceres::Solver::Summary summary;
    ceres::Solve(options_, ceres_.get(), &summary);
    iterations = static_cast<int>(summary.iterations.size());
    if (settings_.full_report) message = summary.FullReport();
    inputs_of(theta_, u, nullptr, nullptr);
    problem_ = nullptr;
    const bool finite = std::all_of(theta_.begin(), theta_.end(), [](double v) { return std::isfinite(v); });
    if (!finite) {
      message = "the solution is not finite";
      return MpcStatus::solver_failed;
    }
    if (summary.termination_type == ceres::CONVERGENCE) return MpcStatus::ok;
    if (!settings_.full_report) message = summary.message;
    return summary.termination_type == ceres::NO_CONVERGENCE ? MpcStatus::not_converged : MpcStatus::solver_failed;
  }

 private:
  // r = U u + q (padded with zero rows), u the active inputs of the
  // solver's variables.
  class Cost final : public ceres::CostFunction {
   public:
    explicit Cost(const CeresBackend& b)
        : b_(b),
          u_(Eigen::VectorXd::Zero(b.rows_)),
          dforce_(static_cast<std::size_t>(b.N_ * b.L_), Mat3::Zero()),
          dvel_(static_cast<std::size_t>(b.N_ * b.L_), Eigen::Vector2d::Zero()) {
      set_num_residuals(b.rows_);
      for (int k = 0; k < b.N_ * b.L_; ++k) {
        mutable_parameter_block_sizes()->push_back(force_block);
        mutable_parameter_block_sizes()->push_back(velocity_block);
      }
    }
    bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
      const CondensedProblem& p = *b_.problem_;
      const int na = p.variables();
      // A flat view (pointer and stride): blocks of it are cheap to form in
      // the loop below (blocks of the Block factor() returns were not: 10x
      // slower Jacobians, perf on mpc_bench).
      const Eigen::Ref<const Eigen::MatrixXd> U = p.factor();
      Eigen::Map<Eigen::VectorXd> r(residuals, b_.rows_);
      b_.inputs_of([&](std::size_t blk) { return parameters[2 * blk]; },
                   [&](std::size_t blk) { return parameters[2 * blk + 1]; }, u_, &dforce_, &dvel_);
      r.head(na).noalias() = U.triangularView<Eigen::Upper>() * u_.head(na);
      r.head(na) += p.residual_offset();
      r.tail(b_.rows_ - na).setZero();
      if (!jacobians) return r.allFinite();
      for (int k = 0; k < b_.N_; ++k)
        for (int i = 0; i < b_.L_; ++i) {
          const auto blk = static_cast<std::size_t>(k * b_.L_ + i);
          const InputBlock ib = p.block(k, i);
          if (ib.force >= 0) {
            if (double* J = jacobians[2 * blk]) {
              Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, force_block, Eigen::RowMajor>> Jm(J, b_.rows_,
                                                                                                 force_block);
              Jm.setZero();
              // U is upper triangular: rows below off + 3 of these columns are zero.
              const int off = ib.force;
              Jm.topRows(off + 3).noalias() = U.block(0, off, off + 3, 3) * dforce_[blk];
            }
          } else if (double* J = jacobians[2 * blk + 1]) {
            Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, velocity_block, Eigen::RowMajor>> Jm(J, b_.rows_,
                                                                                                  velocity_block);
            Jm.setZero();
            const int off = ib.velocity;
            Jm.topRows(off + 2).noalias() = U.block(0, off, off + 2, 2) * dvel_[blk].asDiagonal();
          }
        }
      return r.allFinite();
    }

   private:
    const CeresBackend& b_;
    // Scratch; Ceres evaluates on one thread (num_threads = 1).
    mutable Eigen::VectorXd u_;
    mutable std::vector<Mat3> dforce_;
    mutable std::vector<Eigen::Vector2d> dvel_;
  };

  // u from the solver's variables: block b's force variables at
  // force_vars(b), its velocity variables at velocity_vars(b); the map's
  // Jacobians go to dforce / dvel when given.
  template <class ForceVars, class VelocityVars>
  void inputs_of(ForceVars force_vars, VelocityVars velocity_vars, Eigen::VectorXd& u, std::vector<Mat3>* dforce,
                 std::vector<Eigen::Vector2d>* dvel) const {
    const CondensedProblem& p = *problem_;
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < L_; ++i) {
        const auto b = static_cast<std::size_t>(k * L_ + i);
        const InputBlock ib = p.block(k, i);
        if (ib.force >= 0) {
          Vec3 f;
          map_.force(force_vars(b), f, dforce ? &(*dforce)[b] : nullptr);
          u.segment<3>(ib.force) = f;
        } else {
          Eigen::Vector2d v;
          map_.velocity(velocity_vars(b), v, dvel ? &(*dvel)[b] : nullptr);
          u.segment<2>(ib.velocity) = v;
        }
      }
  }
  void inputs_of(const std::vector<double>& t, Eigen::VectorXd& u, std::vector<Mat3>* dforce,
                 std::vector<Eigen::Vector2d>* dvel) const {
    inputs_of([&](std::size_t b) { return &t[b * block_stride]; },
              [&](std::size_t b) { return &t[b * block_stride + force_block]; }, u, dforce, dvel);
  }
  double cost_of(const std::vector<double>& t) {
    inputs_of(t, ua_, nullptr, nullptr);
    return problem_->cost(ua_);
  }

  void set_constant(std::size_t block, double* ptr, bool constant) {
    if (constant_[block] == constant) return;
    if (constant)
      ceres_->SetParameterBlockConstant(ptr);
    else
      ceres_->SetParameterBlockVariable(ptr);
    constant_[block] = constant;
  }

  // Two starts, the better kept: the warm start (or the weight shared among
  // the stance legs, swing feet at the reference velocity), and the optimum
  // without the pyramid pulled inside it.
  void initialize(const WarmStart& warm) {
    const CondensedProblem& p = *problem_;
    const auto& modes = p.modes();
    const double mg = p.robot().weight();
    const MpcSolution* prev = warm.previous;
    const bool use_warm = prev && prev->modes.size() == static_cast<std::size_t>(N_) &&
                          prev->inputs.size() == static_cast<std::size_t>(N_);
    for (int k = 0; k < N_; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      const auto from = static_cast<std::size_t>(std::min(k + std::max(warm.shift, 0), N_ - 1));
      for (int i = 0; i < L_; ++i) {
        const auto b = static_cast<std::size_t>(k * L_ + i);
        double* f = &theta_[b * block_stride];
        double* v = f + force_block;
        const bool same = use_warm && prev->modes[from].stance(i) == mode.stance(i);
        if (mode.stance(i)) {
          if (same)
            map_.force_variables(Vec3(prev->inputs[from].forces.col(i)), f);
          else
            map_.force_variables(mg / mode.stance_count(), 0.0, 0.0, f);
          map_.velocity_variables(0.0, 0.0, v);  // held constant, unused
        } else {
          map_.force_variables(0.0, 0.0, 0.0, f);  // held constant, unused
          if (same) {
            const Eigen::Vector2d pv = prev->inputs[from].foot_velocities.col(i);
            map_.velocity_variables(pv.x(), pv.y(), v, VariableMap::exact);
          } else {
            const Eigen::Vector2d rv = p.foot_velocity_reference(k);
            map_.velocity_variables(rv.x(), rv.y(), v);
          }
        }
        set_constant(2 * b, f, !mode.stance(i));
        set_constant(2 * b + 1, v, mode.stance(i));
      }
    }
    // The second start: one triangular solve pair, the factor is at hand.
    // Where the pyramid is not active this is the answer; elsewhere it is
    // usually close.
    candidate_ = theta_;
    p.unconstrained_minimum(ua_);
    for (int k = 0; k < N_; ++k) {
      const ContactMode& mode = modes[static_cast<std::size_t>(k)];
      for (int i = 0; i < L_; ++i) {
        const auto b = static_cast<std::size_t>(k * L_ + i);
        const InputBlock ib = p.block(k, i);
        double* t = &candidate_[b * block_stride];
        if (mode.stance(i)) {
          // Pulled well inside: a start deep in the saturation of the smooth
          // map has no gradient to leave it by.
          const int off = ib.force;
          const double floor = 0.1 * mg / mode.stance_count();
          const double fz = std::clamp(ua_[off + 2], floor, 0.9 * map_.f_max);
          map_.force_variables(fz, std::clamp(ua_[off] / (map_.mu * fz), -0.9, 0.9),
                               std::clamp(ua_[off + 1] / (map_.mu * fz), -0.9, 0.9), t);
        } else {
          map_.velocity_variables(ua_[ib.velocity], ua_[ib.velocity + 1], t + force_block);
        }
      }
    }
    if (cost_of(candidate_) < cost_of(theta_)) theta_ = candidate_;
  }

  CeresSettings settings_;
  int N_, L_, rows_;
  VariableMap map_;
  const CondensedProblem* problem_ = nullptr;  // during solve()
  std::vector<double> theta_, candidate_;      // N x L x (3 + 2)
  Eigen::VectorXd ua_;
  std::unique_ptr<Cost> cost_;
  std::unique_ptr<ceres::Problem> ceres_;
  std::vector<bool> constant_;  // per parameter block
  ceres::Solver::Options options_;
};

}  // namespace

std::unique_ptr<MpcBackend> make_ceres_backend(const CeresSettings& settings, const CondensedProblem& problem) {
  return std::make_unique<CeresBackend>(settings, problem);
}

}  // namespace detail
}  // namespace legged
