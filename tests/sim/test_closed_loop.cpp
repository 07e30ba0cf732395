// The whole framework in ODE (and, the tests marked Engine, in MuJoCo too):
// the robots stand, trot, walk on MCTS-planned gaits and recover from a push; the controller's fallbacks answer bad
// settings and failures. Short runs: the suite must stay fast.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "mcts/rng.hpp"
#include "sim/run.hpp"

namespace {

using legged::RobotModel;
using legged::Vec3;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

sim::RunSettings walk_run(const char* gait, double vx, double duration) {
  sim::RunSettings run;
  run.gait.name = gait;
  run.command.vx = vx;
  run.duration = duration;
  return run;
}

// MCTS settings for the tests: the closed loop's default search, with a
// budget cut to keep the suite fast (see docs/results.md, "Closed-loop
// tests", for the figures).
sim::RunSettings mcts_run(double vx, double duration) {
  sim::RunSettings run = walk_run("mcts", vx, duration);
  run.gait.planner.budget.max_iterations = 50;
  run.gait.planner.search.rollouts_per_node = 1;
  return run;
}

// The closed loop on each engine this build has (ODE, MuJoCo): the same
// bounds hold in both.
class Engine : public ::testing::TestWithParam<sim::Engine> {
 protected:
  [[nodiscard]] sim::RunResult run_on(const RobotModel& robot, sim::RunSettings run) const {
    run.sim.engine = GetParam();
    return sim::run(robot, run);
  }
};

std::vector<sim::Engine> engines() {
  std::vector<sim::Engine> e{sim::Engine::ode};
  if (sim::engine_available(sim::Engine::mujoco)) e.push_back(sim::Engine::mujoco);
  return e;
}
std::string engine_name(const ::testing::TestParamInfo<sim::Engine>& info) { return sim::to_string(info.param); }
INSTANTIATE_TEST_SUITE_P(ClosedLoop, Engine, ::testing::ValuesIn(engines()), engine_name);

TEST_P(Engine, StandsThreeSecondsAtItsHeight) {
  const auto robot = load("quadruped.ini");
  const auto r = run_on(robot, walk_run("stand", 0.0, 3.0));
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_LT(r.height_error_max, 0.02);
  EXPECT_LT(r.distance, 0.05);
}

TEST_P(Engine, TrotsAtHalfAMeterPerSecond) {
  const auto robot = load("quadruped.ini");
  const auto r = run_on(robot, walk_run("trot", 0.5, 3.0));
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_NEAR(r.mean_forward_speed, 0.5, 0.1);
  EXPECT_EQ(r.mpc_failures, 0u);
  // A trot lifts every leg about once per period (0.5 s): 6 in 3 s.
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.lift_offs[static_cast<std::size_t>(i)], 6, 1) << "leg " << i;
  // ... and the limit-cycle detector finds that period in what it executed.
  // A mode per MPC solution taken up, 50 Hz; lockstep: the first takes
  // effect 20 ms in, the last (from 2.98 s) after the run.
  ASSERT_EQ(r.modes.size(), 149u);
  EXPECT_EQ(sim::limit_cycle_period(r.modes, 0.02, 1.0, 1.5), 25);  // 25 x 0.02 s
  // A pattern that never repeats within the lag has no period.
  std::vector<legged::ContactMode> noise;
  mcts::Rng rng(5);
  for (unsigned k = 0; k < 200; ++k) noise.push_back({static_cast<std::uint8_t>(rng.uniform_index(16)), 4});
  EXPECT_EQ(sim::limit_cycle_period(noise, 0.02, 1.0, 1.0), 0);
}

// Fed its own estimate (data-sheet sensors, the stock estimator): a trot
// at 1 m/s does not fall, the estimate stays near the truth, and the run is
// a pure function of its seeds (lockstep: the same sensor seed, the same
// run to the last digit; another sensor seed, another run).
TEST_P(Engine, TrotsOnItsOwnEstimateRepeatablyForASeed) {
  const auto robot = load("quadruped.ini");
  sim::RunSettings run = walk_run("trot", 1.0, 3.0);
  run.state = sim::RunSettings::State::estimated;
  const auto a = run_on(robot, run), b = run_on(robot, run);
  ASSERT_FALSE(a.fell) << a.fall_reason;
  ASSERT_TRUE(a.estimator.measured);
  EXPECT_LT(a.estimator.velocity_rmse, 0.03);
  EXPECT_LT(a.estimator.height_rmse, 0.01);
  EXPECT_LT(a.estimator.drift_per_metre, 0.02);
  EXPECT_EQ(a.estimator.fault_ticks, 0u);
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.speed_error, b.speed_error);
  EXPECT_EQ(a.mean_mpc_cost, b.mean_mpc_cost);
  EXPECT_EQ(a.estimator.velocity_rmse, b.estimator.velocity_rmse);
  run.sensors.seed = 2;
  const auto c = run_on(robot, run);
  EXPECT_NE(a.estimator.velocity_rmse, c.estimator.velocity_rmse);
  // Truth-fed, the same run reports no estimator figures.
  run.state = sim::RunSettings::State::truth;
  EXPECT_FALSE(run_on(robot, run).estimator.measured);
}

// A robot whose joints are numbered, signed and zeroed its own way (the
// config's joint map: knees first, legs reversed, every other joint
// flipped, offsets) is built by it in the simulator and walks exactly as
// the plain one: its hinges turn about its own axes, its drives take its
// torques, and the map brings both back to the library's joints.
std::string scrambled_joints(const RobotModel& plain) {
  std::ostringstream ini;
  const int n = plain.leg_count();
  ini << "\n[joints]\norder =";
  for (int j = 2; j >= 0; --j)
    for (int i = n - 1; i >= 0; --i)
      ini << " " << plain.legs[static_cast<std::size_t>(i)].joint_names[static_cast<std::size_t>(j)];
  ini << "\n";
  for (int i = 0; i < n; ++i)
    ini << "[leg" << i << "]\njoint_sign = " << (i % 2 ? "-1 1 -1" : "1 -1 1") << "\njoint_offset = " << 0.1 * i
        << " -0.7 1.3\n";
  return ini.str();
}

TEST_P(Engine, ARobotWithItsOwnJointOrderSignsAndZerosWalksAsThePlainOne) {
  const std::string path = MCTS_GAIT_CONFIG_DIR "/quadruped.ini";
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const auto plain = RobotModel::from_string(text.str(), path);
  const auto mapped = RobotModel::from_string(text.str() + scrambled_joints(plain), path + " (scrambled joints)");
  ASSERT_NE(mapped.joint_map.joints[0][0].index, plain.joint_map.joints[0][0].index);
  for (const char* gait : {"trot", "mcts"}) {
    const sim::RunSettings run = std::string(gait) == "mcts" ? mcts_run(1.0, 2.0) : walk_run(gait, 1.0, 2.0);
    const auto a = run_on(plain, run), b = run_on(mapped, run);
    ASSERT_FALSE(a.fell) << gait << ": " << a.fall_reason;
    ASSERT_FALSE(b.fell) << gait << ": " << b.fall_reason;
    EXPECT_NEAR(b.distance, a.distance, 1e-6) << gait;
    EXPECT_NEAR(b.speed_error, a.speed_error, 1e-6) << gait;
    EXPECT_NEAR(b.mean_mpc_cost, a.mean_mpc_cost, 1e-6 * a.mean_mpc_cost) << gait;
    EXPECT_EQ(b.lift_offs, a.lift_offs) << gait;
    EXPECT_EQ(b.modes, a.modes) << gait << ": the same contact modes at every MPC solve";
  }
}

TEST_P(Engine, WalksOnMctsGaitsAtOneMeterPerSecond) {
  const auto robot = load("quadruped.ini");
  const auto r = run_on(robot, mcts_run(1.0, 2.0));
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.plan_times.size(), 19u);  // 10 Hz; lockstep: the plan from 1.9 s takes effect after the run
  EXPECT_GT(r.distance, 0.8);
  // It steps: every leg lifts at least twice.
  for (int i = 0; i < 4; ++i) EXPECT_GE(r.lift_offs[static_cast<std::size_t>(i)], 2) << "leg " << i;
}

// Drives with their own joint PD loop (ControllerSettings::output
// joint_pd): the simulated drive makes kp (q_des - q) + kd (qd_des - qd) +
// tau_ff every step from the true joint angles. The quadruped trots and
// walks on MCTS at 1 m/s as it does on torques (the same bounds, which
// torque mode meets too; measured mean speed, torque / joint PD: trot 3 s
// 1.025 / 1.030 m/s, MCTS 3 s 1.026 / 1.029 m/s).
TEST(ClosedLoop, TrotsAndWalksOnMctsOnJointPdDrives) {
  const auto robot = load("quadruped.ini");
  sim::RunSettings trot = walk_run("trot", 1.0, 3.0);
  trot.controller.output = legged::DriveOutput::joint_pd;
  const auto t = sim::run(robot, trot);
  ASSERT_FALSE(t.fell) << t.fall_reason;
  EXPECT_NEAR(t.mean_forward_speed, 1.0, 0.1);
  EXPECT_EQ(t.mpc_failures, 0u);
  EXPECT_EQ(t.knee_crossings, 0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(t.lift_offs[static_cast<std::size_t>(i)], 6, 1) << "leg " << i;
  sim::RunSettings mcts = mcts_run(1.0, 3.0);
  mcts.controller.output = legged::DriveOutput::joint_pd;
  const auto m = sim::run(robot, mcts);
  ASSERT_FALSE(m.fell) << m.fall_reason;
  EXPECT_NEAR(m.mean_forward_speed, 1.0, 0.1);
  for (int i = 0; i < 4; ++i) EXPECT_GE(m.lift_offs[static_cast<std::size_t>(i)], 3) << "leg " << i;
}

// Model error (sim::ModelErrorSettings): the controller believes the config, the
// simulated robot is 20 % heavier, or its CoM is 3 cm ahead of and 2 cm to
// the left of where the config puts it. At 1 m/s for 3 s the quadruped
// neither trots nor walks on MCTS gaits into a fall, and it moves on.
sim::RunSettings with_model_error(sim::RunSettings run, int which) {
  if (which == 0)
    run.sim.model_error.mass_scale = 1.2;
  else
    run.sim.model_error.com_offset = Vec3(0.03, 0.02, 0.0);
  return run;
}

TEST(ClosedLoop, TrotsAtOneMeterPerSecondWithModelError) {
  const auto robot = load("quadruped.ini");
  for (int which = 0; which < 2; ++which) {
    const auto run = with_model_error(walk_run("trot", 1.0, 3.0), which);
    const auto r = sim::run(robot, run);
    ASSERT_FALSE(r.fell) << run.sim.model_error.describe() << ": " << r.fall_reason;
    EXPECT_GT(r.distance, 2.0) << run.sim.model_error.describe();
  }
}

TEST(ClosedLoop, WalksOnMctsGaitsAtOneMeterPerSecondWithModelError) {
  const auto robot = load("quadruped.ini");
  for (int which = 0; which < 2; ++which) {
    const auto run = with_model_error(mcts_run(1.0, 3.0), which);
    const auto r = sim::run(robot, run);
    ASSERT_FALSE(r.fell) << run.sim.model_error.describe() << ": " << r.fall_reason;
    EXPECT_GT(r.distance, 1.5) << run.sim.model_error.describe();
  }
}

// The detector learns walking's own miss (ControllerSettings::
// surprise_bias_time): the small quadruped's MPC, which ignores its legs'
// 13 % of the mass, misses every solve alike, and at 2.5 m/s the stride's
// misses spread wide. Without the learned miss and spread the detector
// reported a surprise in 24 % of the ticks at 0.5 m/s (37 onsets in 20 s)
// and in 80 % at 2.5 m/s (tools/surprise_table.sh: now 0 and 1 in 20 s);
// here, with the tests' small search, at most one in 4 s at 0.5 and
// 1.5 m/s (while speeding up from standing), and a 150 N push (with the
// shipped search, below) is one or two.
TEST(ClosedLoop, TheSurpriseDetectorLearnsWalkingsOwnMissOnASmallRobot) {
  const auto robot = load("small_quadruped.ini");
  for (double vx : {0.5, 1.5}) {
    const auto r = sim::run(robot, mcts_run(vx, 4.0));
    ASSERT_FALSE(r.fell) << vx << ": " << r.fall_reason;
    // At most one, while it speeds up from standing and has not learnt the miss yet.
    EXPECT_LE(r.surprises, 1) << vx << " m/s, undisturbed";
    EXPECT_LT(static_cast<double>(r.surprise_ticks), 0.02 * static_cast<double>(r.ticks)) << vx << " m/s";
  }
  sim::RunSettings off = mcts_run(0.5, 4.0);
  off.controller.surprise_bias_time = 0;
  const auto o = sim::run(robot, off);
  EXPECT_GT(static_cast<double>(o.surprise_ticks), 0.1 * static_cast<double>(o.ticks))
      << "every miss counted: walking reads as a surprise";
  // The push with the shipped search (the tests' small one, 50 expansions
  // of one rollout, fell in 1 of 12 planner seeds under it; the default
  // search in none of 12: walk --robot small_quadruped.ini --state truth
  // --duration 4 --push 2.5:0.2:0:150 --seed 0..11).
  sim::RunSettings pushed = walk_run("mcts", 0.5, 4.0);
  pushed.sim.pushes.push_back({2.5, 0.2, Vec3(0, 150, 0)});
  const auto p = sim::run(robot, pushed);
  ASSERT_FALSE(p.fell) << p.fall_reason;
  // The push, once or twice (its sum may dip under the four deviations'
  // threshold and cross it again: the ASan build, whose floating point
  // takes other paths, counts 2).
  EXPECT_GE(p.surprises, 1) << "the push";
  EXPECT_LE(p.surprises, 2) << "the push";
}

// A changing command is not a push (ControllerSettings::
// surprise_holds_on_command_change): the small quadruped under a command
// drawn anew every 1.5 s counted its surprises 0.2-0.55 s after the changes
// (5 in 20 s in walk, seed 1). Here 8 s, two seeds: with the hold at most
// one surprise per run, and fewer than without it over both.
TEST(ClosedLoop, AChangingCommandIsNotASurprise) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // Counts of a chaotic 8 s walk: the sanitizer build's floating point
  // takes other paths (under ASan seed 2 counted 2 with the hold, and both
  // rules 3 over the seeds), and the four runs take 100 s there.
  GTEST_SKIP() << "counts of a chaotic walk, optimisation-dependent; 100 s under a sanitizer";
#endif
  const auto robot = load("small_quadruped.ini");
  int held = 0, counted = 0;
  for (std::uint64_t seed : {1u, 2u}) {
    sim::RunSettings run = mcts_run(0.5, 8.0);
    run.command_changes.every = 1.5;
    run.command_changes.seed = seed;
    const auto a = sim::run(robot, run);
    ASSERT_FALSE(a.fell) << a.fall_reason;
    EXPECT_LE(a.surprises, 1) << "seed " << seed;
    held += a.surprises;
    run.controller.surprise_holds_on_command_change = false;
    run.controller.surprise_sigmas = 3;
    const auto b = sim::run(robot, run);
    counted += b.surprises;
  }
  EXPECT_LT(held, counted) << "the ramps' misses counted, at 3 deviations";
}

// The velocity trim moves the command the MPC tracks every solve; the
// detector's hold on command changes looks at the ramped command only, so a
// push is still a surprise with the trim on (and the trim learns nothing
// from it).
TEST(ClosedLoop, APushIsASurpriseWithTheVelocityTrimOn) {
  const auto robot = load("quadruped.ini");
  sim::RunSettings run = walk_run("trot", 0.5, 4.0);
  run.controller.trim_time = 1.0;  // (the default since issue 23; said here, as it is what is tested)
  run.sim.pushes.push_back({2.5, 0.2, Vec3(0, 150, 0)});
  const auto r = sim::run(robot, run);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.surprises, 1) << "the push";
}

// Touchdowns within the leg's workspace: trotting fast, no leg goes
// straight and no knee passes through zero. Measured without the swing
// target's reach limit (ControllerSettings::max_swing_reach): the quadruped
// at 1.5 m/s reaches 0.98 of its leg, the small quadruped at 2.0 m/s falls;
// with it 0.96 and 0.96. (Before the MPC held standing feet to their hips,
// the legs landed straight from 1.5 m/s, each knee crossing zero ~10 times
// in 5 s.)
TEST(ClosedLoop, FastTrotLandsWithinTheLegsReach) {
  struct Case {
    const char* config;
    double speed, max_extension;
  };
  for (const Case& c : {Case{"quadruped.ini", 1.5, 0.975}, Case{"small_quadruped.ini", 2.0, 0.99}}) {
    const auto robot = load(c.config);
    const auto r = sim::run(robot, walk_run("trot", c.speed, 2.5));
    ASSERT_FALSE(r.fell) << c.config << ": " << r.fall_reason;
    EXPECT_EQ(r.knee_crossings, 0) << c.config;
    EXPECT_LT(r.max_leg_extension, c.max_extension) << c.config;
  }
}

TEST_P(Engine, TripodWalksOnMctsGaits) {
  const auto robot = load("tripod.ini");
  const auto r = run_on(robot, mcts_run(0.5, 2.0));
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_GT(r.distance, 0.4);
  for (int i = 0; i < 3; ++i) EXPECT_GE(r.lift_offs[static_cast<std::size_t>(i)], 1) << "leg " << i;
}

// The tripod under a command that changes every 1.5 s (forward 0-1 m/s,
// sideways 0.3 m/s, turning 0.5 rad/s), walk's defaults: these seeds fell
// with a minimum swing of two tree steps (0.2 s: at 4.9 s fed the truth, at
// 3.9 s fed the estimate), since every swing of the tripod tips its body.
// With the derived one tree step (RobotModel::swing_support_margin() over
// 1 % of the gait length), none of 300 fell (docs/history.md, 2026-12-21).
// That they still fall with 0.2 s is not checked here (it doubles the
// cost): re-check it if the planner or the controller changes (walk ...
// --min-swing 0.2).
TEST(ClosedLoop, TheTripodFollowsAChangingCommand) {
  const auto robot = load("tripod.ini");
  ASSERT_NEAR(robot.gait_timing().min_swing, robot.gait_timing().tree_step, 1e-12);
  struct Case {
    std::uint64_t seed;
    sim::RunSettings::State state;
  };
  for (const Case c : {Case{66, sim::RunSettings::State::truth}, Case{1, sim::RunSettings::State::estimated}}) {
    sim::RunSettings run = walk_run("mcts", 0.5, 6.0);  // walk's first command
    run.command_changes = {
        .every = 1.5, .vx_min = 0.0, .vx_max = 1.0, .vy_max = 0.3, .yaw_rate_max = 0.5, .seed = c.seed};
    run.gait.planner.search.seed = c.seed;
    run.state = c.state;
    run.sensors.seed = c.seed;
    const auto r = sim::run(robot, run);
    EXPECT_FALSE(r.fell) << "seed " << c.seed << ": " << r.fall_reason;
    EXPECT_GT(r.distance, 1.0) << "seed " << c.seed;
  }
}

// A run's log as columns by name (every cell a number; empty ones NaN).
std::map<std::string, std::vector<double>> read_log(const std::string& path) {
  std::ifstream in(path);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream h(line); std::getline(h, cell, ',');) names.push_back(cell);
  std::map<std::string, std::vector<double>> log;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    for (const auto& name : names) {
      std::getline(row, cell, ',');
      log[name].push_back(cell.empty() || cell[0] == '"' ? std::nan("") : std::stod(cell));
    }
  }
  return log;
}

// The controller's surprise detector (ControllerSettings::surprise_detector):
// what the MPC's solutions did not predict. A push is a surprise of about
// its impulse over the mass, in its direction; walking's own velocity swing
// is not, even on the tripod, whose swing passes the command rule's
// deadband (the rule the detector replaces, which flags it).
TEST(ClosedLoop, TheSurpriseDetectorTellsAPushFromTheStride) {
  const std::string dir = ::testing::TempDir();
  {
    const auto robot = load("quadruped.ini");
    sim::RunSettings run = walk_run("trot", 0.5, 2.2);
    run.sim.pushes.push_back({1.5, 0.2, Vec3(0, 80, 0)});  // 16 N s: 0.84 m/s on 19 kg
    run.log_path = dir + "surprise_push.csv";
    const auto r = sim::run(robot, run);
    ASSERT_FALSE(r.fell) << r.fall_reason;
    auto log = read_log(run.log_path);
    const auto& t = log["t"];
    ASSERT_FALSE(t.empty());
    double before = 0, after_y = 0, after_x = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double sx = log["surprise_x"][i], sy = log["surprise_y"][i];
      if (t[i] > 0.5 && t[i] < 1.5) before = std::max(before, std::hypot(sx, sy));
      if (std::abs(t[i] - 1.74) < 5e-4) {
        after_x = sx;
        after_y = sy;
      }
    }
    EXPECT_EQ(before, 0.0) << "trotting, before the push";
    const double impulse = 16.0 / robot.mass;
    EXPECT_GT(after_y, 0.4 * impulse);
    EXPECT_LT(after_y, impulse);
    EXPECT_LT(std::abs(after_x), 0.15);
  }
  // The tripod's swing: with the paper's velocity weights (1e2, 1e1, 1e1;
  // the default is 1e3 both ways, whose tracking keeps it inside the
  // command rule's deadband) its velocity leaves the command by more than
  // the deadband, which the command rule flags and the detector does not.
  const auto robot = load("tripod.ini");
  double flagged[2] = {0, 0};
  for (int rule = 0; rule < 2; ++rule) {
    sim::RunSettings run = mcts_run(0.5, 3.0);
    run.controller.mpc.problem.weights.velocity = run.gait.planner.mpc.weights.velocity = Vec3(1e2, 1e1, 1e1);
    run.controller.surprise_detector = rule ? legged::ControllerSettings::SurpriseDetector::command
                                            : legged::ControllerSettings::SurpriseDetector::prediction;
    run.log_path = dir + "surprise_tripod.csv";
    const auto r = sim::run(robot, run);
    ASSERT_FALSE(r.fell) << r.fall_reason;
    auto log = read_log(run.log_path);
    for (std::size_t i = 0; i < log["t"].size(); ++i)
      if (log["t"][i] > 1.0)
        flagged[rule] = std::max(flagged[rule], std::hypot(log["surprise_x"][i], log["surprise_y"][i]));
  }
  EXPECT_EQ(flagged[0], 0.0) << "the detector: walking is no surprise";
  EXPECT_GT(flagged[1], 0.0) << "the command rule flags the tripod's swing";
}

TEST_P(Engine, TrotRecoversFromASidewaysPush) {
  const auto robot = load("quadruped.ini");
  sim::RunSettings run = walk_run("trot", 0.5, 4.0);
  run.sim.pushes.push_back({1.5, 0.1, Vec3(0, 80, 0)});  // 8 N s sideways
  const auto r = run_on(robot, run);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  // Recovered: back at the commanded speed over the run's settled part.
  EXPECT_NEAR(r.mean_forward_speed, 0.5, 0.15);
}

// Station keeping: a robot trotting in place is pushed 0.2 m/s sideways
// (12 N s); with hold_gain it walks back to where it stood, without it it
// stays where the push left it.
TEST(ClosedLoop, StationKeepingWalksBackAfterAPush) {
  const auto robot = load("quadruped.ini");
  double drift[2] = {0, 0};
  for (int on = 0; on < 2; ++on) {
    sim::RunSettings run = walk_run("trot", 0.0, 5.0);
    run.controller.hold_gain = on ? 2.0 : 0.0;
    run.sim.pushes.push_back({1.0, 0.2, Vec3(0, 60, 0)});
    const auto r = sim::run(robot, run);
    ASSERT_FALSE(r.fell) << r.fall_reason;
    drift[on] = r.distance;
  }
  EXPECT_GT(drift[0], 0.1) << "the push moved the robot";
  EXPECT_LT(drift[1], 0.5 * drift[0]) << drift[1] << " vs " << drift[0];
  EXPECT_LT(drift[1], 0.06);
}

// A gait source of the user's own, written here and not in the library: a
// crawl that lifts one leg at a time, chosen from the state it is asked
// about (the stance foot furthest behind its hip), each swing 0.2 s, then
// 0.04 s on all feet. The controller asks it every 0.1 s; a swing in
// progress goes on (the request's contact clock says which).
class Crawl final : public legged::GaitSource {
 public:
  Crawl(const RobotModel& robot, int& questions) : robot_(robot), questions_(questions) {}
  double period() const override { return 0.1; }
  double horizon() const override { return 0.6; }
  legged::GaitOutcome plan(const legged::GaitRequest& rq, legged::ContactSchedule& out) override {
    ++questions_;
    const int n = robot_.leg_count();
    out.dt = 0.02;
    out.modes.assign(30, legged::ContactMode::all_stance(n));
    int leg = -1;
    double left = 0;  // s of swing still to go
    for (int i = 0; i < n; ++i)
      if (!rq.clock.mode.stance(i)) {
        leg = i;
        left = 0.2 - rq.clock.air_time[static_cast<std::size_t>(i)];
      }
    std::size_t k = 0;
    if (leg >= 0) {  // finish the swing in progress, then the double support
      for (; k < out.modes.size() && (static_cast<double>(k) + 0.5) * out.dt < left; ++k)
        out.modes[k] = out.modes[k].with(leg, false);
      k += 2;
    }
    // Then the stance foot furthest behind its hip, along the heading.
    const Vec3 heading = rq.state.rotation.col(0);
    double worst = 1e300;
    int next = 0;
    for (int i = 0; i < n; ++i) {
      if (i == leg) continue;
      const Vec3 hip = rq.state.position + rq.state.rotation * robot_.legs[static_cast<std::size_t>(i)].hip;
      const double ahead = (rq.state.feet.col(i) - hip).dot(heading);
      if (ahead < worst) {
        worst = ahead;
        next = i;
      }
    }
    for (std::size_t j = 0; j < 10 && k + j < out.modes.size(); ++j)
      out.modes[k + j] = out.modes[k + j].with(next, false);
    legged::GaitOutcome o;
    o.ok = true;
    return o;
  }

 private:
  RobotModel robot_;
  int& questions_;  // the test reads it after the controller (which owns the source) is gone
};

TEST(ClosedLoop, AUserDefinedGaitSourceWalks) {
  const auto robot = load("quadruped.ini");
  sim::RunSettings run = walk_run("unused", 0.3, 3.0);
  int questions = 0;
  run.gait.custom = [&](const RobotModel& r, const legged::MpcSettings&) {
    return std::make_unique<Crawl>(r, questions);
  };
  const auto r = sim::run(robot, run);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(questions, 30);  // every 0.1 s for 3 s
  EXPECT_GT(r.distance, 0.4);
  for (int i = 0; i < 4; ++i) EXPECT_GE(r.lift_offs[static_cast<std::size_t>(i)], 2) << "leg " << i;
  // What it executed is what the source said: never two legs in the air.
  for (const auto& m : r.modes) EXPECT_GE(m.stance_count(), 3) << m;
}

// The design card's solver end to end: the control MPC and the planner's
// rollouts both on Ceres (a cut planner budget: a Ceres rollout is ~20x
// the QP's), 3 s at 1 m/s; and a trot with the Ceres control MPC.
TEST(ClosedLoop, WalksOnTheCeresBackend) {
  const auto robot = load("quadruped.ini");
  sim::RunSettings run = mcts_run(1.0, 3.0);
  run.controller.mpc.solver = legged::CeresSettings{};
  run.gait.planner.mpc_solver = legged::CeresSettings{};
  run.gait.planner.budget.max_iterations = 20;
  const auto r = sim::run(robot, run);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.mpc_failures, 0u);
  EXPECT_EQ(r.plan_times.size(), 29u);  // lockstep: the last plan takes effect after the run
  EXPECT_NEAR(r.mean_forward_speed, 1.0, 0.15);
  sim::RunSettings trot = walk_run("trot", 0.5, 3.0);
  trot.controller.mpc.solver = legged::CeresSettings{};
  const auto t = sim::run(robot, trot);
  ASSERT_FALSE(t.fell) << t.fall_reason;
  EXPECT_NEAR(t.mean_forward_speed, 0.5, 0.1);
}

TEST(ClosedLoop, BadControllerSettingsNameTheSetting) {
  const auto robot = load("quadruped.ini");
  // The field a SettingsError names.
  auto field = [&](const legged::ControllerSettings& s, const legged::PlannerSettings& p) {
    try {
      legged::Controller c(robot, s, std::make_unique<legged::MctsGaitSource>(robot, p));
    } catch (const legged::SettingsError& e) {
      return e.field();
    }
    return std::string("no exception");
  };
  legged::PlannerSettings p;
  p.dt = 0.03;  // not a multiple of the MPC's 0.02 s
  EXPECT_EQ(field({}, p), "GaitSource::period");
  p = {};
  p.horizon = 3;  // 0.3 s: not one period (0.1 s) beyond the MPC's 0.4 s
  EXPECT_EQ(field({}, p), "GaitSource::horizon");
  legged::ControllerSettings s;
  s.max_acceleration = 0;
  EXPECT_EQ(field(s, {}), "ControllerSettings::max_acceleration");
  s = {};
  s.reference.raibert_gain = std::nan("");
  EXPECT_EQ(field(s, {}), "ReferenceSettings::raibert_gain");
  EXPECT_THROW(legged::Controller(robot, {}, nullptr), legged::SettingsError);
  legged::GaitChoice gallop;
  gallop.name = "gallop";
  try {
    legged::make_gait_source(robot, gallop, legged::MpcSettings::control());
    ADD_FAILURE() << "an unknown gait was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gallop"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("trot"), std::string::npos);  // the known ones are listed
  }
}

TEST(ClosedLoop, ANanMeasurementGivesZeroTorquesAndSaysSo) {
  const auto robot = load("quadruped.ini");
  legged::ControllerSettings s;
  s.timing.mode = legged::Timing::instant;
  legged::Controller c(robot, s, legged::fixed_gait_source(legged::FixedGait::named("stand", robot), s));
  legged::Measurement m;
  m.body = legged::standing_state(robot);
  m.body.velocity.x() = std::nan("");
  legged::JointTorques tau;
  tau.fill(Vec3::Ones());
  c.update(m, tau);
  for (const auto& t : tau) EXPECT_EQ(t.norm(), 0.0);
  EXPECT_EQ(c.status().event.kind, legged::FallbackEvent::measurement_not_finite);
  EXPECT_NE(c.status().event.text().find("not finite"), std::string::npos);
}

// A state the MPC cannot solve (a velocity of 1e200 m/s overflows its
// cost): the controller bridges with the last good solution for
// max_mpc_failures solves, then stands in the safe stance, and says so.
TEST(ClosedLoop, FailedMpcSolvesFallBackToTheLastGoodSolutionThenSafeStance) {
  const auto robot = load("quadruped.ini");
  legged::ControllerSettings s;
  s.timing.mode = legged::Timing::instant;  // each tick's solve taken up at once: the fallback's logic, tick by tick
  s.max_mpc_failures = 3;
  legged::Controller c(robot, s, legged::fixed_gait_source(legged::FixedGait::named("trot", robot), s));
  legged::Measurement m;
  m.body = legged::standing_state(robot);
  legged::JointTorques tau;
  c.update(m, tau);
  ASSERT_TRUE(c.mpc_solution().usable());
  std::vector<std::string> events;
  for (int k = 1; k <= 5; ++k) {
    m.time = 0.02 * k;
    m.body.velocity.x() = 1e200;
    c.update(m, tau);
    ASSERT_TRUE(c.status().solved);
    EXPECT_FALSE(c.mpc_solution().usable());
    events.push_back(c.status().event.text());
    for (const auto& t : tau) EXPECT_TRUE(t.allFinite());
  }
  for (int k = 0; k < 3; ++k)
    EXPECT_NE(events[static_cast<std::size_t>(k)].find("last good solution"), std::string::npos)
        << events[static_cast<std::size_t>(k)];
  EXPECT_NE(events[3].find("safe stance"), std::string::npos) << events[3];
  EXPECT_TRUE(c.status().safe_stance);
  EXPECT_EQ(c.status().mode, legged::ContactMode::all_stance(4));
  EXPECT_EQ(c.status().mpc_failures, 5u);
  // In the safe stance with no good solution the balance law holds the
  // body: every foot pushes within its pyramid and limit, and however absurd
  // the state, the forces stay bounded.
  const auto& f = c.status().forces;
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(f(2, i), 0.0);
    EXPECT_LE(f(2, i), robot.max_normal_force);
    EXPECT_LE(f.col(i).head<2>().norm(), robot.friction * f(2, i) + 1e-9);
  }
  EXPECT_GT(f.row(2).sum(), 0.5 * robot.weight());
}

// The balance law (no MPC solution at all: every MPC job throws): the feet
// carry the weight of a body at its height, push harder for one that sags,
// and turn a pitched body back (the front legs push more under a nose
// that dips), while the robot stands in the safe stance.
TEST(ClosedLoop, WithoutAnyMpcSolutionTheBalanceLawHoldsTheBody) {
  const auto robot = load("quadruped.ini");
  legged::ControllerSettings s;
  s.timing.mode = legged::Timing::instant;
  s.max_mpc_failures = 0;
  s.timing.before_mpc = [] { throw std::runtime_error("no MPC today"); };
  auto forces_for = [&](const legged::BodyState& body) {
    legged::Controller c(robot, s, legged::fixed_gait_source(legged::FixedGait::named("stand", robot), s));
    legged::Measurement m;
    m.body = body;
    legged::JointTorques tau{};
    c.update(m, tau);  // the first MPC job throws: safe stance, balancing from here
    EXPECT_TRUE(c.status().safe_stance);
    m.time = 0.001;
    c.update(m, tau);
    return legged::Feet(c.status().forces);
  };
  const legged::BodyState stand = legged::standing_state(robot);
  const legged::Feet level = forces_for(stand);
  EXPECT_NEAR(level.row(2).sum(), robot.weight(), 1e-6 * robot.weight());
  EXPECT_LT(level.topRows(2).norm(), 1e-6);
  legged::BodyState low = stand;
  low.position.z() -= 0.02;
  EXPECT_GT(forces_for(low).row(2).sum(), robot.weight() + 1.0);
  // Nose down: a positive pitch about the body y axis (x forward, z up).
  legged::BodyState pitched = stand;
  pitched.rotation = Eigen::AngleAxisd(0.1, Vec3::UnitY()).toRotationMatrix();
  const legged::Feet p = forces_for(pitched);
  const double front = p(2, 0) + p(2, 1), rear = p(2, 2) + p(2, 3);  // FL FR RL RR
  EXPECT_GT(front, rear + 1.0);
}

// A foot still in the air when its stance begins (a late touchdown) keeps
// reaching for the ground, at rest in the world, instead of pushing the MPC's
// force into the air; once it touches it makes that force. Two controllers
// see the same measurements except the touch flag of that foot.
TEST(ClosedLoop, ALateTouchdownReachesDownInsteadOfPushing) {
  const auto robot = load("quadruped.ini");
  legged::ControllerSettings s;
  s.timing.mode = legged::Timing::instant;
  const auto trot = legged::FixedGait::named("trot", robot);
  legged::Controller on_time(robot, s, legged::fixed_gait_source(trot, s)),
      late(robot, s, legged::fixed_gait_source(trot, s));
  legged::Measurement m;
  m.body = legged::standing_state(robot);
  m.has_contact = true;
  m.contact.fill(true);
  const legged::LegKinematics leg = legged::LegKinematics::of(robot);
  for (int i = 0; i < 4; ++i) {  // joint angles that agree with the feet
    const auto k = static_cast<std::size_t>(i);
    const Vec3 foot_centre = m.body.feet.col(i) + Vec3(0, 0, robot.foot_radius);
    ASSERT_TRUE(leg.inverse(m.body.rotation.transpose() * (foot_centre - m.body.position) - robot.legs[k].hip, m.q[k]));
  }
  legged::JointTorques a{}, b{};
  bool was_swinging = false, checked = false;
  for (int k = 0; k < 1000 && !checked; ++k) {
    m.time = 0.001 * k;
    on_time.update(m, a);
    const bool stance = on_time.status().mode.stance(0);
    if (was_swinging && stance) {
      // Leg 0's stance has just begun. The late foot has not touched.
      legged::Measurement ml = m;
      ml.contact[0] = false;
      late.update(ml, b);
      const Vec3 ground = on_time.status().forces.col(0);
      ASSERT_GT(ground.z(), 10.0);
      const legged::Mat3 jt_inv = leg.jacobian(m.q[0]).transpose().inverse();
      const Vec3 pushed_on_time = jt_inv * a[0],
                 pushed_late = jt_inv * b[0];  // force of the leg on its foot (body frame)
      EXPECT_TRUE(pushed_on_time.isApprox(-(m.body.rotation.transpose() * ground), 1e-9));
      EXPECT_GT((pushed_late - pushed_on_time).norm(), 0.5 * ground.norm());
      EXPECT_LT(pushed_late.z(), 0.0);  // downwards, towards the ground
      // Same MPC force either way; the other legs are untouched.
      EXPECT_TRUE(late.status().forces.isApprox(on_time.status().forces));
      for (std::size_t i = 1; i < 4; ++i) EXPECT_TRUE(a[i].isApprox(b[i])) << i;
      // The next tick it touches: the force is made.
      m.time = 0.001 * (k + 1);
      on_time.update(m, a);
      late.update(m, b);
      EXPECT_TRUE(a[0].isApprox(b[0]));
      checked = true;
    } else {
      late.update(m, b);
    }
    was_swinging = !stance;
  }
  EXPECT_TRUE(checked) << "leg 0 never landed in the first second of the trot";
}

TEST(ClosedLoop, ANonFiniteCommandIsRejected) {
  const auto robot = load("quadruped.ini");
  legged::ControllerSettings s;
  s.timing.mode = legged::Timing::instant;
  legged::Controller c(robot, s, legged::fixed_gait_source(legged::FixedGait::named("stand", robot), s));
  EXPECT_THROW(c.set_command({std::nan(""), 0, 0}), std::invalid_argument);
  EXPECT_THROW(c.set_command({0, 0, INFINITY}), std::invalid_argument);
}

}  // namespace
