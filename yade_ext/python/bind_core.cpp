// Bindings of the Scene and the basic engines. Arrays are returned as NumPy copies in id order.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "yade_ext/contact/models.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/touching_pairs.hpp"
#include "yade_ext/core/verlet_collider.hpp"

namespace py = pybind11;

namespace yade_ext {
namespace {

using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;

BodyKind parse_kind(const std::string& k) {
  if (k == "free") return BodyKind::Free;
  if (k == "fixed") return BodyKind::Fixed;
  if (k == "kinematic") return BodyKind::Kinematic;
  throw ParameterError("Scene.add_sphere: kind = '" + k +
                       "' is invalid: must be 'free', 'fixed' or 'kinematic'");
}

Vec3 to_vec3(const py::object& o, const char* what) {
  std::vector<double> a;
  try {
    a = py::cast<std::vector<double>>(o);
  } catch (const py::cast_error&) {
    throw ParameterError(std::string(what) + " = " + py::str(py::repr(o)).cast<std::string>() +
                         " is invalid: must be 3 finite numbers");
  }
  if (a.size() != 3 || !std::isfinite(a[0]) || !std::isfinite(a[1]) || !std::isfinite(a[2])) {
    throw ParameterError(std::string(what) + " = " + py::str(py::repr(o)).cast<std::string>() +
                         " is invalid: must be 3 finite numbers");
  }
  return Vec3(a[0], a[1], a[2]);
}

py::array_t<double> vec_array(const Scene& s, const std::vector<Vec3>& v) {
  py::array_t<double> out({static_cast<py::ssize_t>(s.size()), py::ssize_t(3)});
  auto m = out.mutable_unchecked<2>();
  for (std::size_t q = 0; q < s.size(); ++q) {
    const Vec3& x = v[static_cast<std::size_t>(s.index_of_id[q])];
    for (int k = 0; k < 3; ++k) m(q, k) = x[k];
  }
  return out;
}

template <class T, class U = T>
py::array_t<U> scalar_array(const Scene& s, const std::vector<T>& v) {
  py::array_t<U> out(static_cast<py::ssize_t>(s.size()));
  auto m = out.template mutable_unchecked<1>();
  for (std::size_t q = 0; q < s.size(); ++q)
    m(q) = static_cast<U>(v[static_cast<std::size_t>(s.index_of_id[q])]);
  return out;
}

template <class T>
py::array_t<T> to_numpy(const std::vector<T>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}
py::array_t<double> to_numpy(const std::vector<Vec3>& v) {
  py::array_t<double> out({static_cast<py::ssize_t>(v.size()), py::ssize_t(3)});
  double* d = out.mutable_data();
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int c = 0; c < 3; ++c) d[3 * k + c] = v[k][c];
  return out;
}
std::vector<Vec3> from_numpy3(const py::handle& h, std::size_t n, const char* what) {
  Arr a = py::cast<Arr>(h);
  if (a.ndim() != 2 || a.shape(1) != 3 || static_cast<std::size_t>(a.shape(0)) != n) {
    throw ParameterError(std::string("state.") + what + " must have shape (" + std::to_string(n) + ", 3)");
  }
  std::vector<Vec3> v(n);
  const double* d = a.data();
  for (std::size_t k = 0; k < n; ++k) v[k] = Vec3(d[3 * k], d[3 * k + 1], d[3 * k + 2]);
  return v;
}
template <class T>
std::vector<T> from_numpy1(const py::handle& h, std::size_t n, const char* what) {
  auto a = py::cast<py::array_t<T, py::array::c_style | py::array::forcecast>>(h);
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n) {
    throw ParameterError(std::string("state.") + what + " must have shape (" + std::to_string(n) + ",)");
  }
  return std::vector<T>(a.data(), a.data() + n);
}

py::dict contacts_dict(const Scene& s) {
  ContactSnapshot c;
  s.contact_snapshot(c);
  py::dict d;
  d["id_i"] = to_numpy(c.id_i);
  d["id_j"] = to_numpy(c.id_j);
  d["position_i"] = to_numpy(c.position_i);
  d["position_j"] = to_numpy(c.position_j);
  d["point"] = to_numpy(c.point);
  d["normal"] = to_numpy(c.normal);
  d["force"] = to_numpy(c.force);
  d["normal_force"] = to_numpy(c.normal_force);
  d["overlap"] = to_numpy(c.overlap);
  d["max_overlap"] = to_numpy(c.max_overlap);
  d["partner"] = to_numpy(c.partner);
  return d;
}

constexpr int kStateVersion = 1;

/// The model's checkpointed history (M::history_fields) as arrays "history_<name>": shape (n,) for
/// a scalar part, (n, 3) for a vector part.
template <class M>
void put_history_fields(py::dict& d, const std::vector<BasicHistoryRecord<typename M::History>>& rec) {
  std::vector<Real> slots(static_cast<std::size_t>(M::kHistorySlots) * rec.size());
  for (std::size_t k = 0; k < rec.size(); ++k) M::save_history(rec[k].history, &slots[k * M::kHistorySlots]);
  int offset = 0;
  for (const HistoryField& f : M::history_fields()) {
    const std::string key = std::string("history_") + f.name;
    if (f.width == 1) {
      std::vector<double> v(rec.size());
      for (std::size_t k = 0; k < rec.size(); ++k) v[k] = slots[k * M::kHistorySlots + offset];
      d[key.c_str()] = to_numpy(v);
    } else {
      std::vector<Vec3> v(rec.size());
      for (std::size_t k = 0; k < rec.size(); ++k)
        v[k] = Vec3(slots[k * M::kHistorySlots + offset], slots[k * M::kHistorySlots + offset + 1],
                    slots[k * M::kHistorySlots + offset + 2]);
      d[key.c_str()] = to_numpy(v);
    }
    offset += f.width;
  }
}

/// The inverse of put_history_fields: nh histories from the arrays "history_<name>".
template <class M>
std::vector<typename M::History> get_history_fields(const py::dict& d, std::size_t nh) {
  std::vector<Real> slots(static_cast<std::size_t>(M::kHistorySlots) * nh);
  int offset = 0;
  for (const HistoryField& f : M::history_fields()) {
    const std::string key = std::string("history_") + f.name;
    if (!d.contains(key.c_str())) throw ParameterError("state is invalid: key '" + key + "' is missing");
    if (f.width == 1) {
      const auto v = from_numpy1<double>(d[key.c_str()], nh, key.c_str());
      for (std::size_t k = 0; k < nh; ++k) slots[k * M::kHistorySlots + offset] = v[k];
    } else {
      const auto v = from_numpy3(d[key.c_str()], nh, key.c_str());
      for (std::size_t k = 0; k < nh; ++k)
        for (int c = 0; c < 3; ++c) slots[k * M::kHistorySlots + offset + c] = v[k][c];
    }
    offset += f.width;
  }
  std::vector<typename M::History> h(nh);
  for (std::size_t k = 0; k < nh; ++k) M::load_history(h[k], &slots[k * M::kHistorySlots]);
  return h;
}

/// Full restart state (id order) with the contact history: bitwise restart (see VerletCollider).
py::dict get_state(const Scene& s) {
  py::dict d;
  d["state_version"] = kStateVersion;
  d["time"] = s.time;
  d["step"] = s.step;
  d["dt"] = s.dt;
  d["wedge"] = s.wedge_angle();
  d["gravity"] = to_numpy(std::vector<Vec3>{s.gravity});
  d["position"] = vec_array(s, s.pos);
  d["velocity"] = vec_array(s, s.vel);
  d["angular_velocity"] = vec_array(s, s.angvel);
  d["kin_origin"] = vec_array(s, s.kin_origin);
  d["radius"] = scalar_array(s, s.radius);
  d["material"] = scalar_array<int, std::int32_t>(s, s.material);
  d["kind"] = scalar_array<BodyKind, std::uint8_t>(s, s.kind);
  d["kin_omega"] = scalar_array(s, s.kin_omega);
  d["wrap"] = scalar_array<int, std::int32_t>(s, s.wrap);
  std::vector<HistoryRecord> rec;
  collect_history(s, rec);
  std::vector<Id> a, b;
  std::vector<std::int32_t> img;
  for (const auto& r : rec) {
    a.push_back(r.id_i);
    b.push_back(r.id_j);
    img.push_back(r.image);
  }
  d["history_id_i"] = to_numpy(a);
  d["history_id_j"] = to_numpy(b);
  d["history_image"] = to_numpy(img);
  put_history_fields<EngineModel>(d, rec);
  return d;
}

/// Restores particles and contact history saved by get_state. Materials and walls must already be
/// in the scene (the scenario rebuilds them from config.json); particles are replaced.
void set_state_into(Scene& s, const py::dict& d);

/// Transactional: the state is built in a copy of the scene and swapped in only when it is valid.
void set_state(Scene& target, const py::dict& d) {
  Scene s = target;
  set_state_into(s, d);
  target = std::move(s);
}

void set_state_into(Scene& s, const py::dict& d) {
  for (const char* key : {"state_version", "time", "step", "dt", "wedge", "gravity", "position", "velocity",
                          "angular_velocity", "kin_origin", "radius", "material", "kind", "kin_omega", "wrap",
                          "history_id_i", "history_id_j", "history_image"}) {
    if (!d.contains(key)) throw ParameterError(std::string("state is invalid: key '") + key + "' is missing");
  }
  const int version = py::cast<int>(d["state_version"]);
  if (version != kStateVersion) {
    throw ParameterError("checkpoint state_version = " + std::to_string(version) +
                         " is not supported: this build reads version " + std::to_string(kStateVersion));
  }
  Arr r = py::cast<Arr>(d["radius"]);
  const std::size_t n = static_cast<std::size_t>(r.shape(0));
  auto pos = from_numpy3(d["position"], n, "position");
  auto vel = from_numpy3(d["velocity"], n, "velocity");
  auto w = from_numpy3(d["angular_velocity"], n, "angular_velocity");
  auto origin = from_numpy3(d["kin_origin"], n, "kin_origin");
  auto rad = from_numpy1<double>(d["radius"], n, "radius");
  auto mat = from_numpy1<std::int32_t>(d["material"], n, "material");
  auto kind = from_numpy1<std::uint8_t>(d["kind"], n, "kind");
  auto om = from_numpy1<double>(d["kin_omega"], n, "kin_omega");
  auto wrap = from_numpy1<std::int32_t>(d["wrap"], n, "wrap");
  for (auto k : kind) {
    if (k > 2) throw ParameterError("state.kind contains an invalid value (allowed 0, 1, 2)");
  }
  s.set_wedge(py::cast<double>(d["wedge"]));
  s.pos.clear();
  s.vel.clear();
  s.angvel.clear();
  s.force.clear();
  s.torque.clear();
  s.radius.clear();
  s.mass.clear();
  s.inv_mass.clear();
  s.inv_inertia.clear();
  s.material.clear();
  s.kind.clear();
  s.kin_omega.clear();
  s.kin_origin.clear();
  s.wrap.clear();
  s.id.clear();
  s.ref_pos.clear();
  s.index_of_id.clear();
  for (std::size_t q = 0; q < n; ++q) {
    const BodyKind k = static_cast<BodyKind>(kind[q]);
    s.add_sphere(origin[q], rad[q], mat[q], k, om[q]);
    s.pos[q] = pos[q];
    s.vel[q] = vel[q];
    s.angvel[q] = w[q];
    s.wrap[q] = wrap[q];
  }
  s.time = py::cast<double>(d["time"]);
  s.step = py::cast<long>(d["step"]);
  s.dt = py::cast<double>(d["dt"]);
  s.gravity = from_numpy3(d["gravity"], 1, "gravity")[0];
  // Seed the contact store with the saved histories; the forced rebuild carries them over.
  const auto a = from_numpy1<Id>(d["history_id_i"], py::len(d["history_id_i"]), "history_id_i");
  const std::size_t nh = a.size();
  const auto b = from_numpy1<Id>(d["history_id_j"], nh, "history_id_j");
  const auto img = from_numpy1<std::int32_t>(d["history_image"], nh, "history_image");
  const auto histories = get_history_fields<EngineModel>(d, nh);
  Interactions I;
  for (std::size_t k = 0; k < nh; ++k) {
    const EngineModel::History& h = histories[k];
    if (a[k] < 0 || static_cast<std::size_t>(a[k]) >= n || b[k] >= static_cast<Id>(n)) {
      throw ParameterError("checkpoint history refers to a particle id outside [0, " + std::to_string(n) +
                           ")");
    }
    if (b[k] >= 0) {
      I.pair_i.push_back(static_cast<Index>(a[k]));
      I.pair_j.push_back(static_cast<Index>(b[k]));
      I.pair_image.push_back(static_cast<std::int8_t>(img[k]));
      I.pair_history.push_back(h);
    } else {
      I.wall_particle.push_back(static_cast<Index>(a[k]));
      I.wall_index.push_back(static_cast<std::int32_t>(-1 - b[k]));
      I.wall_history.push_back(h);
    }
  }
  s.interactions = std::move(I);
  s.force_rebuild = true;
}

}  // namespace

void bind_core(py::module_& m) {
  // The particle kinds' codes, as in Scene.kinds and in a run directory's particles.npz
  // (analysis/rundir.py KIND_*, docs/RUN_DIRECTORY.md).
  py::dict kinds;
  kinds["free"] = static_cast<int>(BodyKind::Free);
  kinds["fixed"] = static_cast<int>(BodyKind::Fixed);
  kinds["kinematic"] = static_cast<int>(BodyKind::Kinematic);
  m.attr("BODY_KINDS") = kinds;
  py::class_<Engine, std::shared_ptr<Engine>>(m, "Engine", "Base of every engine of the loop")
      .def_property_readonly("name", &Engine::name)
      .def_readwrite("dead", &Engine::dead, "skip this engine when True")
      .def("__repr__", [](const Engine& e) { return e.name() + "()"; });
  py::class_<PeriodicEngine, Engine, std::shared_ptr<PeriodicEngine>>(m, "PeriodicEngine")
      .def_readwrite("every_steps", &PeriodicEngine::every_steps, "act every that many steps");

  py::class_<ForceResetter, Engine, std::shared_ptr<ForceResetter>>(m, "ForceResetter").def(py::init<>());
  py::class_<GravityEngine, Engine, std::shared_ptr<GravityEngine>>(m, "GravityEngine",
                                                                    "adds m*scene.gravity to free particles")
      .def(py::init<>());
  py::class_<InteractionLoop, Engine, std::shared_ptr<InteractionLoop>>(
      m, "InteractionLoop", "Ig2/Ip2/Law2 for the engine's contact model(s), chosen per material pair")
      .def(py::init<>());
  py::class_<KinematicMotion, Engine, std::shared_ptr<KinematicMotion>>(
      m, "KinematicMotion", "prescribed rotation about e_z (or translation) of kinematic particles")
      .def(py::init<>());
  py::class_<NewtonIntegrator, Engine, std::shared_ptr<NewtonIntegrator>>(
      m, "NewtonIntegrator", "leapfrog integrator; damping = Cundall non-viscous damping in [0, 1)")
      .def(py::init([](double damping) {
             if (!(damping >= 0 && damping < 1))
               throw ParameterError("NewtonIntegrator.damping = " + num(damping) +
                                    " is invalid: must be in [0, 1)");
             auto e = std::make_shared<NewtonIntegrator>();
             e->damping = damping;
             return e;
           }),
           py::arg("damping") = 0.0)
      .def_readwrite("damping", &NewtonIntegrator::damping);
  py::class_<VerletCollider, Engine, std::shared_ptr<VerletCollider>>(
      m, "VerletCollider",
      "linked cells + Verlet list; skin [m] (0 = 0.2 mean radius), spatial sort every sort_every rebuilds")
      .def(py::init([](double skin, int sort_every) {
             if (!(skin >= 0) || !std::isfinite(skin))
               throw ParameterError("VerletCollider.skin = " + num(skin) + " is invalid: must be >= 0");
             if (sort_every < 0)
               throw ParameterError("VerletCollider.sort_every = " + std::to_string(sort_every) +
                                    " is invalid: must be >= 0");
             auto e = std::make_shared<VerletCollider>();
             e->skin = skin;
             e->sort_every = sort_every;
             return e;
           }),
           py::arg("skin") = 0.0, py::arg("sort_every") = 10)
      .def_readwrite("skin", &VerletCollider::skin)
      .def_readwrite("sort_every", &VerletCollider::sort_every);

  py::class_<Wall>(m, "Wall", "smooth analytic wall (plane z = z0 or cylinder r = R about e_z)")
      .def_static(
          "plane_z",
          [](double z0, int side, int material, double angular_velocity) {
            Wall w;
            w.type = Wall::Type::PlaneZ;
            w.position = z0;
            w.side = side;
            w.material = material;
            w.angular_velocity = angular_velocity;
            return w;
          },
          py::arg("z0"), py::arg("side") = 1, py::arg("material") = 0, py::arg("angular_velocity") = 0.0)
      .def_static(
          "cylinder",
          [](double radius, int side, int material, double angular_velocity) {
            Wall w;
            w.type = Wall::Type::Cylinder;
            w.position = radius;
            w.side = side;
            w.material = material;
            w.angular_velocity = angular_velocity;
            return w;
          },
          py::arg("radius"), py::arg("side") = -1, py::arg("material") = 0, py::arg("angular_velocity") = 0.0)
      .def_readonly("position", &Wall::position)
      .def_readonly("side", &Wall::side)
      .def_readonly("material", &Wall::material)
      .def_readonly("angular_velocity", &Wall::angular_velocity)
      .def_property_readonly(
          "type", [](const Wall& w) { return w.type == Wall::Type::PlaneZ ? "plane_z" : "cylinder"; });

  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "particles, materials, walls, engines")
      .def(py::init<>())
      .def("add_material", &Scene::add_material, py::arg("material"))
      .def("set_material", &Scene::set_material, py::arg("index"), py::arg("material"))
      .def_property_readonly("materials", [](const Scene& s) { return s.materials; })
      .def(
          "add_sphere",
          [](Scene& s, py::object position, double radius, int material, const std::string& kind,
             py::object velocity, double angular_velocity) {
            // Convert and check everything before adding anything (no half-added sphere), and
            // report every problem at once.
            Violations errors("Scene.add_sphere");
            Vec3 x = Vec3::Zero(), v = Vec3::Zero();
            try {
              x = to_vec3(position, "position");
            } catch (const ParameterError& e) {
              errors.add_message(e.what());
            }
            if (!velocity.is_none()) {
              try {
                v = to_vec3(velocity, "velocity");
              } catch (const ParameterError& e) {
                errors.add_message(e.what());
              }
            }
            BodyKind k = BodyKind::Free;
            try {
              k = parse_kind(kind);
            } catch (const ParameterError& e) {
              errors.add_message(e.what());
            }
            s.check_sphere(errors, x, radius, material, k, angular_velocity);
            errors.throw_if_any();
            const Id i = s.add_sphere(x, radius, material, k, angular_velocity);
            if (!velocity.is_none()) s.vel[s.index_of_id[i]] = v;
            return i;
          },
          py::arg("position"), py::arg("radius"), py::arg("material") = 0, py::arg("kind") = "free",
          py::arg("velocity") = py::none(), py::arg("angular_velocity") = 0.0)
      .def(
          "add_spheres",
          [](Scene& s, Arr positions, Arr radii, int material, const std::string& kind,
             double angular_velocity) {
            if (positions.ndim() != 2 || positions.shape(1) != 3)
              throw ParameterError("Scene.add_spheres: positions must have shape (N, 3)");
            if (radii.ndim() != 1 || radii.shape(0) != positions.shape(0))
              throw ParameterError("Scene.add_spheres: radii must have shape (N,) matching positions");
            const BodyKind k = parse_kind(kind);
            const auto P = positions.unchecked<2>();
            const auto R = radii.unchecked<1>();
            // Validate everything before adding anything (nothing half-done).
            for (py::ssize_t q = 0; q < R.shape(0); ++q) {
              if (!(R(q) > 0) || !std::isfinite(R(q)))
                throw ParameterError("Scene.add_spheres: radii[" + std::to_string(q) + "] = " + num(R(q)) +
                                     " is invalid: must be > 0");
            }
            std::vector<Id> ids;
            for (py::ssize_t q = 0; q < P.shape(0); ++q)
              ids.push_back(
                  s.add_sphere(Vec3(P(q, 0), P(q, 1), P(q, 2)), R(q), material, k, angular_velocity));
            return to_numpy(ids);
          },
          py::arg("positions"), py::arg("radii"), py::arg("material") = 0, py::arg("kind") = "free",
          py::arg("angular_velocity") = 0.0)
      .def(
          "set_velocity",
          [](Scene& s, Id i, py::object v) {
            if (i < 0 || i >= static_cast<Id>(s.size()))
              throw ParameterError("Scene.set_velocity: id out of range");
            s.vel[s.index_of_id[i]] = to_vec3(v, "velocity");
          },
          py::arg("id"), py::arg("velocity"))
      .def(
          "set_angular_velocity",
          [](Scene& s, Id i, py::object v) {
            if (i < 0 || i >= static_cast<Id>(s.size()))
              throw ParameterError("Scene.set_angular_velocity: id out of range");
            s.angvel[s.index_of_id[i]] = to_vec3(v, "angular_velocity");
          },
          py::arg("id"), py::arg("angular_velocity"))
      .def(
          "set_position",
          [](Scene& s, Id i, py::object x) {
            if (i < 0 || i >= static_cast<Id>(s.size()))
              throw ParameterError("Scene.set_position: id out of range");
            const Index p = s.index_of_id[i];
            s.pos[p] = to_vec3(x, "position");
            s.kin_origin[p] = s.pos[p];
            s.force_rebuild = true;
          },
          py::arg("id"), py::arg("position"))
      .def("add_wall", &Scene::add_wall, py::arg("wall"))
      .def_readonly("walls", &Scene::walls)
      .def_property("wedge", &Scene::wedge_angle, &Scene::set_wedge, "periodic wedge angle [rad]; 0 = none")
      .def_property(
          "time", [](const Scene& s) { return s.time; },
          [](Scene& s, double t) {
            if (!std::isfinite(t))
              throw ParameterError("Scene.time = " + num(t) + " is invalid: must be finite");
            s.time = t;
          })
      .def_readwrite("step", &Scene::step)
      .def_property(
          "dt", [](const Scene& s) { return s.dt; },
          [](Scene& s, double dt) {
            if (!(dt > 0) || !std::isfinite(dt))
              throw ParameterError("Scene.dt = " + num(dt) + " is invalid: must be > 0");
            s.dt = dt;
          })
      .def_property(
          "gravity",
          [](const Scene& s) {
            return std::vector<double>{s.gravity.x(), s.gravity.y(), s.gravity.z()};
          },
          [](Scene& s, py::object g) { s.gravity = to_vec3(g, "gravity"); })
      .def_property(
          "threads", [](const Scene& s) { return s.threads; },
          [](Scene& s, int t) {
            if (t < 0)
              throw ParameterError("Scene.threads = " + std::to_string(t) +
                                   " is invalid: must be >= 0 (0 = chosen at run time)");
            s.threads = t;
          },
          "OpenMP threads of run(); 0 = chosen at run time from the measured step rate (1 to the "
          "available cores; switches never change a bit of the results)")
      .def_property_readonly(
          "thread_team",
          [](const Scene& s) { return s.threads > 0 ? s.threads : s.thread_governor.chosen(); },
          "team size in use: Scene.threads, or the governor's current choice")
      .def(
          "pop_thread_log", [](Scene& s) { return s.thread_governor.pop_log(); },
          "the thread governor's decisions since the last call (switches and the first choice), one line "
          "each")
      .def_property(
          "thread_epoch_seconds", [](const Scene& s) { return s.thread_governor.options.epoch_seconds; },
          [](Scene& s, double v) {
            if (!(v >= 0) || !std::isfinite(v))
              throw ParameterError("Scene.thread_epoch_seconds = " + num(v) + " is invalid: must be >= 0");
            s.thread_governor.options.epoch_seconds = v;
          },
          "wall time of one measurement epoch of the thread governor [s]")
      .def_property(
          "thread_epoch_min_steps", [](const Scene& s) { return s.thread_governor.options.min_epoch_steps; },
          [](Scene& s, long v) {
            if (v < 1)
              throw ParameterError("Scene.thread_epoch_min_steps = " + std::to_string(v) +
                                   " is invalid: must be >= 1");
            s.thread_governor.options.min_epoch_steps = v;
          },
          "fewest steps of one measurement epoch of the thread governor")
      .def_property(
          "thread_switch_margin", [](const Scene& s) { return s.thread_governor.options.switch_margin; },
          [](Scene& s, double v) {
            if (!(v >= 0) || !std::isfinite(v))
              throw ParameterError("Scene.thread_switch_margin = " + num(v) + " is invalid: must be >= 0");
            s.thread_governor.options.switch_margin = v;
          },
          "the governor switches when a probe's step rate exceeds the current one by this factor "
          "(0: at every probe, for tests)")
      .def_readwrite("parallel_min", &Scene::parallel_min, "loops shorter than this run serially")
      .def_readwrite("batch_kernel", &Scene::batch_kernel,
                     "evaluate touching contacts four at a time with the AVX2 kernel where the CPU has it "
                     "(the same bits as the scalar kernel; False: scalar only)")
      .def_property_readonly_static(
          "batch_kernel_available",
          [](py::object) { return touching_batch_available() && EngineModel::batch_available(); },
          "whether this build and CPU have the AVX2 four-contact kernel")
      .def_property(
          "max_overlap_fraction", [](const Scene& s) { return s.max_overlap_fraction; },
          [](Scene& s, double f) {
            if (!(f > 0 && f <= 2))
              throw ParameterError("Scene.max_overlap_fraction = " + num(f) +
                                   " is invalid: must be in (0, 2]");
            s.max_overlap_fraction = f;
          },
          "blow-up guard: largest overlap as a fraction of the smaller radius")
      .def_readwrite("force_rebuild", &Scene::force_rebuild)
      .def_readwrite("engines", &Scene::engines)
      .def("critical_dt", &Scene::critical_dt, py::arg("fraction") = 1.0 / 50)
      .def("check", &Scene::check)
      .def(
          "run",
          [](Scene& s, long n, long progress_every, long progress_end_step,
             const std::string& progress_label) {
            s.progress.end_step = progress_end_step;
            s.progress.label = progress_label;
            // Ctrl-C: the loop polls Python's signal handlers (GIL taken briefly, at most every
            // 0.2 s) and stops after a complete step; KeyboardInterrupt is then raised here.
            bool interrupted = false;
            {
              py::gil_scoped_release release;
              s.run(n, progress_every, [&interrupted] {
                py::gil_scoped_acquire acquire;
                interrupted = PyErr_CheckSignals() != 0;
                return interrupted;
              });
            }
            if (interrupted) throw py::error_already_set();
          },
          py::arg("steps"), py::arg("progress_every") = 0, py::arg("progress_end_step") = 0,
          py::arg("progress_label") = "",
          "Run `steps` steps in C++ with the GIL released; a progress line every `progress_every` steps "
          "(0: none), labelled `progress_label`, with the ETA to step `progress_end_step` (the end of the "
          "phase; 0: of this call) and to the end of this call. Ctrl-C (SIGINT) stops it within about 0.2 s, "
          "after a complete step, and raises "
          "KeyboardInterrupt.")
      .def("__len__", &Scene::size)
      .def_property_readonly("positions", [](const Scene& s) { return vec_array(s, s.pos); })
      .def_property_readonly("velocities", [](const Scene& s) { return vec_array(s, s.vel); })
      .def_property_readonly("angular_velocities", [](const Scene& s) { return vec_array(s, s.angvel); })
      .def_property_readonly("forces", [](const Scene& s) { return vec_array(s, s.force); })
      .def_property_readonly("torques", [](const Scene& s) { return vec_array(s, s.torque); })
      .def_property_readonly("radii", [](const Scene& s) { return scalar_array(s, s.radius); })
      .def_property_readonly("masses", [](const Scene& s) { return scalar_array(s, s.mass); })
      .def_property_readonly("ids", [](const Scene& s) { return scalar_array<Id>(s, s.id); })
      .def_property_readonly("kinds",
                             [](const Scene& s) { return scalar_array<BodyKind, std::uint8_t>(s, s.kind); })
      .def_property_readonly("phi_unwrapped",
                             [](const Scene& s) {
                               ParticleSnapshot ps;
                               s.particle_snapshot(ps);
                               return to_numpy(ps.phi_unwrapped);
                             })
      .def("contacts", &contacts_dict, "active contacts as a dict of NumPy arrays")
      .def("kinetic_energy", &Scene::kinetic_energy)
      .def("elastic_energy", &Scene::elastic_energy)
      .def("contact_count", &Scene::contact_count)
      .def_property_readonly("n_pairs", [](const Scene& s) { return s.interactions.pairs(); })
      .def_property_readonly("n_rebuilds", [](const Scene& s) { return s.interactions.rebuilds; })
      .def("engine_seconds",
           [](const Scene& s) {
             py::dict d;
             for (const auto& e : s.engines) d[py::str(e->name())] = e->seconds;
             return d;
           })
      .def("get_state", &get_state, "full restart state (dict of arrays), with contact history")
      .def("set_state", &set_state, py::arg("state"));
}

}  // namespace yade_ext
