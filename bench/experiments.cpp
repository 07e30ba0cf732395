// experiments: the paper's closed-loop experiments in ODE (issue 6), as
// seeded case lists that split across machines.
//
//   experiments run cost-vs-speed --csv out.csv            # all cases here
//   experiments run cost-vs-speed --shard 2/8 --csv s2.csv # every 8th case, from the 2nd
//   experiments merge --out all.csv s1.csv ... s8.csv      # = the single-machine CSV
//
// A case is a pure function of its parameters (the simulation and the planner
// are deterministic for a seed), so the merged shards equal one run except
// for the wall-clock columns (plan_ms, mpc_ms, realtime).
#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <numbers>

#include "mcts/rng.hpp"
#include "options/options.hpp"
#include "sim/run.hpp"
#include "sim/run_log.hpp"

namespace {

// What `experiments run` is given: the closed loop every case starts from
// (the shared options set it; a case then sets its gait, seed, command,
// duration and world) and the experiments' own choices.
struct ExperimentSettings {
  options::Settings shared;  // shared.run: every case's settings before its own
  bool quick = false;        // --quick: a small sample of each experiment
  int trials = 250;          // --trials: push-robustness runs per gait, speed and force level
  // --levels V:F,F,...: push forces (N) at speed V (m/s) instead of the
  // defaults; the speeds given are the only ones run.
  std::map<double, std::vector<double>> levels;
  int seeds = 5;                   // --seeds: omnidirectional MCTS seeds per command
  std::string gait;                // --gait: run only this gait's cases (ids kept, so shards still merge)
  std::vector<int> cases;          // --case: run only these case ids
  std::string log_dir;             // --log-dir: each case's log.csv, run.json and events.txt in DIR/case-ID/
  bool sensor_seed_given = false;  // --sensor-seed: every case's sensors take it (else each case's own seed)
};

struct Case {
  int id = 0;
  std::string experiment;
  std::string robot = "quadruped.ini";  // in examples/config
  std::string param;                    // what varies besides gait and speed (a push level, a scenario)
  std::uint64_t seed = 1;
  sim::RunSettings run;
};

double ramp_time(double v) { return std::abs(v) / legged::ControllerSettings{}.max_acceleration; }

Case make_case(const ExperimentSettings& es, const std::string& experiment, const std::string& gait, double speed,
               std::uint64_t seed, double duration) {
  Case c;
  c.run = es.shared.run;
  c.run.stop_on_fall = true;
  c.experiment = experiment;
  c.seed = seed;
  c.run.gait.name = gait;
  c.run.gait.planner.search.seed = seed;
  // A case's sensor noise is drawn from its own seed too, so that the
  // trials of a point on the estimate do not share one noise sequence.
  if (!es.sensor_seed_given) c.run.sensors.seed = seed;
  c.run.command.vx = speed;
  c.run.duration = duration;
  return c;
}

const std::vector<std::string> all_gaits{"mcts", "trot", "pace", "bound"};

// 1. Gait cost over speed (the paper's "cost comparison of MCTS with
// predefined gaits"): the mean MPC running cost over 3 s of steady walking
// (after the command ramp and 1 s), MCTS against trot, pace and bound.
void cost_vs_speed(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<double> speeds = quick ? std::vector<double>{1.0} : std::vector<double>{1.0, 1.5, 2.0, 2.5, 3.0};
  const std::vector<std::string> gaits = quick ? std::vector<std::string>{"mcts", "trot"} : all_gaits;
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
  const double window = quick ? 1.0 : 3.0;
  for (double v : speeds)
    for (const auto& g : gaits)
      for (std::uint64_t s : (g == "mcts" ? seeds : std::vector<std::uint64_t>{1})) {
        const double settle = ramp_time(v) + 1.0;
        Case c = make_case(es, "cost-vs-speed", g, v, s, settle + window);
        c.run.measure_from = settle;
        out.push_back(std::move(c));
      }
}

// 2. Robustness (the paper's "fraction of failed simulations at a defined
// force magnitude"): three pushes of 0.2 s at about t = 2, 3.5 and 5 s, each
// in a random direction averaging 90 degrees from the motion (normal, sd 30
// degrees, random side), at 0.5 m/s (50-200 N) and 1.5 m/s (10-50 N); a
// failure is a fall.
void push_robustness(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  std::vector<double> speeds = quick ? std::vector<double>{0.5} : std::vector<double>{0.5, 1.5};
  if (!es.levels.empty()) {
    speeds.clear();
    for (const auto& [v, levels] : es.levels) speeds.push_back(v);
  }
  const std::vector<std::string> gaits = quick ? std::vector<std::string>{"mcts"} : all_gaits;
  // Force levels per speed: at 1.5 m/s every gait fell 10 of 10 already at
  // 50 N (the first push, 10 N s sideways, topples a fast trot), so the
  // levels there are lower, for fractions between 0 and 1.
  auto forces = [&](double v) {
    if (!es.levels.empty()) return es.levels.at(v);
    if (quick) return std::vector<double>{100};
    return v < 1.0 ? std::vector<double>{50, 100, 150, 200} : std::vector<double>{10, 20, 35, 50};
  };
  const int trials = quick ? 1 : es.trials;
  for (double v : speeds)
    for (const auto& g : gaits)
      for (double f : forces(v))
        for (int t = 0; t < trials; ++t) {
          const auto seed = static_cast<std::uint64_t>(1000 * f + t);
          Case c = make_case(es, "push-robustness", g, v, seed, quick ? 3.0 : 6.5);
          mcts::Rng rng(seed);
          for (double at : quick ? std::vector<double>{1.0, 1.8, 2.6} : std::vector<double>{2.0, 3.5, 5.0}) {
            // Box-Muller for the angle's normal draw.
            const double u1 = std::max(rng.uniform01(), 1e-12), u2 = rng.uniform01();
            const double z = std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
            const double side = rng.uniform01() < 0.5 ? -1.0 : 1.0;
            const double angle = side * (std::numbers::pi / 2 + z * std::numbers::pi / 6);
            const double start = at + 0.3 * (rng.uniform01() - 0.5);
            c.run.sim.pushes.push_back({start, 0.2, {f * std::cos(angle), f * std::sin(angle), 0.0}});
          }
          std::ostringstream p;
          p << f << "N";
          c.param = p.str();
          out.push_back(std::move(c));
        }
}

// 3. Limit cycle: MCTS at 1.5 m/s replanning every 0.1 s; the period of the
// executed contact pattern over the last 4 s of 10 s (0: none found up to 2 s).
void limit_cycle(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<std::uint64_t> seeds =
      quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3, 4, 5};
  for (std::uint64_t s : seeds) out.push_back(make_case(es, "limit-cycle", "mcts", 1.5, s, quick ? 4.0 : 10.0));
  if (!quick) out.push_back(make_case(es, "limit-cycle", "trot", 1.5, 1, 10.0));  // a known period: 0.5 s
}

// 4. Terrain: spinning at 1 rad/s with the left belt at 0.2 m/s and the right
// one still; standing with the front-left foot on a frictionless patch and a
// 40 N sideways push. Scored by the trunk's drift (distance from the start)
// and falls; MCTS against trot (and stand on the patch).
void terrain(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
  const std::vector<std::string> spinners =
      quick ? std::vector<std::string>{"mcts"} : std::vector<std::string>{"mcts", "trot"};
  const std::vector<std::string> standers =
      quick ? std::vector<std::string>{"mcts"} : std::vector<std::string>{"mcts", "trot", "stand"};
  for (const auto& g : spinners)
    for (std::uint64_t s : (g == "mcts" ? seeds : std::vector<std::uint64_t>{1})) {
      Case c = make_case(es, "terrain", g, 0.0, s, quick ? 2.0 : 5.0);
      c.run.command.yaw_rate = 1.0;
      c.run.sim.treadmills = sim::Treadmills{0.2, 0.0};
      c.param = "spin-treadmill";
      out.push_back(std::move(c));
    }
  for (const auto& g : standers)
    for (std::uint64_t s : (g == "mcts" ? seeds : std::vector<std::uint64_t>{1})) {
      Case c = make_case(es, "terrain", g, 0.0, s, quick ? 3.0 : 5.0);
      c.run.sim.slippery = sim::Patch{0.15, 0.45, 0.0, 0.25, 0.0};  // under the front-left foot (0.3, 0.1)
      c.run.sim.pushes.push_back({2.0, 0.2, {0.0, 40.0, 0.0}});
      c.param = "slippery-foot";
      out.push_back(std::move(c));
    }
}

// 5. The three-legged robot at 0.5 m/s: its gait and lift-offs per leg.
void tripod(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
  for (std::uint64_t s : seeds) {
    Case c = make_case(es, "tripod", "mcts", 0.5, s, quick ? 2.0 : 8.0);
    c.robot = "tripod.ini";
    out.push_back(std::move(c));
  }
}

// 6. The closed loop over speeds (docs/results.md, "Over speed, 0.5-3.0
// m/s"): MCTS at 0.5-3.0 m/s, 20 seeds each, 5 s (quick: 0.5 and 1.5 m/s,
// one seed, 2 s).
void closed_loop(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<double> speeds =
      quick ? std::vector<double>{0.5, 1.5} : std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  const int seeds = quick ? 1 : 20;
  for (double v : speeds)
    for (int s = 1; s <= seeds; ++s)
      out.push_back(make_case(es, "closed-loop", "mcts", v, static_cast<std::uint64_t>(s), quick ? 2.0 : 5.0));
}

// 7. Omnidirectional commands (issue 14): forward 0/0.5/1.0/1.5 m/s x
// sideways 0/0.3/0.6 m/s x turning 0/0.5/1.0 rad/s, 5 s each; MCTS (5 seeds)
// against the trot and the pace (deterministic: one run each). Falls and the
// tracking errors (heading-frame velocity and yaw rate, time-averaged).
// Quick: forward 0.5 and 1.5 x sideways 0.3 x turning 0.5, one seed, 2 s.
void omnidirectional(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<double> vxs = quick ? std::vector<double>{0.5, 1.5} : std::vector<double>{0.0, 0.5, 1.0, 1.5};
  const std::vector<double> vys = quick ? std::vector<double>{0.3} : std::vector<double>{0.0, 0.3, 0.6};
  const std::vector<double> yaws = quick ? std::vector<double>{0.5} : std::vector<double>{0.0, 0.5, 1.0};
  const std::vector<std::string> gaits =
      quick ? std::vector<std::string>{"mcts", "trot"} : std::vector<std::string>{"mcts", "trot", "pace"};
  const int seeds = quick ? 1 : es.seeds;
  for (double vx : vxs)
    for (double vy : vys)
      for (double w : yaws)
        for (const auto& g : gaits)
          for (int s = 1; s <= (g == "mcts" ? seeds : 1); ++s) {
            Case c = make_case(es, "omnidirectional", g, vx, static_cast<std::uint64_t>(s), quick ? 2.0 : 5.0);
            c.run.command.vy = vy;
            c.run.command.yaw_rate = w;
            std::ostringstream p;
            p << "vy" << vy << "_w" << w;
            c.param = p.str();
            out.push_back(std::move(c));
          }
}

// 8. Every shipped robot over speeds (issue 15's per-robot table): MCTS at
// 0.5-2.5 m/s, 5 seeds, 5 s, on each robot's own derived timing (quick: the
// small quadruped and the hexapod at 0.5 m/s, one seed, 2 s).
void robots(const ExperimentSettings& es, std::vector<Case>& out) {
  const bool quick = es.quick;
  const std::vector<std::string> configs =
      quick ? std::vector<std::string>{"small_quadruped.ini", "hexapod.ini"}
            : std::vector<std::string>{"quadruped.ini", "small_quadruped.ini", "large_quadruped.ini", "hexapod.ini",
                                       "tripod.ini"};
  const std::vector<double> speeds = quick ? std::vector<double>{0.5} : std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5};
  const int seeds = quick ? 1 : 5;
  for (const auto& robot : configs)
    for (double v : speeds)
      for (int s = 1; s <= seeds; ++s) {
        Case c = make_case(es, "robots", "mcts", v, static_cast<std::uint64_t>(s), quick ? 2.0 : 5.0);
        c.robot = robot;
        out.push_back(std::move(c));
      }
}

const std::vector<std::string> experiment_names{"cost-vs-speed", "push-robustness", "limit-cycle",     "terrain",
                                                "tripod",        "closed-loop",     "omnidirectional", "robots"};

std::vector<Case> cases_of(const std::string& experiment, const ExperimentSettings& es) {
  std::vector<Case> cases;
  if (experiment == "cost-vs-speed")
    cost_vs_speed(es, cases);
  else if (experiment == "push-robustness")
    push_robustness(es, cases);
  else if (experiment == "limit-cycle")
    limit_cycle(es, cases);
  else if (experiment == "terrain")
    terrain(es, cases);
  else if (experiment == "tripod")
    tripod(es, cases);
  else if (experiment == "closed-loop")
    closed_loop(es, cases);
  else if (experiment == "omnidirectional")
    omnidirectional(es, cases);
  else if (experiment == "robots")
    robots(es, cases);
  else {
    std::string known;
    for (const auto& n : experiment_names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown experiment '" + experiment + "' (known: " + known + ")");
  }
  for (std::size_t i = 0; i < cases.size(); ++i) cases[i].id = static_cast<int>(i);
  return cases;
}

// One case's results, as the CSV columns read them.
struct Row {
  const Case& c;
  const legged::RobotModel& robot;
  const sim::RunResult& r;
  int period;  // of the executed contact pattern, in steps of 0.02 s (0: none found)
};

// The CSV's columns, in order: the header's names and the row's values from
// this one list (tools/plot_experiments.py and merge read them by name).
struct Column {
  const char* name;
  void (*write)(std::ostream& out, const Row& row);
};
const Column columns[] = {
    {"id", [](std::ostream& o, const Row& x) { o << x.c.id; }},
    {"experiment", [](std::ostream& o, const Row& x) { o << x.c.experiment; }},
    {"robot", [](std::ostream& o, const Row& x) { o << x.robot.name; }},
    {"gait", [](std::ostream& o, const Row& x) { o << x.c.run.gait.name; }},
    {"speed", [](std::ostream& o, const Row& x) { o << x.c.run.command.vx; }},
    {"param", [](std::ostream& o, const Row& x) { o << x.c.param; }},
    {"seed", [](std::ostream& o, const Row& x) { o << x.c.seed; }},
    {"fell", [](std::ostream& o, const Row& x) { o << (x.r.fell ? 1 : 0); }},
    {"mean_mpc_cost", [](std::ostream& o, const Row& x) { o << x.r.mean_mpc_cost; }},
    {"speed_error", [](std::ostream& o, const Row& x) { o << x.r.speed_error; }},
    {"mean_forward_speed", [](std::ostream& o, const Row& x) { o << x.r.mean_forward_speed; }},
    {"velocity_rms_error", [](std::ostream& o, const Row& x) { o << x.r.velocity_rms_error; }},
    {"distance", [](std::ostream& o, const Row& x) { o << x.r.distance; }},
    {"mean_yaw_rate", [](std::ostream& o, const Row& x) { o << x.r.mean_yaw_rate; }},
    {"period_s", [](std::ostream& o, const Row& x) { o << x.period * 0.02; }},
    {"lift_offs",
     [](std::ostream& o, const Row& x) {
       for (int i = 0; i < x.robot.leg_count(); ++i)
         o << (i ? ";" : "") << x.robot.legs[static_cast<std::size_t>(i)].name << ":"
           << std::to_string(x.r.lift_offs[static_cast<std::size_t>(i)]);
     }},
    {"plan_ms", [](std::ostream& o, const Row& x) { o << sim::median(x.r.plan_times) * 1e3; }},
    {"mpc_ms", [](std::ostream& o, const Row& x) { o << sim::median(x.r.mpc_times) * 1e3; }},
    {"realtime", [](std::ostream& o, const Row& x) { o << x.r.realtime; }},
    {"timing", [](std::ostream& o, const Row& x) { o << legged::to_string(x.c.run.controller.timing.mode); }},
    {"late_plans", [](std::ostream& o, const Row& x) { o << x.r.late_plans; }},
    {"late_mpc", [](std::ostream& o, const Row& x) { o << x.r.late_mpc; }},
    {"plan_p99_ms", [](std::ostream& o, const Row& x) { o << sim::quantile(x.r.plan_times, 0.99) * 1e3; }},
    {"fall_time", [](std::ostream& o, const Row& x) { o << (x.r.fell ? x.r.sim_time : -1.0); }},
    {"cmd_vy", [](std::ostream& o, const Row& x) { o << x.c.run.command.vy; }},
    {"cmd_yaw_rate", [](std::ostream& o, const Row& x) { o << x.c.run.command.yaw_rate; }},
    {"yaw_rate_error", [](std::ostream& o, const Row& x) { o << x.r.yaw_rate_error; }},
    {"knee_crossings", [](std::ostream& o, const Row& x) { o << x.r.knee_crossings; }},
    {"max_leg_extension", [](std::ostream& o, const Row& x) { o << x.r.max_leg_extension; }},
    // What the controller was fed, and (fed its estimate) the estimate's errors.
    {"state", [](std::ostream& o, const Row& x) { o << sim::to_string(x.c.run.state); }},
    {"engine", [](std::ostream& o, const Row& x) { o << sim::to_string(x.c.run.sim.engine); }},
    {"estimator",
     [](std::ostream& o, const Row& x) {
       o << (x.c.run.state == sim::RunSettings::State::estimated ? legged::to_string(x.c.run.estimator.filter)
                                                                 : "none");
     }},
    {"est_velocity_rmse", [](std::ostream& o, const Row& x) { o << x.r.estimator.velocity_rmse; }},
    {"est_height_rmse", [](std::ostream& o, const Row& x) { o << x.r.estimator.height_rmse; }},
    {"est_roll_rms", [](std::ostream& o, const Row& x) { o << x.r.estimator.roll_rms; }},
    {"est_pitch_rms", [](std::ostream& o, const Row& x) { o << x.r.estimator.pitch_rms; }},
    {"est_drift_per_metre", [](std::ostream& o, const Row& x) { o << x.r.estimator.drift_per_metre; }},
    {"est_yaw_drift", [](std::ostream& o, const Row& x) { o << x.r.estimator.yaw_drift; }},
};

void write_header(std::ostream& out) {
  for (const Column& column : columns) out << (&column == columns ? "" : ",") << column.name;
  out << "\n";
}

void write_row(std::ostream& out, const Row& row) {
  for (const Column& column : columns) {
    if (&column != columns) out << ',';
    column.write(out, row);
  }
  out << "\n";
}

// "k/N" -> (k, N) with 1 <= k <= N.
std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  int k = 0, n = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    std::size_t used = 0;
    k = std::stoi(s.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("");
    n = std::stoi(s.substr(slash + 1), &used);
    if (used != s.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard: '" + s + "' is not k/N");
  }
  if (n < 1 || k < 1 || k > n) throw std::invalid_argument("--shard: need 1 <= k <= N (got '" + s + "')");
  return {k, n};
}

int run(const ExperimentSettings& es, const std::string& experiment, const std::string& shard,
        const std::string& config_dir, const std::string& csv_path) {
  const auto [k, n] = parse_shard(shard);
  const auto cases = cases_of(experiment, es);
  std::map<std::string, legged::RobotModel> robots;
  std::ofstream csv(csv_path);
  if (!csv) throw std::runtime_error("--csv: cannot write '" + csv_path + "'");
  write_header(csv);
  csv << std::setprecision(10);
  int done = 0, mine = 0;
  auto wanted = [&](const Case& c) {
    return c.id % n == k - 1 && (es.gait.empty() || c.run.gait.name == es.gait) &&
           (es.cases.empty() || std::find(es.cases.begin(), es.cases.end(), c.id) != es.cases.end());
  };
  for (const int id : es.cases)
    if (id < 0 || static_cast<std::size_t>(id) >= cases.size())
      throw std::invalid_argument("--case: " + std::to_string(id) + " is not a case of " + experiment + " (0.." +
                                  std::to_string(cases.size() - 1) + ")");
  for (const auto& c : cases)
    if (wanted(c)) ++mine;
  for (const auto& c : cases) {
    if (!wanted(c)) continue;
    auto it = robots.find(c.robot);
    if (it == robots.end())
      it = robots.emplace(c.robot, legged::RobotModel::from_file(config_dir + "/" + c.robot)).first;
    const auto& robot = it->second;
    sim::RunSettings settings = c.run;
    std::string dir;
    if (!es.log_dir.empty()) {
      dir = es.log_dir + "/case-" + std::to_string(c.id);
      std::filesystem::create_directories(dir);
      settings.log_path = dir + "/log.csv";
      sim::write_run_description(dir + "/run.json", robot, settings);
    }
    const auto r = sim::run(robot, settings);
    if (!dir.empty()) sim::write_events(dir + "/events.txt", r);
    // The period over the last 4 s (less on short runs), lags up to 2 s.
    const double window = std::min(4.0, c.run.duration - 3.0);
    const int period = r.fell || window < 0.5 ? 0 : sim::limit_cycle_period(r.modes, 0.02, window, 2.0);
    write_row(csv, {c, robot, r, period});
    csv.flush();
    ++done;
    std::cerr << "experiments: case " << c.id << " (" << done << "/" << mine << " of shard " << k << "/" << n
              << "): " << c.experiment << " " << c.run.gait.name << " " << c.run.command.vx << " m/s " << c.param
              << " seed " << c.seed << "  cost " << r.mean_mpc_cost << "  drift " << r.distance
              << (r.fell ? "  FELL (" + r.fall_reason + ")" : std::string()) << "\n";
  }
  std::cout << "experiments: " << experiment << " shard " << k << "/" << n << ": " << done << " cases -> " << csv_path
            << "\n";
  return 0;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

// Merge shard CSVs: one header, rows by id, each id once; then the table.
// Columns are read by name (the shards must share one header).
int merge(const std::vector<std::string>& inputs, const std::string& out_path) {
  if (inputs.empty()) throw std::invalid_argument("merge: no input CSVs");
  std::map<int, std::string> rows;
  std::string first_header;
  for (const auto& path : inputs) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("merge: cannot read '" + path + "'");
    std::string line;
    if (!std::getline(in, line) || line.rfind("id,", 0) != 0)
      throw std::runtime_error("merge: '" + path + "' does not start with an experiments header (id,...)");
    if (first_header.empty())
      first_header = line;
    else if (line != first_header)
      throw std::runtime_error("merge: '" + path + "' has other columns than '" + inputs.front() +
                               "' (shards of different versions?)");
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const int id = std::stoi(line.substr(0, line.find(',')));
      if (!rows.emplace(id, line).second)
        throw std::runtime_error("merge: case " + std::to_string(id) + " appears twice (overlapping shards?)");
    }
  }
  const std::vector<std::string> names = split(first_header);
  auto column = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) throw std::runtime_error("merge: no column '" + name + "' in the header");
    return static_cast<std::size_t>(it - names.begin());
  };
  const std::size_t c_experiment = column("experiment"), c_robot = column("robot"), c_gait = column("gait"),
                    c_speed = column("speed"), c_param = column("param"), c_fell = column("fell"),
                    c_cost = column("mean_mpc_cost"), c_distance = column("distance"),
                    c_yaw_rate = column("mean_yaw_rate"), c_period = column("period_s"), c_lifts = column("lift_offs"),
                    c_speed_error = column("speed_error");
  std::ofstream out(out_path);
  if (!out) throw std::runtime_error("merge: cannot write '" + out_path + "'");
  out << first_header << "\n";
  for (const auto& [id, line] : rows) out << line << "\n";
  const int expected = rows.rbegin()->first + 1;
  if (static_cast<int>(rows.size()) != expected)
    std::cerr << "merge: warning: " << expected - static_cast<int>(rows.size()) << " case ids below " << expected
              << " are missing (a shard not merged?)\n";
  // Table: per experiment, robot, gait, speed and param: runs, falls with a
  // 95 % Wilson interval of the fall fraction, mean cost and drift of the runs
  // that did not fall, the periods found, the lift-offs.
  struct Group {
    int runs = 0, falls = 0;
    double cost = 0, drift = 0, yaw_rate = 0, speed_error = 0;
    std::string periods, lifts;
  };
  std::map<std::string, Group> groups;
  for (const auto& [id, line] : rows) {
    const std::vector<std::string> f = split(line);
    if (f.size() != names.size())
      throw std::runtime_error("merge: case " + std::to_string(id) + " has " + std::to_string(f.size()) +
                               " columns, the header " + std::to_string(names.size()));
    auto& g = groups[f[c_experiment] + " " + f[c_robot] + " " + f[c_gait] + " " + f[c_speed] + " m/s " + f[c_param]];
    g.runs += 1;
    const bool fell = f[c_fell] == "1";
    g.falls += fell ? 1 : 0;
    if (!fell) {
      g.cost += std::stod(f[c_cost]);
      g.drift += std::stod(f[c_distance]);
      g.yaw_rate += std::stod(f[c_yaw_rate]);
      g.speed_error += std::stod(f[c_speed_error]);
    }
    if (g.periods.size() < 60) g.periods += (g.periods.empty() ? "" : " ") + f[c_period];
    if (g.lifts.size() < 60) g.lifts += (g.lifts.empty() ? "" : " ") + f[c_lifts];
  }
  std::cout << "group | runs | falls (95 % CI of the fraction) | mean cost | mean speed error m/s | mean drift m | "
               "mean yaw rate | period s | lift-offs\n";
  for (const auto& [name, g] : groups) {
    const double n = g.runs, p = g.falls / n, z = 1.96;
    const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
    const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n);
    const int ok = g.runs - g.falls;
    std::cout << name << " | " << g.runs << " | " << g.falls << " (" << std::fixed << std::setprecision(2)
              << std::max(0.0, centre - half) << "-" << std::min(1.0, centre + half) << ") | " << std::setprecision(0)
              << (ok ? g.cost / ok : 0.0) << " | " << std::setprecision(3) << (ok ? g.speed_error / ok : 0.0) << " | "
              << (ok ? g.drift / ok : 0.0) << " | " << (ok ? g.yaw_rate / ok : 0.0) << " | " << g.periods << " | "
              << g.lifts << std::defaultfloat << "\n";
  }
  std::cout << "experiments: merged " << rows.size() << " cases -> " << out_path << "\n";
  return 0;
}

// --levels V:F,F,...: push forces (N) at speed V (m/s), into `levels`.
void add_levels(const std::string& spec, std::map<double, std::vector<double>>& levels) {
  const auto colon = spec.find(':');
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("'" + spec + "': " + why + " (want V:F,F,..., e.g. 0.5:250,300)");
  };
  if (colon == std::string::npos) throw bad("no ':'");
  double v = 0;
  try {
    v = options::read_number(spec.substr(0, colon));
  } catch (const std::invalid_argument&) {
    throw bad("the speed is not a number");
  }
  if (!(v >= 0 && v <= 5)) throw bad("the speed must be a number of m/s in [0, 5]");
  std::vector<double> forces;
  std::stringstream in(spec.substr(colon + 1));
  for (std::string f; std::getline(in, f, ',');) {
    double x = 0;
    try {
      x = options::read_number(f);
    } catch (const std::invalid_argument&) {
      throw bad("'" + f + "' is not a number");
    }
    if (!(x >= 0 && x <= 2000)) throw bad("a force must be a number of N in [0, 2000]");
    forces.push_back(x);
  }
  if (forces.empty()) throw bad("no force");
  levels[v] = forces;
}

}  // namespace

int main(int argc, char** argv) {
  ExperimentSettings es;
  // The controller is fed its estimate unless told --state truth (issue 23:
  // the default once its targets held; docs/results.md, "Closed loop: the
  // quadruped"; docs/history.md, 2026-12-22).
  es.shared.run.state = sim::RunSettings::State::estimated;
  std::string command, shard = "1/1", config_dir = options::config_dir(), csv = "experiments.csv",
                       merged = "experiments.csv";
  std::vector<std::string> args;
  options::Parser cli("experiments",
                      "experiments: the paper's closed-loop experiments, sharded\n"
                      "  experiments run EXPERIMENT [--quick] [--shard k/N] --csv F\n"
                      "    EXPERIMENT: cost-vs-speed, push-robustness, limit-cycle, terrain, tripod, closed-loop, "
                      "omnidirectional, robots\n"
                      "  experiments merge --out F a.csv b.csv ...\n"
                      "  (the options of the closed loop set every case; --timing: lockstep or instant)");
  cli.add(options::value("command", command, "run | merge"));
  cli.add(options::list(
      "args", [&args](const std::string& a) { args.push_back(a); }, "the experiment (run) or the CSVs (merge)", true));
  cli.add(options::flag("quick", es.quick, "a small sample (CI's smoke test, a minute on 2 cores)"));
  cli.add(options::value("trials", es.trials, "push-robustness: runs per gait, speed and force level"));
  cli.add(options::list(
      "levels", [&es](const std::string& spec) { add_levels(spec, es.levels); },
      "push-robustness: V:F,F,... push forces (N) at speed V (m/s), repeatable; only the speeds given run "
      "(default: 0.5:50,100,150,200 and 1.5:10,20,35,50)",
      true));
  cli.add(options::value("seeds", es.seeds, "omnidirectional: MCTS seeds per command"));
  cli.add(options::value("gait", es.gait, "run only the cases of this gait (mcts, trot, ...; ids are kept)"));
  cli.add(options::list(
      "case",
      [&es](const std::string& id) {
        es.cases.push_back(static_cast<int>(options::read_integer(id, INT_MIN, INT_MAX)));
      },
      "run only these case ids (the CSV's id column)", true));
  cli.add(options::value("log-dir", es.log_dir,
                         "write each case's log.csv, run.json and events.txt into DIR/case-ID/ (for tools/replay.py, "
                         "plot_gait.py)"));
  cli.add(options::settings_options(es.shared), {"hold-gain",
                                                 "trim-time",
                                                 "trim-max-speed",
                                                 "swing-reach",
                                                 "plan-iterations",
                                                 "contact-cost",
                                                 "raibert-gain",
                                                 "recovery-time",
                                                 "surprise",
                                                 "surprise-threshold",
                                                 "surprise-bias-time",
                                                 "friction-fraction",
                                                 "mpc-velocity-weight",
                                                 "reuse-max-error",
                                                 "timing",
                                                 "mpc-latency",
                                                 "plan-latency",
                                                 "output",
                                                 "swing-joint-kp",
                                                 "swing-joint-kd",
                                                 "stance-joint-kd",
                                                 "state",
                                                 "estimator",
                                                 "sensors",
                                                 "sensor-config",
                                                 "noise-scale",
                                                 "sensor-seed",
                                                 "imu-rate",
                                                 "imu-delay",
                                                 "joint-delay",
                                                 "no-contact-sensors",
                                                 "sim-mass-scale",
                                                 "sim-inertia-scale",
                                                 "sim-com-offset",
                                                 "sim-link-mass-scale",
                                                 "sim-joint-damping",
                                                 "sim-joint-friction",
                                                 "sim-motor-max-speed",
                                                 "engine"});
  cli.add(options::value("shard", shard, "k/N: run cases with id % N == k - 1"));
  cli.add(options::value("config-dir", config_dir, "where the robot configs are"));
  cli.add(options::value("csv", csv, "output CSV (run)"));
  cli.add(options::value("out", merged, "merged CSV (merge)"));
  cli.positional("command", 1);
  cli.positional("args", -1);
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  es.sensor_seed_given = cli.given("sensor-seed");
  if (!cli.given("command")) {
    cli.print_help(std::cout);
    return 2;
  }
  try {
    // The experiments' own rules; the closed loop's are the library's
    // (every case starts from es.shared.run).
    if (es.trials < 1) throw std::invalid_argument("--trials: must be >= 1");
    if (es.seeds < 1 || es.seeds > 1000) throw std::invalid_argument("--seeds: must be 1..1000");
    if (es.shared.run.controller.timing.mode == legged::Timing::threaded)
      throw std::invalid_argument("--timing: 'wall' is not lockstep or instant (the cases run in simulated time)");
    es.shared.run.validate();
    es.shared.run.controller.validate();
    es.shared.run.gait.validate();
    es.shared.run.sim.model_error.validate();  // its ranges; each robot's own when its case starts
    if (!es.shared.run.sim.model_error.none())
      std::cerr << "experiments: model error: every case's simulated robot has "
                << es.shared.run.sim.model_error.describe() << "\n";
    if (command == "run") {
      if (args.size() != 1)
        throw std::invalid_argument(
            "run: name one experiment (cost-vs-speed, push-robustness, limit-cycle, terrain, tripod, closed-loop, "
            "omnidirectional, robots)");
      return run(es, args[0], shard, config_dir, csv);
    }
    if (command == "merge") return merge(args, merged);
    throw std::invalid_argument("unknown command '" + command + "' (run or merge)");
  } catch (const std::exception& e) {
    std::cerr << "experiments: " << cli.explain(e) << "\n";
    return 2;
  }
}
