// Command-line parsing shared by the example executables: --help, and a
// clear error (exit code 2) for a bad option.
#pragma once

#include <boost/program_options.hpp>
#include <iostream>
#include <optional>

namespace examples {

// Parses argv into vm. Returns the exit code to return at once (0 after
// --help, 2 after an error), or nothing to go on.
inline std::optional<int> parse_command_line(int argc, char** argv,
                                             const boost::program_options::options_description& desc,
                                             const char* program, boost::program_options::variables_map& vm) {
  namespace po = boost::program_options;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n" << desc << "\n";
    return 2;
  }
  if (vm.count("help")) {
    std::cout << desc << "\n";
    return 0;
  }
  return std::nullopt;
}

}  // namespace examples
