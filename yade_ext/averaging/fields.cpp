#include "yade_ext/averaging/fields.hpp"

#include <cmath>
#include <limits>
#include <utility>

namespace yade_ext {
namespace averaging {

const FieldArray* FieldSet::find(const std::string& name) const {
  for (const auto& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

std::string field_unit(const std::string& name) {
  static const std::pair<const char*, const char*> kUnits[] = {
      {"r", "m"},
      {"z", "m"},
      {"volume_fraction", "1"},
      {"density", "kg/m^3"},
      {"momentum", "kg/(m^2 s)"},
      {"velocity", "m/s"},
      {"v_r", "m/s"},
      {"v_phi", "m/s"},
      {"v_z", "m/s"},
      {"omega", "rad/s"},
      {"strain_rate", "1/s"},
      {"sigma", "Pa"},
      {"sigma_contact", "Pa"},
      {"sigma_kinetic", "Pa"},
      {"p", "Pa"},
      {"tau", "Pa"},
  };
  std::string base = name;
  const std::string suffix = "_err";
  if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0)
    base.resize(base.size() - suffix.size());
  for (const auto& u : kUnits)
    if (base == u.first) return u.second;
  return "";
}

std::vector<double> grid_derivative(const std::vector<double>& f, std::size_t nr, std::size_t nz, int axis,
                                    double h) {
  std::vector<double> d(f.size());
  const std::size_t n = axis == 0 ? nr : nz;
  const std::size_t stride = axis == 0 ? nz : 1;
  const std::size_t lines = axis == 0 ? nz : nr;
  for (std::size_t l = 0; l < lines; ++l) {
    const std::size_t base = axis == 0 ? l : l * nz;
    auto at = [&](std::size_t k) { return f[base + k * stride]; };
    for (std::size_t k = 0; k < n; ++k) {
      double v;
      if (n == 2) {
        v = (at(1) - at(0)) / h;
      } else if (k == 0) {
        v = (-3.0 * at(0) + 4.0 * at(1) - at(2)) / (2.0 * h);
      } else if (k == n - 1) {
        v = (3.0 * at(n - 1) - 4.0 * at(n - 2) + at(n - 3)) / (2.0 * h);
      } else {
        v = (at(k + 1) - at(k - 1)) / (2.0 * h);
      }
      d[base + k * stride] = v;
    }
  }
  return d;
}

std::vector<double> strain_rate(const std::vector<double>& r, const std::vector<double>& z,
                                const std::vector<double>& v_phi, bool half) {
  const std::size_t nr = r.size(), nz = z.size();
  const double hr = nr > 1 ? (r.back() - r.front()) / static_cast<double>(nr - 1) : 1.0;
  const double hz = nz > 1 ? (z.back() - z.front()) / static_cast<double>(nz - 1) : 1.0;
  const auto dr = grid_derivative(v_phi, nr, nz, 0, hr);
  const auto dz = grid_derivative(v_phi, nr, nz, 1, hz);
  const double k = half ? 0.5 : 1.0;
  std::vector<double> out(v_phi.size());
  for (std::size_t i = 0; i < nr; ++i) {
    for (std::size_t m = 0; m < nz; ++m) {
      const std::size_t q = i * nz + m;
      if (!(r[i] > 0)) {
        out[q] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      // D_rφ = ½(∂_r v_φ − v_φ/r), D_zφ = ½ ∂_z v_φ (docs/PHYSICS.md §5).
      const double a = dr[q] - v_phi[q] / r[i];
      out[q] = k * std::sqrt(a * a + dz[q] * dz[q]);
    }
  }
  return out;
}

}  // namespace averaging
}  // namespace yade_ext
