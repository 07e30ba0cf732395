// One table of command-line options for walk, experiments and plan_bench.
//
// An option is one entry: its flag, the help, how its value is read, the
// setting it sets and the library fields whose errors are its. The shared
// entries (settings_options) set an options::Settings, the robot and the
// closed loop (sim::RunSettings, the planner's settings in it); a program
// picks the ones it offers, adds its own (value(), flag(), list() bound to
// its own variables) and parses:
//
//   options::Settings s;                       // the library's defaults
//   options::Parser cli("walk", "walk: ...");
//   cli.add(options::settings_options(s), {"robot", "gait", "vx"});
//   cli.add(options::value("out", out, "directory for the log"));
//   if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
//   ... s.run.validate() ...                   // the library checks the values
//   catch (const std::exception& e) { std::cerr << "walk: " << cli.explain(e); }
//
// --help shows each option's default as the value its setting holds before
// parsing (the library's default, or the program's own where it sets one);
// explain() names the option a legged::SettingsError's field (or a
// sim::SimError's) came from.
#pragma once

#include <string>
#include <vector>

#include "options/parser.hpp"
#include "sim/run.hpp"

namespace options {

// examples/config of the source tree (the shipped robots).
std::string config_dir();

// What the shared options set.
struct Settings {
  std::string robot = config_dir() + "/quadruped.ini";  // --robot
  sim::RunSettings run;                                 // the closed loop; run.gait.planner: the planner's settings
};

// The shared options, bound to `s`, in the order they are applied (an
// option that completes another comes after it: --slippery-friction after
// --slippery). Each sets part of `s` and nothing else:
//   robot; gait gait-period; vx vy yaw-rate duration measure-from; engine push treadmill-left
//   treadmill-right slippery slippery-friction; sim-mass-scale
//   sim-inertia-scale sim-com-offset sim-link-mass-scale sim-joint-damping
//   sim-joint-friction sim-motor-max-speed; seed plan-iterations
//   plan-rollouts plan-expansion-batch plan-rollouts-per-expansion
//   plan-stable plan-horizon plan-dt min-swing plan-mpc-solver plan-deadline
//   threads contact-cost min-stance-legs max-reach no-tree-reuse
//   reuse-max-error no-cache paper; timing mpc-latency plan-latency
//   measured-latency mpc-solver friction-fraction mpc-velocity-weight hold-gain raibert-gain
//   recovery-time surprise surprise-threshold touchdown-depth swing-reach;
//   output swing-kp swing-kd swing-joint-kp swing-joint-kd stance-joint-kd; state sensors
//   noise-scale sensor-seed imu-rate imu-delay joint-delay no-contact-sensors.
std::vector<Option> settings_options(Settings& s);

// --timing's name of a timing mode: lockstep, instant or wall (Timing::threaded).
const char* timing_name(legged::Timing t);

}  // namespace options
