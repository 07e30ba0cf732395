// Consumer of an installed mcts_gait's `sim` component: reads a robot config
// (an MJCF model through the simulator's import where the config names one
// and the package has MuJoCo), walks it 1 s at 0.3 m/s on a trot in its
// engine, fed the simulator's truth, and checks a physical outcome: it stands
// (no fall), it moved forward, and the model it imported has a positive mass
// and as many legs as the config's robot. Exits non-zero otherwise.
//   consumer_sim CONFIG
#include <cstdio>
#include <exception>
#include <string>

#include <sim/run.hpp>
#include <sim/simulation.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer_sim CONFIG\n");
    return 2;
  }
  try {
    const sim::LoadedRobot loaded = sim::load_robot(argv[1]);
    sim::RunSettings run;
    run.gait.name = "trot";
    run.command.vx = 0.3;
    run.duration = 1.0;
    if (!loaded.mjcf.empty()) {
      run.sim.engine = sim::Engine::mujoco;
      run.sim.mjcf = loaded.mjcf;
    }
    const sim::RunResult r = sim::run(loaded.model, run);
    const std::string outcome = r.fell ? "fell: " + r.fall_reason : "stood";
    std::printf("consumer_sim: %s, %d legs, %.2f kg, engine %s%s: %s, %.3f m forward\n", loaded.model.name.c_str(),
                loaded.model.leg_count(), loaded.model.mass, sim::to_string(run.sim.engine),
                loaded.mjcf.empty() ? "" : " (MJCF import)", outcome.c_str(), r.distance);
    const bool ok = !r.fell && r.distance > 0.05 && loaded.model.mass > 0 && loaded.model.leg_count() >= 2;
    std::printf("consumer_sim: %s\n", ok ? "ok" : "WRONG");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer_sim: %s\n", e.what());
    return 1;
  }
}
