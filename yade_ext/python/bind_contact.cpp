// Bindings of the hysteretic adhesive contact law: the material (keyword constructor, properties
// and docs generated from HystereticAdhesiveMat::specs(), validation on set, pickling), the
// per-pair constants made by Ip2, and kernel probes that drive one contact through a prescribed
// history with the very kernel the engine inlines. Thin: no physics here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"
#include "yade_ext/contact/hysteretic_adhesive/material.hpp"
#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"
#include "yade_ext/contact/models.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/python/parameter_binding.hpp"

namespace py = pybind11;

namespace yade_ext {
namespace {

using Mat = HystereticAdhesiveMat;
using Phys = HystereticAdhesivePhys;
using DArr = py::array_t<double, py::array::c_style | py::array::forcecast>;

const char* reference_name(CoulombReference r) {
  return r == CoulombReference::Shifted ? "shifted" : "absolute";
}

/// "shifted" / "absolute" or the enum → CoulombReference; anything else is a ParameterError.
CoulombReference parse_reference(const py::handle& v, const std::string& owner) {
  if (py::isinstance<CoulombReference>(v)) return py::cast<CoulombReference>(v);
  if (py::isinstance<py::str>(v)) {
    const std::string s = py::cast<std::string>(v);
    if (s == "shifted") return CoulombReference::Shifted;
    if (s == "absolute") return CoulombReference::Absolute;
  }
  throw ParameterError(owner + ".coulomb_reference = " + py::cast<std::string>(py::repr(v)) +
                       " is invalid: must be 'shifted' (mu (f_n + kc delta), Luding 2008) or "
                       "'absolute' (mu |f_n|, YADE and MercuryDPM)");
}

double to_real(const py::handle& v, const char* name) {
  return binding::to_real(v, "HystereticAdhesiveMat", name);
}
using binding::spec_doc;

py::dict spec_dict(const ParameterSpec& s) {
  py::dict d;
  d["name"] = s.name;
  d["symbol"] = s.symbol;
  d["unit"] = s.unit;
  d["default"] = s.default_value;
  d["range"] = s.range.describe();
  d["low"] = s.range.lo;
  d["high"] = s.range.hi;
  d["low_open"] = s.range.lo_open;
  d["high_open"] = s.range.hi_open;
  d["doc"] = s.doc;
  return d;
}

/// Sets every keyword on a material, then validates once, so that all violations are reported
/// together. Unknown keywords are a TypeError listing the valid ones.
void apply_keywords(Mat& m, const py::dict& kw) {
  for (const auto& item : kw) {
    const std::string key = py::cast<std::string>(item.first);
    if (key == "coulomb_reference") {
      m.coulomb_reference = parse_reference(item.second, "HystereticAdhesiveMat");
      continue;
    }
    const int f = Mat::field_index(key);
    if (f < 0) {
      std::string names;
      for (const auto& s : Mat::specs()) names += std::string(names.empty() ? "" : ", ") + s.name;
      throw py::type_error("HystereticAdhesiveMat got an unexpected keyword argument '" + key +
                           "'; valid: " + names + ", coulomb_reference");
    }
    m.values[f] = to_real(item.second, Mat::specs()[f].name);
  }
  m.validate();
}

py::dict material_values(const Mat& m) {
  py::dict d;
  for (int f = 0; f < Mat::kNumFields; ++f) d[Mat::specs()[f].name] = m.values[f];
  d["coulomb_reference"] = reference_name(m.coulomb_reference);
  return d;
}

std::string material_repr(const Mat& m) {
  std::string s = "HystereticAdhesiveMat(";
  for (int f = 0; f < Mat::kNumFields; ++f) {
    s += std::string(Mat::specs()[f].name) + "=" + py::cast<std::string>(py::repr(py::float_(m.values[f]))) +
         ", ";
  }
  return s + "coulomb_reference='" + reference_name(m.coulomb_reference) + "')";
}

/// A model's constants from a material (Ip2 of the material with itself) or a Phys, as the engine's
/// model takes them (contact/models.hpp): the probes evaluate the engine's own code.
EngineModel::Phys as_phys(const py::handle& law) {
  if (py::isinstance<Phys>(law)) return py::cast<Phys>(law);
  if (py::isinstance<LinearSpringDashpotPhys>(law)) return py::cast<LinearSpringDashpotPhys>(law);
  if (py::isinstance<Mat>(law) || py::isinstance<LinearSpringDashpotMat>(law)) {
    const EngineModel::Material m = py::cast<EngineModel::Material>(law);
    return EngineModel::ip2(m, m);
  }
  throw py::type_error("expected a HystereticAdhesiveMat, LinearSpringDashpotMat or their Phys, got " +
                       py::cast<std::string>(py::repr(law)));
}

/// One evaluation of the engine's model with its pair constant, as the engine's loop does it.
ContactOutput model_force(const EngineModel::Phys& p, EngineModel::History& h, const ContactGeometry& g,
                          Real dt) {
  return EngineModel::force(p, h, g, dt, EngineModel::pair_constant(p));
}

void check_positive(const char* owner, const char* name, double v, bool allow_inf = false) {
  if (!(v > 0) || (!allow_inf && !std::isfinite(v))) {
    std::ostringstream o;
    o.precision(12);
    o << owner << "." << name << " = " << v << " is invalid: must be > 0"
      << (allow_inf ? " (inf: a wall)" : "");
    throw ParameterError(o.str());
  }
}

std::vector<double> list1(const py::handle& h, const char* owner, const char* name, long n = -1) {
  DArr a = py::cast<DArr>(h);
  if (a.ndim() != 1) throw ParameterError(std::string(owner) + "." + name + " must be one-dimensional");
  if (n >= 0 && a.shape(0) != n) {
    throw ParameterError(std::string(owner) + "." + name + " has " + std::to_string(a.shape(0)) +
                         " entries, expected " + std::to_string(n));
  }
  const auto v = a.unchecked<1>();
  std::vector<double> out(static_cast<size_t>(a.shape(0)));
  for (py::ssize_t q = 0; q < a.shape(0); ++q) {
    if (!std::isfinite(v(q))) {
      throw ParameterError(std::string(owner) + "." + name + "[" + std::to_string(q) + "] is not finite");
    }
    out[q] = v(q);
  }
  return out;
}

std::vector<Vec3> list3(const py::handle& h, const char* owner, const char* name, long n) {
  if (h.is_none()) return std::vector<Vec3>(static_cast<size_t>(n), Vec3::Zero());
  DArr a = py::cast<DArr>(h);
  if (a.ndim() == 1 && a.shape(0) == 3) {  // one vector for every step
    const auto v = a.unchecked<1>();
    return std::vector<Vec3>(static_cast<size_t>(n), Vec3(v(0), v(1), v(2)));
  }
  if (a.ndim() != 2 || a.shape(1) != 3 || a.shape(0) != n) {
    throw ParameterError(std::string(owner) + "." + name + " must have shape (" + std::to_string(n) +
                         ", 3) or (3,)");
  }
  const auto v = a.unchecked<2>();
  std::vector<Vec3> out(static_cast<size_t>(n));
  for (py::ssize_t q = 0; q < n; ++q) {
    out[q] = Vec3(v(q, 0), v(q, 1), v(q, 2));
    if (!out[q].allFinite()) {
      throw ParameterError(std::string(owner) + "." + name + "[" + std::to_string(q) + "] is not finite");
    }
  }
  return out;
}

py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::array_t<double> to_array3(const std::vector<Vec3>& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), py::ssize_t(3)});
  auto w = a.mutable_unchecked<2>();
  for (size_t q = 0; q < v.size(); ++q) {
    for (int c = 0; c < 3; ++c) w(q, c) = v[q][c];
  }
  return a;
}

/// The pull-off force of contacts compressed to max_overlap with contact radius a12 (arrays of one
/// shape, or scalars), from the kernel (hysteretic_pull_off_force); also δ* and the cap (the
/// pull-off force at δmax ≥ δ*).
py::dict pull_off_force(const py::handle& law, const py::array_t<double, py::array::forcecast>& max_overlap,
                        const py::array_t<double, py::array::forcecast>& contact_radius) {
  const EngineModel::Phys any = as_phys(law);
  if (!std::holds_alternative<Phys>(any))
    throw ParameterError(
        "pull_off_force: law must be a HystereticAdhesiveMat or its Phys (the linear model has "
        "no adhesion)");
  const Phys& p = std::get<Phys>(any);
  py::array_t<double> dmax = max_overlap, a12 = contact_radius;
  if (dmax.ndim() != a12.ndim() || !std::equal(dmax.shape(), dmax.shape() + dmax.ndim(), a12.shape()))
    throw ParameterError("pull_off_force: max_overlap and contact_radius must have the same shape");
  const py::ssize_t n = dmax.size();
  const double* d = dmax.data();
  const double* a = a12.data();
  for (py::ssize_t k = 0; k < n; ++k) {
    if (!(d[k] >= 0) || !std::isfinite(d[k]))
      throw ParameterError("pull_off_force: max_overlap[" + std::to_string(k) +
                           "] = " + std::to_string(d[k]) + " is invalid: must be a finite number >= 0 [m]");
    if (!(a[k] > 0) || !std::isfinite(a[k]))
      throw ParameterError("pull_off_force: contact_radius[" + std::to_string(k) +
                           "] = " + std::to_string(a[k]) + " is invalid: must be a finite number > 0 [m]");
  }
  std::vector<py::ssize_t> shape(dmax.shape(), dmax.shape() + dmax.ndim());
  py::array_t<double> force(shape), limit(shape), cap(shape);
  double* f = force.mutable_data();
  double* s = limit.mutable_data();
  double* c = cap.mutable_data();
  const double inf = std::numeric_limits<double>::infinity();
  for (py::ssize_t k = 0; k < n; ++k) {
    f[k] = hysteretic_pull_off_force(p, d[k], a[k]);
    s[k] = plastic_flow_overlap(p, a[k]);
    c[k] = std::isinf(s[k]) ? 0.0 : hysteretic_pull_off_force(p, inf, a[k]);
  }
  py::dict out;
  out["force"] = force;
  out["plastic_limit"] = limit;
  out["cap"] = cap;
  return out;
}

/// Normal-only probe: one contact along e_z driven through δ_k with approach rates δ̇_k. History is
/// erased at δ ≤ 0 (docs/PHYSICS.md §2.2), where f_n = 0. radius_j = inf: a smooth wall (a12 = 2 a_i).
py::tuple normal_force_path(const py::handle& law, const py::handle& overlaps, double radius_i,
                            double radius_j, double dt, const py::handle& approach_velocities) {
  const char* owner = "normal_force_path";
  const EngineModel::Phys p = as_phys(law);
  check_positive(owner, "radius_i", radius_i);
  check_positive(owner, "radius_j", radius_j, /*allow_inf=*/true);
  check_positive(owner, "dt", dt);
  const std::vector<double> d = list1(overlaps, owner, "overlaps");
  const long n = static_cast<long>(d.size());
  const std::vector<double> rate = approach_velocities.is_none()
                                       ? std::vector<double>(d.size(), 0.0)
                                       : list1(approach_velocities, owner, "approach_velocities", n);
  const bool wall = std::isinf(radius_j);
  for (long k = 0; k < n; ++k) {
    if (d[k] >= (wall ? radius_i : std::min(radius_i, radius_j))) {
      throw ParameterError(std::string(owner) + ".overlaps[" + std::to_string(k) +
                           "] = " + std::to_string(d[k]) + " is invalid: must be < the smaller radius");
    }
  }
  std::vector<double> fn(d.size(), 0.0), dmax(d.size(), 0.0);
  {
    py::gil_scoped_release release;
    EngineModel::History h;
    const Real range = EngineModel::interaction_range(p);  // the non-contact part's reach
    for (long k = 0; k < n; ++k) {
      if (d[k] <= 0 && !(-d[k] < range)) {  // apart, out of range: no force, history erased
        h = EngineModel::History{};
        continue;
      }
      // Geometry of i above its partner along n = e_z, field by field so that any δ > 0 is
      // represented exactly (a wall is the limit a_j → ∞ of ig2_sphere_sphere, cf.
      // ig2_wall_sphere).
      ContactGeometry g;
      g.normal = Vec3::UnitZ();
      g.overlap = d[k];
      g.branch_i = radius_i - 0.5 * d[k];
      if (wall) {
        g.contact_radius = 2 * radius_i;
        g.branch_j = 0;
        g.rolling_radius = g.branch_i;
      } else {
        g.contact_radius = 2 * radius_i * radius_j / (radius_i + radius_j);
        g.branch_j = radius_j - 0.5 * d[k];
        g.rolling_radius = g.branch_i * g.branch_j / (g.branch_i + g.branch_j);
      }
      g.relative_velocity = Vec3(0, 0, -rate[k]);  // v_i − v_j = −δ̇ n
      g.contact_point = Vec3(0, 0, -0.5 * d[k]);
      fn[k] = model_force(p, h, g, dt).normal_force;
      dmax[k] = h.max_overlap;
    }
  }
  return py::make_tuple(to_array(fn), to_array(dmax));
}

/// General probe: sphere i and sphere j through prescribed states (positions, velocities, spins per
/// step), with the Ig2 and the kernel of the engine. Returns a dict of arrays, one row per step.
py::dict contact_probe(const py::handle& law, double radius_i, double radius_j, const py::handle& positions_i,
                       const py::handle& positions_j, double dt, const py::handle& velocities_i,
                       const py::handle& velocities_j, const py::handle& angular_velocities_i,
                       const py::handle& angular_velocities_j) {
  const char* owner = "contact_probe";
  const EngineModel::Phys p = as_phys(law);
  check_positive(owner, "radius_i", radius_i);
  check_positive(owner, "radius_j", radius_j);
  check_positive(owner, "dt", dt);
  DArr xi_arr = py::cast<DArr>(positions_i);
  if (xi_arr.ndim() != 2 || xi_arr.shape(1) != 3) {
    throw ParameterError("contact_probe.positions_i must have shape (N, 3)");
  }
  const long n = static_cast<long>(xi_arr.shape(0));
  const auto xi = list3(positions_i, owner, "positions_i", n);
  const auto xj = list3(positions_j, owner, "positions_j", n);
  const auto vi = list3(velocities_i, owner, "velocities_i", n);
  const auto vj = list3(velocities_j, owner, "velocities_j", n);
  const auto wi = list3(angular_velocities_i, owner, "angular_velocities_i", n);
  const auto wj = list3(angular_velocities_j, owner, "angular_velocities_j", n);
  std::vector<double> overlap(n, 0.0), fn(n, 0.0), dmax(n, 0.0), energy(n, 0.0);
  std::vector<char> sliding(n, 0);
  std::vector<Vec3> force(n, Vec3::Zero()), ft(n, Vec3::Zero()), ti(n, Vec3::Zero()), tj(n, Vec3::Zero()),
      normal(n, Vec3::Zero()), spring(n, Vec3::Zero());
  {
    py::gil_scoped_release release;
    EngineModel::History h;
    const Real reach = radius_i + radius_j + EngineModel::interaction_range(p);  // the engine's pass 1
    for (long k = 0; k < n; ++k) {
      ContactGeometry g;
      const Real d2 = (xi[k] - xj[k]).squaredNorm();
      if (d2 >= reach * reach || d2 <= 0) {
        h = EngineModel::History{};  // contact open, out of range: history erased (§2.2)
        overlap[k] = radius_i + radius_j - (xi[k] - xj[k]).norm();
        continue;
      }
      sphere_sphere_pair_geometry(xi[k], radius_i, vi[k], wi[k], xj[k], radius_j, vj[k], wj[k], g);
      const ContactOutput out = model_force(p, h, g, dt);
      overlap[k] = g.overlap;
      normal[k] = g.normal;
      fn[k] = out.normal_force;
      force[k] = out.force;
      ft[k] = out.tangential_force;
      ti[k] = out.torque_i;
      tj[k] = out.torque_j;
      energy[k] = out.elastic_energy;
      sliding[k] = out.sliding ? 1 : 0;
      dmax[k] = h.max_overlap;
      spring[k] = h.tangential_spring;
    }
  }
  py::dict d;
  d["overlap"] = to_array(overlap);
  d["normal"] = to_array3(normal);
  d["normal_force"] = to_array(fn);
  d["force"] = to_array3(force);
  d["tangential_force"] = to_array3(ft);
  d["torque_i"] = to_array3(ti);
  d["torque_j"] = to_array3(tj);
  d["elastic_energy"] = to_array(energy);
  py::array_t<bool> slide(static_cast<py::ssize_t>(n));
  for (long k = 0; k < n; ++k) slide.mutable_data()[k] = sliding[k] != 0;
  d["sliding"] = slide;
  d["max_overlap"] = to_array(dmax);
  d["tangential_spring"] = to_array3(spring);
  return d;
}

}  // namespace

void bind_contact(py::module_& m) {
  py::enum_<CoulombReference>(m, "CoulombReference",
                              "Normal force to which the Coulomb limit refers (docs/PHYSICS.md §2.6)")
      .value("shifted", CoulombReference::Shifted, "mu * max(0, f_n + kc delta) (Luding 2008, woo)")
      .value("absolute", CoulombReference::Absolute, "mu * |f_n| (YADE LudingPM, MercuryDPM)");

  std::string mat_doc =
      "Material of Luding's adhesive, plastic, hysteretic contact law (Luding, Granular Matter "
      "10:235, 2008; yade_ext/contact/hysteretic_adhesive/README.md).\n\n"
      "Keyword constructor; every keyword is optional and defaults to the paper's value. Values "
      "are "
      "validated together (all violations in one ParameterError) and again on every set.\n\n"
      "Parameters (SI):\n";
  for (const auto& s : Mat::specs()) mat_doc += std::string("  ") + s.name + ": " + spec_doc(s) + "\n";
  mat_doc += "  coulomb_reference: 'shifted' (mu (f_n + kc delta), default) or 'absolute' (mu |f_n|)\n";

  py::class_<Mat> cls(m, "HystereticAdhesiveMat", mat_doc.c_str());
  cls.def(py::init([](const py::kwargs& kw) {
            Mat mat;  // paper defaults
            apply_keywords(mat, kw);
            return mat;
          }),
          "HystereticAdhesiveMat(**parameters): see the class doc for names, units and ranges")
      .def_static(
          "parameters",
          []() {
            py::list l;
            for (const auto& s : Mat::specs()) l.append(spec_dict(s));
            return l;
          },
          "the parameter table: list of dicts with name, symbol, unit, default, range (text), low, "
          "high, low_open, high_open, doc")
      .def("values", &material_values, "all parameter values (and coulomb_reference) as a dict")
      .def("validate", &Mat::validate, "raise ParameterError if any value is invalid")
      .def("copy", [](const Mat& a) { return a; })
      .def("__copy__", [](const Mat& a) { return a; })
      .def(
          "__deepcopy__", [](const Mat& a, const py::dict&) { return a; }, py::arg("memo"))
      .def("__repr__", &material_repr)
      .def("__eq__",
           [](const Mat& a, const py::object& b) {
             if (!py::isinstance<Mat>(b)) return false;
             const Mat& o = py::cast<const Mat&>(b);
             return a.values == o.values && a.coulomb_reference == o.coulomb_reference;
           })
      .def_property_readonly("rolling_enabled", &Mat::rolling_enabled)
      .def_property_readonly("torsion_enabled", &Mat::torsion_enabled)
      .def_property(
          "coulomb_reference", [](const Mat& a) { return std::string(reference_name(a.coulomb_reference)); },
          [](Mat& a, const py::object& v) {
            a.coulomb_reference = parse_reference(v, "HystereticAdhesiveMat");
          },
          "'shifted' (mu (f_n + kc delta), Luding 2008, default) or 'absolute' (mu |f_n|, YADE)")
      .def(py::pickle([](const Mat& a) { return material_values(a); },
                      [](const py::dict& d) {
                        Mat mat;
                        apply_keywords(mat, d);
                        return mat;
                      }));
  cls.attr("__hash__") = py::none();  // mutable, compared by value
  for (int f = 0; f < Mat::kNumFields; ++f) {
    const auto field = static_cast<Mat::Field>(f);
    const ParameterSpec& s = Mat::specs()[f];
    const std::string doc = spec_doc(s);
    cls.def_property(
        s.name, [field](const Mat& a) { return a.get(field); },
        [field](Mat& a, const py::object& v) { a.set(field, to_real(v, Mat::specs()[field].name)); },
        doc.c_str());
  }

  py::class_<Phys>(m, "HystereticAdhesivePhys",
                   "Contact constants of one material pair, made by ip2(mat_a, mat_b) "
                   "(Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys)")
      .def_readonly("loading_stiffness", &Phys::loading_stiffness, "k1 [N/m]")
      .def_readonly("unloading_stiffness_max", &Phys::unloading_stiffness_max, "kp [N/m]")
      .def_readonly("adhesion_stiffness", &Phys::adhesion_stiffness, "kc [N/m]")
      .def_readonly("plasticity_depth", &Phys::plasticity_depth, "phi_f [1]")
      .def_readonly("tangential_stiffness", &Phys::tangential_stiffness, "kt [N/m]")
      .def_readonly("static_friction", &Phys::static_friction, "mu_s [1]")
      .def_readonly("dynamic_friction", &Phys::dynamic_friction, "mu_d [1]")
      .def_readonly("normal_viscosity", &Phys::normal_viscosity, "gamma_n [kg/s]")
      .def_readonly("tangential_viscosity", &Phys::tangential_viscosity, "gamma_t [kg/s]")
      .def_readonly("rolling_stiffness", &Phys::rolling_stiffness, "kr [N/m]")
      .def_readonly("rolling_friction", &Phys::rolling_friction, "mu_r [1]")
      .def_readonly("rolling_viscosity", &Phys::rolling_viscosity, "gamma_r [kg/s]")
      .def_readonly("torsion_stiffness", &Phys::torsion_stiffness, "ko [N/m]")
      .def_readonly("torsion_friction", &Phys::torsion_friction, "mu_o [1]")
      .def_readonly("torsion_viscosity", &Phys::torsion_viscosity, "gamma_o [kg/s]")
      .def_property_readonly("coulomb_reference",
                             [](const Phys& p) { return std::string(reference_name(p.coulomb_reference)); })
      .def_property_readonly(
          "noncontact_adhesion", [](const Phys& p) { return p.noncontact.force_per_radius; }, "c_nc [N/m]")
      .def_property_readonly(
          "noncontact_range", [](const Phys& p) { return p.noncontact.range; }, "s_c [m]")
      .def(
          "plastic_flow_overlap",
          [](const Phys& p, double contact_radius) {
            check_positive("HystereticAdhesivePhys.plastic_flow_overlap", "contact_radius", contact_radius);
            return plastic_flow_overlap(p, contact_radius);
          },
          py::arg("contact_radius"),
          "delta* = kp/(kp - k1) phi_f a12 [m] (Luding 2008 eq. 7); inf for k1 = kp")
      .def("__repr__", [](const Phys& p) {
        std::ostringstream o;
        o.precision(12);
        o << "HystereticAdhesivePhys(k1=" << p.loading_stiffness << ", kp=" << p.unloading_stiffness_max
          << ", kc=" << p.adhesion_stiffness << ", phi_f=" << p.plasticity_depth
          << ", kt=" << p.tangential_stiffness << ", mu_s=" << p.static_friction
          << ", mu_d=" << p.dynamic_friction << ", gamma_n=" << p.normal_viscosity
          << ", gamma_t=" << p.tangential_viscosity << ", coulomb_reference='"
          << reference_name(p.coulomb_reference) << "')";
        return o.str();
      });

  m.def("ip2", &ip2_hysteretic_adhesive, py::arg("mat_a"), py::arg("mat_b"),
        "Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys: mixing of two "
        "materials into contact constants (stiffnesses and viscosities 2ab/(a+b), friction min, "
        "plasticity depth mean; coulomb_reference must agree)");

  m.def("pull_off_force", &pull_off_force, py::arg("law"), py::arg("max_overlap"), py::arg("contact_radius"),
        "Pull-off force [N] of contacts compressed to max_overlap [m] with contact radius a12 [m] "
        "(arrays of one shape), from the engine's hysteretic adhesive kernel (docs/PHYSICS.md §2.4); law: "
        "a HystereticAdhesiveMat (mixed with itself) or its Phys. Returns a dict of arrays: force, "
        "plastic_limit (delta*, inf without plasticity), cap (the force at max_overlap >= delta*).");

  m.def("normal_force_path", &normal_force_path, py::arg("law"), py::arg("overlaps"), py::arg("radius_i"),
        py::arg("radius_j"), py::arg("dt") = 1e-6, py::arg("approach_velocities") = py::none(),
        "Drive one contact through the overlaps delta_k [m] (approach rates [m/s], default 0) with "
        "the engine's kernel; law: a HystereticAdhesiveMat or LinearSpringDashpotMat (mixed with "
        "itself) or their Phys; radius_j = inf for a wall. History is erased where delta <= 0; "
        "with a non-contact adhesion (noncontact_range s_c > 0) the pair still interacts for -s_c < delta <= "
        "0. "
        "Returns (normal_force [N], > 0 repulsive; max_overlap [m]) as NumPy arrays.");

  m.def("contact_probe", &contact_probe, py::arg("law"), py::arg("radius_i"), py::arg("radius_j"),
        py::arg("positions_i"), py::arg("positions_j"), py::arg("dt"), py::arg("velocities_i") = py::none(),
        py::arg("velocities_j") = py::none(), py::arg("angular_velocities_i") = py::none(),
        py::arg("angular_velocities_j") = py::none(),
        "Drive one sphere pair through prescribed states (arrays (N,3); velocities and spins (N,3), "
        "(3,) or None = 0) with Ig2_Sphere_Sphere and the law's kernel. Returns a dict of arrays: "
        "overlap, normal, normal_force, force (on i), tangential_force, torque_i, torque_j, "
        "elastic_energy, sliding, max_overlap, tangential_spring.");
}

}  // namespace yade_ext
