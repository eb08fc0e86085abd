#include "yade_ext/io/vtk_writer.hpp"

#include <unistd.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "yade_ext/core/parameter.hpp"

namespace fs = std::filesystem;

namespace yade_ext {
namespace vtk_io {
namespace {

/// Hidden temporary beside the target (same directory, so rename stays on one file system); the
/// pid keeps two processes writing into one directory apart.
fs::path temp_name(const fs::path& target) {
  fs::path tmp = target;
  tmp.replace_filename("." + target.filename().string() + ".tmp" + std::to_string(::getpid()));
  return tmp;
}

void rename_onto(const fs::path& tmp, const fs::path& target) {
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw WriteError("cannot write '" + target.string() + "': rename failed (" + reason + ")");
  }
}

vtkNew<vtkDoubleArray> double_array(const char* name, int components, vtkIdType n) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(n);
  return a;
}

vtkNew<vtkIntArray> int_array(const char* name, vtkIdType n) {
  vtkNew<vtkIntArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(1);
  a->SetNumberOfTuples(n);
  return a;
}

vtkNew<vtkTypeInt64Array> id_array(const char* name, vtkIdType n) {
  vtkNew<vtkTypeInt64Array> a;
  a->SetName(name);
  a->SetNumberOfComponents(1);
  a->SetNumberOfTuples(n);
  return a;
}

void set_vec(vtkDoubleArray* a, vtkIdType k, const Vec3& v) {
  a->SetTypedComponent(k, 0, v.x());
  a->SetTypedComponent(k, 1, v.y());
  a->SetTypedComponent(k, 2, v.z());
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string xml_unescape(const std::string& s) {
  static const std::pair<const char*, char> table[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string out;
  for (std::size_t k = 0; k < s.size();) {
    bool done = false;
    if (s[k] == '&') {
      for (const auto& e : table) {
        const std::size_t len = std::strlen(e.first);
        if (s.compare(k, len, e.first) == 0) {
          out += e.second;
          k += len;
          done = true;
          break;
        }
      }
    }
    if (!done) out += s[k++];
  }
  return out;
}

/// Value of attribute `name="..."` in one XML element line; false when absent.
bool attribute(const std::string& line, const std::string& name, std::string& value) {
  std::size_t at = 0;
  while ((at = line.find(name + "=\"", at)) != std::string::npos) {
    // Require a separator before the name, so that `file` does not match `profile`.
    if (at == 0 || line[at - 1] == ' ' || line[at - 1] == '\t') {
      const std::size_t begin = at + name.size() + 2;
      const std::size_t end = line.find('"', begin);
      if (end == std::string::npos) return false;
      value = xml_unescape(line.substr(begin, end - begin));
      return true;
    }
    at += name.size();
  }
  return false;
}

Real resolved_wedge(Real wedge_angle) {
  return (wedge_angle > 0 && wedge_angle < 2 * M_PI) ? wedge_angle : 2 * M_PI;
}

}  // namespace

// ---- plumbing -----------------------------------------------------------------------------------

void write_atomically(vtkXMLWriter* writer, const std::string& path, const WriteOptions& options) {
  if (options.binary) {
    // Raw (not base64) appended data: the most compact encoding VTK's XML readers accept.
    writer->SetDataModeToAppended();
    writer->EncodeAppendedDataOff();
    writer->SetCompressorTypeToZLib();
  } else {
    writer->SetDataModeToAscii();
    writer->SetCompressorTypeToNone();
  }
  // 64-bit block headers: files over 4 GiB stay readable.
  writer->SetHeaderTypeToUInt64();
  const fs::path target(path);
  const fs::path tmp = temp_name(target);
  writer->SetFileName(tmp.c_str());
  const int ok = writer->Write();
  if (ok != 1 || writer->GetErrorCode() != 0) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw WriteError("cannot write '" + path + "': VTK writer failed (error code " +
                     std::to_string(writer->GetErrorCode()) + ")");
  }
  rename_onto(tmp, target);
}

void ensure_writable_directory(const std::string& directory, const std::string& owner) {
  auto fail = [&](const std::string& reason) {
    throw ParameterError(owner + ".directory = '" + directory + "' is invalid: " + reason);
  };
  if (directory.empty()) fail("must not be empty");
  std::error_code ec;
  const fs::path dir(directory);
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) fail("exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) fail("cannot create it (" + ec.message() + ")");
  const fs::path probe = dir / (".write_probe.tmp" + std::to_string(::getpid()));
  {
    std::ofstream f(probe);
    if (!f) fail("cannot create files in it (" + std::string(std::strerror(errno)) + ")");
  }
  fs::remove(probe, ec);
}

// ---- particles ----------------------------------------------------------------------------------

std::vector<Real> displacement_per_second(const ParticleSnapshot& current,
                                          const std::vector<Real>& previous_phi_unwrapped, Real dt) {
  std::vector<Real> out(current.size(), 0.0);
  if (!(dt > 0)) return out;
  const std::size_t n = std::min(current.size(), previous_phi_unwrapped.size());
  for (std::size_t q = 0; q < n; ++q) {
    const Vec3& x = current.position[q];
    out[q] = std::hypot(x.x(), x.y()) * (current.phi_unwrapped[q] - previous_phi_unwrapped[q]) / dt;
  }
  return out;
}

void write_particles_vtu(const std::string& path, const ParticleSnapshot& p,
                         const std::vector<Real>& displacement_per_second, const WriteOptions& options) {
  const vtkIdType n = static_cast<vtkIdType>(p.size());
  if (!displacement_per_second.empty() && displacement_per_second.size() != p.size()) {
    throw ParameterError("write_particles_vtu: displacement_per_second has " +
                         std::to_string(displacement_per_second.size()) + " values for " +
                         std::to_string(p.size()) + " particles");
  }
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  vtkNew<vtkCellArray> cells;
  cells->AllocateExact(n, n);
  auto id = id_array("id", n);
  auto group = int_array("group", n);
  auto radius = double_array("radius [m]", 1, n);
  auto mass = double_array("mass [kg]", 1, n);
  auto velocity = double_array("velocity [m/s]", 3, n);
  auto spin = double_array("angular_velocity [rad/s]", 3, n);
  auto dps = double_array("displacement_per_second [m/s]", 1, n);
  for (vtkIdType k = 0; k < n; ++k) {
    const std::size_t q = static_cast<std::size_t>(k);
    points->SetPoint(k, p.position[q].data());
    cells->InsertNextCell(1, &k);
    id->SetValue(k, p.id[q]);
    group->SetValue(k, p.kind[q]);
    radius->SetValue(k, p.radius[q]);
    mass->SetValue(k, p.mass[q]);
    set_vec(velocity, k, p.velocity[q]);
    set_vec(spin, k, p.angular_velocity[q]);
    dps->SetValue(k, displacement_per_second.empty() ? 0.0 : displacement_per_second[q]);
  }
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  grid->SetCells(VTK_VERTEX, cells);
  vtkPointData* pd = grid->GetPointData();
  pd->AddArray(id);
  pd->AddArray(group);
  pd->AddArray(radius);
  pd->AddArray(mass);
  pd->AddArray(velocity);
  pd->AddArray(spin);
  pd->AddArray(dps);
  pd->SetActiveScalars("radius [m]");  // the Glyph filter's default scale array
  pd->SetActiveVectors("velocity [m/s]");
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetInputData(grid);
  write_atomically(writer, path, options);
}

// ---- contacts -----------------------------------------------------------------------------------

void write_contacts_vtu(const std::string& path, const ContactSnapshot& c, const WriteOptions& options) {
  const vtkIdType n = static_cast<vtkIdType>(c.size());
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(2 * n);
  vtkNew<vtkCellArray> cells;
  cells->AllocateExact(n, 2 * n);
  auto id_i = id_array("id_i", n);
  auto id_j = id_array("id_j", n);
  auto partner = int_array("partner", n);
  auto adhesive = int_array("adhesive", n);
  auto fn = double_array("normal_force [N]", 1, n);
  auto overlap = double_array("overlap [m]", 1, n);
  auto max_overlap = double_array("max_overlap [m]", 1, n);
  auto force = double_array("force [N]", 3, n);
  for (vtkIdType k = 0; k < n; ++k) {
    const std::size_t q = static_cast<std::size_t>(k);
    const bool wall = c.partner[q] == static_cast<std::uint8_t>(PartnerKind::Wall);
    // A wall has no centre: the line ends where the force acts.
    const Vec3& end = wall ? c.point[q] : c.position_j[q];
    points->SetPoint(2 * k, c.position_i[q].data());
    points->SetPoint(2 * k + 1, end.data());
    const vtkIdType line[2] = {2 * k, 2 * k + 1};
    cells->InsertNextCell(2, line);
    id_i->SetValue(k, c.id_i[q]);
    id_j->SetValue(k, c.id_j[q]);
    partner->SetValue(k, c.partner[q]);
    adhesive->SetValue(k, c.normal_force[q] < 0 ? 1 : 0);
    fn->SetValue(k, c.normal_force[q]);
    overlap->SetValue(k, c.overlap[q]);
    max_overlap->SetValue(k, c.max_overlap[q]);
    set_vec(force, k, c.force[q]);
  }
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  grid->SetCells(VTK_LINE, cells);
  vtkCellData* cd = grid->GetCellData();
  cd->AddArray(id_i);
  cd->AddArray(id_j);
  cd->AddArray(partner);
  cd->AddArray(adhesive);
  cd->AddArray(fn);
  cd->AddArray(overlap);
  cd->AddArray(max_overlap);
  cd->AddArray(force);
  cd->SetActiveScalars("normal_force [N]");
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetInputData(grid);
  write_atomically(writer, path, options);
}

// ---- walls --------------------------------------------------------------------------------------

WallExtent wall_extent(const ParticleSnapshot& p, const std::vector<Wall>& walls) {
  const Real inf = std::numeric_limits<Real>::infinity();
  Real pr_lo = inf, pr_hi = -inf, pz_lo = inf, pz_hi = -inf;
  for (std::size_t q = 0; q < p.size(); ++q) {
    const Vec3& x = p.position[q];
    const Real r = std::hypot(x.x(), x.y());
    pr_lo = std::min(pr_lo, r - p.radius[q]);
    pr_hi = std::max(pr_hi, r + p.radius[q]);
    pz_lo = std::min(pz_lo, x.z() - p.radius[q]);
    pz_hi = std::max(pz_hi, x.z() + p.radius[q]);
  }
  // Innermost surfaces that bound the material: the highest floor (side +1) and lowest lid
  // (side −1) plane, the largest inner (side +1) and smallest outer (side −1) cylinder.
  Real floor = -inf, lid = inf, inner = -inf, outer = inf, cyl_hi = -inf, plane_lo = inf;
  for (const Wall& w : walls) {
    if (w.type == Wall::Type::PlaneZ) {
      if (w.side > 0)
        floor = std::max(floor, w.position);
      else
        lid = std::min(lid, w.position);
      plane_lo = std::min(plane_lo, w.position);
    } else {
      if (w.side > 0)
        inner = std::max(inner, w.position);
      else
        outer = std::min(outer, w.position);
      cyl_hi = std::max(cyl_hi, w.position);
    }
  }
  Real z_lo = std::isfinite(floor) ? floor : pz_lo;
  Real z_hi = std::isfinite(lid) ? lid : pz_hi;
  WallExtent e;
  e.r_min = std::isfinite(inner) ? inner : (std::isfinite(pr_lo) ? std::max<Real>(0, pr_lo) : 0);
  e.r_max = std::isfinite(outer) ? outer : (std::isfinite(pr_hi) ? pr_hi : cyl_hi);
  if (!std::isfinite(e.r_max) || !(e.r_max > e.r_min)) e.r_max = e.r_min + 1;
  if (!(z_hi > z_lo)) {
    // No particles and at most one plane: a cylinder as tall as the annulus is wide.
    const Real z0 = std::isfinite(z_lo) ? z_lo : (std::isfinite(plane_lo) ? plane_lo : 0);
    z_lo = z0;
    z_hi = z0 + (e.r_max - e.r_min);
  }
  e.z_min = z_lo;
  e.z_max = z_hi;
  return e;
}

void write_walls_vtp(const std::string& path, const std::vector<Wall>& walls, Real wedge_angle,
                     const WallExtent& extent, const WriteOptions& options, int segments_per_turn) {
  Violations errors("write_walls_vtp");
  if (segments_per_turn < 4) errors.add("segments_per_turn", segments_per_turn, "must be >= 4");
  if (!(extent.r_min >= 0) || !(extent.r_max > extent.r_min))
    errors.add_message("extent must have 0 <= r_min < r_max");
  if (!(extent.z_max > extent.z_min)) errors.add_message("extent must have z_min < z_max");
  errors.throw_if_any();

  const Real theta = resolved_wedge(wedge_angle);
  const bool full = theta >= 2 * M_PI;
  const int n_seg = std::max(4, static_cast<int>(std::ceil(segments_per_turn * theta / (2 * M_PI))));
  const int n_col = full ? n_seg : n_seg + 1;  // azimuthal point columns (a full ring closes up)
  auto column = [&](int k) { return k % n_col; };

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  vtkNew<vtkCellArray> polys;
  auto velocity = double_array("velocity [m/s]", 3, 0);
  auto normals = double_array("Normals", 3, 0);
  auto wall_index = int_array("wall_index", 0);
  auto wall_type = int_array("wall_type", 0);
  auto side = int_array("side", 0);
  auto omega = double_array("angular_velocity [rad/s]", 1, 0);

  auto add_point = [&](const Vec3& x, const Vec3& normal, const Wall& w) {
    velocity->InsertNextTuple(w.surface_velocity(x).data());
    normals->InsertNextTuple(normal.data());
    return points->InsertNextPoint(x.data());
  };
  auto add_cell = [&](std::initializer_list<vtkIdType> ids, std::size_t index, const Wall& w) {
    // The listed order gives the normal along side·(e_z or e_r); reverse it for side −1 so that
    // the polygon normal (right-hand rule) points into the material, like "Normals".
    std::vector<vtkIdType> v(ids);
    if (w.side < 0) std::reverse(v.begin(), v.end());
    polys->InsertNextCell(static_cast<vtkIdType>(v.size()), v.data());
    wall_index->InsertNextValue(static_cast<int>(index));
    wall_type->InsertNextValue(static_cast<int>(w.type));
    side->InsertNextValue(w.side);
    omega->InsertNextValue(w.angular_velocity);
  };

  for (std::size_t index = 0; index < walls.size(); ++index) {
    const Wall& w = walls[index];
    const vtkIdType base = points->GetNumberOfPoints();
    if (w.type == Wall::Type::PlaneZ) {
      const Vec3 normal(0, 0, w.side > 0 ? 1 : -1);
      const bool disc = extent.r_min <= 0;
      // Columns of (inner, outer) points; a disc reaching the axis has one centre point instead.
      if (disc) add_point(Vec3(0, 0, w.position), normal, w);
      const vtkIdType first = points->GetNumberOfPoints();
      for (int k = 0; k < n_col; ++k) {
        const Real phi = theta * k / n_seg;
        const Vec3 er(std::cos(phi), std::sin(phi), 0);
        if (!disc) add_point(extent.r_min * er + Vec3(0, 0, w.position), normal, w);
        add_point(extent.r_max * er + Vec3(0, 0, w.position), normal, w);
      }
      const int per = disc ? 1 : 2;
      for (int k = 0; k < n_seg; ++k) {
        const vtkIdType a = first + per * column(k), b = first + per * column(k + 1);
        if (disc) {
          add_cell({base, a, b}, index, w);  // e_r × e_φ = e_z
        } else {
          add_cell({a, a + 1, b + 1, b}, index, w);
        }
      }
    } else {
      const Real s = w.side > 0 ? 1 : -1;
      for (int k = 0; k < n_col; ++k) {
        const Real phi = theta * k / n_seg;
        const Vec3 er(std::cos(phi), std::sin(phi), 0);
        add_point(w.position * er + Vec3(0, 0, extent.z_min), s * er, w);
        add_point(w.position * er + Vec3(0, 0, extent.z_max), s * er, w);
      }
      for (int k = 0; k < n_seg; ++k) {
        const vtkIdType a = base + 2 * column(k), b = base + 2 * column(k + 1);
        add_cell({a, b, b + 1, a + 1}, index, w);  // e_φ × e_z = e_r
      }
    }
  }

  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(polys);
  poly->GetPointData()->AddArray(velocity);
  poly->GetPointData()->SetNormals(normals);
  vtkCellData* cd = poly->GetCellData();
  cd->AddArray(wall_index);
  cd->AddArray(wall_type);
  cd->AddArray(side);
  cd->AddArray(omega);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputData(poly);
  write_atomically(writer, path, options);
}

// ---- collections --------------------------------------------------------------------------------

void write_pvd(const std::string& path, const std::vector<PvdEntry>& entries) {
  const fs::path target(path);
  const fs::path tmp = temp_name(target);
  {
    std::ofstream f(tmp);
    if (!f) {
      throw WriteError("cannot write '" + path + "': " + std::strerror(errno));
    }
    f.precision(17);  // round-trips a double
    f << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "  <Collection>\n";
    for (const auto& e : entries) {
      f << "    <DataSet timestep=\"" << e.time << "\" group=\"\" part=\"0\" file=\"" << xml_escape(e.file)
        << "\"/>\n";
    }
    f << "  </Collection>\n</VTKFile>\n";
    f.flush();
    if (!f) {
      std::error_code ignore;
      fs::remove(tmp, ignore);
      throw WriteError("cannot write '" + path + "': write failed");
    }
  }
  rename_onto(tmp, target);
}

std::vector<PvdEntry> read_pvd(const std::string& path) {
  std::vector<PvdEntry> out;
  std::ifstream f(path);
  if (!f) return out;
  std::string line;
  while (std::getline(f, line)) {
    if (line.find("<DataSet") == std::string::npos) continue;
    PvdEntry e;
    std::string t;
    if (!attribute(line, "file", e.file)) continue;
    if (attribute(line, "timestep", t)) {
      try {
        e.time = std::stod(t);
      } catch (const std::exception&) {
        e.time = 0;
      }
    }
    out.push_back(e);
  }
  return out;
}

}  // namespace vtk_io
}  // namespace yade_ext
