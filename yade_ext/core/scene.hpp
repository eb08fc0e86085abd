// Scene: particle state (structure of arrays), materials, walls, periodic wedge, interactions and
// the ordered engine list. Scene::run(n) executes n steps in C++.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "yade_ext/contact/models.hpp"
#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/interactions.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/snapshot.hpp"
#include "yade_ext/core/thread_governor.hpp"
#include "yade_ext/core/types.hpp"
#include "yade_ext/core/walls.hpp"

namespace yade_ext {

/// Raised when the run becomes unphysical (non-finite state, excessive overlap). Python: BlowUpError.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Scene {
 public:
  Scene();

  // ---- particles (storage order changes when the collider sorts; ids never change) ----------
  std::vector<Vec3> pos, vel, angvel, force, torque;
  std::vector<Real> radius, mass, inv_mass, inv_inertia;
  std::vector<int> material;
  std::vector<BodyKind> kind;
  std::vector<Real> kin_omega;   ///< prescribed Ω about e_z of kinematic particles [rad/s]
  std::vector<Vec3> kin_origin;  ///< position of a kinematic particle at t = 0 (unwrapped) [m]
  std::vector<int> wrap;         ///< net number of −Θ rotations applied by the periodic wedge
  std::vector<Id> id;
  std::vector<Vec3> ref_pos;       ///< positions at the last neighbour-list build
  std::vector<Index> index_of_id;  ///< id → current storage index

  std::size_t size() const { return pos.size(); }
  /// Adds a sphere; returns its id. Mass and moment of inertia from the material density.
  Id add_sphere(const Vec3& position, Real radius, int material, BodyKind kind, Real angular_velocity = 0);
  /// The checks of add_sphere, added to `errors` (so a caller can report more problems at once).
  void check_sphere(Violations& errors, const Vec3& position, Real radius, int material, BodyKind kind,
                    Real angular_velocity) const;

  // ---- materials, walls, periodicity -----------------------------------------------------------
  /// The contact model's material and material-pair constants (contact/models.hpp).
  using Material = EngineModel::Material;
  using Phys = EngineModel::Phys;
  std::vector<Material> materials;
  /// Adds a material; throws ParameterError (and leaves the scene as it was) if the material is
  /// invalid or the model refuses a pair of it with an existing material (the Ip2 step).
  int add_material(const Material& m);
  void set_material(int index, const Material& m);  ///< e.g. switch adhesion on after settling
  /// Mixed contact constants per material pair (Ip2, made once per pair, not per contact).
  const Phys& phys(int a, int b) const { return phys_table_[a * n_materials_ + b]; }
  int n_materials() const { return n_materials_; }
  /// The gap up to which a material pair interacts (the model's interaction_range; 0 = contact only)
  /// [m], and its largest value over the pairs: the pair lists reach that much further.
  Real interaction_range(int a, int b) const { return range_table_[a * n_materials_ + b]; }
  const Real* interaction_range_table() const { return range_table_.data(); }
  Real max_interaction_range() const { return max_range_; }

  std::vector<Wall> walls;
  int add_wall(const Wall& w);

  /// Periodic wedge 0 ≤ φ < Θ; Θ = 0 means not periodic. 0 < Θ ≤ 2π.
  void set_wedge(Real angle);
  Real wedge_angle() const { return wedge_; }
  /// Rotation by s·Θ about e_z (s in [−3, 3]).
  const Mat3& image_rotation(int s) const { return image_rot_[s + 3]; }
  /// Fully periodic box with Lees–Edwards images (periodic_box.hpp); off unless enabled. With the
  /// box on, pair_image holds box image codes (translations) instead of wedge rotations.
  PeriodicBox box;

  // ---- time -------------------------------------------------------------------------------------
  Real time = 0;
  long step = 0;
  Real dt = 0;
  Vec3 gravity = Vec3(0, 0, -9.81);
  /// Largest stable-resolution time step: t_c(stiffest spring, lightest pair)/50 (docs/PHYSICS.md
  /// §3.4); the stiffness is the model's critical_stiffness.
  Real critical_dt(Real fraction = 1.0 / 50) const;

  // ---- interactions (the contact store) ------------------------------------------------------
  Interactions interactions;
  bool force_rebuild = true;  ///< next collider call rebuilds (set at start and after a restart)

  // ---- engines ----------------------------------------------------------------------------------
  std::vector<EnginePtr> engines;
  /// Checks the engine list (one collider, one interaction loop, one integrator, dt > 0, every
  /// material pair has contact physics); throws ParameterError listing everything missing.
  void check() const;
  /// Runs n steps. progress_every > 0 prints a progress line every that many steps.
  /// `interrupt` (optional) is polled after a step at most every 0.2 s of wall time (and at
  /// progress lines); returning true stops the run early, after a complete step.
  void run(long n, long progress_every = 0, const std::function<bool()>& interrupt = {});
  /// What the progress lines say: the phase's name and the step at which the phase (the whole
  /// run, across several run() calls) ends, for its ETA; 0 = the end of this call.
  struct Progress {
    std::string label;
    long end_step = 0;
  };
  Progress progress;

  // ---- diagnostics ------------------------------------------------------------------------------
  Real kinetic_energy() const;  ///< of free particles, translation + rotation [J]
  Real elastic_energy() const;  ///< stored in the contact springs at the last evaluation [J]
  std::size_t contact_count() const;
  /// Largest overlap allowed, as a fraction of the smaller radius (blow-up guard).
  Real max_overlap_fraction = 0.5;

  // ---- snapshots --------------------------------------------------------------------------------
  void particle_snapshot(ParticleSnapshot& out) const;  ///< in id order
  void contact_snapshot(ContactSnapshot& out) const;    ///< active contacts (and pairs apart with a force)

  /// OpenMP threads for run(); 0 = chosen at run time by `thread_governor`, between 1 and the
  /// available cores (OMP_NUM_THREADS or the CPU affinity), from the measured step rate.
  int threads = 0;
  ThreadGovernor thread_governor;
  /// Loops shorter than this run serially: a parallel region costs microseconds, which dominates
  /// small scenes (tests, contact probes). Results do not depend on it (bitwise).
  long parallel_min = 1024;
  /// Touching sphere–sphere contacts go four at a time through the model's AVX2 path where the
  /// model has one and the CPU has AVX2 (contact/batch_lane.hpp), and pass 1 of the pair loop four
  /// pairs at a time (touching_pairs.hpp). The same bits as the scalar path; false forces the
  /// scalar path (benchmarks, tests).
  bool batch_kernel = true;

  void rebuild_index_of_id();
  void refresh_phys_table();

 private:
  Id add_sphere_unchecked(const Vec3& position, Real radius, int material, BodyKind kind,
                          Real angular_velocity);
  Real wedge_ = 0;
  Mat3 image_rot_[7];
  int n_materials_ = 0;
  std::vector<Phys> phys_table_;
  std::vector<Real> range_table_;
  Real max_range_ = 0;
};

}  // namespace yade_ext
