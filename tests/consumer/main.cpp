// Consumer of an installed mcts_gait: a three-step counting puzzle whose
// optimum is known (always take the action worth least), searched with the
// default policies. Exits non-zero when the search misses it.
#include <cstdio>
#include <vector>

#include <legged/model/contact.hpp>
#include <legged/model/robot_model.hpp>
#include <mcts/mcts.hpp>

struct Countdown {
  struct State {
    int depth;
    double cost;
  };
  using Action = int;
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.depth < 3) out.insert(out.end(), {1, 2, 3});
  }
  State apply(const State& s, const Action& a) const { return {s.depth + 1, s.cost + a}; }
  double rollout(const State& s, mcts::Rng& rng) const {
    double c = s.cost;
    for (int d = s.depth; d < 3; ++d) c += 1.0 + static_cast<double>(rng.uniform_index(3));
    return c;
  }
};
static_assert(mcts::Domain<Countdown>);

int main() {
  mcts::Search<Countdown> search(Countdown{},
                                 mcts::Options{.exploration = 1.0, .rollouts_per_node = 4, .seed = 3, .threads = 1});
  const auto r = search.run(Countdown::State{0, 0.0}, mcts::Budget{.max_iterations = 200, .stop_at_full_depth = false});
  std::printf("consumer: path");
  for (int a : r.actions) std::printf(" %d", a);
  std::printf("  cost %.3f  iterations %llu\n", r.cost, static_cast<unsigned long long>(r.iterations));
  const bool ok = r.actions == std::vector<int>{1, 1, 1} && r.cost == 3.0;
  std::printf("consumer: %s\n", ok ? "optimum found" : "MISSED the optimum");

  // mcts_gait::legged: a robot from config text, and the minimum-swing rule.
  const auto robot = legged::RobotModel::from_string(
      "[body]\nmass = 10\ninertia = 0.1 0.2 0.2\nsize = 0.4 0.2 0.1\nnominal_height = 0.3\n"
      "[legs]\ncount = 2\nupper_length = 0.2\nlower_length = 0.2\nfriction = 0.6\nmax_normal_force = 200\n"
      "max_joint_torque = 20 20 20\n[leg0]\nhip = 0 0.1 0\n[leg1]\nhip = 0 -0.1 0\n",
      "consumer.ini");
  std::vector<legged::ContactMode> modes;
  legged::MinSwingRule{0.2}.feasible(legged::SwingClock::standing(robot.leg_count()), modes);
  const bool legged_ok = robot.leg_count() == 2 && modes.size() == 4;
  std::printf("consumer: biped with %d legs, %zu modes from standing: %s\n", robot.leg_count(), modes.size(),
              legged_ok ? "ok" : "WRONG");
  return ok && legged_ok ? 0 : 1;
}
