// Python bindings of the linear spring–dashpot model (contact/linear_spring_dashpot/): its material
// (keyword constructor over the parameter table, validated as a whole), its pair constants and Ip2.
// The probes normal_force_path and contact_probe (bind_contact.cpp) take its materials too, and a
// Scene takes them in add_material (the model is chosen per material pair, contact/models.hpp).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>
#include <string>

#include "yade_ext/contact/linear_spring_dashpot/physics.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/python/parameter_binding.hpp"

namespace py = pybind11;

namespace yade_ext {
namespace {

using Mat = LinearSpringDashpotMat;
using Phys = LinearSpringDashpotPhys;

double to_real(const py::handle& v, const char* name) {
  return binding::to_real(v, "LinearSpringDashpotMat", name);
}
using binding::spec_doc;

void apply_keywords(Mat& m, const py::dict& kw) {
  for (const auto& item : kw) {
    const std::string key = py::cast<std::string>(item.first);
    const int f = Mat::field_index(key);
    if (f < 0) {
      std::string names;
      for (const auto& s : Mat::specs()) names += std::string(names.empty() ? "" : ", ") + s.name;
      throw py::type_error("LinearSpringDashpotMat got an unexpected keyword argument '" + key +
                           "'; valid: " + names);
    }
    m.values[f] = to_real(item.second, Mat::specs()[f].name);
  }
  m.validate();
}

py::dict material_values(const Mat& m) {
  py::dict d;
  for (int f = 0; f < Mat::kNumFields; ++f) d[Mat::specs()[f].name] = m.values[f];
  return d;
}

std::string material_repr(const Mat& m) {
  std::string s = "LinearSpringDashpotMat(";
  for (int f = 0; f < Mat::kNumFields; ++f) {
    s += std::string(f ? ", " : "") + Mat::specs()[f].name + "=" +
         py::cast<std::string>(py::repr(py::float_(m.values[f])));
  }
  return s + ")";
}

}  // namespace

void bind_linear(py::module_& m) {
  std::string doc =
      "Material of the linear spring-dashpot contact: f_n = k_n delta + gamma_n delta_dot (no adhesion, "
      "no plasticity), with the tangential spring-dashpot-slider, rolling and torsion parts of the "
      "hysteretic law (yade_ext/contact/linear_spring_dashpot/). A material pair of this and a "
      "HystereticAdhesiveMat is refused by Scene.add_material.\n\nParameters (SI):\n";
  for (const auto& s : Mat::specs()) doc += std::string("  ") + s.name + ": " + spec_doc(s) + "\n";

  py::class_<Mat> cls(m, "LinearSpringDashpotMat", doc.c_str());
  cls.def(py::init([](const py::kwargs& kw) {
            Mat mat;
            apply_keywords(mat, kw);
            return mat;
          }),
          "LinearSpringDashpotMat(**parameters): see the class doc for names, units and ranges")
      .def_static(
          "parameters",
          []() {
            py::list l;
            for (const auto& s : Mat::specs()) {
              py::dict d;
              d["name"] = s.name;
              d["symbol"] = s.symbol;
              d["unit"] = s.unit;
              d["default"] = s.default_value;
              d["range"] = s.range.describe();
              d["doc"] = s.doc;
              l.append(d);
            }
            return l;
          },
          "the parameter table: list of dicts with name, symbol, unit, default, range (text), doc")
      .def("values", &material_values, "all parameter values as a dict")
      .def("validate", &Mat::validate, "raise ParameterError if any value is invalid")
      .def("copy", [](const Mat& a) { return a; })
      .def("__copy__", [](const Mat& a) { return a; })
      .def(
          "__deepcopy__", [](const Mat& a, const py::dict&) { return a; }, py::arg("memo"))
      .def("__repr__", &material_repr)
      .def("__eq__",
           [](const Mat& a, const py::object& b) {
             return py::isinstance<Mat>(b) && a.values == py::cast<const Mat&>(b).values;
           })
      .def(py::pickle([](const Mat& a) { return material_values(a); },
                      [](const py::dict& d) {
                        Mat mat;
                        apply_keywords(mat, d);
                        return mat;
                      }));
  cls.attr("__hash__") = py::none();  // mutable, compared by value
  for (int f = 0; f < Mat::kNumFields; ++f) {
    const auto field = static_cast<Mat::Field>(f);
    const std::string fdoc = spec_doc(Mat::specs()[f]);
    cls.def_property(
        Mat::specs()[f].name, [field](const Mat& a) { return a.get(field); },
        [field](Mat& a, const py::object& v) { a.set(field, to_real(v, Mat::specs()[field].name)); },
        fdoc.c_str());
  }

  py::class_<Phys>(m, "LinearSpringDashpotPhys",
                   "Contact constants of one material pair, made by ip2(mat_a, mat_b) "
                   "(Ip2_LinearSpringDashpotMat_LinearSpringDashpotMat_LinearSpringDashpotPhys)")
      .def_readonly("normal_stiffness", &Phys::normal_stiffness, "k_n [N/m]")
      .def_readonly("normal_viscosity", &Phys::normal_viscosity, "gamma_n [kg/s]")
      .def_readonly("tangential_stiffness", &Phys::tangential_stiffness, "kt [N/m]")
      .def_readonly("static_friction", &Phys::static_friction, "mu_s [1]")
      .def_readonly("dynamic_friction", &Phys::dynamic_friction, "mu_d [1]")
      .def_readonly("tangential_viscosity", &Phys::tangential_viscosity, "gamma_t [kg/s]")
      .def_readonly("rolling_stiffness", &Phys::rolling_stiffness, "kr [N/m]")
      .def_readonly("rolling_friction", &Phys::rolling_friction, "mu_r [1]")
      .def_readonly("rolling_viscosity", &Phys::rolling_viscosity, "gamma_r [kg/s]")
      .def_readonly("torsion_stiffness", &Phys::torsion_stiffness, "ko [N/m]")
      .def_readonly("torsion_friction", &Phys::torsion_friction, "mu_o [1]")
      .def_readonly("torsion_viscosity", &Phys::torsion_viscosity, "gamma_o [kg/s]")
      .def_property_readonly(
          "noncontact_adhesion", [](const Phys& p) { return p.noncontact.force_per_radius; }, "c_nc [N/m]")
      .def_property_readonly(
          "noncontact_range", [](const Phys& p) { return p.noncontact.range; }, "s_c [m]")
      .def("__repr__", [](const Phys& p) {
        std::ostringstream o;
        o.precision(12);
        o << "LinearSpringDashpotPhys(k_n=" << p.normal_stiffness << ", gamma_n=" << p.normal_viscosity
          << ", kt=" << p.tangential_stiffness << ", mu_s=" << p.static_friction
          << ", mu_d=" << p.dynamic_friction << ", gamma_t=" << p.tangential_viscosity << ")";
        return o.str();
      });

  m.def("ip2", &ip2_linear_spring_dashpot, py::arg("mat_a"), py::arg("mat_b"),
        "Ip2_LinearSpringDashpotMat_LinearSpringDashpotMat_LinearSpringDashpotPhys: stiffnesses and "
        "viscosities 2ab/(a+b), friction min");
}

}  // namespace yade_ext
