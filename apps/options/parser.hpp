// The command-line mechanism of every program of the tree (apps/, bench/,
// examples/): an option is one entry, its flag, the help, how its value is
// read, the setting it sets and the library fields whose errors are its; a
// program adds the entries it offers (its own value(), flag(), list() bound to
// its variables, or the shared table of options.hpp) and parses:
//
//   options::Parser cli("connect_four", "connect_four: MCTS plays Connect Four");
//   cli.add(options::value("iterations", iterations, "MCTS iterations per move"));
//   if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
//
// --help shows each option's default as the value its setting holds before
// parsing (the library's default, or the program's own where it sets one);
// a bad value exits 2 with a message naming the option; explain() names the
// option a legged::SettingsError's field (or a sim::SimError's) came from.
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

namespace options {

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
bool read_bool(const std::string& text);                                         // true/false, yes/no, on/off, 1/0
std::string text_of(double x);  // the shortest text that reads back as x
std::vector<double> read_numbers(const std::string& text, std::size_t count);
// `text` cut at each `separator`, the items as written (empty ones too: "a,,b" -> a, "", b).
std::vector<std::string> split(const std::string& text, char separator);  // "a:b:c" -> count numbers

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
    else if constexpr (std::is_same_v<T, bool>)
      target = read_bool(text);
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
    else if constexpr (std::is_same_v<T, bool>)
      return std::string(target ? "true" : "false");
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
