// Plain-data snapshots of the particle state and of the active contacts. They are the one
// interface between the engine and its consumers (averaging, VTK, Python/NumPy, checkpoints), and
// the form a YADE script fills from NumPy arrays so that both hosts feed the same averaging code.
#pragma once
#include <cstdint>
#include <vector>

#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// Particle kinds (also the `kind` column of particles.npz and VTK `group`).
enum class BodyKind : std::uint8_t {
  Free = 0,       ///< mobile, integrated
  Fixed = 1,      ///< never moves (static wall particle)
  Kinematic = 2,  ///< prescribed rotation about e_z (rotating wall particle)
};

struct ParticleSnapshot {
  std::vector<Id> id;
  std::vector<Vec3> position;          ///< [m]
  std::vector<Vec3> velocity;          ///< [m/s]
  std::vector<Vec3> angular_velocity;  ///< [rad/s]
  std::vector<Real> radius;            ///< [m]
  std::vector<Real> mass;              ///< [kg]
  std::vector<std::uint8_t> kind;      ///< BodyKind
  std::vector<Real> phi_unwrapped;     ///< azimuth with the periodic-wedge wraps [rad]
  std::size_t size() const { return id.size(); }
};

/// Partner type of a contact. Body i is always a mobile particle when the contact has one.
enum class PartnerKind : std::uint8_t {
  Mobile = 0,        ///< i–j both mobile: stress by the centre-to-centre line integral
  WallParticle = 1,  ///< j fixed or kinematic: stress from the contact point to r_i
  Wall = 2,          ///< j an analytic wall (id_j = −1 − wall index)
};

struct ContactSnapshot {
  std::vector<Id> id_i, id_j;
  std::vector<Vec3> position_i;       ///< centre of i [m]
  std::vector<Vec3> position_j;       ///< centre of j, or its periodic image in i's frame [m]
  std::vector<Vec3> point;            ///< contact point c [m]
  std::vector<Vec3> normal;           ///< unit normal from j to i
  std::vector<Vec3> force;            ///< total force on i [N]
  std::vector<Real> normal_force;     ///< f_n (> 0 repulsive) [N]
  std::vector<Real> overlap;          ///< δ [m]
  std::vector<Real> max_overlap;      ///< δmax [m]
  std::vector<std::uint8_t> partner;  ///< PartnerKind
  std::size_t size() const { return id_i.size(); }
  void clear();
  void reserve(std::size_t n);
};

}  // namespace yade_ext
