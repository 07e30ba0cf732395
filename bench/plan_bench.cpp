// The gait planner on a fixed, seeded set of cases (speeds 0..2.5 m/s, a
// random push on the initial state), against the exhaustive optimum where the
// horizon allows. Writes a CSV and prints, last:
//   cases N  mcts/exact mean X  plan median Y ms  solves/plan Z  bonmin/mcts time W
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <iostream>
#include <chrono>
#include <numbers>
#include <optional>
#include <sstream>

#include <mcts/rng.hpp>

#include "legged/gait/gait_planner.hpp"
#include "options/options.hpp"
#ifdef MCTS_GAIT_HAVE_BONMIN
#include "miqp.hpp"
#endif

using namespace legged;

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double mean_over(const std::vector<double>& v, double n) {
  double mean = 0;
  for (double x : v) mean += x / n;
  return mean;
}

// --expansion-limits: "3,4,5", each a count >= 1 (empty items skipped).
std::vector<std::uint64_t> expansion_limits_of(const std::string& text) {
  std::vector<std::uint64_t> limits;
  for (const std::string& item : options::split(text, ',')) {
    if (item.empty()) continue;
    unsigned long long v = 0;
    try {
      v = options::read_count(item, std::numeric_limits<long>::max());
    } catch (const std::invalid_argument&) {
      v = 0;
    }
    if (v < 1) throw std::invalid_argument("--expansion-limits: '" + item + "' is not a count >= 1");
    limits.push_back(static_cast<std::uint64_t>(v));
  }
  return limits;
}

// --deadlines: "5,10,20", each a number of ms in (0, 1e6] (empty items skipped).
std::vector<double> deadlines_of(const std::string& text) {
  std::vector<double> deadlines;
  for (const std::string& item : options::split(text, ',')) {
    if (item.empty()) continue;
    double v = 0;
    try {
      v = options::read_number(item);
    } catch (const std::invalid_argument&) {
      v = 0;
    }
    if (!(v > 0) || v > 1e6)
      throw std::invalid_argument("--deadlines: '" + item + "' is not a number of ms in (0, 1e6]");
    deadlines.push_back(v);
  }
  return deadlines;
}

std::string sequence_string(const std::vector<ContactMode>& seq) {
  std::string out;
  for (const auto& m : seq) {
    if (!out.empty()) out += ' ';
    out += m.str();
  }
  return out;
}

// What plan_bench compares, and the planners it compares with.
struct Methods {
  bool exact = false;       // the enumeration's optimum (the horizon allows it)
  bool compare_qp = false;  // the planner on Ceres: each case planned on the QP too
  bool miqp = false;        // the paper's MIQP with Bonmin
  std::string miqp_algorithm;
  double miqp_time_limit = 600;
  bool miqp_cutoff = false;
  int miqp_log = 0;
  std::vector<std::uint64_t> limits;  // the search cut at these iteration counts
  std::vector<double> deadlines;      // ms: the same search with a wall-clock deadline
};

// The figures over the cases, per method.
struct Tally {
  std::vector<double> ratios, plan_ms, solves, exact_ms, miqp_ms, qp_cost_ratio, qp_time_ratio;
  int miqp_agree = 0, miqp_compared = 0, miqp_unsolved = 0;
  std::vector<std::vector<double>> limited_ratio, limited_ms, deadline_ratio, deadline_ms;
  std::vector<int> deadline_cut;
  explicit Tally(const Methods& m)
      : limited_ratio(m.limits.size()),
        limited_ms(m.limits.size()),
        deadline_ratio(m.deadlines.size()),
        deadline_ms(m.deadlines.size()),
        deadline_cut(m.deadlines.size(), 0) {}
};

class Bench {
 public:
  Bench(const RobotModel& robot, const PlannerSettings& settings, Methods methods, std::ostream& csv)
      : robot_(robot), settings_(settings), m_(std::move(methods)), csv_(csv), planner_(robot, settings), tally_(m_) {
    if (m_.compare_qp) {
      PlannerSettings qp_settings = settings;
      qp_settings.mpc_solver = ActiveSetSettings{};
      qp_planner_.emplace(robot, qp_settings);
    }
    for (auto l : m_.limits) {
      PlannerSettings s = settings;
      s.budget.max_iterations = l;
      s.budget.stop_at_full_depth = false;
      s.reuse_tree = false;
      try {
        limited_.emplace_back(robot, s);
      } catch (const SettingsError& e) {
        throw std::invalid_argument(std::string("--expansion-limits: ") + e.what());
      }
    }
  }

  void write_header() {
    csv_ << "case,speed,push_x,push_y,mcts_cost,exact_cost,ratio,plan_ms,mpc_solves,cache_hits,iterations,exact_ms,"
            "sequences";
    if (m_.compare_qp) csv_ << ",qp_cost,qp_ms";
    if (m_.miqp) csv_ << ",miqp_status,miqp_objective,miqp_cost,miqp_ms,miqp_sequence,exact_sequence";
    for (auto l : m_.limits) csv_ << ",cost_cut" << l << ",ms_cut" << l;
    for (double d : m_.deadlines) csv_ << ",cost_deadline" << d << ",ms_deadline" << d;
    csv_ << "\n";
  }

  // Case c: a speed and a push drawn from `rng`, planned by every method.
  void run_case(int c, int cases, double push, mcts::Rng& rng) {
    Tally& t = tally_;
    const double speed = 2.5 * rng.uniform01();
    const double force = 2.0 * push * rng.uniform01();  // mean = --push
    const double angle = 2 * std::numbers::pi * rng.uniform01();
    BodyState x = standing_state(robot_);
    x.velocity = Vec3(speed, 0, 0) + Vec3(std::cos(angle), std::sin(angle), 0) * force * 0.1 / robot_.mass;
    const VelocityCommand cmd{speed, 0, 0};
    const SwingClock standing = SwingClock::standing(robot_.leg_count());
    const auto plan = planner_.plan(x, standing, cmd);
    t.plan_ms.push_back(plan.stats.time.count() * 1e-6);
    t.solves.push_back(static_cast<double>(plan.stats.mpc_solves));
    double best = std::nan(""), ems = std::nan("");
    std::uint64_t sequences = 0;
    std::vector<ContactMode> exact_sequence;
    if (m_.exact) {
      const auto e = enumerate_optimum(robot_, settings_, x, standing, cmd);
      best = e.cost;
      ems = e.time.count() * 1e-6;
      sequences = e.sequences;
      exact_sequence = e.best;
      t.ratios.push_back(best > 0 ? plan.cost / best : 1.0);
      t.exact_ms.push_back(ems);
    }
    csv_ << c << ',' << speed << ',' << x.velocity.x() - speed << ',' << x.velocity.y() << ',' << plan.cost << ','
         << best << ',' << (m_.exact ? plan.cost / best : std::nan("")) << ',' << t.plan_ms.back() << ','
         << plan.stats.mpc_solves << ',' << plan.stats.cache_hits << ',' << plan.stats.iterations << ',' << ems << ','
         << sequences;
    if (m_.compare_qp) {
      // The same case planned on the QP; both plans costed by the QP's MPC
      // (the exact optimum of each sequence), so that the ratio compares
      // the sequences, not the solvers' tolerances.
      const auto q = qp_planner_->plan(x, standing, cmd);
      const double ceres_plan_on_qp = qp_planner_->evaluate(plan.schedule.modes);
      const double q_ms = q.stats.time.count() * 1e-6;
      t.qp_cost_ratio.push_back(ceres_plan_on_qp / q.cost);
      t.qp_time_ratio.push_back(t.plan_ms.back() / q_ms);
      csv_ << ',' << q.cost << ',' << q_ms;
    }
#ifdef MCTS_GAIT_HAVE_BONMIN
    if (m_.miqp) {
      const auto mq = bench::solve_miqp(robot_, settings_, x, standing, cmd,
                                        {.algorithm = m_.miqp_algorithm,
                                         .time_limit = m_.miqp_time_limit,
                                         .cutoff = m_.miqp_cutoff ? plan.cost * (1 + 1e-6) + 1e-6 : 0.0,
                                         .log_level = m_.miqp_log});
      // The MIQP's sequence costed by the MPC the other methods use.
      const double m_cost = mq.solved ? planner_.evaluate(mq.best) : std::nan("");
      t.miqp_ms.push_back(mq.time.count() * 1e-6);
      if (!mq.solved) ++t.miqp_unsolved;
      if (!m_.exact && mq.solved) t.ratios.push_back(m_cost > 0 ? plan.cost / m_cost : 1.0);
      if (m_.exact && mq.solved) {
        ++t.miqp_compared;
        if (std::abs(m_cost - best) <= 1e-6 * std::max(1.0, best)) ++t.miqp_agree;
      }
      csv_ << ',' << mq.status << ',' << mq.cost << ',' << m_cost << ',' << t.miqp_ms.back() << ','
           << sequence_string(mq.best) << ',' << sequence_string(exact_sequence);
      std::cerr << "  miqp " << mq.status << "  objective " << mq.cost << "  mpc cost " << m_cost << "  "
                << t.miqp_ms.back() << " ms\n";
    }
#endif
    for (std::size_t l = 0; l < m_.limits.size(); ++l) {
      const auto p = limited_[l].plan(x, standing, cmd);
      csv_ << ',' << p.cost << ',' << p.stats.time.count() * 1e-6;
      t.limited_ratio[l].push_back(p.cost / plan.cost);
      t.limited_ms[l].push_back(p.stats.time.count() * 1e-6);
    }
    for (std::size_t d = 0; d < m_.deadlines.size(); ++d) {
      // The same planner, the same budget, a deadline on top.
      const auto until =
          std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                 std::chrono::duration<double, std::milli>(m_.deadlines[d]));
      Plan p;
      planner_.plan_into(x, standing, cmd, {}, p, {.deadline = until});
      csv_ << ',' << p.cost << ',' << p.stats.time.count() * 1e-6;
      t.deadline_ratio[d].push_back(p.cost / plan.cost);
      t.deadline_ms[d].push_back(p.stats.time.count() * 1e-6);
      if (p.stats.stop == mcts::StopReason::time_limit) ++t.deadline_cut[d];
    }
    csv_ << '\n';
    std::cerr << "case " << c + 1 << "/" << cases << "  v " << speed << "  mcts " << plan.cost << "  exact " << best
              << "  plan " << t.plan_ms.back() << " ms\n";
  }

  // The summary lines, the last one the cases' (see the top of the file).
  void print_summary(int cases) const {
    const Tally& t = tally_;
    const double mean_ratio = mean_over(t.ratios, static_cast<double>(t.ratios.size()));
    const double mean_solves = mean_over(t.solves, cases);
    for (std::size_t l = 0; l < m_.limits.size(); ++l)
      std::cout << "cut at " << m_.limits[l] << " expansions: cost / unbounded mean "
                << mean_over(t.limited_ratio[l], cases) << "  plan median " << median(t.limited_ms[l]) << " ms\n";
    for (std::size_t d = 0; d < m_.deadlines.size(); ++d) {
      double mean = 0, worst = 0;
      for (double r : t.deadline_ratio[d]) {
        mean += r / cases;
        worst = std::max(worst, r);
      }
      std::cout << "deadline " << m_.deadlines[d] << " ms: cost / unbounded mean " << mean << "  worst " << worst
                << "  cut by the deadline " << t.deadline_cut[d] << " of " << cases << "  plan median "
                << median(t.deadline_ms[d]) << " ms  max "
                << *std::max_element(t.deadline_ms[d].begin(), t.deadline_ms[d].end()) << " ms\n";
    }
    if (m_.miqp)
      std::cout << "miqp: " << t.miqp_ms.size() - static_cast<std::size_t>(t.miqp_unsolved) << " of "
                << t.miqp_ms.size() << " solved, median " << median(t.miqp_ms) << " ms"
                << (m_.exact ? ", equal to the enumeration optimum in " + std::to_string(t.miqp_agree) + " of " +
                                   std::to_string(t.miqp_compared)
                             : std::string())
                << "\n";
    if (m_.compare_qp)
      std::cout << "ceres/qp: plan cost (both plans costed by the QP's MPC) mean "
                << mean_over(t.qp_cost_ratio, static_cast<double>(t.qp_cost_ratio.size())) << "  plan time median "
                << median(t.qp_time_ratio) << "x\n";
    std::ostringstream bonmin_ratio;
    if (m_.miqp)
      bonmin_ratio << median(t.miqp_ms) / median(t.plan_ms);
    else
      bonmin_ratio << "n/a";
    std::cout << "cases " << cases << "  mcts/exact mean " << (m_.exact || m_.miqp ? mean_ratio : std::nan(""))
              << "  plan median " << median(t.plan_ms) << " ms  solves/plan " << mean_solves << "  bonmin/mcts time "
              << bonmin_ratio.str()
              << (m_.exact ? "  (enumeration/mcts time " + std::to_string(median(t.exact_ms) / median(t.plan_ms)) + ")"
                           : "")
              << "\n";
  }

 private:
  const RobotModel& robot_;
  const PlannerSettings& settings_;
  Methods m_;
  std::ostream& csv_;
  GaitPlanner planner_;
  std::optional<GaitPlanner> qp_planner_;
  std::vector<GaitPlanner> limited_;
  Tally tally_;
};
}  // namespace

int main(int argc, char** argv) {
  options::Settings shared;
  shared.run.gait.planner.horizon = 3;  // plan_bench's: the exhaustive optimum is in reach
  PlannerSettings& settings = shared.run.gait.planner;
  int cases = 50, exact_max_horizon = 3, miqp_log = 0;
  std::uint64_t seed = 1;
  double push = 30.0, miqp_time_limit = 600;
  std::string expansion_limits, deadlines_ms, miqp_algorithm = "B-BB", csv_path = "plan_bench.csv";
  bool miqp = false, miqp_cutoff = false;
  options::Parser cli("plan_bench",
                      "plan_bench: MCTS gait plans against the exhaustive optimum\n"
                      "  (with --plan-mpc-solver ceres each case is also planned on the QP and the last line gives the "
                      "cost and time ratios)");
  const auto table = options::settings_options(shared);
  cli.add(table, {"robot"});
  cli.add(options::value("cases", cases, "number of seeded cases"));
  cli.add(options::value("seed", seed, "seed of the case set"));
  cli.add(table, {"plan-horizon", "plan-iterations", "plan-rollouts", "min-stance-legs", "plan-expansion-batch",
                  "plan-rollouts-per-expansion", "plan-stable", "threads", "no-cache"});
  // The spellings plan_bench had before the options were one table.
  for (const auto& [name, old_name] : {std::pair{"plan-horizon", "horizon"},
                                       {"plan-iterations", "iterations"},
                                       {"plan-rollouts", "rollouts"},
                                       {"plan-expansion-batch", "expansion-batch"},
                                       {"plan-rollouts-per-expansion", "rollouts-per-expansion"},
                                       {"plan-stable", "stable"}})
    cli.alias(name, old_name);
  cli.add(options::value("exact-max-horizon", exact_max_horizon, "enumerate the optimum only up to this horizon"));
  cli.add(options::value("push", push, "mean push magnitude, N (applied for 0.1 s to the initial state)"));
  cli.add(options::value("expansion-limits", expansion_limits,
                         "also plan each case with the search cut at these iteration counts, e.g. 3,4,5,6 (the paper's "
                         "last figure)"));
  cli.add(options::value("deadlines", deadlines_ms,
                         "also plan each case with these wall-clock deadlines (ms, e.g. 5,10,20,40,80: the real-time "
                         "loop's budget is the plan period less a margin), against the unbounded plan"));
  cli.add(table, {"paper", "plan-mpc-solver"});
  cli.alias("plan-mpc-solver", "mpc-solver");
  cli.add(options::flag("miqp", miqp,
                        "also solve each case as the paper's MIQP with Bonmin; every method then solves the paper's "
                        "problem (no reach or support rule, the mode-independent linearisation)"));
  cli.add(options::value("miqp-algorithm", miqp_algorithm, "Bonmin algorithm: B-BB or B-QG"));
  cli.add(options::flag("miqp-cutoff", miqp_cutoff,
                        "give Bonmin the MCTS plan's cost as an upper bound (prunes; still exact)"));
  cli.add(options::value("miqp-time-limit", miqp_time_limit, "s per MIQP"));
  cli.add(options::value("miqp-log", miqp_log, "Bonmin's branch-and-bound log level (0-3)"));
  cli.add(options::value("csv", csv_path, "output CSV"));
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  try {
    const auto robot = RobotModel::from_file(shared.robot);
    if (cases < 1) throw std::invalid_argument("--cases must be >= 1");
    Methods methods;
    methods.compare_qp = std::holds_alternative<CeresSettings>(settings.mpc_solver);
    methods.exact = settings.horizon <= exact_max_horizon;
#ifndef MCTS_GAIT_HAVE_BONMIN
    if (miqp)
      throw std::invalid_argument("--miqp: this build has no Bonmin (install coinor-libbonmin-dev, reconfigure)");
#endif
    if (!(miqp_time_limit > 0)) throw std::invalid_argument("--miqp-time-limit: must be > 0 s");
    if (miqp_log < 0 || miqp_log > 3) throw std::invalid_argument("--miqp-log: must be 0..3");
    if (miqp_algorithm != "B-BB" && miqp_algorithm != "B-QG")
      throw std::invalid_argument("--miqp-algorithm: '" + miqp_algorithm +
                                  "' is not B-BB or B-QG (the others abort "
                                  "with Debian's Cbc)");
    if (miqp) {
      settings.max_reach = -1;
      settings.min_stance_legs = -1;
      settings.mpc.linearization = Linearization::fixed;
    }
    settings.reuse_tree = false;  // every case is its own situation
    methods.miqp = miqp;
    methods.miqp_algorithm = miqp_algorithm;
    methods.miqp_time_limit = miqp_time_limit;
    methods.miqp_cutoff = miqp_cutoff;
    methods.miqp_log = miqp_log;
    std::ofstream csv(csv_path);
    csv.precision(17);  // costs to the last digit (behaviour checks compare them)
    if (!csv) throw std::runtime_error("cannot write --csv '" + csv_path + "'");
    methods.limits = expansion_limits_of(expansion_limits);
    methods.deadlines = deadlines_of(deadlines_ms);
    Bench bench(robot, settings, methods, csv);
    bench.write_header();
    mcts::Rng rng(seed);
    for (int c = 0; c < cases; ++c) bench.run_case(c, cases, push, rng);
    bench.print_summary(cases);
  } catch (const std::exception& e) {
    std::cerr << "plan_bench: " << cli.explain(e) << "\n";
    return 1;
  }
  return 0;
}
