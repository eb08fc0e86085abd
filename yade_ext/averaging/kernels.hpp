// Coarse-graining kernels for φ-symmetric (toroidal) averaging on (r, z) points (docs/PHYSICS.md §6.1).
// Header-only, no engine includes: the functions the unit tests call directly.
//
// Every kernel Φ(r, z | r_s, z_s) is a volume density [1/m³] of one source (a particle centre or a
// quadrature point of a contact branch) seen from the grid point (r, z); it is normalised so that
// ∫∫ Φ · Θ r dr dz = 1 over the wedge of angle Θ (only the sources inside the wedge are summed).
#pragma once
#include <cmath>
#include <string>

namespace yade_ext {
namespace averaging {

enum class KernelType : int {
  Gauss = 0,  ///< ring-averaged 3-D Gaussian of width w, cut off at c = 3w and renormalised
  Lucy = 1,   ///< 2-D Lucy polynomial in (r, z) of cut-off c = 3w, divided by Θ r
  Bin = 2,    ///< plain binning: 1/V_b for the bin (centred on the grid point) holding the source
};

inline const char* kernel_name(KernelType k) {
  switch (k) {
    case KernelType::Gauss: return "gauss";
    case KernelType::Lucy: return "lucy";
    case KernelType::Bin: return "bin";
  }
  return "?";
}
/// Returns false if `name` is not a kernel name.
inline bool parse_kernel(const std::string& name, KernelType& out) {
  if (name == "gauss") {
    out = KernelType::Gauss;
    return true;
  }
  if (name == "lucy") {
    out = KernelType::Lucy;
    return true;
  }
  if (name == "bin") {
    out = KernelType::Bin;
    return true;
  }
  return false;
}

/// Cut-off of every kernel in units of the width w (MercuryDPM's default for Gaussians).
constexpr double kCutoffInWidths = 3.0;

/// Exponentially scaled modified Bessel function of order 0, I0e(x) = e^{−x} I0(x), for x ≥ 0
/// (negative x use |x|; I0 is even). Power series (all terms positive, no cancellation) below
/// x = 40, the asymptotic series e^{−x} I0(x) = (2πx)^{−1/2} Σ_k [(2k−1)!!]² / (k! (8x)^k) above
/// (Abramowitz & Stegun 9.7.1); both to ~1e-16 relative.
inline double bessel_i0e(double x) {
  x = std::fabs(x);
  if (x < 40.0) {
    const double q = 0.25 * x * x;
    double term = 1.0, sum = 1.0;
    for (int k = 1; k < 200; ++k) {
      term *= q / (static_cast<double>(k) * k);
      sum += term;
      if (term < 1e-17 * sum) break;
    }
    return sum * std::exp(-x);
  }
  double term = 1.0, sum = 1.0;
  for (int k = 1; k < 40; ++k) {
    const double t = 2.0 * k - 1.0;
    term *= t * t / (8.0 * k * x);
    sum += term;
    if (term < 1e-17 * sum) break;
  }
  return sum / std::sqrt(2.0 * M_PI * x);
}

/// Constant prefactor of the ring-averaged Gaussian, (2π/Θ)(2πw²)^{−3/2} / (1 − e^{−c²/2w²}).
/// The last factor renormalises the (r, z)-disc cut at c (MercuryCG `getGaussPrefactor`).
inline double gauss_prefactor(double width, double cutoff, double wedge) {
  const double w2 = width * width;
  const double cut = 1.0 - std::exp(-cutoff * cutoff / (2.0 * w2));
  return (2.0 * M_PI / wedge) * std::pow(2.0 * M_PI * w2, -1.5) / cut;
}

/// The radial factor of the ring-averaged Gaussian at grid radius r for a source at r_s (without
/// the z factor exp(−Δz²/2w²) and without the prefactor):
///   exp(−(r − r_s)²/2w²) · I0e(r r_s / w²),
/// which is the φ-average of exp(−|x − x_s|²_(r,φ)/2w²) over a full turn (docs/PHYSICS.md §6.1).
inline double gauss_radial(double r, double r_s, double width) {
  const double w2 = width * width;
  const double d = r - r_s;
  return std::exp(-d * d / (2.0 * w2)) * bessel_i0e(r * r_s / w2);
}

/// Full ring-averaged Gaussian Φ(r, z | r_s, z_s) [1/m³] with cut-off c in the (r, z) plane.
inline double gauss_kernel(double r, double z, double r_s, double z_s, double width, double cutoff,
                           double wedge) {
  const double dz = z - z_s, dr = r - r_s;
  if (dr * dr + dz * dz >= cutoff * cutoff) return 0.0;
  return gauss_prefactor(width, cutoff, wedge) * gauss_radial(r, r_s, width) *
         std::exp(-dz * dz / (2.0 * width * width));
}

/// 2-D Lucy polynomial φ₂D(s) = 5/(πc²) (1 + 3q)(1 − q)³, q = s/c < 1 (= 5/(πc²)(−3q⁴ + 8q³ −
/// 6q² + 1) of MercuryCG); ∫ φ₂D dA = 1.
inline double lucy_2d(double s, double cutoff) {
  const double q = s / cutoff;
  if (q >= 1.0) return 0.0;
  const double omq = 1.0 - q;
  return 5.0 / (M_PI * cutoff * cutoff) * (1.0 + 3.0 * q) * omq * omq * omq;
}

/// Lucy kernel as a volume density: φ₂D / (Θ r), r at the grid point (mass-conserving on a grid:
/// Σ Φ Θ r Δr Δz = Σ φ₂D Δr Δz). Needs r > 0.
inline double lucy_kernel(double r, double z, double r_s, double z_s, double cutoff, double wedge) {
  const double s = std::hypot(r - r_s, z - z_s);
  return lucy_2d(s, cutoff) / (wedge * r);
}

/// Volume of the torus cell (bin) around a grid point: (Θ/2)(r_hi² − r_lo²) Δz, with
/// r_lo = max(0, r − Δr/2), r_hi = r + Δr/2.
inline double bin_volume(double r, double dr, double dz, double wedge) {
  const double lo = std::fmax(0.0, r - 0.5 * dr), hi = r + 0.5 * dr;
  return 0.5 * wedge * (hi * hi - lo * lo) * dz;
}

/// 4-point Gauss–Legendre rule on [0, 1] (nodes and weights; the weights sum to 1).
struct GaussLegendre4 {
  static constexpr int n = 4;
  static constexpr double node[4] = {0.5 - 0.5 * 0.8611363115940526, 0.5 - 0.5 * 0.3399810435848563,
                                     0.5 + 0.5 * 0.3399810435848563, 0.5 + 0.5 * 0.8611363115940526};
  static constexpr double weight[4] = {0.5 * 0.3478548451374538, 0.5 * 0.6521451548625461,
                                       0.5 * 0.6521451548625461, 0.5 * 0.3478548451374538};
};

}  // namespace averaging
}  // namespace yade_ext
