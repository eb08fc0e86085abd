// Bindings of the periodic Lees–Edwards box: Scene.set_periodic_box / Scene.periodic_box, the
// PeriodicBoxCollider and PeriodicBoxDeformation engines, the box stress. Thin: no physics here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>

#include "yade_ext/core/box_deformation.hpp"
#include "yade_ext/core/box_stress.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/periodic_box_collider.hpp"
#include "yade_ext/core/scene.hpp"

namespace py = pybind11;

namespace yade_ext {
namespace {

Vec3 vec3_arg(const py::object& o, const std::string& what) {
  std::vector<double> a;
  try {
    a = py::cast<std::vector<double>>(o);
  } catch (const py::cast_error&) {
    a.clear();
  }
  if (a.size() != 3 || !std::isfinite(a[0]) || !std::isfinite(a[1]) || !std::isfinite(a[2])) {
    throw ParameterError(what + " = " + py::str(py::repr(o)).cast<std::string>() +
                         " is invalid: must be 3 finite numbers");
  }
  return Vec3(a[0], a[1], a[2]);
}

py::array_t<double> mat_array(const Mat3& m) {
  py::array_t<double> out({py::ssize_t(3), py::ssize_t(3)});
  auto a = out.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a(r, c) = m(r, c);
  return out;
}

py::array_t<double> vec_array(const Vec3& v) {
  py::array_t<double> out(py::ssize_t(3));
  auto a = out.mutable_unchecked<1>();
  for (int k = 0; k < 3; ++k) a(k) = v[k];
  return out;
}

py::dict stress_dict(const BoxStress& s) {
  py::dict d;
  d["total"] = mat_array(s.total());
  d["total_normal"] = mat_array(s.total_normal());
  d["kinetic"] = mat_array(s.kinetic);
  d["contact"] = mat_array(s.contact);
  d["contact_normal"] = mat_array(s.contact_normal);
  return d;
}

StressServo::Mode parse_control(const std::string& c) {
  if (c == "none") return StressServo::Mode::None;
  if (c == "normal_stress") return StressServo::Mode::NormalStress;
  if (c == "mean_stress") return StressServo::Mode::MeanStress;
  throw ParameterError("PeriodicBoxDeformation.control = '" + c +
                       "' is invalid: must be 'none', 'normal_stress' or 'mean_stress'");
}

const char* control_name(StressServo::Mode m) {
  switch (m) {
    case StressServo::Mode::NormalStress: return "normal_stress";
    case StressServo::Mode::MeanStress: return "mean_stress";
    case StressServo::Mode::None: break;
  }
  return "none";
}

void check_finite(double v, const char* what) {
  if (!std::isfinite(v))
    throw ParameterError(std::string(what) + " = " + num(v) + " is invalid: must be finite");
}

void check_non_negative(double v, const char* what, const char* unit) {
  if (!(v >= 0) || !std::isfinite(v))
    throw ParameterError(std::string(what) + " = " + num(v) + " is invalid: must be >= 0 [" + unit + "]");
}

}  // namespace

void bind_periodic_box(py::module_& m) {
  py::class_<PeriodicBox>(
      m, "PeriodicBox",
      "fully periodic box [0, Lx) x [0, Ly) x [0, Lz) with Lees-Edwards images: x flow, y gradient, "
      "z vorticity; the image across the top face is shifted by shear_offset in x and moves at "
      "shear_rate * Ly")
      .def_readonly("enabled", &PeriodicBox::enabled)
      .def_property_readonly(
          "size", [](const PeriodicBox& b) { return vec_array(b.size); }, "(Lx, Ly, Lz) [m]")
      .def_property(
          "shear_rate", [](const PeriodicBox& b) { return b.shear_rate; },
          [](PeriodicBox& b, double g) {
            check_finite(g, "PeriodicBox.shear_rate");
            b.shear_rate = g;
          },
          "gamma_dot = du_x/dy [1/s]")
      .def_property(
          "shear_offset", [](const PeriodicBox& b) { return b.shear_offset; },
          [](PeriodicBox& b, double d) {
            check_finite(d, "PeriodicBox.shear_offset");
            b.shear_offset = d;
          },
          "x shift Delta of the image across the top face [m] (wrapped into [0, Lx) at each build)")
      .def_property(
          "shear_strain", [](const PeriodicBox& b) { return b.shear_strain; },
          [](PeriodicBox& b, double g) {
            check_finite(g, "PeriodicBox.shear_strain");
            b.shear_strain = g;
          },
          "accumulated shear strain integral of gamma_dot dt [1]")
      .def_property_readonly(
          "strain_rate", [](const PeriodicBox& b) { return vec_array(b.strain_rate); },
          "normal strain rates dL_k/dt / L_k of the last step [1/s]")
      .def_property_readonly("volume", &PeriodicBox::volume, "[m^3]")
      .def(
          "image_shift", [](const PeriodicBox& b, int code) { return vec_array(b.image_shift(code)); },
          py::arg("code"))
      .def(
          "image_velocity", [](const PeriodicBox& b, int code) { return vec_array(b.image_velocity(code)); },
          py::arg("code"))
      .def_static(
          "image_code",
          [](int nx, int ny, int nz) {
            if (!box_image_in_range(nx, ny, nz))
              throw ParameterError("image indices must satisfy |nx| <= 2, |ny| <= 1, |nz| <= 1");
            return box_image_code(nx, ny, nz);
          },
          py::arg("nx"), py::arg("ny"), py::arg("nz"))
      .def_static(
          "image_indices",
          [](int code) {
            if (code < -kBoxImageOffset || code > kBoxImageOffset)
              throw ParameterError("image code must be in [-22, 22]");
            int nx, ny, nz;
            box_image_indices(code, nx, ny, nz);
            return py::make_tuple(nx, ny, nz);
          },
          py::arg("code"));

  py::object scene_cls = m.attr("Scene");
  scene_cls.attr("set_periodic_box") = py::cpp_function(
      [](Scene& s, py::object size) { enable_periodic_box(s, vec3_arg(size, "periodic box size")); },
      py::name("set_periodic_box"), py::is_method(scene_cls), py::arg("size"),
      "make the scene a fully periodic Lees-Edwards box of size (Lx, Ly, Lz) [m] (no walls, no wedge)");
  scene_cls.attr("set_periodic_box_size") = py::cpp_function(
      [](Scene& s, py::object size) {
        if (!s.box.enabled)
          throw ParameterError("Scene.set_periodic_box_size: the scene has no periodic box");
        const Vec3 L = vec3_arg(size, "periodic box size");
        if (!(L.minCoeff() > 0)) throw ParameterError("periodic box size must be > 0 [m]");
        s.box.size = L;
        s.force_rebuild = true;
      },
      py::name("set_periodic_box_size"), py::is_method(scene_cls), py::arg("size"),
      "set the box lengths without moving the particles (restoring a state)");
  py::object property = py::module_::import("builtins").attr("property");
  scene_cls.attr("periodic_box") = property(py::cpp_function([](Scene& s) -> PeriodicBox& { return s.box; },
                                                             py::return_value_policy::reference_internal));

  py::class_<PeriodicBoxCollider, Engine, std::shared_ptr<PeriodicBoxCollider>>(
      m, "PeriodicBoxCollider",
      "Verlet list of the Lees-Edwards box; skin [m] (0 = 0.2 mean radius), spatial sort every sort_every "
      "builds")
      .def(py::init([](double skin, int sort_every) {
             check_non_negative(skin, "PeriodicBoxCollider.skin", "m");
             if (sort_every < 0)
               throw ParameterError("PeriodicBoxCollider.sort_every = " + std::to_string(sort_every) +
                                    " is invalid: must be >= 0");
             auto e = std::make_shared<PeriodicBoxCollider>();
             e->skin = skin;
             e->sort_every = sort_every;
             return e;
           }),
           py::arg("skin") = 0.0, py::arg("sort_every") = 10)
      .def_readwrite("skin", &PeriodicBoxCollider::skin)
      .def_readwrite("sort_every", &PeriodicBoxCollider::sort_every);

  py::class_<PeriodicBoxDeformation, Engine, std::shared_ptr<PeriodicBoxDeformation>>(
      m, "PeriodicBoxDeformation",
      "advances the shear offset and the box lengths (affine map of the particles); control = 'none' "
      "(prescribed strain_rate, zero: constant volume), 'normal_stress' (sigma_yy -> target_stress through "
      "the box height) or 'mean_stress' (tr(sigma)/3 -> target_stress, isotropic); rate = "
      "clamp(gain (sigma - target), +-max_strain_rate). Place after InteractionLoop, before "
      "NewtonIntegrator.")
      .def(py::init([](const std::string& control, double target, double gain, double max_rate,
                       py::object rate, bool measure) {
             auto e = std::make_shared<PeriodicBoxDeformation>();
             e->servo.mode = parse_control(control);
             check_finite(target, "PeriodicBoxDeformation.target_stress");
             check_non_negative(gain, "PeriodicBoxDeformation.gain", "1/(Pa s)");
             check_non_negative(max_rate, "PeriodicBoxDeformation.max_strain_rate", "1/s");
             e->servo.target = target;
             e->servo.gain = gain;
             e->servo.max_strain_rate = max_rate;
             e->strain_rate = vec3_arg(rate, "PeriodicBoxDeformation.strain_rate");
             e->measure = measure;
             return e;
           }),
           py::arg("control") = "none", py::arg("target_stress") = 0.0, py::arg("gain") = 0.0,
           py::arg("max_strain_rate") = 0.0, py::arg("strain_rate") = std::vector<double>{0, 0, 0},
           py::arg("measure") = false)
      .def_property(
          "control", [](const PeriodicBoxDeformation& e) { return control_name(e.servo.mode); },
          [](PeriodicBoxDeformation& e, const std::string& c) { e.servo.mode = parse_control(c); })
      .def_property(
          "target_stress", [](const PeriodicBoxDeformation& e) { return e.servo.target; },
          [](PeriodicBoxDeformation& e, double v) {
            check_finite(v, "PeriodicBoxDeformation.target_stress");
            e.servo.target = v;
          })
      .def_property(
          "gain", [](const PeriodicBoxDeformation& e) { return e.servo.gain; },
          [](PeriodicBoxDeformation& e, double v) {
            check_non_negative(v, "PeriodicBoxDeformation.gain", "1/(Pa s)");
            e.servo.gain = v;
          })
      .def_property(
          "max_strain_rate", [](const PeriodicBoxDeformation& e) { return e.servo.max_strain_rate; },
          [](PeriodicBoxDeformation& e, double v) {
            check_non_negative(v, "PeriodicBoxDeformation.max_strain_rate", "1/s");
            e.servo.max_strain_rate = v;
          })
      .def_property(
          "strain_rate", [](const PeriodicBoxDeformation& e) { return vec_array(e.strain_rate); },
          [](PeriodicBoxDeformation& e, py::object r) {
            e.strain_rate = vec3_arg(r, "PeriodicBoxDeformation.strain_rate");
          })
      .def_readwrite("measure", &PeriodicBoxDeformation::measure)
      .def_property_readonly("last_stress",
                             [](const PeriodicBoxDeformation& e) { return stress_dict(e.last_stress); })
      .def_readonly("samples", &PeriodicBoxDeformation::samples)
      .def(
          "take_average",
          [](PeriodicBoxDeformation& e) {
            py::dict d;
            const double k = e.samples > 0 ? 1.0 / static_cast<double>(e.samples) : 0.0;
            d["stress"] = mat_array(e.stress_sum * k);
            d["stress_normal"] = mat_array(e.stress_normal_sum * k);
            d["samples"] = e.samples;
            e.stress_sum.setZero();
            e.stress_normal_sum.setZero();
            e.samples = 0;
            return d;
          },
          "mean box stress (full and normal-force-only) over the steps since the last call, and their "
          "number; resets")
      .def(
          "get_sums",
          [](const PeriodicBoxDeformation& e) {
            return py::make_tuple(mat_array(e.stress_sum), mat_array(e.stress_normal_sum), e.samples);
          },
          "the running sums (for checkpoints)")
      .def(
          "set_sums",
          [](PeriodicBoxDeformation& e, py::array_t<double> a, py::array_t<double> b, long n) {
            if (a.size() != 9 || b.size() != 9 || n < 0)
              throw ParameterError("set_sums: two 3x3 arrays and samples >= 0");
            for (int k = 0; k < 9; ++k) {
              e.stress_sum(k / 3, k % 3) = a.data()[k];
              e.stress_normal_sum(k / 3, k % 3) = b.data()[k];
            }
            e.samples = n;
          },
          py::arg("stress_sum"), py::arg("stress_normal_sum"), py::arg("samples"));

  m.def(
      "box_stress", [](const Scene& s) { return stress_dict(box_stress(s)); }, py::arg("scene"),
      "box stress (1/V)(sum m v'v' + sum f l), compression positive: dict of 3x3 arrays total, total_normal "
      "(normal contact forces only), kinetic, contact, contact_normal [Pa]");
  m.def("box_kinetic_energy", &box_kinetic_energy, py::arg("scene"),
        "kinetic energy relative to the mean shear flow, translation + rotation [J]");
  m.def("add_streaming_velocity", &add_streaming_velocity, py::arg("scene"),
        "add the mean shear flow gamma_dot (y - Ly/2) e_x to every free particle's velocity");
}

}  // namespace yade_ext
