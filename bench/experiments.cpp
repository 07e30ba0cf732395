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
#include <boost/program_options.hpp>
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
#include "sim/run.hpp"
#include "sim/run_log.hpp"

namespace po = boost::program_options;

namespace {

struct Case {
  int id = 0;
  std::string experiment;
  std::string robot = "quadruped.ini";  // in examples/config
  std::string param;                    // what varies besides gait and speed (a push level, a scenario)
  std::uint64_t seed = 1;
  sim::RunSettings run;
};

const char* header =
    "id,experiment,robot,gait,speed,param,seed,fell,mean_mpc_cost,speed_error,mean_forward_speed,distance,"
    "mean_yaw_rate,period_s,lift_offs,plan_ms,mpc_ms,realtime,timing,late_plans,late_mpc,plan_p99_ms,fall_time,"
    "cmd_vy,cmd_yaw_rate,yaw_rate_error,knee_crossings,max_leg_extension";

double ramp_time(double v) { return std::abs(v) / legged::ControllerSettings{}.max_acceleration; }

Case make_case(const std::string& experiment, const std::string& gait, double speed, std::uint64_t seed,
               double duration) {
  Case c;
  c.experiment = experiment;
  c.seed = seed;
  c.run.gait.name = gait;
  c.run.gait.planner.search.seed = seed;
  c.run.command.vx = speed;
  c.run.duration = duration;
  return c;
}

const std::vector<std::string> all_gaits{"mcts", "trot", "pace", "bound"};

// 1. Gait cost over speed (the paper's "cost comparison of MCTS with
// predefined gaits"): the mean MPC running cost over 3 s of steady walking
// (after the command ramp and 1 s), MCTS against trot, pace and bound.
void cost_vs_speed(bool quick, std::vector<Case>& out) {
  const std::vector<double> speeds = quick ? std::vector<double>{1.0} : std::vector<double>{1.0, 1.5, 2.0, 2.5, 3.0};
  const std::vector<std::string> gaits = quick ? std::vector<std::string>{"mcts", "trot"} : all_gaits;
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
  const double window = quick ? 1.0 : 3.0;
  for (double v : speeds)
    for (const auto& g : gaits)
      for (std::uint64_t s : (g == "mcts" ? seeds : std::vector<std::uint64_t>{1})) {
        const double settle = ramp_time(v) + 1.0;
        Case c = make_case("cost-vs-speed", g, v, s, settle + window);
        c.run.measure_from = settle;
        out.push_back(std::move(c));
      }
}

// 2. Robustness (the paper's "fraction of failed simulations at a defined
// force magnitude"): three pushes of 0.2 s at about t = 2, 3.5 and 5 s, each
// in a random direction averaging 90 degrees from the motion (normal, sd 30
// degrees, random side), at 0.5 m/s (50-200 N) and 1.5 m/s (10-50 N); a
// failure is a fall.
int push_trials = 250;  // --trials
// --levels V:F,F,...: push forces (N) at speed V (m/s) instead of the
// defaults; the speeds given are the only ones run.
std::map<double, std::vector<double>> push_levels;
legged::Timing timing = legged::Timing::lockstep;  // --timing
double mpc_latency_ms = -1, plan_latency_ms = -1;  // --mpc-latency, --plan-latency (< 0: one period)
int omni_seeds = 5;  // --seeds (omnidirectional)
double reuse_max_error = legged::PlannerSettings{}.reuse_max_velocity_error;  // --reuse-max-error
double hold_gain = legged::ControllerSettings{}.hold_gain;  // --hold-gain
double swing_reach = legged::ControllerSettings{}.max_swing_reach;  // --swing-reach
double raibert_gain = legged::ReferenceSettings{}.raibert_gain;      // --raibert-gain
double recovery_time = legged::ReferenceSettings{}.recovery_time;    // --recovery-time
legged::ControllerSettings::SurpriseDetector surprise_detector = legged::ControllerSettings{}.surprise_detector;  // --surprise
double surprise_threshold = legged::ControllerSettings{}.surprise_threshold;  // --surprise-threshold
double friction_fraction = legged::MpcProblemSettings{}.friction_fraction;    // --friction-fraction
double contact_cost = legged::PlannerSettings{}.contact_cost;        // --contact-cost
std::uint64_t plan_iterations = legged::PlannerSettings{}.budget.max_iterations;  // --plan-iterations
std::string only_gait;  // --gait: run only this gait's cases (ids kept, so shards still merge)
std::vector<int> only_cases;  // --case: run only these case ids
std::string log_dir;          // --log-dir: each case's log.csv, run.json and events.txt in DIR/case-ID/

void push_robustness(bool quick, std::vector<Case>& out) {
  std::vector<double> speeds = quick ? std::vector<double>{0.5} : std::vector<double>{0.5, 1.5};
  if (!push_levels.empty()) {
    speeds.clear();
    for (const auto& [v, levels] : push_levels) speeds.push_back(v);
  }
  const std::vector<std::string> gaits = quick ? std::vector<std::string>{"mcts"} : all_gaits;
  // Force levels per speed: at 1.5 m/s every gait fell 10 of 10 already at
  // 50 N (the first push, 10 N s sideways, topples a fast trot), so the
  // levels there are lower, for fractions between 0 and 1.
  auto forces = [&](double v) {
    if (!push_levels.empty()) return push_levels.at(v);
    if (quick) return std::vector<double>{100};
    return v < 1.0 ? std::vector<double>{50, 100, 150, 200} : std::vector<double>{10, 20, 35, 50};
  };
  const int trials = quick ? 1 : push_trials;
  for (double v : speeds)
    for (const auto& g : gaits)
      for (double f : forces(v))
        for (int t = 0; t < trials; ++t) {
          const auto seed = static_cast<std::uint64_t>(1000 * f + t);
          Case c = make_case("push-robustness", g, v, seed, quick ? 3.0 : 6.5);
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
void limit_cycle(bool quick, std::vector<Case>& out) {
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3, 4, 5};
  for (std::uint64_t s : seeds) out.push_back(make_case("limit-cycle", "mcts", 1.5, s, quick ? 4.0 : 10.0));
  if (!quick) out.push_back(make_case("limit-cycle", "trot", 1.5, 1, 10.0));  // a known period: 0.5 s
}

// 4. Terrain: spinning at 1 rad/s with the left belt at 0.2 m/s and the right
// one still; standing with the front-left foot on a frictionless patch and a
// 40 N sideways push. Scored by the trunk's drift (distance from the start)
// and falls; MCTS against trot (and stand on the patch).
void terrain(bool quick, std::vector<Case>& out) {
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
  const std::vector<std::string> spinners = quick ? std::vector<std::string>{"mcts"} : std::vector<std::string>{"mcts", "trot"};
  const std::vector<std::string> standers =
      quick ? std::vector<std::string>{"mcts"} : std::vector<std::string>{"mcts", "trot", "stand"};
  for (const auto& g : spinners)
    for (std::uint64_t s : (g == "mcts" ? seeds : std::vector<std::uint64_t>{1})) {
      Case c = make_case("terrain", g, 0.0, s, quick ? 2.0 : 5.0);
      c.run.command.yaw_rate = 1.0;
      c.run.sim.treadmills = sim::Treadmills{0.2, 0.0};
      c.param = "spin-treadmill";
      out.push_back(std::move(c));
    }
  for (const auto& g : standers)
    for (std::uint64_t s : (g == "mcts" ? seeds : std::vector<std::uint64_t>{1})) {
      Case c = make_case("terrain", g, 0.0, s, quick ? 3.0 : 5.0);
      c.run.sim.slippery = sim::Patch{0.15, 0.45, 0.0, 0.25, 0.0};  // under the front-left foot (0.3, 0.1)
      c.run.sim.pushes.push_back({2.0, 0.2, {0.0, 40.0, 0.0}});
      c.param = "slippery-foot";
      out.push_back(std::move(c));
    }
}

// 5. The three-legged robot at 0.5 m/s: its gait and lift-offs per leg.
void tripod(bool quick, std::vector<Case>& out) {
  const std::vector<std::uint64_t> seeds = quick ? std::vector<std::uint64_t>{1} : std::vector<std::uint64_t>{1, 2, 3};
  for (std::uint64_t s : seeds) {
    Case c = make_case("tripod", "mcts", 0.5, s, quick ? 2.0 : 8.0);
    c.robot = "tripod.ini";
    out.push_back(std::move(c));
  }
}

// 6. The closed loop over speeds (docs/results.md's closed-loop table): MCTS
// at 0.5-3.0 m/s, 20 seeds each, 5 s (quick: 0.5 and 1.5 m/s, one seed, 2 s).
void closed_loop(bool quick, std::vector<Case>& out) {
  const std::vector<double> speeds = quick ? std::vector<double>{0.5, 1.5} : std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  const int seeds = quick ? 1 : 20;
  for (double v : speeds)
    for (int s = 1; s <= seeds; ++s) out.push_back(make_case("closed-loop", "mcts", v, static_cast<std::uint64_t>(s), quick ? 2.0 : 5.0));
}

// 7. Omnidirectional commands (issue 14): forward 0/0.5/1.0/1.5 m/s x
// sideways 0/0.3/0.6 m/s x turning 0/0.5/1.0 rad/s, 5 s each; MCTS (5 seeds)
// against the trot and the pace (deterministic: one run each). Falls and the
// tracking errors (heading-frame velocity and yaw rate, time-averaged).
// Quick: forward 0.5 and 1.5 x sideways 0.3 x turning 0.5, one seed, 2 s.
void omnidirectional(bool quick, std::vector<Case>& out) {
  const std::vector<double> vxs = quick ? std::vector<double>{0.5, 1.5} : std::vector<double>{0.0, 0.5, 1.0, 1.5};
  const std::vector<double> vys = quick ? std::vector<double>{0.3} : std::vector<double>{0.0, 0.3, 0.6};
  const std::vector<double> yaws = quick ? std::vector<double>{0.5} : std::vector<double>{0.0, 0.5, 1.0};
  const std::vector<std::string> gaits = quick ? std::vector<std::string>{"mcts", "trot"}
                                               : std::vector<std::string>{"mcts", "trot", "pace"};
  const int seeds = quick ? 1 : omni_seeds;
  for (double vx : vxs)
    for (double vy : vys)
      for (double w : yaws)
        for (const auto& g : gaits)
          for (int s = 1; s <= (g == "mcts" ? seeds : 1); ++s) {
            Case c = make_case("omnidirectional", g, vx, static_cast<std::uint64_t>(s), quick ? 2.0 : 5.0);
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
void robots(bool quick, std::vector<Case>& out) {
  const std::vector<std::string> configs =
      quick ? std::vector<std::string>{"small_quadruped.ini", "hexapod.ini"}
            : std::vector<std::string>{"quadruped.ini", "small_quadruped.ini", "large_quadruped.ini", "hexapod.ini",
                                       "tripod.ini"};
  const std::vector<double> speeds = quick ? std::vector<double>{0.5} : std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5};
  const int seeds = quick ? 1 : 5;
  for (const auto& robot : configs)
    for (double v : speeds)
      for (int s = 1; s <= seeds; ++s) {
        Case c = make_case("robots", "mcts", v, static_cast<std::uint64_t>(s), quick ? 2.0 : 5.0);
        c.robot = robot;
        out.push_back(std::move(c));
      }
}

const std::vector<std::string> experiment_names{"cost-vs-speed", "push-robustness", "limit-cycle", "terrain", "tripod",
                                                "closed-loop", "omnidirectional", "robots"};

std::vector<Case> cases_of(const std::string& experiment, bool quick) {
  std::vector<Case> cases;
  if (experiment == "cost-vs-speed") cost_vs_speed(quick, cases);
  else if (experiment == "push-robustness") push_robustness(quick, cases);
  else if (experiment == "limit-cycle") limit_cycle(quick, cases);
  else if (experiment == "terrain") terrain(quick, cases);
  else if (experiment == "tripod") tripod(quick, cases);
  else if (experiment == "closed-loop") closed_loop(quick, cases);
  else if (experiment == "omnidirectional") omnidirectional(quick, cases);
  else if (experiment == "robots") robots(quick, cases);
  else {
    std::string known;
    for (const auto& n : experiment_names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown experiment '" + experiment + "' (known: " + known + ")");
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    cases[i].id = static_cast<int>(i);
    cases[i].run.stop_on_fall = true;
    cases[i].run.controller.timing.mode = timing;
    cases[i].run.controller.timing.mpc_latency = mpc_latency_ms < 0 ? -1 : mpc_latency_ms * 1e-3;
    cases[i].run.controller.timing.plan_latency = plan_latency_ms < 0 ? -1 : plan_latency_ms * 1e-3;
    cases[i].run.gait.planner.reuse_max_velocity_error = reuse_max_error;
    cases[i].run.controller.hold_gain = hold_gain;
    cases[i].run.controller.max_swing_reach = swing_reach;
    cases[i].run.controller.reference.raibert_gain = raibert_gain;
    cases[i].run.controller.reference.recovery_time = recovery_time;
    cases[i].run.controller.surprise_detector = surprise_detector;
    cases[i].run.controller.surprise_threshold = surprise_threshold;
    cases[i].run.controller.mpc.problem.friction_fraction = friction_fraction;
    cases[i].run.gait.planner.mpc.friction_fraction = friction_fraction;
    cases[i].run.gait.planner.contact_cost = contact_cost;
    cases[i].run.gait.planner.budget.max_iterations = plan_iterations;
  }
  return cases;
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

int run(const std::string& experiment, bool quick, const std::string& shard, const std::string& config_dir,
        const std::string& csv_path) {
  const auto [k, n] = parse_shard(shard);
  const auto cases = cases_of(experiment, quick);
  std::map<std::string, legged::RobotModel> robots;
  std::ofstream csv(csv_path);
  if (!csv) throw std::runtime_error("--csv: cannot write '" + csv_path + "'");
  csv << header << "\n" << std::setprecision(10);
  int done = 0, mine = 0;
  auto wanted = [&](const Case& c) {
    return c.id % n == k - 1 && (only_gait.empty() || c.run.gait.name == only_gait) &&
           (only_cases.empty() || std::find(only_cases.begin(), only_cases.end(), c.id) != only_cases.end());
  };
  for (const int id : only_cases)
    if (id < 0 || static_cast<std::size_t>(id) >= cases.size())
      throw std::invalid_argument("--case: " + std::to_string(id) + " is not a case of " + experiment + " (0.." +
                                  std::to_string(cases.size() - 1) + ")");
  for (const auto& c : cases)
    if (wanted(c)) ++mine;
  for (const auto& c : cases) {
    if (!wanted(c)) continue;
    auto it = robots.find(c.robot);
    if (it == robots.end()) it = robots.emplace(c.robot, legged::RobotModel::from_file(config_dir + "/" + c.robot)).first;
    const auto& robot = it->second;
    sim::RunSettings settings = c.run;
    std::string dir;
    if (!log_dir.empty()) {
      dir = log_dir + "/case-" + std::to_string(c.id);
      std::filesystem::create_directories(dir);
      settings.log_path = dir + "/log.csv";
      sim::write_run_description(dir + "/run.json", robot, settings);
    }
    const auto r = sim::run(robot, settings);
    if (!dir.empty()) sim::write_events(dir + "/events.txt", r);
    // The period over the last 4 s (less on short runs), lags up to 2 s.
    const double window = std::min(4.0, c.run.duration - 3.0);
    const int period = r.fell || window < 0.5 ? 0 : sim::limit_cycle_period(r.modes, 0.02, window, 2.0);
    std::string lifts;
    for (int i = 0; i < robot.leg_count(); ++i)
      lifts += (i ? ";" : "") + robot.legs[static_cast<std::size_t>(i)].name + ":" +
               std::to_string(r.lift_offs[static_cast<std::size_t>(i)]);
    csv << c.id << ',' << c.experiment << ',' << robot.name << ',' << c.run.gait.name << ',' << c.run.command.vx
        << ',' << c.param << ',' << c.seed << ',' << (r.fell ? 1 : 0) << ',' << r.mean_mpc_cost << ',' << r.speed_error
        << ',' << r.mean_forward_speed << ',' << r.distance << ',' << r.mean_yaw_rate << ',' << period * 0.02 << ','
        << lifts << ','
        << sim::median(r.plan_times) * 1e3 << ',' << sim::median(r.mpc_times) * 1e3 << ',' << r.realtime << ','
        << legged::to_string(c.run.controller.timing.mode) << ',' << r.late_plans << ',' << r.late_mpc << ','
        << sim::quantile(r.plan_times, 0.99) * 1e3 << ',' << (r.fell ? r.sim_time : -1.0) << ',' << c.run.command.vy
        << ',' << c.run.command.yaw_rate << ',' << r.yaw_rate_error << ',' << r.knee_crossings << ',' << r.max_leg_extension << "\n";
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
    if (first_header.empty()) first_header = line;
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
                    c_yaw_rate = column("mean_yaw_rate"), c_period = column("period_s"),
                    c_lifts = column("lift_offs"), c_speed_error = column("speed_error");
  std::ofstream out(out_path);
  if (!out) throw std::runtime_error("merge: cannot write '" + out_path + "'");
  out << first_header << "\n";
  for (const auto& [id, line] : rows) out << line << "\n";
  const int expected = rows.rbegin()->first + 1;
  if (static_cast<int>(rows.size()) != expected)
    std::cerr << "merge: warning: " << expected - static_cast<int>(rows.size()) << " case ids below "
              << expected << " are missing (a shard not merged?)\n";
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
  std::cout << "group | runs | falls (95 % CI of the fraction) | mean cost | mean speed error m/s | mean drift m | mean yaw rate | period s | lift-offs\n";
  for (const auto& [name, g] : groups) {
    const double n = g.runs, p = g.falls / n, z = 1.96;
    const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
    const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n);
    const int ok = g.runs - g.falls;
    std::cout << name << " | " << g.runs << " | " << g.falls << " (" << std::fixed << std::setprecision(2)
              << std::max(0.0, centre - half) << "-" << std::min(1.0, centre + half) << ") | " << std::setprecision(0)
              << (ok ? g.cost / ok : 0.0) << " | " << std::setprecision(3) << (ok ? g.speed_error / ok : 0.0) << " | "
              << (ok ? g.drift / ok : 0.0) << " | "
              << (ok ? g.yaw_rate / ok : 0.0) << " | "
              << g.periods << " | " << g.lifts << std::defaultfloat << "\n";
  }
  std::cout << "experiments: merged " << rows.size() << " cases -> " << out_path << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  po::options_description desc(
      "experiments: the paper's closed-loop experiments, sharded\n"
      "  experiments run EXPERIMENT [--quick] [--shard k/N] --csv F\n"
      "    EXPERIMENT: cost-vs-speed, push-robustness, limit-cycle, terrain, tripod, closed-loop, omnidirectional, robots\n"
      "  experiments merge --out F a.csv b.csv ...\n"
      "Options");
  desc.add_options()("help,h", "show this help")
      ("command", po::value<std::string>(), "run | merge")
      ("args", po::value<std::vector<std::string>>()->multitoken(), "the experiment (run) or the CSVs (merge)")
      ("quick", po::bool_switch(), "a small sample (CI's smoke test, a minute on 2 cores)")
      ("trials", po::value<int>()->default_value(250), "push-robustness: runs per gait, speed and force level")
      ("levels", po::value<std::vector<std::string>>()->multitoken(),
       "push-robustness: V:F,F,... push forces (N) at speed V (m/s), repeatable; only the speeds given run "
       "(default: 0.5:50,100,150,200 and 1.5:10,20,35,50)")
      ("seeds", po::value<int>()->default_value(5), "omnidirectional: MCTS seeds per command")
      ("gait", po::value<std::string>()->default_value(""), "run only the cases of this gait (mcts, trot, ...; ids are kept)")
      ("case", po::value<std::vector<int>>()->multitoken(), "run only these case ids (the CSV's id column)")
      ("log-dir", po::value<std::string>()->default_value(""),
       "write each case's log.csv, run.json and events.txt into DIR/case-ID/ (for tools/replay.py, plot_gait.py)")
      ("hold-gain", po::value<double>()->default_value(legged::ControllerSettings{}.hold_gain),
       "1/s: station keeping while the commanded linear velocity is zero (0: off)")
      ("swing-reach", po::value<double>()->default_value(legged::ControllerSettings{}.max_swing_reach),
       "m: a swing's target within this of its hip at touchdown (0: 0.8 x the leg's horizontal reach; < 0: no limit)")
      ("plan-iterations", po::value<std::uint64_t>()->default_value(legged::PlannerSettings{}.budget.max_iterations),
       "MCTS iterations (expansions) per plan")
      ("contact-cost", po::value<double>()->default_value(legged::PlannerSettings{}.contact_cost),
       "R_c: the planner's cost per leg in the air per tree step")
      ("raibert-gain", po::value<double>()->default_value(legged::ReferenceSettings{}.raibert_gain),
       "s: k of the foothold correction k (v - v_cmd)")
      ("recovery-time", po::value<double>()->default_value(legged::ReferenceSettings{}.recovery_time),
       "s: after a velocity surprise the MPC reference's velocity error decays with this time constant (0: the "
       "robot's; < 0: at once)")
      ("surprise", po::value<std::string>()->default_value("prediction"),
       "what is a velocity surprise: prediction (what the MPC's last solution did not predict, summed and decaying) "
       "or command (the error to the command beyond the robot's surprise velocity)")
      ("surprise-threshold", po::value<double>()->default_value(legged::ControllerSettings{}.surprise_threshold),
       "m/s: --surprise prediction counts the part of the sum beyond this (0: half the robot's surprise velocity)")
      ("friction-fraction", po::value<double>()->default_value(legged::MpcProblemSettings{}.friction_fraction),
       "the MPCs' friction pyramid |f_x|, |f_y| <= this x mu x f_z (0.707: inside the Coulomb cone; 1: the paper's)")
      ("reuse-max-error", po::value<double>()->default_value(legged::PlannerSettings{}.reuse_max_velocity_error),
       "m/s: the planner drops its reused tree when the CoM velocity leaves the last plan's prediction by more (0: "
       "the robot's; < 0: off)")
      ("timing", po::value<std::string>()->default_value("lockstep"),
       "lockstep (each computation takes effect one period after its input, simulated time) or instant (free "
       "computation, the paper's idealisation)")
      ("mpc-latency", po::value<double>()->default_value(-1),
       "lockstep: ms from an MPC input to its effect (< 0: one MPC period, 20 ms)")
      ("plan-latency", po::value<double>()->default_value(-1),
       "lockstep: ms from a plan's input to its effect (< 0: one plan period, 100 ms)")
      ("shard", po::value<std::string>()->default_value("1/1"), "k/N: run cases with id % N == k - 1")
      ("config-dir", po::value<std::string>()->default_value(MCTS_GAIT_CONFIG_DIR), "where the robot configs are")
      ("csv", po::value<std::string>()->default_value("experiments.csv"), "output CSV (run)")
      ("out", po::value<std::string>()->default_value("experiments.csv"), "merged CSV (merge)");
  po::positional_options_description pos;
  pos.add("command", 1).add("args", -1);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(desc).positional(pos).run(), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "experiments: " << e.what() << "\n" << desc << "\n";
    return 2;
  }
  if (vm.count("help") || !vm.count("command")) {
    std::cout << desc << "\n";
    return vm.count("help") ? 0 : 2;
  }
  try {
    const auto cmd = vm["command"].as<std::string>();
    const auto args = vm.count("args") ? vm["args"].as<std::vector<std::string>>() : std::vector<std::string>{};
    push_trials = vm["trials"].as<int>();
    if (vm.count("levels"))
      for (const std::string& spec : vm["levels"].as<std::vector<std::string>>()) {
        const auto colon = spec.find(':');
        const auto bad = [&](const std::string& why) {
          return std::invalid_argument("--levels: '" + spec + "': " + why + " (want V:F,F,..., e.g. 0.5:250,300)");
        };
        if (colon == std::string::npos) throw bad("no ':'");
        std::size_t used = 0;
        double v = 0;
        try {
          v = std::stod(spec.substr(0, colon), &used);
        } catch (const std::exception&) {
          throw bad("the speed is not a number");
        }
        if (used != colon || !(v >= 0 && v <= 5)) throw bad("the speed must be a number of m/s in [0, 5]");
        std::vector<double> levels;
        std::stringstream in(spec.substr(colon + 1));
        for (std::string f; std::getline(in, f, ',');) {
          double x = 0;
          try {
            x = std::stod(f, &used);
          } catch (const std::exception&) {
            throw bad("'" + f + "' is not a number");
          }
          if (used != f.size() || !(x >= 0 && x <= 2000)) throw bad("a force must be a number of N in [0, 2000]");
          levels.push_back(x);
        }
        if (levels.empty()) throw bad("no force");
        push_levels[v] = levels;
      }
    const std::string t = vm["timing"].as<std::string>();
    if (t == "lockstep") timing = legged::Timing::lockstep;
    else if (t == "instant") timing = legged::Timing::instant;
    else throw std::invalid_argument("--timing: '" + t + "' is not lockstep or instant");
    if (push_trials < 1) throw std::invalid_argument("--trials: must be >= 1");
    omni_seeds = vm["seeds"].as<int>();
    only_gait = vm["gait"].as<std::string>();
    if (vm.count("case")) only_cases = vm["case"].as<std::vector<int>>();
    log_dir = vm["log-dir"].as<std::string>();
    reuse_max_error = vm["reuse-max-error"].as<double>();
    hold_gain = vm["hold-gain"].as<double>();
    swing_reach = vm["swing-reach"].as<double>();
    raibert_gain = vm["raibert-gain"].as<double>();
    recovery_time = vm["recovery-time"].as<double>();
    if (!(std::isfinite(recovery_time) && recovery_time <= 10))
      throw std::invalid_argument("--recovery-time: must be a finite number of seconds <= 10");
    surprise_detector = legged::surprise_detector_of(vm["surprise"].as<std::string>());
    surprise_threshold = vm["surprise-threshold"].as<double>();
    friction_fraction = vm["friction-fraction"].as<double>();
    if (!(friction_fraction > 0 && friction_fraction <= 1))
      throw std::invalid_argument("--friction-fraction: must be a number in (0, 1]");
    if (!(surprise_threshold >= 0 && surprise_threshold <= 10))
      throw std::invalid_argument("--surprise-threshold: must be a number of m/s in [0, 10]");
    contact_cost = vm["contact-cost"].as<double>();
    plan_iterations = vm["plan-iterations"].as<std::uint64_t>();
    if (plan_iterations < 1 || plan_iterations > 100000) throw std::invalid_argument("--plan-iterations: must be 1..100000");
    if (!(contact_cost >= 0 && contact_cost <= 1e6)) throw std::invalid_argument("--contact-cost: must be in [0, 1e6]");
    if (!(raibert_gain >= 0 && raibert_gain <= 1)) throw std::invalid_argument("--raibert-gain: must be in [0, 1] s");
    if (!std::isfinite(swing_reach) || swing_reach > 10) throw std::invalid_argument("--swing-reach: must be a finite number of metres <= 10");
    if (!(hold_gain >= 0 && hold_gain <= 100)) throw std::invalid_argument("--hold-gain: must be in [0, 100] 1/s");
    if (!std::isfinite(reuse_max_error)) throw std::invalid_argument("--reuse-max-error: must be a finite number of m/s");
    if (omni_seeds < 1 || omni_seeds > 1000) throw std::invalid_argument("--seeds: must be 1..1000");
    mpc_latency_ms = vm["mpc-latency"].as<double>();
    plan_latency_ms = vm["plan-latency"].as<double>();
    if (!std::isfinite(mpc_latency_ms) || !std::isfinite(plan_latency_ms))
      throw std::invalid_argument("--mpc-latency, --plan-latency: must be finite numbers of ms");
    if (cmd == "run") {
      if (args.size() != 1)
        throw std::invalid_argument("run: name one experiment (cost-vs-speed, push-robustness, limit-cycle, terrain, tripod, closed-loop, omnidirectional, robots)");
      return run(args[0], vm["quick"].as<bool>(), vm["shard"].as<std::string>(), vm["config-dir"].as<std::string>(),
                 vm["csv"].as<std::string>());
    }
    if (cmd == "merge") return merge(args, vm["out"].as<std::string>());
    throw std::invalid_argument("unknown command '" + cmd + "' (run or merge)");
  } catch (const std::exception& e) {
    std::cerr << "experiments: " << e.what() << "\n";
    return 2;
  }
}
