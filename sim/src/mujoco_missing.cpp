// The MuJoCo engine in a build that did not find MuJoCo: asking for it is
// an error that says what to install.
#include "physics.hpp"

namespace sim {

bool engine_available(Engine e) { return e == Engine::ode; }

namespace detail {

std::unique_ptr<Physics> make_mujoco(const legged::RobotModel&, const SimSettings&, const legged::JointMap&, double,
                                     double, double) {
  throw SimError(
      "engine: mujoco is not in this build (apt-get install libmujoco-dev libqhull-dev, then configure "
      "again)");
}

legged::RobotModel robot_from_mjcf(const std::string& mjcf_path, const std::string&, const std::string& source) {
  throw SimError(
      "mjcf: " + source + " names the MJCF model " + mjcf_path +
      ", and this build has no MuJoCo to read it (apt-get install libmujoco-dev libqhull-dev, then configure "
      "again)");
}

}  // namespace detail
}  // namespace sim
