#include "legged/gait/gait_choice.hpp"

#include <algorithm>
#include <cmath>

#include "legged/model/settings_error.hpp"

namespace legged {

void GaitChoice::validate() const {
  const auto& known = FixedGait::names();
  if (name != "mcts" && std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list = "mcts";
    for (const auto& g : known) list += ", " + g;
    throw SettingsError("GaitChoice::name", "unknown gait '" + name + "' (known: " + list + ")");
  }
  require(std::isfinite(period) && (period == 0 || (period >= 0.04 && period <= 60)), "GaitChoice::period",
          "must be a number of seconds in [0.04, 60] (two MPC steps at least; 0: the robot's)");
  planner.validate();
}

std::unique_ptr<GaitSource> make_gait_source(const RobotModel& robot, const GaitChoice& choice,
                                             const MpcSettings& mpc) {
  if (choice.custom) return choice.custom(robot, mpc);
  choice.validate();
  // What is "the robot's", on the MPC's grid (the planner's and
  // FixedGait::named's own default grid is the default MPC's).
  if (choice.name == "mcts") return std::make_unique<MctsGaitSource>(robot, choice.planner.for_robot(robot, mpc.dt));
  const double period = choice.period > 0 ? choice.period : robot.gait_timing(mpc.dt).period;
  return make_fixed_gait_source(FixedGait::named(choice.name, robot, period), mpc);
}

std::unique_ptr<GaitSource> make_fixed_gait_source(const FixedGait& gait, const MpcSettings& mpc) {
  return std::make_unique<FixedGaitSource>(gait, mpc.dt,
                                           static_cast<double>(mpc.steps) * mpc.dt + std::max(gait.period, mpc.dt));
}

}  // namespace legged
