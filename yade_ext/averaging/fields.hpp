// Time-averaged coarse-grained fields on the (r, z) grid: the in-memory form of fields.npz and
// fields.vts (docs/RUN_DIRECTORY.md), the table of field names and units, and the grid operators
// (strain rate by finite differences, docs/PHYSICS.md §5).
#pragma once
#include <cstddef>
#include <string>
#include <variant>
#include <vector>

namespace yade_ext {
namespace averaging {

/// One field: shape (nr, nz) + `components`, C order; components is {} (scalar), {3} (vector in
/// (r, φ, z)) or {3, 3} (tensor, row-major in (r, φ, z)).
struct FieldArray {
  std::string name;
  std::string unit;  ///< SI unit as written in docs/RUN_DIRECTORY.md ("1" for dimensionless)
  std::vector<std::size_t> components;
  std::vector<double> data;
  std::size_t n_components() const {
    std::size_t n = 1;
    for (auto c : components) n *= c;
    return n;
  }
};

using MetaValue = std::variant<double, long, bool, std::string>;

struct FieldSet {
  std::vector<double> r, z;  ///< grid-point coordinates [m]
  std::vector<FieldArray> arrays;
  std::vector<std::pair<std::string, MetaValue>> metadata;
  std::size_t nr() const { return r.size(); }
  std::size_t nz() const { return z.size(); }
  const FieldArray* find(const std::string& name) const;
};

/// Unit of a fields.npz key (also for `X_err`, which has the unit of X); "" if unknown. The one
/// place where the field names and their units are declared.
std::string field_unit(const std::string& name);

/// Derivative along one axis of a grid function f (nr × nz, C order): central differences inside,
/// second-order one-sided differences at the two ends (first order if the axis has 2 points).
/// axis 0 = r (spacing h), axis 1 = z.
std::vector<double> grid_derivative(const std::vector<double>& f, std::size_t nr, std::size_t nz, int axis,
                                    double h);

/// Strain rate γ̇ = k √((∂_r v_φ − v_φ/r)² + (∂_z v_φ)²) on the grid, with k = ½ when
/// `half` (docs/PHYSICS.md §5, the symmetric strain-rate tensor) and k = 1 otherwise (engineering
/// shear rate). NaN in v_φ propagates to the neighbouring points; r = 0 gives NaN.
std::vector<double> strain_rate(const std::vector<double>& r, const std::vector<double>& z,
                                const std::vector<double>& v_phi, bool half);

}  // namespace averaging
}  // namespace yade_ext
