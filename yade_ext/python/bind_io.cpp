// Bindings of the VTK export: the VTKRecorder engine and one-shot writers (docs/PARAVIEW.md).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>

#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/io/vtk_recorder.hpp"
#include "yade_ext/io/vtk_writer.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace yade_ext {
namespace {

/// str or os.PathLike → path string.
std::string to_path(const py::object& o) {
  return py::cast<std::string>(py::module_::import("os").attr("fspath")(o));
}

/// A one-shot writer's target must be in an existing directory: say so as bad input, before VTK
/// reports a generic write failure.
std::string checked_target(const py::object& path, const char* function) {
  const std::string p = to_path(path);
  const fs::path parent = fs::path(p).parent_path();
  std::error_code ec;
  if (p.empty() || fs::is_directory(p, ec) || (!parent.empty() && !fs::is_directory(parent, ec))) {
    throw ParameterError(std::string(function) + ": path = '" + p +
                         "' is invalid: must be a file name in an existing directory");
  }
  return p;
}

vtk_io::WallExtent extent_from(const Scene& scene, const ParticleSnapshot& ps, const py::object& r_range,
                               const py::object& z_range) {
  vtk_io::WallExtent e = vtk_io::wall_extent(ps, scene.walls);
  if (!r_range.is_none()) {
    auto r = py::cast<std::pair<double, double>>(r_range);
    e.r_min = r.first;
    e.r_max = r.second;
  }
  if (!z_range.is_none()) {
    auto z = py::cast<std::pair<double, double>>(z_range);
    e.z_min = z.first;
    e.z_max = z.second;
  }
  return e;
}

}  // namespace

void bind_io(py::module_& m) {
  py::register_exception<vtk_io::WriteError>(m, "VTKWriteError", PyExc_OSError);

  py::class_<VTKRecorder, PeriodicEngine, std::shared_ptr<VTKRecorder>>(m, "VTKRecorder", R"doc(
Periodic engine writing the run for ParaView into ``directory`` (created if missing):
``particles_NNNNNN.vtu``, ``contacts_NNNNNN.vtu`` (contacts=True), ``walls_NNNNNN.vtp``
(walls=True) and the collections ``particles.pvd``, ``contacts.pvd``, ``walls.pvd`` listing every
step written (rewritten atomically each time). Put it after the integrator: the files hold the
state after the step's integration, labelled with step ``scene.step + 1`` at ``scene.time +
scene.dt``, written when that step is a multiple of ``every_steps``.

Parameters: directory (str or path), every_steps (>= 1), binary (True: raw binary appended +
zlib; False: ASCII), contacts, walls (write those series), append (keep the entries of existing
.pvd files that precede the first step written: for a run resumed from a checkpoint).
Array names and units: docs/PARAVIEW.md.)doc")
      .def(py::init([](const py::object& directory, long every_steps, bool binary, bool contacts, bool walls,
                       bool append) {
             return std::make_shared<VTKRecorder>(to_path(directory), every_steps, binary, contacts, walls,
                                                  append);
           }),
           py::arg("directory"), py::arg("every_steps"), py::arg("binary") = true, py::arg("contacts") = true,
           py::arg("walls") = true, py::arg("append") = false)
      .def_property(
          "every_steps", [](const VTKRecorder& r) { return r.every_steps; }, &VTKRecorder::set_every_steps,
          "write every that many steps (>= 1)")
      .def_property_readonly("directory", &VTKRecorder::directory)
      .def_readwrite("binary", &VTKRecorder::binary, "True: binary appended (zlib); False: ASCII")
      .def_readwrite("contacts", &VTKRecorder::contacts, "write contacts_NNNNNN.vtu")
      .def_readwrite("walls", &VTKRecorder::walls, "write walls_NNNNNN.vtp")
      .def_property(
          "wall_segments_per_turn", [](const VTKRecorder& r) { return r.wall_segments_per_turn; },
          [](VTKRecorder& r, int n) {
            if (n < 4)
              throw ParameterError("VTKRecorder.wall_segments_per_turn = " + std::to_string(n) +
                                   " is invalid: must be >= 4");
            r.wall_segments_per_turn = n;
          },
          "azimuthal segments of a full turn of a wall surface")
      .def_property_readonly("steps", &VTKRecorder::steps, "steps written so far (ascending)")
      .def(
          "record",
          [](VTKRecorder& r, const Scene& s) {
            py::gil_scoped_release release;
            r.record(s);
          },
          py::arg("scene"), "write the current state now (step scene.step, time scene.time)")
      .def_static("particles_file", &VTKRecorder::particles_file, py::arg("step"))
      .def_static("contacts_file", &VTKRecorder::contacts_file, py::arg("step"))
      .def_static("walls_file", &VTKRecorder::walls_file, py::arg("step"))
      .def("__repr__", [](const VTKRecorder& r) {
        return "VTKRecorder(directory='" + r.directory() + "', every_steps=" + std::to_string(r.every_steps) +
               ")";
      });

  m.def(
      "write_particles_vtu",
      [](const Scene& s, const py::object& path, bool binary, const py::object& dps) {
        const std::string p = checked_target(path, "write_particles_vtu");
        ParticleSnapshot ps;
        s.particle_snapshot(ps);
        std::vector<Real> d;
        if (!dps.is_none()) {
          auto a = py::cast<py::array_t<double, py::array::c_style | py::array::forcecast>>(dps);
          if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != ps.size())
            throw ParameterError("write_particles_vtu: displacement_per_second must have shape (" +
                                 std::to_string(ps.size()) + ",) in id order");
          d.assign(a.data(), a.data() + a.shape(0));
        }
        py::gil_scoped_release release;
        vtk_io::write_particles_vtu(p, ps, d, vtk_io::WriteOptions{binary});
      },
      py::arg("scene"), py::arg("path"), py::arg("binary") = true,
      py::arg("displacement_per_second") = py::none(),
      "Write the particles as .vtu (point data: id, group, radius [m], mass [kg], "
      "velocity [m/s], angular_velocity [rad/s], displacement_per_second [m/s]). "
      "displacement_per_second: (N,) [m/s] in id order, default zeros.");

  m.def(
      "write_contacts_vtu",
      [](const Scene& s, const py::object& path, bool binary) {
        const std::string p = checked_target(path, "write_contacts_vtu");
        py::gil_scoped_release release;
        ContactSnapshot cs;
        s.contact_snapshot(cs);
        vtk_io::write_contacts_vtu(p, cs, vtk_io::WriteOptions{binary});
      },
      py::arg("scene"), py::arg("path"), py::arg("binary") = true,
      "Write the active contacts as line cells (.vtu; cell data: id_i, id_j, partner, adhesive, "
      "normal_force [N], overlap [m], max_overlap [m], force [N]).");

  m.def(
      "wall_extent",
      [](const Scene& s) {
        ParticleSnapshot ps;
        s.particle_snapshot(ps);
        const vtk_io::WallExtent e = vtk_io::wall_extent(ps, s.walls);
        py::dict d;
        d["r_min"] = e.r_min;
        d["r_max"] = e.r_max;
        d["z_min"] = e.z_min;
        d["z_max"] = e.z_max;
        return d;
      },
      py::arg("scene"),
      "Region in which write_walls_vtp draws the walls [m]: dict r_min, r_max, z_min, z_max.");

  m.def(
      "write_walls_vtp",
      [](const Scene& s, const py::object& path, bool binary, const py::object& r_range,
         const py::object& z_range, int segments_per_turn) {
        const std::string p = checked_target(path, "write_walls_vtp");
        ParticleSnapshot ps;
        s.particle_snapshot(ps);
        const vtk_io::WallExtent e = extent_from(s, ps, r_range, z_range);
        py::gil_scoped_release release;
        vtk_io::write_walls_vtp(p, s.walls, s.wedge_angle(), e, vtk_io::WriteOptions{binary},
                                segments_per_turn);
      },
      py::arg("scene"), py::arg("path"), py::arg("binary") = true, py::arg("r_range") = py::none(),
      py::arg("z_range") = py::none(), py::arg("segments_per_turn") = 128,
      "Write the analytic walls as polygon surfaces (.vtp) over the wedge. r_range (planes) and "
      "z_range (cylinders) as (min, max) [m]; default wall_extent(scene).");

  m.def(
      "write_pvd",
      [](const py::object& path, const std::vector<std::pair<double, std::string>>& entries) {
        const std::string p = checked_target(path, "write_pvd");
        std::vector<vtk_io::PvdEntry> list;
        for (const auto& e : entries) list.push_back({e.first, e.second});
        vtk_io::write_pvd(p, list);
      },
      py::arg("path"), py::arg("entries"),
      "Write a ParaView collection atomically; entries: [(time [s], file relative to the "
      ".pvd)].");

  m.def(
      "read_pvd",
      [](const py::object& path) {
        std::vector<std::pair<double, std::string>> out;
        for (const auto& e : vtk_io::read_pvd(to_path(path))) out.emplace_back(e.time, e.file);
        return out;
      },
      py::arg("path"), "Entries [(time [s], file)] of a .pvd; [] when the file does not exist.");
}

}  // namespace yade_ext
