#include "options/parser.hpp"

#include <boost/program_options.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <thread>

#include "legged/model/settings_error.hpp"

#include "sim/simulation.hpp"

namespace po = boost::program_options;

namespace options {

double read_number(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const bool blank = text.empty() || std::isspace(static_cast<unsigned char>(text.front()));
  const double x = blank ? 0.0 : std::strtod(begin, &end);
  if (blank || end != begin + text.size() || (errno == ERANGE && std::isinf(x)))
    throw std::invalid_argument("'" + text + "' is not a number");
  return x;
}

long long read_integer(const std::string& text, long long min, long long max) {
  long long x = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (text.empty() || error == std::errc::invalid_argument || end != text.data() + text.size())
    throw std::invalid_argument("'" + text + "' is not a whole number");
  if (error == std::errc::result_out_of_range || x < min || x > max)
    throw std::invalid_argument("'" + text + "' is not a whole number from " + std::to_string(min) + " to " +
                                std::to_string(max));
  return x;
}

unsigned long long read_count(const std::string& text, unsigned long long max) {
  unsigned long long x = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (text.empty() || error == std::errc::invalid_argument || end != text.data() + text.size())
    throw std::invalid_argument("'" + text + "' is not a whole number >= 0");
  if (error == std::errc::result_out_of_range || x > max)
    throw std::invalid_argument("'" + text + "' is more than " + std::to_string(max));
  return x;
}

bool read_bool(const std::string& text) {
  if (text == "true" || text == "yes" || text == "on" || text == "1") return true;
  if (text == "false" || text == "no" || text == "off" || text == "0") return false;
  throw std::invalid_argument("'" + text + "' is not true or false");
}

std::string text_of(double x) {
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, x);
  return error == std::errc() ? std::string(buffer, end) : std::to_string(x);
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, separator);) items.push_back(item);
  return items;
}

std::vector<double> read_numbers(const std::string& text, std::size_t count) {
  std::vector<double> v;
  for (const std::string& part : split(text, ':')) {
    double x = std::nan("");
    try {
      x = read_number(part);
    } catch (const std::invalid_argument&) {
    }
    if (!std::isfinite(x)) throw std::invalid_argument("'" + part + "' is not a number");
    v.push_back(x);
  }
  if (v.size() != count)
    throw std::invalid_argument("expected " + std::to_string(count) + " numbers separated by ':', got '" + text + "'");
  return v;
}

Option flag(std::string name, bool& target, std::string help, std::vector<std::string> fields) {
  return flag(
      std::move(name), [&target] { target = true; }, std::move(help), std::move(fields));
}

Option flag(std::string name, std::function<void()> act, std::string help, std::vector<std::string> fields) {
  Option o;
  o.name = std::move(name);
  o.kind = Option::Kind::flag;
  o.help = std::move(help);
  o.set = [act = std::move(act)](const std::string&) { act(); };
  o.fields = std::move(fields);
  return o;
}

Option list(std::string name, std::function<void(const std::string&)> add, std::string help, bool multitoken,
            std::vector<std::string> fields) {
  Option o;
  o.name = std::move(name);
  o.kind = Option::Kind::list;
  o.multitoken = multitoken;
  o.help = std::move(help);
  o.set = std::move(add);
  o.fields = std::move(fields);
  return o;
}

struct Parser::Impl {
  struct Entry {
    Option option;
    std::vector<std::string> aliases;
  };
  std::string program, usage;
  std::vector<Entry> entries;
  std::vector<std::pair<std::string, int>> positionals;
  po::variables_map vm;
  std::optional<po::options_description> help;  // as parse() found the defaults

  Entry* find(const std::string& name) {
    for (auto& e : entries)
      if (e.option.name == name) return &e;
    return nullptr;
  }
  bool taken(const std::string& name) const {
    if (name == "help") return true;
    for (const auto& e : entries)
      if (e.option.name == name || std::find(e.aliases.begin(), e.aliases.end(), name) != e.aliases.end()) return true;
    return false;
  }
  // Whether `name` (the option's or an alias) was on the command line.
  bool given_as(const Entry& e, const std::string& name) const {
    if (!vm.count(name)) return false;
    if (e.option.kind == Option::Kind::flag) return vm[name].as<bool>();
    return !vm[name].defaulted();
  }
  // --help's options (`visible`) and the aliases (`hidden`), with the defaults the settings hold now.
  void describe(po::options_description& visible, po::options_description& hidden) const {
    visible.add_options()("help,h", "show this help");
    for (const auto& e : entries) {
      const Option& o = e.option;
      std::string help = o.help;
      for (std::size_t i = 0; i < e.aliases.size(); ++i) help += (i ? ", --" : " (also --") + e.aliases[i];
      if (!e.aliases.empty()) help += ")";
      const std::string spec = o.short_name ? o.name + "," + o.short_name : o.name;
      auto semantic = [&o](bool with_default) -> const po::value_semantic* {
        if (o.kind == Option::Kind::flag) return po::bool_switch();
        if (o.kind == Option::Kind::list) {
          auto* v = po::value<std::vector<std::string>>()->composing();
          return o.multitoken ? v->multitoken() : v;
        }
        auto* v = po::value<std::string>();
        if (with_default && o.show)
          if (const auto shown = o.show()) v->default_value(*shown);
        return v;
      };
      visible.add_options()(spec.c_str(), semantic(true), help.c_str());
      for (const auto& a : e.aliases) hidden.add_options()(a.c_str(), semantic(false));
    }
  }
};

Parser::Parser(std::string program, std::string usage) : impl_(std::make_unique<Impl>()) {
  impl_->program = std::move(program);
  impl_->usage = std::move(usage);
}
Parser::~Parser() = default;

void Parser::add(const std::vector<Option>& table, const std::vector<std::string>& names) {
  for (const auto& name : names) {
    const auto it = std::find_if(table.begin(), table.end(), [&](const Option& o) { return o.name == name; });
    if (it == table.end()) throw std::logic_error("options: no option '" + name + "' in the table");
    add(*it);
  }
}

void Parser::add(Option option) {
  if (impl_->taken(option.name)) throw std::logic_error("options: --" + option.name + " twice");
  impl_->entries.push_back({std::move(option), {}});
}

void Parser::alias(const std::string& name, const std::string& old_name) {
  Impl::Entry* e = impl_->find(name);
  if (!e) throw std::logic_error("options: alias of an option not added, --" + name);
  if (impl_->taken(old_name)) throw std::logic_error("options: --" + old_name + " twice");
  e->aliases.push_back(old_name);
}

void Parser::positional(const std::string& name, int count) {
  if (!impl_->find(name)) throw std::logic_error("options: positional of an option not added, --" + name);
  impl_->positionals.emplace_back(name, count);
}

std::optional<int> Parser::parse(int argc, char** argv) {
  Impl& m = *impl_;
  po::options_description& visible = m.help.emplace(m.usage + "\nOptions");
  po::options_description hidden, all;
  m.describe(visible, hidden);
  all.add(visible).add(hidden);
  po::positional_options_description positional;
  for (const auto& [name, count] : m.positionals) positional.add(name.c_str(), count);
  try {
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), m.vm);
    po::notify(m.vm);
  } catch (const std::exception& e) {
    std::cerr << m.program << ": " << e.what() << "\n" << visible << "\n";
    return 2;
  }
  if (m.vm.count("help")) {
    std::cout << visible << "\n";
    return 0;
  }
  try {
    for (const auto& e : m.entries) {
      std::vector<std::string> names{e.option.name};
      names.insert(names.end(), e.aliases.begin(), e.aliases.end());
      std::erase_if(names, [&](const std::string& n) { return !m.given_as(e, n); });
      if (names.empty()) continue;
      if (names.size() > 1) throw OptionError("--" + names[0] + " and --" + names[1] + " are one option: give it once");
      try {
        switch (e.option.kind) {
          case Option::Kind::flag:
            e.option.set("");
            break;
          case Option::Kind::value:
            e.option.set(m.vm[names[0]].as<std::string>());
            break;
          case Option::Kind::list:
            for (const auto& v : m.vm[names[0]].as<std::vector<std::string>>()) e.option.set(v);
            break;
        }
      } catch (const std::exception& error) {
        throw OptionError("--" + e.option.name + ": " + error.what());
      }
    }
  } catch (const std::exception& e) {
    std::cerr << m.program << ": " << e.what() << "\n";
    return 2;
  }
  return std::nullopt;
}

bool Parser::given(const std::string& name) const {
  for (const auto& e : impl_->entries) {
    if (e.option.name != name) continue;
    if (impl_->given_as(e, name)) return true;
    for (const auto& a : e.aliases)
      if (impl_->given_as(e, a)) return true;
  }
  return false;
}

void Parser::print_help(std::ostream& out) const {
  if (impl_->help) {
    out << *impl_->help << "\n";
    return;
  }
  po::options_description visible(impl_->usage + "\nOptions"), hidden;
  impl_->describe(visible, hidden);
  out << visible << "\n";
}

std::string Parser::explain(const std::exception& e) const {
  const std::string what = e.what();
  std::string field;
  if (const auto* s = dynamic_cast<const legged::SettingsError*>(&e))
    field = s->field();
  else if (dynamic_cast<const sim::SimError*>(&e))
    field = what.substr(0, what.find(':'));  // "field: reason"
  if (field.empty()) return what;
  std::string flags;
  for (const auto& entry : impl_->entries)
    if (std::find(entry.option.fields.begin(), entry.option.fields.end(), field) != entry.option.fields.end())
      flags += (flags.empty() ? "--" : "/--") + entry.option.name;
  return flags.empty() ? what : flags + ": " + what;
}

}  // namespace options
