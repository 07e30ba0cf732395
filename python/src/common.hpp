// What the binding files share: the settings structs as Python classes
// whose fields are attributes and whose constructor takes them as keywords.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace mcts_gait_python {

namespace py = pybind11;

// A C++ struct as a Python class: field() binds a member as a read-write
// attribute and records its name; finish() adds
//   T(**fields)  every field at the library's default unless given (an
//                unknown keyword is a TypeError naming it and the fields),
//   repr(),      T(field=value, ...), and
//   fields       the field names, in order (a class attribute),
// and copy.copy / copy.deepcopy (a C++ copy).
template <class T>
class Struct {
 public:
  Struct(py::handle scope, const char* name, const char* doc)
      : cls_(scope, name, doc), name_(name), fields_(std::make_shared<std::vector<std::string>>()) {}

  // An Eigen member reads as a writable numpy view on the C++ value
  // (s.force[2] = 10 changes s); assigning a whole array of its shape works too.
  template <class M>
  Struct& field(const char* name, M T::*member, const char* doc) {
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<M>, M>) {
      cls_.def_property(name,
                        py::cpp_function([member](T& self) -> M& { return self.*member; },
                                         py::return_value_policy::reference_internal),
                        py::cpp_function([member](T& self, const M& value) { self.*member = value; }), doc);
    } else {
      cls_.def_readwrite(name, member, doc);
    }
    fields_->emplace_back(name);
    return *this;
  }
  // A field read and written through functions (a unit conversion, a variant).
  template <class Get, class Set>
  Struct& property(const char* name, Get&& get, Set&& set, const char* doc) {
    cls_.def_property(name, std::forward<Get>(get), std::forward<Set>(set), doc);
    fields_->emplace_back(name);
    return *this;
  }
  py::class_<T>& cls() { return cls_; }

  py::class_<T>& finish() {
    auto fields = fields_;
    const std::string name = name_;
    std::string doc = "Every field at the library's default unless given as a keyword: " + name + "(" +
                      join(*fields, "=..., ") + (fields->empty() ? "" : "=...") + ").";
    cls_.def(py::init([fields, name](const py::kwargs& kw) {
               T value{};
               py::object view = py::cast(&value, py::return_value_policy::reference);
               for (const auto& item : kw) {
                 const std::string key = py::str(item.first);
                 if (std::find(fields->begin(), fields->end(), key) == fields->end())
                   throw py::type_error(name + "(): no field '" + key + "' (its fields: " + join(*fields, ", ") + ")");
                 view.attr(item.first) = item.second;
               }
               return value;
             }),
             doc.c_str());
    cls_.def("__repr__", [fields, name](const py::object& self) {
      std::string s = name + "(";
      for (std::size_t i = 0; i < fields->size(); ++i) {
        if (i > 0) s += ", ";
        s += (*fields)[i] + "=" + std::string(py::repr(self.attr((*fields)[i].c_str())));
      }
      return s + ")";
    });
    cls_.def("__copy__", [](const T& self) { return T(self); });
    cls_.def(
        "__deepcopy__", [](const T& self, const py::dict&) { return T(self); }, py::arg("memo"));
    py::tuple names(fields->size());
    for (std::size_t i = 0; i < fields->size(); ++i) names[i] = py::str((*fields)[i]);
    cls_.attr("fields") = names;
    return cls_;
  }

 private:
  static std::string join(const std::vector<std::string>& v, const char* sep) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) s += (i > 0 ? sep : "") + v[i];
    return s;
  }

  py::class_<T> cls_;
  std::string name_;
  std::shared_ptr<std::vector<std::string>> fields_;
};

// One call at a time per object. A call that releases the GIL marks its
// object busy for its length; another call on the same object meanwhile
// (from another Python thread, or from a Python callback of the call
// itself) is a RuntimeError saying so, not a data race.
class BusyGuard {
 public:
  BusyGuard(std::atomic<bool>& flag, const char* what) : flag_(flag) {
    if (flag_.exchange(true))
      throw std::runtime_error(std::string(what) + ": in use by another call (one call at a time per object)");
  }
  ~BusyGuard() { flag_.store(false); }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  std::atomic<bool>& flag_;
};

// The first of `methods` that `object` lacks (nullptr: it has them all):
// what a Python gait source, estimator or search domain is checked for.
inline const char* missing_method(const py::handle& object, std::initializer_list<const char*> methods) {
  for (const char* method : methods)
    if (!py::hasattr(object, method)) return method;
  return nullptr;
}

// Per-leg flags (contacts, trust) as a Python list of bools (a copy), and
// back from one of at most max_legs entries (the rest false); ValueError
// naming `what` for more.
template <std::size_t N>
std::vector<bool> bools_of(const std::array<bool, N>& flags) {
  return std::vector<bool>(flags.begin(), flags.end());
}
template <std::size_t N>
void set_bools(std::array<bool, N>& flags, const std::vector<bool>& v, const char* what) {
  if (v.size() > N) throw py::value_error(std::string(what) + ": at most " + std::to_string(N) + " legs");
  flags.fill(false);
  for (std::size_t i = 0; i < v.size(); ++i) flags[i] = v[i];
}

// The binding files, each adding its part to the module.
void bind_model(py::module_& m);
void bind_settings(py::module_& m);
void bind_run(py::module_& m);
void bind_control(py::module_& m);
void bind_sensors(py::module_& m);
void bind_planning(py::module_& m);
void bind_search(py::module_& m);

}  // namespace mcts_gait_python
