// The gait planner on a fixed, seeded set of cases (speeds 0..2.5 m/s, a
// random push on the initial state), against the exhaustive optimum where the
// horizon allows. Writes a CSV and prints, last:
//   cases N  mcts/exact mean X  plan median Y ms  solves/plan Z  bonmin/mcts time W
#include <algorithm>
#include <cmath>
#include <fstream>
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
    const bool compare_qp = std::holds_alternative<CeresSettings>(settings.mpc_solver);
    const bool exact = settings.horizon <= exact_max_horizon;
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
    GaitPlanner planner(robot, settings);
    PlannerSettings qp_settings = settings;
    qp_settings.mpc_solver = ActiveSetSettings{};
    std::optional<GaitPlanner> qp_planner;
    if (compare_qp) qp_planner.emplace(robot, qp_settings);
    std::vector<double> qp_cost_ratio, qp_time_ratio;
    std::ofstream csv(csv_path);
    csv.precision(17);  // costs to the last digit (behaviour checks compare them)
    if (!csv) throw std::runtime_error("cannot write --csv '" + csv_path + "'");
    std::vector<std::uint64_t> limits;
    {
      std::stringstream in(expansion_limits);
      std::string item;
      while (std::getline(in, item, ',')) {
        if (item.empty()) continue;
        std::size_t used = 0;
        long v = 0;
        try {
          v = std::stol(item, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != item.size() || v < 1)
          throw std::invalid_argument("--expansion-limits: '" + item + "' is not a count >= 1");
        limits.push_back(static_cast<std::uint64_t>(v));
      }
    }
    std::vector<GaitPlanner> limited;
    for (auto l : limits) {
      PlannerSettings s = settings;
      s.budget.max_iterations = l;
      s.budget.stop_at_full_depth = false;
      s.reuse_tree = false;
      try {
        limited.emplace_back(robot, s);
      } catch (const SettingsError& e) {
        throw std::invalid_argument(std::string("--expansion-limits: ") + e.what());
      }
    }
    std::vector<std::vector<double>> limited_ratio(limits.size()), limited_ms(limits.size());
    std::vector<double> deadlines;
    {
      std::stringstream in(deadlines_ms);
      std::string item;
      while (std::getline(in, item, ',')) {
        if (item.empty()) continue;
        std::size_t used = 0;
        double v = 0;
        try {
          v = std::stod(item, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != item.size() || !(v > 0) || v > 1e6)
          throw std::invalid_argument("--deadlines: '" + item + "' is not a number of ms in (0, 1e6]");
        deadlines.push_back(v);
      }
    }
    std::vector<std::vector<double>> deadline_ratio(deadlines.size()), deadline_ms(deadlines.size());
    std::vector<int> deadline_cut(deadlines.size(), 0);
    csv << "case,speed,push_x,push_y,mcts_cost,exact_cost,ratio,plan_ms,mpc_solves,cache_hits,iterations,exact_ms,"
           "sequences";
    if (compare_qp) csv << ",qp_cost,qp_ms";
    if (miqp) csv << ",miqp_status,miqp_objective,miqp_cost,miqp_ms,miqp_sequence,exact_sequence";
    for (auto l : limits) csv << ",cost_cut" << l << ",ms_cut" << l;
    for (double d : deadlines) csv << ",cost_deadline" << d << ",ms_deadline" << d;
    csv << "\n";

    mcts::Rng rng(seed);
    std::vector<double> ratios, plan_ms, solves, exact_ms, miqp_ms;
    int miqp_agree = 0, miqp_compared = 0, miqp_unsolved = 0;
    auto sequence_string = [](const std::vector<ContactMode>& seq) {
      std::string out;
      for (const auto& m : seq) {
        if (!out.empty()) out += ' ';
        out += m.str();
      }
      return out;
    };
    for (int c = 0; c < cases; ++c) {
      const double speed = 2.5 * rng.uniform01();
      const double force = 2.0 * push * rng.uniform01();  // mean = --push
      const double angle = 2 * std::numbers::pi * rng.uniform01();
      BodyState x = standing_state(robot);
      x.velocity = Vec3(speed, 0, 0) + Vec3(std::cos(angle), std::sin(angle), 0) * force * 0.1 / robot.mass;
      const VelocityCommand cmd{speed, 0, 0};
      const auto plan = planner.plan(x, SwingClock::standing(robot.leg_count()), cmd);
      plan_ms.push_back(plan.stats.time.count() * 1e-6);
      solves.push_back(static_cast<double>(plan.stats.mpc_solves));
      double best = std::nan(""), ems = std::nan("");
      std::uint64_t sequences = 0;
      std::vector<ContactMode> exact_sequence;
      if (exact) {
        const auto e = enumerate_optimum(robot, settings, x, SwingClock::standing(robot.leg_count()), cmd);
        best = e.cost;
        ems = e.time.count() * 1e-6;
        sequences = e.sequences;
        exact_sequence = e.best;
        ratios.push_back(best > 0 ? plan.cost / best : 1.0);
        exact_ms.push_back(ems);
      }
      csv << c << ',' << speed << ',' << x.velocity.x() - speed << ',' << x.velocity.y() << ',' << plan.cost << ','
          << best << ',' << (exact ? plan.cost / best : std::nan("")) << ',' << plan_ms.back() << ','
          << plan.stats.mpc_solves << ',' << plan.stats.cache_hits << ',' << plan.stats.iterations << ',' << ems << ','
          << sequences;
      if (compare_qp) {
        // The same case planned on the QP; both plans costed by the QP's MPC
        // (the exact optimum of each sequence), so that the ratio compares
        // the sequences, not the solvers' tolerances.
        const auto q = qp_planner->plan(x, SwingClock::standing(robot.leg_count()), cmd);
        const double ceres_plan_on_qp = qp_planner->evaluate(plan.schedule.modes);
        const double q_ms = q.stats.time.count() * 1e-6;
        qp_cost_ratio.push_back(ceres_plan_on_qp / q.cost);
        qp_time_ratio.push_back(plan_ms.back() / q_ms);
        csv << ',' << q.cost << ',' << q_ms;
      }
#ifdef MCTS_GAIT_HAVE_BONMIN
      if (miqp) {
        const auto m = bench::solve_miqp(robot, settings, x, SwingClock::standing(robot.leg_count()), cmd,
                                         {.algorithm = miqp_algorithm,
                                          .time_limit = miqp_time_limit,
                                          .cutoff = miqp_cutoff ? plan.cost * (1 + 1e-6) + 1e-6 : 0.0,
                                          .log_level = miqp_log});
        // The MIQP's sequence costed by the MPC the other methods use.
        const double m_cost = m.solved ? planner.evaluate(m.best) : std::nan("");
        miqp_ms.push_back(m.time.count() * 1e-6);
        if (!m.solved) ++miqp_unsolved;
        if (!exact && m.solved) ratios.push_back(m_cost > 0 ? plan.cost / m_cost : 1.0);
        if (exact && m.solved) {
          ++miqp_compared;
          if (std::abs(m_cost - best) <= 1e-6 * std::max(1.0, best)) ++miqp_agree;
        }
        csv << ',' << m.status << ',' << m.cost << ',' << m_cost << ',' << miqp_ms.back() << ','
            << sequence_string(m.best) << ',' << sequence_string(exact_sequence);
        std::cerr << "  miqp " << m.status << "  objective " << m.cost << "  mpc cost " << m_cost << "  "
                  << miqp_ms.back() << " ms\n";
      }
#endif
      for (std::size_t l = 0; l < limits.size(); ++l) {
        const auto p = limited[l].plan(x, SwingClock::standing(robot.leg_count()), cmd);
        csv << ',' << p.cost << ',' << p.stats.time.count() * 1e-6;
        limited_ratio[l].push_back(p.cost / plan.cost);
        limited_ms[l].push_back(p.stats.time.count() * 1e-6);
      }
      for (std::size_t d = 0; d < deadlines.size(); ++d) {
        // The same planner, the same budget, a deadline on top.
        const auto until =
            std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                   std::chrono::duration<double, std::milli>(deadlines[d]));
        Plan p;
        planner.plan_into(x, SwingClock::standing(robot.leg_count()), cmd, {}, p, {.deadline = until});
        csv << ',' << p.cost << ',' << p.stats.time.count() * 1e-6;
        deadline_ratio[d].push_back(p.cost / plan.cost);
        deadline_ms[d].push_back(p.stats.time.count() * 1e-6);
        if (p.stats.stop == mcts::StopReason::time_limit) ++deadline_cut[d];
      }
      csv << '\n';
      std::cerr << "case " << c + 1 << "/" << cases << "  v " << speed << "  mcts " << plan.cost << "  exact " << best
                << "  plan " << plan_ms.back() << " ms\n";
    }
    double mean_ratio = 0;
    for (double r : ratios) mean_ratio += r / static_cast<double>(ratios.size());
    double mean_solves = 0;
    for (double s : solves) mean_solves += s / cases;
    for (std::size_t l = 0; l < limits.size(); ++l) {
      double mean = 0;
      for (double r : limited_ratio[l]) mean += r / cases;
      std::cout << "cut at " << limits[l] << " expansions: cost / unbounded mean " << mean << "  plan median "
                << median(limited_ms[l]) << " ms\n";
    }
    for (std::size_t d = 0; d < deadlines.size(); ++d) {
      double mean = 0, worst = 0;
      for (double r : deadline_ratio[d]) {
        mean += r / cases;
        worst = std::max(worst, r);
      }
      std::cout << "deadline " << deadlines[d] << " ms: cost / unbounded mean " << mean << "  worst " << worst
                << "  cut by the deadline " << deadline_cut[d] << " of " << cases << "  plan median "
                << median(deadline_ms[d]) << " ms  max "
                << *std::max_element(deadline_ms[d].begin(), deadline_ms[d].end()) << " ms\n";
    }
    if (miqp)
      std::cout << "miqp: " << miqp_ms.size() - static_cast<std::size_t>(miqp_unsolved) << " of " << miqp_ms.size()
                << " solved, median " << median(miqp_ms) << " ms"
                << (exact ? ", equal to the enumeration optimum in " + std::to_string(miqp_agree) + " of " +
                                std::to_string(miqp_compared)
                          : std::string())
                << "\n";
    if (compare_qp) {
      double mean_cost = 0;
      for (double r : qp_cost_ratio) mean_cost += r / static_cast<double>(qp_cost_ratio.size());
      std::cout << "ceres/qp: plan cost (both plans costed by the QP's MPC) mean " << mean_cost << "  plan time median "
                << median(qp_time_ratio) << "x\n";
    }
    std::ostringstream bonmin_ratio;
    if (miqp)
      bonmin_ratio << median(miqp_ms) / median(plan_ms);
    else
      bonmin_ratio << "n/a";
    std::cout << "cases " << cases << "  mcts/exact mean " << (exact || miqp ? mean_ratio : std::nan(""))
              << "  plan median " << median(plan_ms) << " ms  solves/plan " << mean_solves << "  bonmin/mcts time "
              << bonmin_ratio.str()
              << (exact ? "  (enumeration/mcts time " + std::to_string(median(exact_ms) / median(plan_ms)) + ")" : "")
              << "\n";
  } catch (const std::exception& e) {
    std::cerr << "plan_bench: " << cli.explain(e) << "\n";
    return 1;
  }
  return 0;
}
