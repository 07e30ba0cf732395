// What the physics engine costs: the quadruped trotting at 0.5 m/s (the
// trot's MPC and torque law, lockstep), each iteration one simulated second
// (1000 steps of 1 ms); only Simulation::step is timed (manual time), so the
// figure is the engine's cost per simulated second on one core, ODE's and
// MuJoCo's side by side. Counters: contacts are what the engine resolves,
// so the feet in contact per step (mean) says both engines saw the same walk.
#include <benchmark/benchmark.h>

#include <chrono>

#include "legged/control/controller.hpp"
#include "sim/simulation.hpp"

#ifndef MCTS_GAIT_CONFIG_DIR
#error "MCTS_GAIT_CONFIG_DIR must name examples/config"
#endif

namespace {

void engine_step(benchmark::State& state, sim::Engine engine) {
  if (!sim::engine_available(engine)) {
    state.SkipWithError("this build does not have the engine");
    return;
  }
  const auto robot = legged::RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  sim::SimSettings settings;
  settings.engine = engine;
  sim::Simulation s(robot, settings);
  legged::ControllerSettings cs;
  cs.timing.mode = legged::Timing::lockstep;
  legged::Controller c(robot, cs, legged::fixed_gait_source(legged::FixedGait::named("trot", robot), cs));
  c.set_command({0.5, 0.0, 0.0});
  legged::JointTorques tau = legged::Measurement::zero_vectors();
  double contacts = 0, steps = 0;
  for (auto _ : state) {
    double busy = 0;
    for (int k = 0; k < 1000; ++k) {
      const legged::Measurement m = s.measure();
      for (int i = 0; i < robot.leg_count(); ++i) contacts += m.contact[static_cast<std::size_t>(i)] ? 1 : 0;
      c.update(m, tau);
      s.set_torques(tau);
      const auto t0 = std::chrono::steady_clock::now();
      s.step();
      busy += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    steps += 1000;
    state.SetIterationTime(busy);
    if (s.fallen()) {
      state.SkipWithError(("the robot fell: " + s.fall_reason()).c_str());
      return;
    }
  }
  state.counters["feet_in_contact"] = contacts / steps;
}

}  // namespace

// One simulated second an iteration: the time reported is per simulated second.
BENCHMARK_CAPTURE(engine_step, ode, sim::Engine::ode)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(10);
BENCHMARK_CAPTURE(engine_step, mujoco, sim::Engine::mujoco)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);

BENCHMARK_MAIN();
