// VTKRecorder: the periodic engine that writes a run for ParaView (docs/PARAVIEW.md). Every
// `every_steps` steps it writes into `directory`
//   particles_NNNNNN.vtu  (always)
//   contacts_NNNNNN.vtu   (contacts = true)
//   walls_NNNNNN.vtp      (walls = true)
// and rewrites particles.pvd / contacts.pvd / walls.pvd, which list every step written so far
// (NNNNNN = step number, zero-padded to at least 6 digits). Formats: yade_ext/io/vtk_writer.hpp.
//
// Step and time convention: the recorder sits after the integrator in the engine list, so in its
// action() the state is the one after this step's integration, i.e. at step scene.step + 1 and
// time scene.time + scene.dt (Scene::run increments both after the engines). That step number
// labels the files and decides whether the recorder is due: with every_steps = k it writes at
// steps k, 2k, ... record() writes the current state outside a run (scene.step, scene.time), e.g.
// the initial state before the first run.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/snapshot.hpp"
#include "yade_ext/io/vtk_writer.hpp"

namespace yade_ext {

class VTKRecorder : public PeriodicEngine {
 public:
  /// Validates everything at once and creates `directory` (ParameterError, form
  /// `VTKRecorder.every_steps = 0 is invalid: must be >= 1`). `append` keeps the entries of .pvd
  /// files already in the directory whose step precedes the first step this recorder writes
  /// (a run resumed from a checkpoint); otherwise the collections start empty.
  VTKRecorder(std::string directory, long every_steps, bool binary = true, bool contacts = true,
              bool walls = true, bool append = false);

  void action(Scene& scene) override;
  std::string name() const override { return "VTKRecorder"; }

  /// Writes the scene's current state now, labelled scene.step at scene.time. Writing a step
  /// already in the collection replaces its entry.
  void record(const Scene& scene);

  void set_every_steps(long every_steps);  ///< validated (>= 1)
  const std::string& directory() const { return directory_; }
  /// Steps written so far (ascending; includes kept entries of an appended collection).
  std::vector<long> steps() const;

  bool binary = true;                ///< raw binary appended + zlib; false: ASCII
  bool contacts = true;              ///< write contacts_NNNNNN.vtu
  bool walls = true;                 ///< write walls_NNNNNN.vtp
  int wall_segments_per_turn = 128;  ///< azimuthal resolution of the wall surfaces

  /// File names of one step, relative to directory().
  static std::string particles_file(long step);
  static std::string contacts_file(long step);
  static std::string walls_file(long step);

 private:
  void write(const Scene& scene, long step, double time);
  void load_existing(long first_step);
  void rewrite_pvd(const std::string& series, const std::map<long, vtk_io::PvdEntry>& entries) const;

  std::string directory_;
  bool append_ = false;
  bool first_write_ = true;
  std::map<long, vtk_io::PvdEntry> particles_pvd_, contacts_pvd_, walls_pvd_;

  // Previous call, for the displacement per second.
  std::vector<Real> previous_phi_;
  std::vector<Real> last_displacement_;
  double previous_time_ = 0;
  bool has_previous_ = false;

  ParticleSnapshot particles_;
  ContactSnapshot contacts_;
};

}  // namespace yade_ext
