// A text file's whole content, for the tests (empty when it cannot be read).
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace test_files {

inline std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace test_files
