// Helpers shared by the bindings of the materials' parameter tables (core/parameter.hpp): a Python
// number to double with a TypeError that names the parameter, and a parameter's docstring.
#pragma once

#include <pybind11/pybind11.h>

#include <sstream>
#include <string>

#include "yade_ext/core/parameter.hpp"

namespace yade_ext::binding {

/// A Python number → double; strings and other objects are a TypeError naming `owner.name`.
inline double to_real(const pybind11::handle& v, const char* owner, const char* name) {
  namespace py = pybind11;
  if (py::isinstance<py::str>(v) ||
      !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v) || py::hasattr(v, "__float__"))) {
    throw py::type_error(std::string(owner) + "." + name + " must be a number, got " +
                         py::cast<std::string>(py::repr(v)));
  }
  return py::cast<double>(py::float_(py::reinterpret_borrow<py::object>(v)));
}

/// "doc [unit]; symbol s; allowed range; default value".
inline std::string spec_doc(const ParameterSpec& s) {
  std::ostringstream o;
  o.precision(12);
  o << s.doc << " [" << s.unit << "]; symbol " << s.symbol << "; allowed " << s.range.describe()
    << "; default " << s.default_value;
  return o.str();
}

}  // namespace yade_ext::binding
