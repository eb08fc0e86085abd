// Bindings of the averaging: the ToroidalAverager engine, its NumPy host (accumulate_arrays, for
// YADE scripts), fields as NumPy dicts, state for bitwise restart, and write_fields_vts. Thin: the
// physics is in yade_ext/averaging/.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <string>

#include "yade_ext/averaging/toroidal_averager.hpp"
#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/io/fields_vts.hpp"

namespace py = pybind11;

namespace yade_ext {
namespace {

using averaging::AveragerConfig;
using averaging::AveragerState;
using averaging::FieldArray;
using averaging::FieldSet;
using averaging::MetaValue;
using averaging::ToroidalAveragerCore;
using DArr = py::array_t<double, py::array::c_style | py::array::forcecast>;
using LArr = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

constexpr const char* kStateFormat = "ToroidalAverager/1";

[[noreturn]] void input_error(const std::string& what, const std::string& rule) {
  throw ParameterError("ToroidalAverager." + what + " is invalid: " + rule);
}

/// (N, 3) array → vector<Vec3>; an empty array of any shape gives n = 0.
std::vector<Vec3> vec3_list(const py::handle& h, const std::string& what, long n = -1) {
  DArr a = py::cast<DArr>(h);
  if (a.size() == 0 && (n <= 0)) return {};
  if (a.ndim() != 2 || a.shape(1) != 3) input_error(what, "must have shape (N, 3)");
  if (n >= 0 && a.shape(0) != n)
    input_error(what, "has " + std::to_string(a.shape(0)) + " rows, expected " + std::to_string(n));
  const auto v = a.unchecked<2>();
  std::vector<Vec3> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t q = 0; q < a.shape(0); ++q) out[q] = Vec3(v(q, 0), v(q, 1), v(q, 2));
  return out;
}

template <typename T, typename A>
std::vector<T> list1(const py::handle& h, const std::string& what, long n) {
  A a = py::cast<A>(h);
  if (a.size() == 0 && n <= 0) return {};
  if (a.ndim() != 1) input_error(what, "must be one-dimensional");
  if (n >= 0 && a.shape(0) != n)
    input_error(what, "has " + std::to_string(a.shape(0)) + " entries, expected " + std::to_string(n));
  const auto v = a.template unchecked<1>();
  std::vector<T> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t q = 0; q < a.shape(0); ++q) out[q] = static_cast<T>(v(q));
  return out;
}

std::vector<std::uint8_t> small_codes(const py::handle& h, const std::string& what, long n, int max_code,
                                      const char* meaning) {
  const auto v = list1<std::int64_t, LArr>(h, what, n);
  std::vector<std::uint8_t> out(v.size());
  for (std::size_t q = 0; q < v.size(); ++q) {
    if (v[q] < 0 || v[q] > max_code)
      input_error(what + "[" + std::to_string(q) + "] = " + std::to_string(v[q]),
                  std::string("must be ") + meaning);
    out[q] = static_cast<std::uint8_t>(v[q]);
  }
  return out;
}

ParticleSnapshot particles_from_arrays(const py::object& position, const py::object& velocity,
                                       const py::object& radius, const py::object& mass,
                                       const py::object& kind, const py::object& ids,
                                       const py::object& angular_velocity) {
  ParticleSnapshot ps;
  ps.position = vec3_list(position, "accumulate_arrays.position");
  const long n = static_cast<long>(ps.position.size());
  ps.velocity = vec3_list(velocity, "accumulate_arrays.velocity", n);
  ps.radius = list1<double, DArr>(radius, "accumulate_arrays.radius", n);
  ps.mass = list1<double, DArr>(mass, "accumulate_arrays.mass", n);
  ps.kind = kind.is_none()
                ? std::vector<std::uint8_t>(n, 0)
                : small_codes(kind, "accumulate_arrays.kind", n, 2, "0 (free), 1 (fixed) or 2 (kinematic)");
  if (ids.is_none()) {
    ps.id.resize(n);
    for (long q = 0; q < n; ++q) ps.id[q] = q;
  } else {
    ps.id = list1<Id, LArr>(ids, "accumulate_arrays.ids", n);
  }
  ps.angular_velocity = angular_velocity.is_none()
                            ? std::vector<Vec3>(n, Vec3::Zero())
                            : vec3_list(angular_velocity, "accumulate_arrays.angular_velocity", n);
  ps.phi_unwrapped.resize(n);
  for (long q = 0; q < n; ++q) ps.phi_unwrapped[q] = std::atan2(ps.position[q].y(), ps.position[q].x());
  return ps;
}

ContactSnapshot contacts_from_dict(const py::object& contacts) {
  ContactSnapshot cs;
  if (contacts.is_none()) return cs;
  const py::dict d = py::cast<py::dict>(contacts);
  for (const char* key : {"id_i", "id_j", "position_i", "position_j", "point", "normal", "force", "partner"})
    if (!d.contains(key))
      throw ParameterError(std::string("ToroidalAverager.accumulate_arrays: contacts has no key '") + key +
                           "' (needs id_i, id_j, position_i, position_j, point, normal, force, partner)");
  cs.id_i = list1<Id, LArr>(d["id_i"], "contacts.id_i", -1);
  const long m = static_cast<long>(cs.id_i.size());
  cs.id_j = list1<Id, LArr>(d["id_j"], "contacts.id_j", m);
  cs.position_i = vec3_list(d["position_i"], "contacts.position_i", m);
  cs.position_j = vec3_list(d["position_j"], "contacts.position_j", m);
  cs.point = vec3_list(d["point"], "contacts.point", m);
  cs.normal = vec3_list(d["normal"], "contacts.normal", m);
  cs.force = vec3_list(d["force"], "contacts.force", m);
  cs.partner =
      small_codes(d["partner"], "contacts.partner", m, 2, "0 (mobile), 1 (wall particle) or 2 (wall)");
  cs.normal_force.resize(m);
  for (long q = 0; q < m; ++q) cs.normal_force[q] = cs.force[q].dot(cs.normal[q]);
  cs.overlap = d.contains("overlap") ? list1<double, DArr>(d["overlap"], "contacts.overlap", m)
                                     : std::vector<double>(m, 0.0);
  cs.max_overlap = d.contains("max_overlap")
                       ? list1<double, DArr>(d["max_overlap"], "contacts.max_overlap", m)
                       : std::vector<double>(m, 0.0);
  return cs;
}

py::object meta_to_py(const MetaValue& v) {
  py::module_ np = py::module_::import("numpy");
  if (const auto* s = std::get_if<std::string>(&v)) return np.attr("asarray")(py::str(*s));
  if (const auto* d = std::get_if<double>(&v)) return np.attr("asarray")(*d, "float64");
  if (const auto* l = std::get_if<long>(&v)) return np.attr("asarray")(*l, "int64");
  return np.attr("asarray")(std::get<bool>(v), "bool");
}

py::dict fields_to_dict(const FieldSet& f) {
  py::dict d;
  d["r"] = py::array_t<double>(static_cast<py::ssize_t>(f.nr()), f.r.data());
  d["z"] = py::array_t<double>(static_cast<py::ssize_t>(f.nz()), f.z.data());
  for (const auto& a : f.arrays) {
    std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(f.nr()), static_cast<py::ssize_t>(f.nz())};
    for (auto c : a.components) shape.push_back(static_cast<py::ssize_t>(c));
    d[py::str(a.name)] = py::array_t<double>(shape, a.data.data());
  }
  for (const auto& kv : f.metadata) d[py::str(kv.first)] = meta_to_py(kv.second);
  return d;
}

/// A fields dict (as from ToroidalAverager.fields() or np.load("fields.npz")) → FieldSet.
/// Arrays of shape (nr, nz[, 3[, 3]]) become fields; 0-d values become metadata; others are
/// ignored.
FieldSet fields_from_dict(const py::dict& d) {
  if (!d.contains("r") || !d.contains("z"))
    throw ParameterError("write_fields_vts: fields needs the grid keys 'r' and 'z'");
  FieldSet f;
  f.r = list1<double, DArr>(d["r"], "fields.r", -1);
  f.z = list1<double, DArr>(d["z"], "fields.z", -1);
  const auto nr = static_cast<py::ssize_t>(f.r.size()), nz = static_cast<py::ssize_t>(f.z.size());
  py::module_ np = py::module_::import("numpy");
  for (auto item : d) {
    const std::string key = py::cast<std::string>(item.first);
    if (key == "r" || key == "z") continue;
    py::array a = np.attr("asarray")(item.second);
    if (a.ndim() == 0) {
      const std::string kind(1, a.dtype().kind());
      if (kind == "U" || kind == "S")
        f.metadata.emplace_back(key, py::cast<std::string>(py::str(a.attr("item")())));
      else if (kind == "b")
        f.metadata.emplace_back(key, py::cast<bool>(a.attr("item")()));
      else if (kind == "i" || kind == "u")
        f.metadata.emplace_back(key, py::cast<long>(a.attr("item")()));
      else if (kind == "f")
        f.metadata.emplace_back(key, py::cast<double>(a.attr("item")()));
      continue;
    }
    if (a.ndim() < 2 || a.shape(0) != nr || a.shape(1) != nz || a.ndim() > 4) continue;
    const char kind = a.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u') continue;
    FieldArray fa;
    fa.name = key;
    fa.unit = averaging::field_unit(key);
    for (py::ssize_t k = 2; k < a.ndim(); ++k) fa.components.push_back(static_cast<std::size_t>(a.shape(k)));
    DArr c = py::cast<DArr>(a);
    fa.data.assign(c.data(), c.data() + c.size());
    f.arrays.push_back(std::move(fa));
  }
  return f;
}

std::string path_of(const py::object& p) {
  return py::cast<std::string>(py::module_::import("os").attr("fspath")(p));
}

py::dict state_to_dict(const AveragerState& s, std::size_t nr, std::size_t nz) {
  py::module_ np = py::module_::import("numpy");
  py::dict d;
  d["format"] = np.attr("asarray")(py::str(kStateFormat));
  const auto& sp = AveragerConfig::specs();
  for (int f = 0; f < AveragerConfig::kNumFields; ++f)
    d[sp[f].name] = np.attr("asarray")(s.config.get(static_cast<AveragerConfig::Field>(f)), "float64");
  d["kernel"] = np.attr("asarray")(py::str(averaging::kernel_name(s.config.kernel)));
  d["stress_forces"] = np.attr("asarray")(py::str(averaging::stress_forces_name(s.config.stress_forces)));
  d["strain_rate_half"] = np.attr("asarray")(s.config.strain_rate_half, "bool");
  d["n_snapshots"] = np.attr("asarray")(s.n_snapshots, "int64");
  d["block_size"] = np.attr("asarray")(s.block_size, "int64");
  d["current_bucket"] = np.attr("asarray")(s.current_bucket, "int64");
  d["t_first"] = np.attr("asarray")(s.t_first, "float64");
  d["t_last"] = np.attr("asarray")(s.t_last, "float64");
  std::vector<std::int64_t> counts(s.counts.begin(), s.counts.end());
  d["counts"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(counts.size()), counts.data());
  const std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(s.counts.size()),
                                          static_cast<py::ssize_t>(nr), static_cast<py::ssize_t>(nz),
                                          averaging::kNumPrimary};
  d["sums"] = py::array_t<double>(shape, s.sums.data());
  return d;
}

AveragerState state_from_dict(const py::dict& d) {
  auto need = [&](const char* key) -> py::object {
    if (!d.contains(key))
      throw ParameterError(std::string("ToroidalAverager.set_state: state has no key '") + key + "'");
    return d[key];
  };
  py::module_ np = py::module_::import("numpy");
  auto as_np = [&](const char* key) { return py::object(np.attr("asarray")(need(key))); };
  const std::string format = py::cast<std::string>(py::str(as_np("format").attr("item")()));
  if (format != kStateFormat)
    throw ParameterError("ToroidalAverager.set_state: state format '" + format + "' is not '" + kStateFormat +
                         "'");
  AveragerState s;
  const auto& sp = AveragerConfig::specs();
  for (int f = 0; f < AveragerConfig::kNumFields; ++f)
    s.config.set(static_cast<AveragerConfig::Field>(f), py::cast<double>(as_np(sp[f].name).attr("item")()));
  const std::string kernel = py::cast<std::string>(py::str(as_np("kernel").attr("item")()));
  const std::string forces = py::cast<std::string>(py::str(as_np("stress_forces").attr("item")()));
  if (!averaging::parse_kernel(kernel, s.config.kernel))
    throw ParameterError("ToroidalAverager.set_state: kernel '" + kernel + "' is unknown");
  if (!averaging::parse_stress_forces(forces, s.config.stress_forces))
    throw ParameterError("ToroidalAverager.set_state: stress_forces '" + forces + "' is unknown");
  s.config.strain_rate_half = py::cast<bool>(as_np("strain_rate_half").attr("item")());
  s.n_snapshots = py::cast<long>(as_np("n_snapshots").attr("item")());
  s.block_size = py::cast<long>(as_np("block_size").attr("item")());
  s.current_bucket = py::cast<long>(as_np("current_bucket").attr("item")());
  s.t_first = py::cast<double>(as_np("t_first").attr("item")());
  s.t_last = py::cast<double>(as_np("t_last").attr("item")());
  const auto counts = list1<std::int64_t, LArr>(need("counts"), "state.counts", -1);
  s.counts.assign(counts.begin(), counts.end());
  DArr sums = py::cast<DArr>(need("sums"));
  s.sums.assign(sums.data(), sums.data() + sums.size());
  return s;
}

AveragerConfig make_config(double r_min, double r_max, long nr, double z_min, double z_max, long nz,
                           double width, const std::string& kernel, const py::object& wedge, double t_start,
                           double t_end, long every_steps, const std::string& stress_forces,
                           bool strain_rate_half, long n_blocks) {
  AveragerConfig c;
  c.r_min = r_min;
  c.r_max = r_max;
  c.nr = nr;
  c.z_min = z_min;
  c.z_max = z_max;
  c.nz = nz;
  c.width = width;
  c.wedge = wedge.is_none() ? std::numeric_limits<double>::quiet_NaN() : py::cast<double>(wedge);
  c.t_start = t_start;
  c.t_end = t_end;
  c.every_steps = every_steps;
  c.n_blocks = n_blocks;
  c.strain_rate_half = strain_rate_half;
  // Every violation at once: the two names, then the numeric parameters.
  std::string problems;
  if (!averaging::parse_kernel(kernel, c.kernel))
    problems += "ToroidalAverager.kernel = '" + kernel + "' is invalid: must be 'gauss', 'lucy' or 'bin'";
  if (!averaging::parse_stress_forces(stress_forces, c.stress_forces))
    problems += std::string(problems.empty() ? "" : "; ") + "ToroidalAverager.stress_forces = '" +
                stress_forces + "' is invalid: must be 'normal' or 'full'";
  try {
    c.validate();
  } catch (const ParameterError& err) {
    problems += std::string(problems.empty() ? "" : "; ") + err.what();
  }
  if (!problems.empty()) throw ParameterError(problems);
  if (c.wedge_set()) c.wedge = AveragerConfig::resolve_wedge(c.wedge);
  return c;
}

const char* kClassDoc = R"doc(
ToroidalAverager(r_min, r_max, nr, z_min, z_max, nz, width, kernel="gauss", wedge=None,
                 t_start=0.0, t_end=inf, every_steps=25000, stress_forces="normal",
                 strain_rate_half=True, n_blocks=4)

Coarse-grained continuum fields on toroidal (r, z) grid points (docs/PHYSICS.md §6), averaged over the
snapshots of the time window. Works two ways:

* as a periodic engine in ``scene.engines``: every ``every_steps`` steps with
  ``t_start <= scene.time <= t_end`` it takes a particle and contact snapshot and accumulates it
  (C++, no Python per particle or contact);
* as the NumPy host for YADE scripts: ``accumulate_arrays(position, velocity, radius, mass, time,
  kind=..., contacts=...)``.

Both feed the same C++ code, so the same state gives the same bits.

Parameters (SI):
  r_min, r_max [m], nr: radii of the first and last of nr >= 3 grid points (r_min >= 0).
  z_min, z_max [m], nz: heights of the first and last of nz >= 3 grid points.
  width [m]: kernel width w (Gaussian standard deviation); cut-off 3w for "gauss" and "lucy".
    Paper default: the mean particle radius, with grid spacing = w.
  kernel: "gauss" (ring-averaged Gaussian with the I0e Bessel factor, cut at 3w, renormalised),
    "lucy" (2-D Lucy polynomial of cut-off 3w divided by Theta*r; needs r_min > 0) or "bin"
    (plain binning in torus cells centred on the grid points; exact branch line integrals).
  wedge [rad]: azimuthal extent Theta of the simulated wedge (0 or 2*pi = full ring). None: the
    engine takes scene.wedge at its first snapshot; the NumPy host then needs it set.
  t_start, t_end [s]: averaging window (t_end may be inf).
  every_steps: steps between snapshots of the engine.
  stress_forces: "normal" (the paper's default: only (f.n) n of every contact) or "full".
  strain_rate_half: True: gamma_dot = 1/2 sqrt((d_r v_phi - v_phi/r)^2 + (d_z v_phi)^2) (the
    symmetric strain-rate tensor); False: without the 1/2 (then double gamma_dot_c).
  n_blocks: blocks for the standard errors (equal time blocks of a finite window; with
    t_end = inf, 2*n_blocks buckets merged pairwise as they fill).

Stress is compression positive; vectors and tensors are in the local (r, phi, z) basis.
Raises ParameterError (a ValueError) listing every invalid parameter.
)doc";

}  // namespace

void bind_averaging(py::module_& m) {
  py::class_<ToroidalAverager, PeriodicEngine, std::shared_ptr<ToroidalAverager>> cls(m, "ToroidalAverager",
                                                                                      kClassDoc);
  cls.def(
      py::init([](double r_min, double r_max, long nr, double z_min, double z_max, long nz, double width,
                  const std::string& kernel, const py::object& wedge, double t_start, double t_end,
                  long every_steps, const std::string& stress_forces, bool strain_rate_half, long n_blocks) {
        return std::make_shared<ToroidalAverager>(make_config(r_min, r_max, nr, z_min, z_max, nz, width,
                                                              kernel, wedge, t_start, t_end, every_steps,
                                                              stress_forces, strain_rate_half, n_blocks));
      }),
      py::arg("r_min"), py::arg("r_max"), py::arg("nr"), py::arg("z_min"), py::arg("z_max"), py::arg("nz"),
      py::arg("width"), py::arg("kernel") = "gauss", py::arg("wedge") = py::none(), py::arg("t_start") = 0.0,
      py::arg("t_end") = std::numeric_limits<double>::infinity(), py::arg("every_steps") = 25000,
      py::arg("stress_forces") = "normal", py::arg("strain_rate_half") = true, py::arg("n_blocks") = 4);
  cls.def_static(
      "parameters",
      []() {
        py::list out;
        for (const auto& s : AveragerConfig::specs()) {
          py::dict d;
          d["name"] = s.name;
          d["symbol"] = s.symbol;
          d["unit"] = s.unit;
          d["default"] = s.default_value;
          d["range"] = s.range.describe();
          d["doc"] = s.doc;
          out.append(d);
        }
        return out;
      },
      "list of dicts (name, symbol, unit, default, range, doc) of the numeric parameters");
  const auto cfg = [](const ToroidalAverager& a) -> const AveragerConfig& { return a.core.config(); };
  cls.def_property_readonly(
         "r_min", [cfg](const ToroidalAverager& a) { return cfg(a).r_min; }, "[m]")
      .def_property_readonly(
          "r_max", [cfg](const ToroidalAverager& a) { return cfg(a).r_max; }, "[m]")
      .def_property_readonly("nr", [cfg](const ToroidalAverager& a) { return cfg(a).nr; })
      .def_property_readonly(
          "z_min", [cfg](const ToroidalAverager& a) { return cfg(a).z_min; }, "[m]")
      .def_property_readonly(
          "z_max", [cfg](const ToroidalAverager& a) { return cfg(a).z_max; }, "[m]")
      .def_property_readonly("nz", [cfg](const ToroidalAverager& a) { return cfg(a).nz; })
      .def_property_readonly(
          "width", [cfg](const ToroidalAverager& a) { return cfg(a).width; }, "[m]")
      .def_property_readonly(
          "cutoff", [cfg](const ToroidalAverager& a) { return cfg(a).cutoff(); }, "[m]")
      .def_property_readonly(
          "kernel",
          [cfg](const ToroidalAverager& a) { return std::string(averaging::kernel_name(cfg(a).kernel)); })
      .def_property_readonly("stress_forces",
                             [cfg](const ToroidalAverager& a) {
                               return std::string(averaging::stress_forces_name(cfg(a).stress_forces));
                             })
      .def_property_readonly("strain_rate_half",
                             [cfg](const ToroidalAverager& a) { return cfg(a).strain_rate_half; })
      .def_property_readonly("n_blocks", [cfg](const ToroidalAverager& a) { return cfg(a).n_blocks; })
      .def_property_readonly(
          "t_start", [cfg](const ToroidalAverager& a) { return cfg(a).t_start; }, "[s]")
      .def_property_readonly(
          "t_end", [cfg](const ToroidalAverager& a) { return cfg(a).t_end; }, "[s]")
      .def_property(
          "wedge",
          [cfg](const ToroidalAverager& a) -> py::object {
            return cfg(a).wedge_set() ? py::object(py::float_(cfg(a).wedge)) : py::object(py::none());
          },
          [](ToroidalAverager& a, double w) { a.core.set_wedge(w); },
          "wedge angle [rad] (None until set; 0 means 2*pi); fixed once a snapshot is in")
      .def_property(
          "every_steps", [](const ToroidalAverager& a) { return a.every_steps; },
          [](ToroidalAverager& a, long k) {
            a.core.set_every_steps(k);
            a.every_steps = k;
          },
          "steps between snapshots (>= 1)")
      .def_property_readonly(
          "r",
          [](const ToroidalAverager& a) { return py::array_t<double>(a.core.r().size(), a.core.r().data()); },
          "grid radii [m]")
      .def_property_readonly(
          "z",
          [](const ToroidalAverager& a) { return py::array_t<double>(a.core.z().size(), a.core.z().data()); },
          "grid heights [m]")
      .def_property_readonly("n_snapshots", [](const ToroidalAverager& a) { return a.core.n_snapshots(); });

  cls.def(
      "accumulate_arrays",
      [](ToroidalAverager& a, const py::object& position, const py::object& velocity,
         const py::object& radius, const py::object& mass, double time, const py::object& kind,
         const py::object& ids, const py::object& angular_velocity, const py::object& contacts, int threads) {
        const ParticleSnapshot ps =
            particles_from_arrays(position, velocity, radius, mass, kind, ids, angular_velocity);
        const ContactSnapshot cs = contacts_from_dict(contacts);
        py::gil_scoped_release release;
        ThreadScope scope(threads);
        return a.core.accumulate(ps, cs, time);
      },
      py::arg("position"), py::arg("velocity"), py::arg("radius"), py::arg("mass"), py::arg("time"),
      py::arg("kind") = py::none(), py::arg("ids") = py::none(), py::arg("angular_velocity") = py::none(),
      py::arg("contacts") = py::none(), py::arg("threads") = 0, R"doc(
The NumPy host: accumulate one snapshot given as arrays (YADE scripts). Returns False (and does
nothing) when ``time`` is outside [t_start, t_end].

  position, velocity: (N, 3) [m], [m/s], Cartesian; radius (N,) [m]; mass (N,) [kg];
  time [s]; kind: (N,) 0 free (mobile), 1 fixed, 2 kinematic wall particle (default all free;
  only free particles carry mass, momentum and kinetic stress); ids: (N,) ids used by the
  contacts (default 0..N-1); angular_velocity: (N, 3) [rad/s] (unused by the fields);
  contacts: dict of arrays as from Scene.contacts(): id_i, id_j (M,), position_i, position_j
  (centre of j or its periodic image in i's frame), point (contact point), normal (unit, j -> i),
  force (total force on i) (M, 3) and partner (M,): 0 mobile pair (centre-to-centre branch),
  1 wall particle or 2 wall (branch from the contact point to the centre of i);
  threads: OpenMP threads (0 = default; the result does not depend on it).
)doc");
  cls.def(
      "accumulate_scene",
      [](ToroidalAverager& a, Scene& scene) {
        ParticleSnapshot ps;
        ContactSnapshot cs;
        scene.particle_snapshot(ps);
        scene.contact_snapshot(cs);
        if (!a.core.config().wedge_set()) a.core.set_wedge(scene.wedge_angle());
        py::gil_scoped_release release;
        ThreadScope scope(scene.threads);
        return a.core.accumulate(ps, cs, scene.time);
      },
      py::arg("scene"),
      "take a snapshot of the scene now (at scene.time, if inside the window), whatever the step");
  cls.def(
      "fields", [](const ToroidalAverager& a) { return fields_to_dict(a.core.finalize()); },
      "time-averaged fields as a dict of NumPy arrays and 0-d metadata (docs/RUN_DIRECTORY.md)");
  cls.def(
      "write_vts",
      [](const ToroidalAverager& a, const py::object& path) {
        const std::string p = path_of(path);
        const FieldSet f = a.core.finalize();
        py::gil_scoped_release release;
        write_fields_vts(p, f);
      },
      py::arg("path"), "write fields.vts (VTK structured grid, atomic)");
  cls.def(
      "get_state",
      [](const ToroidalAverager& a) {
        return state_to_dict(a.core.state(), a.core.r().size(), a.core.z().size());
      },
      "everything needed to continue exactly (dict of NumPy arrays; savable with np.savez)");
  cls.def(
      "set_state", [](ToroidalAverager& a, const py::dict& d) { a.core.set_state(state_from_dict(d)); },
      py::arg("state"),
      "restore get_state(); the configuration must match (ParameterError naming the differences)");
  cls.def(
      "reset", [](ToroidalAverager& a) { a.core.reset(); }, "forget every snapshot");
  cls.def("__repr__", [](const ToroidalAverager& a) {
    const auto& c = a.core.config();
    return "ToroidalAverager(kernel='" + std::string(averaging::kernel_name(c.kernel)) +
           "', width=" + std::to_string(c.width) + ", nr=" + std::to_string(c.nr) +
           ", nz=" + std::to_string(c.nz) + ", n_snapshots=" + std::to_string(a.core.n_snapshots()) + ")";
  });

  m.def(
      "write_fields_vts",
      [](const py::object& path, const py::dict& fields) {
        const std::string p = path_of(path);
        const FieldSet f = fields_from_dict(fields);
        py::gil_scoped_release release;
        write_fields_vts(p, f);
      },
      py::arg("path"), py::arg("fields"),
      "write a fields dict (ToroidalAverager.fields() or the contents of fields.npz) as "
      "fields.vts");
}

}  // namespace yade_ext
