// Built instead of urdf_import.cpp when CMake found no urdfdom: a config
// that names a URDF gets an error that says how to get the importer.
#include "config_keys.hpp"

namespace legged::detail {

void add_urdf_keys_from_xml(Keys& keys, const std::string&, const std::string& path) {
  throw ConfigError(keys.source, "urdf",
                    "cannot import " + path +
                        ": this build of mcts_gait has no URDF support (install urdfdom, "
                        "Debian's liburdfdom-dev, and rebuild)");
}

void add_urdf_keys(Keys& keys, const std::string& path) { add_urdf_keys_from_xml(keys, "", path); }

}  // namespace legged::detail
