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

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "sim/run.hpp"

namespace options {

// examples/config of the source tree (the shipped robots).
std::string config_dir();

// What the shared options set.
struct Settings {
  std::string robot = config_dir() + "/quadruped.ini";  // --robot
  sim::RunSettings run;                                 // the closed loop; run.gait.planner: the planner's settings
};

// A bad option value (the message names the option).
class OptionError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Option {
  enum class Kind {
    value,  // --name VALUE, once
    list,   // --name VALUE, each value added (repeatable; multitoken: --name A B C)
    flag,   // --name, no value
  };
  std::string name;     // the flag without its "--"
  char short_name = 0;  // -x, or none
  Kind kind = Kind::value;
  bool multitoken = false;
  std::string help;
  // Reads one value (a flag: "") into the setting; throws std::invalid_argument
  // with the reason (the parser names the option).
  std::function<void(const std::string&)> set;
  // The value the setting holds, as --help shows it for the default (none: no default shown).
  std::function<std::optional<std::string>()> show;
  // The legged::SettingsError::field()s (and sim::SimError fields) of the
  // settings this option sets: an error of the library about one of them is
  // reported as this option's.
  std::vector<std::string> fields;
};

// Reading and writing values (the messages give the reason, not the option).
double read_number(const std::string& text);                                     // a number (nan, inf too)
long long read_integer(const std::string& text, long long min, long long max);   // a whole number in [min, max]
unsigned long long read_count(const std::string& text, unsigned long long max);  // a whole number in [0, max]
std::string text_of(double x);                                                 // the shortest text that reads back as x
std::vector<double> read_numbers(const std::string& text, std::size_t count);  // "a:b:c" -> count numbers

// An option that reads its value into `target` (a number, a whole number or
// a string) and shows what `target` holds as its default.
template <class T>
Option value(std::string name, T& target, std::string help, std::vector<std::string> fields = {}) {
  Option o;
  o.name = std::move(name);
  o.help = std::move(help);
  o.fields = std::move(fields);
  o.set = [&target](const std::string& text) {
    if constexpr (std::is_same_v<T, std::string>)
      target = text;
    else if constexpr (std::is_floating_point_v<T>)
      target = static_cast<T>(read_number(text));
    else if constexpr (std::is_signed_v<T>)
      target = static_cast<T>(read_integer(text, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
    else
      target = static_cast<T>(read_count(text, std::numeric_limits<T>::max()));
  };
  o.show = [&target]() -> std::optional<std::string> {
    if constexpr (std::is_same_v<T, std::string>)
      return target;
    else if constexpr (std::is_floating_point_v<T>)
      return text_of(target);
    else
      return std::to_string(target);
  };
  return o;
}
// A switch that sets `target` to true.
Option flag(std::string name, bool& target, std::string help, std::vector<std::string> fields = {});
// A switch that does `act`.
Option flag(std::string name, std::function<void()> act, std::string help, std::vector<std::string> fields = {});
// An option given any number of times (or with several values: multitoken),
// `add` called with each value.
Option list(std::string name, std::function<void(const std::string&)> add, std::string help, bool multitoken = false,
            std::vector<std::string> fields = {});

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

// A program's options: --help, the shared ones it picks, its own.
class Parser {
 public:
  // `usage`: the lines --help prints above the options.
  Parser(std::string program, std::string usage);
  ~Parser();
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  // These options of `table`, in this order (a name not in it: std::logic_error).
  void add(const std::vector<Option>& table, const std::vector<std::string>& names);
  void add(Option option);
  // An older spelling of option `name` that this program still accepts
  // (--help lists it with the option).
  void alias(const std::string& name, const std::string& old_name);
  // Bare arguments: the first `count` go to option `name` (-1: all the rest).
  void positional(const std::string& name, int count);

  // Parses argv and sets each option given, in the order the options were
  // added. Returns the exit code to return at once: 0 after --help, 2 after
  // a bad option (said on stderr), or nothing to go on.
  [[nodiscard]] std::optional<int> parse(int argc, char** argv);
  [[nodiscard]] bool given(const std::string& name) const;
  void print_help(std::ostream& out) const;
  // e.what(), prefixed with the options the error is about when it is a
  // legged::SettingsError (or a sim::SimError) about a field one of this
  // program's options sets: "--plan-horizon: PlannerSettings::horizon: ...".
  [[nodiscard]] std::string explain(const std::exception& e) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace options
