// The compiled part of the Python package, mcts_gait._core: the library's
// errors as Python exceptions, then the binding files' parts.
#include <mcts/version.hpp>

#include "common.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/settings_error.hpp"
#include "sim/simulation.hpp"

namespace mcts_gait_python {
namespace {

// The exception types live as the module's attributes (which keep them);
// the translator only borrows them.
py::handle settings_error_type, config_error_type, sim_error_type;

// An exception of `type` with `message`, its attributes set, raised in Python.
void raise(py::handle type, const char* message, const std::vector<std::pair<const char*, std::string>>& attributes) {
  py::object error = py::reinterpret_borrow<py::object>(type)(message);
  for (const auto& [name, value] : attributes) error.attr(name) = value;
  PyErr_SetObject(type.ptr(), error.ptr());
}

}  // namespace
}  // namespace mcts_gait_python

PYBIND11_MODULE(_core, m) {
  using namespace mcts_gait_python;
  m.doc() = "mcts_gait's compiled core (import mcts_gait, not this)";
  m.attr("__version__") = std::to_string(MCTS_GAIT_VERSION_MAJOR) + "." + std::to_string(MCTS_GAIT_VERSION_MINOR) +
                          "." + std::to_string(MCTS_GAIT_VERSION_PATCH);

  // Subclasses of ValueError: a bad value the caller gave. Each carries what
  // names the culprit, as the C++ exception does.
  settings_error_type = py::exception<legged::SettingsError>(m, "SettingsError", PyExc_ValueError);
  m.attr("SettingsError").attr("__doc__") =
      "A setting the library cannot use. `field` names it (\"PlannerSettings::horizon\"); str() adds the reason.";
  config_error_type = py::exception<legged::ConfigError>(m, "ConfigError", PyExc_ValueError);
  m.attr("ConfigError").attr("__doc__") =
      "A robot config (INI, URDF, MJCF) that does not parse or validate. `key` names the key, `reason` says why.";
  sim_error_type = py::exception<sim::SimError>(m, "SimError", PyExc_ValueError);
  m.attr("SimError").attr("__doc__") = "Simulator settings it cannot run with (the message names the field).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const legged::SettingsError& e) {
      raise(settings_error_type, e.what(), {{"field", e.field()}});
    } catch (const legged::ConfigError& e) {
      raise(config_error_type, e.what(), {{"key", e.key()}, {"reason", e.reason()}});
    } catch (const sim::SimError& e) {
      raise(sim_error_type, e.what(), {});
    }
  });

  bind_model(m);
  bind_settings(m);
  bind_run(m);
  bind_sensors(m);
  bind_control(m);
  bind_planning(m);
  bind_search(m);
}
