// MPC problems recorded with their optima, and re-solved against them: the
// check that a change to the MPC's solver keeps its answers.
//
//   mpc_exactness record FILE [--per-robot N] [--seed S]
//     draws N control problems (20 x 0.02 s) and N rollout problems
//     (6 x 0.1 s) per robot of examples/config (random commands, disturbed
//     states, random contact sequences under the 0.2 s minimum swing),
//     solves each with the exact QP (the default MPC) and writes problem and
//     optimum to FILE (text, every number to 17 digits);
//   mpc_exactness check FILE [--tolerance T]
//     reads FILE, solves every problem with this build and prints the
//     relative cost differences (median, p99, max) and the statuses; exits 1
//     if a status differs or a cost differs by more than T relative
//     (default 1e-6).
//
// The file holds the problems themselves (state, contact modes, reference),
// so a build whose reference or gait code differs still solves the same
// problems. It names the robot's INI, which both builds must read alike.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <mcts/rng.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "options/parser.hpp"

#include "legged/gait/fixed_gait.hpp"
#include "legged/mpc/mpc.hpp"

#ifndef MCTS_GAIT_CONFIG_DIR
#error "MCTS_GAIT_CONFIG_DIR must name examples/config"
#endif

namespace {

using namespace legged;

struct Problem {
  std::string robot;  // INI file name in examples/config
  std::string kind;   // control | rollout
  BodyState x0;
  std::vector<ContactMode> modes;
  Reference ref;
  double cost = 0;
  int status = 0;
  int iterations = 0;
};

const char* usage =
    "usage: mpc_exactness record FILE [--per-robot N] [--seed S]\n"
    "       mpc_exactness check FILE [--tolerance T]\n"
    "  record: draw N control (20 x 0.02 s) and N rollout (6 x 0.1 s) MPC problems per robot of\n"
    "          examples/config (default N = 100), solve them with the exact QP, write them with their optima\n"
    "  check:  solve the problems of FILE with this build; print the relative cost differences; exit 1\n"
    "          if a status differs or a cost differs by more than T relative (default 1e-6)\n";

const std::vector<std::string> robots = {"quadruped.ini", "tripod.ini", "hexapod.ini", "small_quadruped.ini",
                                         "large_quadruped.ini"};

const RobotModel& robot_of(const std::string& name) {
  static std::map<std::string, RobotModel> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/" + name)).first;
  return it->second;
}

MpcSettings settings_of(const std::string& kind) {
  return kind == "control" ? MpcSettings::control() : MpcSettings::rollout();
}

double uniform(mcts::Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform01(); }

// A contact sequence under the 0.2 s minimum swing, from a random start.
std::vector<ContactMode> random_sequence(mcts::Rng& rng, int legs, int steps, double dt) {
  const MinSwingRule rule{0.2};
  SwingClock clock = SwingClock::standing(legs);
  std::vector<ContactMode> seq, options;
  // A random history first, so that the sequence does not always start standing.
  const int warm = static_cast<int>(rng.uniform_index(10));
  for (int k = 0; k < warm + steps; ++k) {
    options.clear();
    rule.feasible(clock, options);
    const ContactMode m = options[rng.uniform_index(options.size())];
    clock = clock.after(m, dt);
    if (k >= warm) seq.push_back(m);
  }
  return seq;
}

Problem draw(mcts::Rng& rng, const std::string& robot_name, const std::string& kind) {
  const RobotModel& robot = robot_of(robot_name);
  const MpcSettings s = settings_of(kind);
  Problem p;
  p.robot = robot_name;
  p.kind = kind;
  const VelocityCommand cmd{uniform(rng, -0.5, 2.5), uniform(rng, -0.5, 0.5), uniform(rng, -1.0, 1.0)};
  BodyState x = standing_state(robot, Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), 0), uniform(rng, -3, 3));
  const Mat3 R = x.rotation;
  x.velocity = R * Vec3(cmd.vx + uniform(rng, -0.4, 0.4), cmd.vy + uniform(rng, -0.3, 0.3), uniform(rng, -0.1, 0.1));
  x.angular_velocity = Vec3(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), cmd.yaw_rate + uniform(rng, -0.3, 0.3));
  x.rotation = x.rotation * Eigen::AngleAxisd(uniform(rng, -0.1, 0.1), Vec3::UnitX()).toRotationMatrix() *
               Eigen::AngleAxisd(uniform(rng, -0.1, 0.1), Vec3::UnitY()).toRotationMatrix();
  x.position.z() += uniform(rng, -0.03, 0.03);
  for (int i = 0; i < robot.leg_count(); ++i)
    x.feet.col(i).head<2>() += Eigen::Vector2d(uniform(rng, -0.08, 0.08), uniform(rng, -0.05, 0.05));
  p.x0 = x;
  p.modes = random_sequence(rng, robot.leg_count(), s.steps, s.dt);
  make_reference(robot, x, cmd, s.dt, s.steps, {}, p.ref);
  return p;
}

void solve(Problem& p) {
  Mpc mpc(robot_of(p.robot), settings_of(p.kind));
  MpcSolution sol;
  mpc.solve(p.x0, p.modes, p.ref, {}, sol);
  p.cost = sol.cost;
  p.status = static_cast<int>(sol.status);
  p.iterations = sol.iterations;
}

template <class M>
void put(std::ostream& o, const M& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r) o << ' ' << m(r, c);
}
template <class M>
void get(std::istream& in, M& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r) in >> m(r, c);
}

void write(std::ostream& o, const Problem& p) {
  o << "problem " << p.robot << ' ' << p.kind << ' ' << p.modes.size() << ' ' << p.ref.dt << ' ' << p.ref.command.vx
    << ' ' << p.ref.command.vy << ' ' << p.ref.command.yaw_rate << '\n';
  o << "x0";
  put(o, p.x0.position);
  put(o, p.x0.velocity);
  put(o, p.x0.rotation);
  put(o, p.x0.angular_velocity);
  put(o, p.x0.feet);
  o << "\nmodes";
  for (const auto& m : p.modes) o << ' ' << static_cast<int>(m.bits());
  o << '\n';
  for (const auto& r : p.ref.steps) {
    o << "ref";
    put(o, r.position);
    put(o, r.velocity);
    put(o, r.rotation);
    put(o, r.angular_velocity);
    put(o, r.feet);
    put(o, r.foot_offset);
    o << '\n';
  }
  o << "optimum " << p.cost << ' ' << p.status << ' ' << p.iterations << '\n';
}

bool read(std::istream& in, Problem& p) {
  std::string tag;
  std::size_t n = 0;
  if (!(in >> tag)) return false;
  if (tag != "problem") throw std::runtime_error("mpc_exactness: expected 'problem', got '" + tag + "'");
  in >> p.robot >> p.kind >> n >> p.ref.dt >> p.ref.command.vx >> p.ref.command.vy >> p.ref.command.yaw_rate;
  const int legs = robot_of(p.robot).leg_count();
  in >> tag;
  get(in, p.x0.position);
  get(in, p.x0.velocity);
  get(in, p.x0.rotation);
  get(in, p.x0.angular_velocity);
  get(in, p.x0.feet);
  in >> tag;
  p.modes.clear();
  for (std::size_t k = 0; k < n; ++k) {
    int bits = 0;
    in >> bits;
    p.modes.emplace_back(static_cast<std::uint8_t>(bits), legs);
  }
  p.ref.steps.assign(n + 1, StepReference{});
  for (auto& r : p.ref.steps) {
    in >> tag;
    get(in, r.position);
    get(in, r.velocity);
    get(in, r.rotation);
    get(in, r.angular_velocity);
    get(in, r.feet);
    get(in, r.foot_offset);
  }
  in >> tag >> p.cost >> p.status >> p.iterations;
  if (!in || tag != "optimum") throw std::runtime_error("mpc_exactness: a problem's record is cut short");
  return true;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(
      std::min<double>(static_cast<double>(v.size() - 1), std::floor(q * static_cast<double>(v.size()))))];
}

}  // namespace

int main(int argc, char** argv) {
  std::string cmd, file;
  int per_robot = 100;
  std::uint64_t seed = 1;
  double tolerance = 1e-6;
  options::Parser cli("mpc_exactness", usage);
  auto command_option = options::value("command", cmd, "record or check (or the first bare argument)");
  auto file_option = options::value("file", file, "the problems' file (or the second bare argument)");
  command_option.show = file_option.show = nullptr;
  cli.add(std::move(command_option));
  cli.add(std::move(file_option));
  cli.add(options::value("per-robot", per_robot, "record: problems of each kind per robot"));
  cli.add(options::value("seed", seed, "record: the seed the problems are drawn with"));
  cli.add(options::value("tolerance", tolerance, "check: the relative cost difference that fails"));
  cli.positional("command", 1);
  cli.positional("file", 1);
  if (argc < 2) {
    cli.print_help(std::cerr);
    return 2;
  }
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  try {
    if (file.empty()) throw std::invalid_argument("mpc_exactness: no FILE (mpc_exactness record|check FILE)");
    if (per_robot < 1) throw std::invalid_argument("mpc_exactness: --per-robot must be >= 1");
    if (cmd == "record") {
      std::ofstream out(file);
      if (!out) throw std::runtime_error("mpc_exactness: cannot write " + file);
      out.precision(17);
      mcts::Rng rng(seed);
      int count = 0;
      for (const auto& robot : robots)
        for (const char* kind : {"control", "rollout"})
          for (int c = 0; c < per_robot; ++c) {
            Problem p = draw(rng, robot, kind);
            solve(p);
            write(out, p);
            ++count;
          }
      std::cout << "recorded " << count << " problems to " << file << '\n';
      return out ? 0 : 1;
    }
    if (cmd != "check") {
      std::cerr << "mpc_exactness: unknown command '" << cmd << "' (record or check)\n";
      cli.print_help(std::cerr);
      return 2;
    }
    std::ifstream in(file);
    if (!in) throw std::runtime_error("mpc_exactness: cannot read " + file);
    std::vector<double> rel;
    int count = 0, status_diff = 0, beyond = 0, with_iterations = 0;
    double worst = 0;
    std::string worst_at;
    Problem p;
    while (read(in, p)) {
      const double recorded = p.cost;
      const int recorded_status = p.status;
      with_iterations += p.iterations > 0 ? 1 : 0;
      solve(p);
      ++count;
      if (p.status != recorded_status) {
        ++status_diff;
        std::cout << "problem " << count << " (" << p.robot << ", " << p.kind << "): status " << p.status
                  << ", recorded " << recorded_status << '\n';
        continue;
      }
      const double r = std::abs(p.cost - recorded) / std::max(1.0, std::abs(recorded));
      rel.push_back(r);
      if (r > worst) {
        worst = r;
        worst_at = std::to_string(count) + " (" + p.robot + ", " + p.kind + ")";
      }
      if (r > tolerance) ++beyond;
    }
    std::printf("problems %d (%d with active constraints when recorded)  status differs %d\n", count, with_iterations,
                status_diff);
    std::printf("relative cost difference: median %.3g  p99 %.3g  max %.3g (problem %s)  beyond %.0e: %d\n",
                quantile(rel, 0.5), quantile(rel, 0.99), worst, worst_at.c_str(), tolerance, beyond);
    return status_diff == 0 && beyond == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 2;
  }
}
