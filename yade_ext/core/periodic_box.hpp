// PeriodicBox: a fully periodic, axis-aligned box [0, L_x) × [0, L_y) × [0, L_z) with
// Lees–Edwards images (Lees & Edwards, J. Phys. C 5, 1921 (1972)) for homogeneous simple shear.
//
// Conventions: x is the flow direction, y the gradient direction, z the vorticity direction; the
// mean flow is u(x) = L·x with the velocity gradient
//     L = [[ε̇_x, γ̇, 0], [0, ε̇_y, 0], [0, 0, ε̇_z]],   γ̇ = ∂u_x/∂y,
// the same convention as YADE's Cell.velGrad (row = velocity component, column = derivative).
// The lattice of images is spanned by a1 = (L_x, 0, 0), a2 = (Δ, L_y, 0), a3 = (0, 0, L_z): the image
// of particle j with integer image indices n = (n_x, n_y, n_z) sits at
//     x_j + T(n),   T(n) = (n_x L_x + n_y Δ, n_y L_y, n_z L_z),
// and moves at v_j + U(n), U(n) = (n_y γ̇ L_y, 0, 0): the image across the top face is shifted in x
// by the accumulated offset Δ (dΔ/dt = ε̇_x Δ + γ̇ L_y, kept in [0, L_x) at each neighbour-list
// build) and carries the velocity jump γ̇ L_y.
//
// Velocities are lab-frame velocities (they contain the mean shear flow); a particle that leaves
// through the top face re-enters at the bottom at x − Δ with v_x − γ̇ L_y (and the reverse), so
// that Newton's equation holds unchanged in the lab frame. The normal strain rates ε̇_k (box
// deformation, stress servo) move the particles affinely, x_k → (1 + ε̇_k dt) x_k, outside the
// integrator; the affine dilation velocity is therefore not part of the stored velocities nor of a
// contact's relative velocity (its effect on the contact law is O(ε̇/γ̇)); the overlap, computed
// from the positions, contains it exactly.
#pragma once
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// Image indices n = (n_x, n_y, n_z), |n_x| ≤ 2, |n_y|, |n_z| ≤ 1, packed into one small integer
/// (the pair list's `pair_image`); (0, 0, 0) ↦ 0.
constexpr int kBoxImageOffset = 22;
constexpr int kBoxImageCodes = 45;

inline bool box_image_in_range(int nx, int ny, int nz) {
  return nx >= -2 && nx <= 2 && ny >= -1 && ny <= 1 && nz >= -1 && nz <= 1;
}
inline int box_image_code(int nx, int ny, int nz) {
  return (nx + 2) + 5 * (ny + 1) + 15 * (nz + 1) - kBoxImageOffset;
}
inline void box_image_indices(int code, int& nx, int& ny, int& nz) {
  const int u = code + kBoxImageOffset;
  nx = u % 5 - 2;
  ny = (u / 5) % 3 - 1;
  nz = u / 15 - 1;
}

struct PeriodicBox {
  bool enabled = false;
  Vec3 size = Vec3::Ones();         ///< L = (L_x, L_y, L_z) [m]
  Real shear_rate = 0;              ///< γ̇ = ∂u_x/∂y [1/s]
  Real shear_offset = 0;            ///< Δ: x shift of the image across the top face [m]
  Vec3 strain_rate = Vec3::Zero();  ///< (ε̇_x, ε̇_y, ε̇_z) = L̇_k / L_k of the last step [1/s]
  Real shear_strain = 0;            ///< γ = ∫ γ̇ dt [1]

  Real volume() const { return size.x() * size.y() * size.z(); }
  /// T(n) of image code `code` [m].
  Vec3 image_shift(int code) const {
    int nx, ny, nz;
    box_image_indices(code, nx, ny, nz);
    return Vec3(nx * size.x() + ny * shear_offset, ny * size.y(), nz * size.z());
  }
  /// U(n): velocity of the image relative to the particle [m/s].
  Vec3 image_velocity(int code) const {
    int nx, ny, nz;
    box_image_indices(code, nx, ny, nz);
    return Vec3(ny * (shear_rate * size.y()), 0, 0);
  }
  /// Mean shear flow at x, centred on the box: u = γ̇ (y − L_y/2) e_x [m/s] (fluctuation velocities
  /// v' = v − u are what the kinetic stress and the kinetic energy of the box use).
  Vec3 streaming_velocity(const Vec3& x) const { return Vec3(shear_rate * (x.y() - 0.5 * size.y()), 0, 0); }
  /// Tables of T and U for every code, indexed [code + kBoxImageOffset].
  void image_tables(Vec3 (&shift)[kBoxImageCodes], Vec3 (&velocity)[kBoxImageCodes]) const {
    for (int c = 0; c < kBoxImageCodes; ++c) {
      shift[c] = image_shift(c - kBoxImageOffset);
      velocity[c] = image_velocity(c - kBoxImageOffset);
    }
  }
};

class Scene;
/// Switches the scene to a periodic box of the given size (no wedge, no walls); throws
/// ParameterError naming what is wrong. Particles are wrapped into the box at the next build.
void enable_periodic_box(Scene& scene, const Vec3& size);

}  // namespace yade_ext
