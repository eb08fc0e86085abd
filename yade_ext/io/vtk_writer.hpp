// VTK export for ParaView: particles and the contact network as .vtu, the analytic walls as .vtp
// surfaces, and the .pvd collection that lists a time series. Everything except the tiny .pvd is
// written by the VTK library (vtkXMLUnstructuredGridWriter, vtkXMLPolyDataWriter).
//
// Every file is written under a hidden temporary name in the target directory and then renamed
// onto its final name, so a run killed mid-write never leaves a truncated file behind (rename is
// atomic on POSIX file systems). Array names carry their SI unit in brackets (docs/PARAVIEW.md).
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

#include "yade_ext/core/snapshot.hpp"
#include "yade_ext/core/types.hpp"
#include "yade_ext/core/walls.hpp"

class vtkXMLWriter;

namespace yade_ext {
namespace vtk_io {

/// Raised when a file cannot be written (disk full, directory removed during the run). Input
/// errors found before writing (bad paths given by the user) are ParameterError instead.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct WriteOptions {
  /// true: raw binary appended data, zlib-compressed (compact, the default); false: ASCII (for
  /// reading by eye or diffing).
  bool binary = true;
};

// ---- particles ----------------------------------------------------------------------------------
/// Particle centres as points with one VTK_VERTEX cell each; point data:
///   "id", "group" (0 mobile, 1 static wall particle, 2 rotating wall particle: ParticleSnapshot
///   kind), "radius [m]", "mass [kg]", "velocity [m/s]", "angular_velocity [rad/s]",
///   "displacement_per_second [m/s]".
/// `displacement_per_second` is indexed like the snapshot (id order); empty means all zero.
void write_particles_vtu(const std::string& path, const ParticleSnapshot& particles,
                         const std::vector<Real>& displacement_per_second, const WriteOptions& options = {});

/// Tangential displacement per second r·Δφ/Δt [m/s] between two snapshots, from the unwrapped
/// azimuth (periodic-wedge wraps included), r the current distance from the axis. Particles with
/// no previous value (ids beyond previous.size()) and a non-positive dt give 0.
std::vector<Real> displacement_per_second(const ParticleSnapshot& current,
                                          const std::vector<Real>& previous_phi_unwrapped, Real dt);

// ---- contacts -----------------------------------------------------------------------------------
/// One VTK_LINE cell per active contact, with its own two points: centre of i to centre of j
/// (j's periodic image in i's frame) for particle pairs, centre of i to the contact point for an
/// analytic wall. Cell data: "id_i", "id_j" (−1 − wall index for walls), "partner" (0 mobile,
/// 1 wall particle, 2 analytic wall), "adhesive" (1 where f_n < 0, else 0), "normal_force [N]"
/// (f_n, > 0 repulsive), "overlap [m]", "max_overlap [m]", "force [N]" (total force on i).
void write_contacts_vtu(const std::string& path, const ContactSnapshot& contacts,
                        const WriteOptions& options = {});

// ---- walls --------------------------------------------------------------------------------------
/// Region drawn for the analytic walls: planes are annuli r_min ≤ r ≤ r_max, cylinders span
/// z_min ≤ z ≤ z_max; both over the azimuth 0 ≤ φ ≤ Θ (the wedge, 2π when not periodic).
struct WallExtent {
  Real r_min = 0, r_max = 1;
  Real z_min = 0, z_max = 1;
};

/// The region bounded by the walls, where they are missing by the particles' extent:
/// z from the highest floor plane (side +1) to the lowest lid plane (side −1), a missing one
/// replaced by the particles' extent (z ± radius); r from the largest inner cylinder (side +1) to
/// the smallest outer cylinder (side −1), a missing one replaced by the particles' extent
/// (r ± radius, r_min ≥ 0). Without particles it falls back to the walls' positions and finally
/// to a unit interval, so the result is never degenerate.
WallExtent wall_extent(const ParticleSnapshot& particles, const std::vector<Wall>& walls);

/// Tessellated wall surfaces as polygons (quads; triangles at the axis when r_min = 0), each wall
/// with its own points; normals point into the material. Cell data: "wall_index", "wall_type"
/// (0 plane_z, 1 cylinder), "side", "angular_velocity [rad/s]"; point data: "velocity [m/s]"
/// (surface velocity Ω e_z × x) and "Normals". `wedge_angle` 0 means the full ring.
/// `segments_per_turn` is the azimuthal resolution of a full turn (at least 4 segments per wall).
void write_walls_vtp(const std::string& path, const std::vector<Wall>& walls, Real wedge_angle,
                     const WallExtent& extent, const WriteOptions& options = {}, int segments_per_turn = 128);

// ---- collections --------------------------------------------------------------------------------
struct PvdEntry {
  double time = 0;   ///< simulation time of the step [s]
  std::string file;  ///< path relative to the .pvd file's directory
};

/// Rewrites the whole ParaView collection atomically (temp + rename). VTK has no writer for
/// .pvd, so this is the only hand-written XML; file names are XML-escaped.
void write_pvd(const std::string& path, const std::vector<PvdEntry>& entries);

/// Reads back a .pvd written by write_pvd (or any with one `<DataSet timestep=".." file=".."/>`
/// per line, attributes in any order). A missing file gives an empty list.
std::vector<PvdEntry> read_pvd(const std::string& path);

// ---- plumbing -----------------------------------------------------------------------------------
/// Runs `writer` (input already set) on a temporary name beside `path`, then renames it onto
/// `path`. Throws WriteError naming the file when VTK reports an error. Usable by any XML writer
/// (the averaging engine's fields.vts, too).
void write_atomically(vtkXMLWriter* writer, const std::string& path, const WriteOptions& options);

/// Checks that `directory` exists or can be created and that a file can be created in it; throws
/// ParameterError `<owner>.directory = '<dir>' is invalid: <reason>` otherwise.
void ensure_writable_directory(const std::string& directory, const std::string& owner);

}  // namespace vtk_io
}  // namespace yade_ext
