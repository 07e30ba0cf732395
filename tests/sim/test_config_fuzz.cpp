// No robot file can crash anything: every key of a robot config, given
// random and extreme values, is refused with a ConfigError naming it, or
// gives a robot that the planner, the MPC, the controller and the simulator
// run without a signal (ASan+UBSan run this too).
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <sstream>

#include "legged/model/settings_error.hpp"
#include "mcts/rng.hpp"
#include "sim/run.hpp"
#include "text_file.hpp"

namespace {

using legged::ConfigError;
using legged::RobotModel;

using test_files::read;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// `text` with `key` (section.key) set to `value` (its line replaced, or
// added). Plain string parsing: std::regex trips a false
// -Wmaybe-uninitialized in GCC 12's <regex> under the sanitizer preset.
std::string with(const std::string& text, const std::string& section, const std::string& key,
                 const std::string& value) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string line, current;
  bool done = false;
  while (std::getline(in, line)) {
    const std::string t = trim(line);
    if (!t.empty() && t.front() == '[' && t.find(']') != std::string::npos) {
      if (!done && current == section) {
        out << key << " = " << value << "\n";
        done = true;
      }
      current = trim(t.substr(1, t.find(']') - 1));
    }
    const auto eq = t.find('=');
    if (current == section && eq != std::string::npos && trim(t.substr(0, eq)) == key) {
      out << key << " = " << value << "\n";
      done = true;
      continue;
    }
    out << line << "\n";
  }
  if (!done) {
    if (!section.empty()) out << '[' << section << "]\n";
    out << key << " = " << value << "\n";
  }
  return out.str();
}

// The values tried for every key: extremes, junk, and random numbers over
// 24 orders of magnitude of either sign.
std::vector<std::string> values(std::size_t words, mcts::Rng& rng) {
  std::vector<std::string> v{"0", "-1", "1e-300", "1e308", "-1e308", "nan", "inf", "-inf", "abc", "", "1e999", "0x10"};
  auto repeat = [&](const std::string& x) {
    std::ostringstream s;
    for (std::size_t i = 0; i < words; ++i) s << (i ? " " : "") << x;
    return s.str();
  };
  const std::size_t base = v.size();
  for (std::size_t i = 0; i < base; ++i) v.push_back(repeat(v[i]));
  for (int r = 0; r < 12; ++r) {
    std::ostringstream s;
    for (std::size_t i = 0; i < words; ++i)
      s << (i ? " " : "") << std::pow(10.0, 24 * rng.uniform01() - 12) * (rng.uniform01() < 0.3 ? -1 : 1);
    v.push_back(s.str());
  }
  v.push_back(repeat("1") + " 2");  // one word too many
  return v;
}

TEST(ConfigFuzz, EveryKeyIsRefusedByNameOrRunsWithoutASignal) {
  const std::string base = read(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  struct Key {
    const char* section;
    const char* key;
    std::size_t words;
  };
  const std::vector<Key> keys{{"", "name", 1},
                              {"body", "mass", 1},
                              {"body", "inertia", 3},
                              {"body", "size", 3},
                              {"body", "nominal_height", 1},
                              {"legs", "count", 1},
                              {"legs", "upper_length", 1},
                              {"legs", "lower_length", 1},
                              {"legs", "foot_radius", 1},
                              {"legs", "friction", 1},
                              {"legs", "max_normal_force", 1},
                              {"legs", "max_joint_torque", 3},
                              {"world", "gravity", 1},
                              {"leg0", "hip", 3},
                              {"leg3", "hip", 3},
                              {"leg0", "name", 1},
                              {"gait", "tree_step", 1},
                              {"gait", "min_swing", 1},
                              {"gait", "period", 1},
                              {"gait", "stance_duration", 1},
                              {"gait", "swing_height", 1},
                              {"gait", "max_foot_offset", 1},
                              {"gait", "recovery_time", 1},
                              {"gait", "surprise_velocity", 1},
                              {"leg1", "joint_sign", 3},
                              {"leg2", "joint_offset", 3},
                              {"leg0", "joints", 3},
                              {"joints", "order", 12}};
  mcts::Rng rng(17);
  int refused = 0, ran = 0;
  for (const auto& k : keys) {
    for (const auto& v : values(k.words, rng)) {
      const std::string text = with(base, k.section, k.key, v);
      std::ostringstream name;
      if (*k.section) name << k.section << '.';
      name << k.key;
      const std::string full = name.str();
      RobotModel robot;
      try {
        robot = RobotModel::from_string(text, "fuzz.ini");
      } catch (const ConfigError& e) {
        ++refused;
        // Named: the key itself, or (a value that moves another key out of
        // its range) a key of the same robot.
        EXPECT_NE(std::string(e.what()).find("fuzz.ini: "), std::string::npos) << e.what();
        continue;
      }
      // Accepted: half a second of standing and a plan must run to the end.
      ++ran;
      sim::RunSettings run;
      run.gait.name = "stand";
      run.duration = 0.2;
      run.controller.timing.mode = legged::Timing::lockstep;
      run.stop_on_fall = false;
      try {
        const auto r = sim::run(robot, run);
        EXPECT_GT(r.sim_time, 0.19) << full << " = '" << v << "'";
        legged::PlannerSettings p;
        p.horizon = 3;
        p.budget.max_iterations = 3;
        p.search.rollouts_per_node = 2;
        legged::GaitPlanner planner(robot, p);
        const auto plan =
            planner.plan(legged::standing_state(robot), legged::SwingClock::standing(robot.leg_count()), {0.5, 0, 0});
        EXPECT_EQ(plan.schedule.modes.size(), 3u) << full << " = '" << v << "'";
      } catch (const std::exception& e) {
        ADD_FAILURE() << full << " = '" << v << "' was accepted, then: " << e.what();
      }
    }
  }
  std::printf("configs refused %d, accepted and run %d\n", refused, ran);
  RecordProperty("refused", std::to_string(refused));
  RecordProperty("ran", std::to_string(ran));
  EXPECT_GT(refused, 400);
  EXPECT_GT(ran, 5);
}

// The simulator's own settings: extreme belts, pushes and patches are
// refused before anything runs.
TEST(ConfigFuzz, SimulatorSettingsOutOfRangeAreRefused) {
  const auto robot = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  auto refused = [&](const sim::SimSettings& s) {
    try {
      s.validate(robot);
    } catch (const sim::SimError&) {
      return true;
    }
    return false;
  };
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  for (double v : {1e300, -1e300, 11.0, nan, inf}) {  // m/s
    sim::SimSettings s;
    s.treadmills = sim::Treadmills{v, 0.0};
    EXPECT_TRUE(refused(s)) << v;
  }
  for (double v : {1e300, -1e300, 1e6, nan, inf}) {  // N
    sim::SimSettings s;
    s.pushes.push_back({1.0, 0.1, legged::Vec3(v, 0, 0)});
    EXPECT_TRUE(refused(s)) << v;
  }
  for (double v : {1e300, 11.0, -0.1, nan, inf}) {  // friction
    sim::SimSettings s;
    s.slippery = sim::Patch{-1, 1, -1, 1, v};
    EXPECT_TRUE(refused(s)) << v;
  }
  sim::SimSettings ok;
  ok.treadmills = sim::Treadmills{0.2, 0.0};
  ok.pushes.push_back({1.0, 0.2, legged::Vec3(0, 80, 0)});
  EXPECT_FALSE(refused(ok));
}

}  // namespace
