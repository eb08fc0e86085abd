// ToroidalAverager: coarse-grained continuum fields on toroidal (r, z) grid points, accumulated
// from particle and contact snapshots while the run goes on (docs/PHYSICS.md §5–6).
//
//  * ToroidalAveragerCore — the host-independent part: configuration, accumulation of the primary
//    fields of each snapshot into time-window sums (with block sums for standard errors), and
//    finalize() into the fields of docs/RUN_DIRECTORY.md. Fed by our engine and by the NumPy host
//    (YADE scripts) with the same ParticleSnapshot / ContactSnapshot, so both give identical bits.
//  * ToroidalAverager — the engine of the loop: every `every_steps` steps inside [t_start, t_end]
//    it takes a snapshot of the scene and accumulates it.
//
// Primary fields per snapshot (sums over sources, each weighted by the kernel Φ [1/m³]):
//   ν = Σ V_i Φ_i, ρ = Σ m_i Φ_i, j = Σ m_i v_i Φ_i, k = Σ m_i v_i v_i Φ_i (free particles only),
//   σ^c = Σ_contacts f ⊗ b ψ (ψ = ∫_0^1 Φ(x(s)) ds along the branch b; compression positive),
// all vectors and tensors in the local (r, φ, z) basis of the source point. Time averages are
// ratios of averages (V = ⟨j⟩/⟨ρ⟩, σ^k = ⟨k⟩ − ⟨j⟩⟨j⟩/⟨ρ⟩).
//
// Determinism: sources are bucketed by grid row in source order and every grid row is summed by
// one thread in that order, so the result is bitwise identical for any OpenMP thread count.
#pragma once
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "yade_ext/averaging/fields.hpp"
#include "yade_ext/averaging/kernels.hpp"
#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/snapshot.hpp"

namespace yade_ext {
namespace averaging {

/// Which part of the contact force enters the contact stress.
enum class StressForces : int {
  Normal = 0,  ///< (f·n) n only — the paper's default ("we disregard the (small) tangential forces")
  Full = 1,    ///< the total force f_n n + f_t (σ^c is then not symmetric)
};
inline const char* stress_forces_name(StressForces s) {
  return s == StressForces::Normal ? "normal" : "full";
}
bool parse_stress_forces(const std::string& name, StressForces& out);

struct AveragerConfig {
  /// Real-valued parameters, declared once (name, symbol, unit, default, range, doc).
  enum Field : int {
    kRMin,
    kRMax,
    kNr,
    kZMin,
    kZMax,
    kNz,
    kWidth,
    kWedge,
    kTStart,
    kTEnd,
    kEverySteps,
    kNBlocks,
    kNumFields
  };
  static const std::array<ParameterSpec, kNumFields>& specs();

  double r_min = 0, r_max = 0;
  long nr = 0;
  double z_min = 0, z_max = 0;
  long nz = 0;
  double width = 0;
  /// Wedge angle Θ [rad]; 0 or 2π = full ring; NaN = not set yet (the engine takes the scene's).
  double wedge = std::numeric_limits<double>::quiet_NaN();
  double t_start = 0;
  double t_end = std::numeric_limits<double>::infinity();
  long every_steps = 25000;
  long n_blocks = 4;
  KernelType kernel = KernelType::Gauss;
  StressForces stress_forces = StressForces::Normal;
  bool strain_rate_half = true;

  double get(Field f) const;
  void set(Field f, double v);  ///< no validation; call validate()
  /// Throws ParameterError listing every violation (form `ToroidalAverager.width = -1 is invalid:
  /// must be > 0`).
  void validate() const;
  bool wedge_set() const { return !std::isnan(wedge); }
  double cutoff() const { return kCutoffInWidths * width; }
  double dr() const { return (r_max - r_min) / static_cast<double>(nr - 1); }
  double dz() const { return (z_max - z_min) / static_cast<double>(nz - 1); }
  /// Full-ring convention: 0 means 2π.
  static double resolve_wedge(double w) { return w == 0.0 ? 2.0 * M_PI : w; }
};

/// Index of each primary field in the per-grid-point record of the sums.
enum Primary : int {
  kVolumeFraction = 0,
  kDensity = 1,
  kMomentum = 2,        ///< 3: j_r, j_φ, j_z
  kKinetic = 5,         ///< 6: k_rr, k_rφ, k_rz, k_φφ, k_φz, k_zz
  kContactStress = 11,  ///< 9: σ^c row-major in (r, φ, z)
  kNumPrimary = 20
};
constexpr int kNumParticleValues = 11;  ///< ν … k_zz, from each free particle
constexpr int kNumContactValues = 9;    ///< σ^c, from each quadrature point of a branch

/// Everything needed to continue an accumulation exactly (bitwise restart).
struct AveragerState {
  AveragerConfig config;  ///< for the consistency check on restore
  long n_snapshots = 0;
  long block_size = 1;      ///< snapshots per bucket (doubling scheme, t_end = ∞)
  long current_bucket = 0;  ///< bucket being filled (doubling scheme)
  double t_first = std::numeric_limits<double>::quiet_NaN();
  double t_last = std::numeric_limits<double>::quiet_NaN();
  std::vector<long> counts;  ///< snapshots per bucket
  std::vector<double> sums;  ///< [bucket][ir][iz][Primary]
};

struct DepositScratch;  // work arrays, reused between snapshots (toroidal_averager.cpp)

class ToroidalAveragerCore {
 public:
  /// Validates the configuration (ParameterError listing all violations).
  explicit ToroidalAveragerCore(const AveragerConfig& config);
  ~ToroidalAveragerCore();
  ToroidalAveragerCore(ToroidalAveragerCore&&) noexcept;
  ToroidalAveragerCore(const ToroidalAveragerCore&) = delete;
  ToroidalAveragerCore& operator=(const ToroidalAveragerCore&) = delete;

  const AveragerConfig& config() const { return config_; }
  const std::vector<double>& r() const { return r_; }
  const std::vector<double>& z() const { return z_; }

  /// Sets Θ if it was not set (the engine passes the scene's wedge before its first snapshot);
  /// a different Θ after the first snapshot is a ParameterError.
  void set_wedge(double wedge);
  void set_every_steps(long every_steps);  ///< validated
  /// t_start ≤ t ≤ t_end.
  bool in_window(double time) const { return time >= config_.t_start && time <= config_.t_end; }

  /// Adds one snapshot at `time` if it lies in the window (returns false and does nothing
  /// otherwise). Contacts whose body i is not free (wall particle–wall particle) are skipped.
  /// Throws ParameterError for inconsistent snapshots or an unset wedge.
  bool accumulate(const ParticleSnapshot& particles, const ContactSnapshot& contacts, double time);

  /// Primary fields of one snapshot alone (nr × nz × kNumPrimary), without touching the sums.
  std::vector<double> snapshot_primary(const ParticleSnapshot& particles,
                                       const ContactSnapshot& contacts) const;

  long n_snapshots() const { return n_snapshots_; }
  /// Time-averaged fields, derived fields and block standard errors (docs/RUN_DIRECTORY.md).
  /// With no snapshot yet, every field is NaN.
  FieldSet finalize() const;
  /// Forgets every snapshot (the configuration stays).
  void reset();

  AveragerState state() const;
  /// Restores a state; the configuration in it must match this one (ParameterError listing the
  /// differences; a wedge not set yet is taken from the state).
  void set_state(const AveragerState& state);

  std::size_t n_buckets() const { return counts_.size(); }
  std::size_t n_points() const { return r_.size() * z_.size(); }

 private:
  void deposit(const ParticleSnapshot& particles, const ContactSnapshot& contacts, double* grid) const;
  void check_ready(const ParticleSnapshot& particles, const ContactSnapshot& contacts) const;
  /// Mean primary fields → derived fields, in the fixed key order of finalize().
  std::vector<FieldArray> derive(const double* sums, long count) const;

  AveragerConfig config_;
  std::vector<double> r_, z_;
  long n_snapshots_ = 0;
  long block_size_ = 1;
  long current_bucket_ = 0;
  double t_first_, t_last_;
  std::vector<long> counts_;
  std::vector<double> sums_;
  mutable std::unique_ptr<DepositScratch> scratch_;  ///< not state: work arrays only
};

}  // namespace averaging

/// The engine: every `every_steps` steps with t in [t_start, t_end], snapshot + accumulate.
class ToroidalAverager : public PeriodicEngine {
 public:
  explicit ToroidalAverager(const averaging::AveragerConfig& config);
  void action(Scene& scene) override;
  std::string name() const override { return "ToroidalAverager"; }
  averaging::ToroidalAveragerCore core;

 private:
  ParticleSnapshot particles_;
  ContactSnapshot contacts_;
};

}  // namespace yade_ext
