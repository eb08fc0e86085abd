#include "yade_ext/averaging/toroidal_averager.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>

#include "yade_ext/core/scene.hpp"

namespace yade_ext {
namespace averaging {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kOwner = "ToroidalAverager";

/// Rotation of Cartesian components into the local (e_r, e_φ, e_z) basis at x (e_r = e_x on the
/// axis).
struct CylBasis {
  double c = 1, s = 0;
  explicit CylBasis(const Vec3& x) {
    const double r = std::hypot(x.x(), x.y());
    if (r > 0) {
      c = x.x() / r;
      s = x.y() / r;
    }
  }
  Vec3 apply(const Vec3& v) const { return Vec3(c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z()); }
};

/// Point sources of one kind: (r, z) and nv values per source.
struct Sources {
  int nv;
  std::vector<double> r, z, v;
  explicit Sources(int n_values) : nv(n_values) {}
  void clear() {
    r.clear();
    z.clear();
    v.clear();
  }
  void reserve(std::size_t n) {
    r.reserve(n);
    z.reserve(n);
    v.reserve(n * nv);
  }
  double* push(double rr, double zz) {
    r.push_back(rr);
    z.push_back(zz);
    v.resize(v.size() + nv, 0.0);
    return v.data() + v.size() - nv;
  }
  std::size_t size() const { return r.size(); }
};

/// Adds the weighted dyad (w f) ⊗ b in the cylindrical basis at x to a 9-value source record.
void push_dyad(Sources& s, const Vec3& x, double weight, const Vec3& f, const Vec3& b) {
  const CylBasis basis(x);
  const Vec3 fc = basis.apply(f), bc = basis.apply(b);
  double* out = s.push(std::hypot(x.x(), x.y()), x.z());
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) out[3 * a + c] = weight * fc[a] * bc[c];
}

/// Splits the segment a + s d, s in [0, 1], at every crossing of a bin edge in r or z (exact
/// line integral of the bin indicator) and pushes one source per piece at its midpoint, weighted
/// by the piece's length fraction.
void push_binned_segment(Sources& out, const Vec3& a, const Vec3& d, const Vec3& f, const AveragerConfig& cfg,
                         std::vector<double>& cuts) {
  cuts.clear();
  cuts.push_back(0.0);
  cuts.push_back(1.0);
  const double dr = cfg.dr(), dz = cfg.dz();
  // r²(s) = A s² + B s + C0.
  const double A = d.x() * d.x() + d.y() * d.y();
  const double B = 2.0 * (a.x() * d.x() + a.y() * d.y());
  const double C0 = a.x() * a.x() + a.y() * a.y();
  auto r_at = [&](double s) { return std::sqrt(std::max(0.0, (A * s + B) * s + C0)); };
  double rlo = std::min(r_at(0.0), r_at(1.0)), rhi = std::max(r_at(0.0), r_at(1.0));
  if (A > 0) {
    const double smin = -B / (2.0 * A);
    if (smin > 0 && smin < 1) rlo = std::min(rlo, r_at(smin));
  }
  // Bin edges in r: r_min + (k − ½) dr, k = 0 … nr.
  const long k0 = std::max(0L, static_cast<long>(std::ceil((rlo - cfg.r_min) / dr + 0.5)));
  const long k1 = std::min(cfg.nr, static_cast<long>(std::floor((rhi - cfg.r_min) / dr + 0.5)));
  for (long k = k0; k <= k1 && A > 0; ++k) {
    const double R = cfg.r_min + (k - 0.5) * dr;
    if (R <= 0) continue;
    const double C = C0 - R * R;
    const double disc = B * B - 4.0 * A * C;
    if (disc < 0) continue;
    const double sq = std::sqrt(disc);
    for (double s : {(-B - sq) / (2.0 * A), (-B + sq) / (2.0 * A)})
      if (s > 0 && s < 1) cuts.push_back(s);
  }
  if (d.z() != 0) {
    const double zlo = std::min(a.z(), a.z() + d.z()), zhi = std::max(a.z(), a.z() + d.z());
    const long m0 = std::max(0L, static_cast<long>(std::ceil((zlo - cfg.z_min) / dz + 0.5)));
    const long m1 = std::min(cfg.nz, static_cast<long>(std::floor((zhi - cfg.z_min) / dz + 0.5)));
    for (long m = m0; m <= m1; ++m) {
      const double s = (cfg.z_min + (m - 0.5) * dz - a.z()) / d.z();
      if (s > 0 && s < 1) cuts.push_back(s);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  for (std::size_t q = 0; q + 1 < cuts.size(); ++q) {
    const double len = cuts[q + 1] - cuts[q];
    if (!(len > 0)) continue;
    const Vec3 x = a + 0.5 * (cuts[q] + cuts[q + 1]) * d;
    push_dyad(out, x, len, f, d);
  }
}

/// id → kind lookup (dense vector when the ids allow it).
class KindLookup {
 public:
  explicit KindLookup(const ParticleSnapshot& ps) {
    Id max_id = -1;
    bool non_negative = true;
    for (Id i : ps.id) {
      max_id = std::max(max_id, i);
      non_negative = non_negative && i >= 0;
    }
    dense_ = non_negative && max_id < static_cast<Id>(4 * ps.size() + 64);
    if (dense_) {
      table_.assign(static_cast<std::size_t>(max_id + 1), kMissing);
      for (std::size_t p = 0; p < ps.size(); ++p) table_[static_cast<std::size_t>(ps.id[p])] = ps.kind[p];
    } else {
      for (std::size_t p = 0; p < ps.size(); ++p) map_[ps.id[p]] = ps.kind[p];
    }
  }
  /// Kind of a particle id, or -1 if the id is not in the snapshot.
  int operator()(Id i) const {
    if (dense_) {
      if (i < 0 || i >= static_cast<Id>(table_.size())) return -1;
      const std::uint8_t k = table_[static_cast<std::size_t>(i)];
      return k == kMissing ? -1 : k;
    }
    const auto it = map_.find(i);
    return it == map_.end() ? -1 : it->second;
  }

 private:
  static constexpr std::uint8_t kMissing = 255;
  bool dense_ = false;
  std::vector<std::uint8_t> table_;
  std::unordered_map<Id, std::uint8_t> map_;
};

/// Work arrays of spread(), kept between snapshots (no allocation and page faults per snapshot).
struct SpreadBuffers {
  std::vector<std::int32_t> start, bucket_of, order, fill, m0, m1;
  std::vector<double> sr, sz, sv, zf;
};

/// Grid and kernel constants for the deposition of point sources.
struct SpreadGrid {
  const double* r;
  const double* z;
  long nr, nz;
  double r_min, z_min, dr, dz, cutoff, width, wedge;
  bool gauss;
};

/// Adds Σ_s Φ(r_k, z_m | r_s, z_s) v_s to grid[k][m][offset …] for every point within the
/// cut-off. Sources are counting-sorted by their nearest grid row (stable: source order inside a
/// row) and copied into that order, so the loop reads them contiguously; then every grid row is
/// summed by one thread in that fixed order: the result does not depend on the thread count.
/// For the Gaussian the z factors exp(−Δz²/2w²) of each source are computed once, not per row.
template <int NV>
void spread(const Sources& s, int offset, const SpreadGrid& g, SpreadBuffers& buf, double* grid) {
  const double c = g.cutoff, c2 = c * c;
  const long H = static_cast<long>(std::ceil(c / g.dr));
  const long n_buckets = g.nr + 2 * H + 2;
  auto& start = buf.start;
  auto& bucket_of = buf.bucket_of;
  start.assign(static_cast<std::size_t>(n_buckets + 1), 0);
  bucket_of.assign(s.size(), -1);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double fb = std::floor((s.r[i] - g.r_min) / g.dr + 0.5) + static_cast<double>(H + 1);
    if (!(fb >= 0 && fb < static_cast<double>(n_buckets)) || !std::isfinite(s.z[i])) continue;
    bucket_of[i] = static_cast<std::int32_t>(fb);
    ++start[bucket_of[i] + 1];
  }
  for (long b = 0; b < n_buckets; ++b) start[b + 1] += start[b];
  const std::size_t n = static_cast<std::size_t>(start[n_buckets]);
  auto& order = buf.order;
  order.resize(n);
  buf.fill.assign(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (bucket_of[i] >= 0) order[buf.fill[bucket_of[i]]++] = static_cast<std::int32_t>(i);
  // Sorted copies, and the z window [m0, m1] with its Gaussian factors (every entry is written
  // below, so the reused buffers need no clearing).
  const long L = 2 * static_cast<long>(std::ceil(c / g.dz)) + 2;
  auto &sr = buf.sr, &sz = buf.sz, &sv = buf.sv, &zf = buf.zf;
  auto &m0 = buf.m0, &m1 = buf.m1;
  sr.resize(n);
  sz.resize(n);
  sv.resize(n * NV);
  zf.resize(g.gauss ? n * L : 0);
  m0.resize(n);
  m1.resize(n);
  const double inv_2w2 = 1.0 / (2.0 * g.width * g.width);
#pragma omp parallel for schedule(static)
  for (long j = 0; j < static_cast<long>(n); ++j) {
    const std::size_t i = static_cast<std::size_t>(order[j]);
    sr[j] = s.r[i];
    sz[j] = s.z[i];
    for (int t = 0; t < NV; ++t) sv[j * NV + t] = s.v[i * NV + t];
    const long lo = std::max(0L, static_cast<long>(std::ceil((sz[j] - c - g.z_min) / g.dz)));
    const long hi = std::min(g.nz - 1, static_cast<long>(std::floor((sz[j] + c - g.z_min) / g.dz)));
    m0[j] = static_cast<std::int32_t>(lo);
    m1[j] = static_cast<std::int32_t>(std::min(hi, lo + L - 1));
    if (g.gauss)
      for (long m = lo; m <= m1[j]; ++m) {
        const double e = g.z[m] - sz[j];
        zf[j * L + (m - lo)] = std::exp(-e * e * inv_2w2);
      }
  }
  const double pref = gauss_prefactor(g.width, c, g.wedge);
#pragma omp parallel for schedule(dynamic, 1)
  for (long k = 0; k < g.nr; ++k) {
    const double rk = g.r[k];
    const long bmid = k + H + 1;
    const long b0 = std::max(0L, bmid - H - 1), b1 = std::min(n_buckets - 1, bmid + H + 1);
    double* row = grid + static_cast<std::size_t>(k) * g.nz * kNumPrimary + offset;
    for (std::int32_t j = start[b0]; j < start[b1 + 1]; ++j) {
      const double d = rk - sr[j];
      const double d2 = d * d;
      if (d2 >= c2) continue;
      // Radial factor: ring-averaged Gaussian (with the Bessel factor) or 1/(Θ r_k) for Lucy.
      const double radial = g.gauss ? pref * gauss_radial(rk, sr[j], g.width) : 1.0 / (g.wedge * rk);
      const double* v = sv.data() + static_cast<std::size_t>(j) * NV;
      const double zs = sz[j];
      for (long m = m0[j]; m <= m1[j]; ++m) {
        const double e = g.z[m] - zs;
        const double s2 = d2 + e * e;
        if (s2 >= c2) continue;
        const double phi = g.gauss ? radial * zf[static_cast<std::size_t>(j) * L + (m - m0[j])]
                                   : radial * lucy_2d(std::sqrt(s2), c);
        double* cell = row + m * kNumPrimary;
        for (int t = 0; t < NV; ++t) cell[t] += phi * v[t];
      }
    }
  }
}

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}
}  // namespace

/// Per-core work arrays of deposit(), reused from one snapshot to the next.
struct DepositScratch {
  Sources parts{kNumParticleValues}, branch{kNumContactValues};
  std::vector<double> cuts;
  SpreadBuffers buffers;
};

bool parse_stress_forces(const std::string& name, StressForces& out) {
  if (name == "normal") {
    out = StressForces::Normal;
    return true;
  }
  if (name == "full") {
    out = StressForces::Full;
    return true;
  }
  return false;
}

// ------------------------------------------------------------------------------------------------
// Configuration
// ------------------------------------------------------------------------------------------------

const std::array<ParameterSpec, AveragerConfig::kNumFields>& AveragerConfig::specs() {
  static const std::array<ParameterSpec, kNumFields> s = {{
      {"r_min", "r_min", "m", 0.0, Range::non_negative(), "radius of the first grid point"},
      {"r_max", "r_max", "m", 0.0, Range::positive(), "radius of the last grid point"},
      {"nr", "n_r", "1", 0.0, Range::closed(3, kInf), "number of grid points in r"},
      {"z_min", "z_min", "m", 0.0, Range(), "height of the first grid point"},
      {"z_max", "z_max", "m", 0.0, Range(), "height of the last grid point"},
      {"nz", "n_z", "1", 0.0, Range::closed(3, kInf), "number of grid points in z"},
      {"width", "w", "m", 0.0, Range::positive(),
       "kernel width (Gaussian standard deviation; every kernel is cut off at 3w); paper "
       "default: the mean particle radius"},
      {"wedge", "Θ", "rad", kNaN, Range::closed(0, 2 * M_PI),
       "azimuthal extent of the simulated wedge; 0 or 2π = full ring; unset = the scene's"},
      {"t_start", "t_a", "s", 0.0, Range(), "start of the averaging window"},
      {"t_end", "t_end", "s", kInf, Range(), "end of the averaging window (may be infinite)"},
      {"every_steps", "k", "1", 25000.0, Range::closed(1, kInf),
       "steps between snapshots (25000 = 0.1 s at dt = 4 µs)"},
      {"n_blocks", "n_b", "1", 4.0, Range::closed(2, kInf), "blocks of the window for the standard errors"},
  }};
  return s;
}

double AveragerConfig::get(Field f) const {
  switch (f) {
    case kRMin: return r_min;
    case kRMax: return r_max;
    case kNr: return static_cast<double>(nr);
    case kZMin: return z_min;
    case kZMax: return z_max;
    case kNz: return static_cast<double>(nz);
    case kWidth: return width;
    case kWedge: return wedge;
    case kTStart: return t_start;
    case kTEnd: return t_end;
    case kEverySteps: return static_cast<double>(every_steps);
    case kNBlocks: return static_cast<double>(n_blocks);
    default: return kNaN;
  }
}

void AveragerConfig::set(Field f, double v) {
  switch (f) {
    case kRMin: r_min = v; break;
    case kRMax: r_max = v; break;
    case kNr: nr = static_cast<long>(v); break;
    case kZMin: z_min = v; break;
    case kZMax: z_max = v; break;
    case kNz: nz = static_cast<long>(v); break;
    case kWidth: width = v; break;
    case kWedge: wedge = v; break;
    case kTStart: t_start = v; break;
    case kTEnd: t_end = v; break;
    case kEverySteps: every_steps = static_cast<long>(v); break;
    case kNBlocks: n_blocks = static_cast<long>(v); break;
    default: break;
  }
}

void AveragerConfig::validate() const {
  Violations e(kOwner);
  const auto& sp = specs();
  for (int f = 0; f < kNumFields; ++f) {
    const double v = get(static_cast<Field>(f));
    if (f == kWedge && !wedge_set()) continue;  // unset: taken from the scene
    if (f == kTEnd && v == kInf) continue;      // open-ended window
    e.check(sp[f], v);
  }
  if (std::isfinite(r_max) && std::isfinite(r_min) && !(r_max > r_min))
    e.add("r_max", r_max, "must be > r_min = " + number_text(r_min));
  if (std::isfinite(z_max) && std::isfinite(z_min) && !(z_max > z_min))
    e.add("z_max", z_max, "must be > z_min = " + number_text(z_min));
  if (std::isfinite(t_start) && !(t_end > t_start))
    e.add("t_end", t_end, "must be > t_start = " + number_text(t_start));
  if (kernel == KernelType::Lucy && !(r_min > 0))
    e.add("r_min", r_min, "must be > 0 for kernel \"lucy\" (it divides by r)");
  e.throw_if_any();
}

// ------------------------------------------------------------------------------------------------
// Core
// ------------------------------------------------------------------------------------------------

ToroidalAveragerCore::~ToroidalAveragerCore() = default;
ToroidalAveragerCore::ToroidalAveragerCore(ToroidalAveragerCore&&) noexcept = default;

ToroidalAveragerCore::ToroidalAveragerCore(const AveragerConfig& config) : config_(config) {
  config_.validate();
  r_.resize(static_cast<std::size_t>(config_.nr));
  z_.resize(static_cast<std::size_t>(config_.nz));
  for (long k = 0; k < config_.nr; ++k) r_[k] = config_.r_min + k * config_.dr();
  for (long m = 0; m < config_.nz; ++m) z_[m] = config_.z_min + m * config_.dz();
  r_.back() = config_.r_max;
  z_.back() = config_.z_max;
  reset();
}

void ToroidalAveragerCore::reset() {
  // Finite window: n_blocks buckets of equal duration. Open window: 2 n_blocks buckets of
  // block_size snapshots each, pairwise merged (block_size doubled) when all are full.
  const std::size_t nb =
      static_cast<std::size_t>(std::isfinite(config_.t_end) ? config_.n_blocks : 2 * config_.n_blocks);
  counts_.assign(nb, 0);
  sums_.assign(nb * n_points() * kNumPrimary, 0.0);
  n_snapshots_ = 0;
  block_size_ = 1;
  current_bucket_ = 0;
  t_first_ = kNaN;
  t_last_ = kNaN;
}

void ToroidalAveragerCore::set_wedge(double wedge) {
  const double w = AveragerConfig::resolve_wedge(wedge);
  if (config_.wedge_set() && AveragerConfig::resolve_wedge(config_.wedge) == w) return;
  Violations e(kOwner);
  if (!(w > 0 && w <= 2 * M_PI + 1e-12)) e.add("wedge", wedge, "must be in [0, 2π]");
  if (config_.wedge_set() && n_snapshots_ > 0)
    e.add("wedge", wedge, "differs from " + number_text(config_.wedge) + " used by the snapshots so far");
  e.throw_if_any();
  config_.wedge = w;
}

void ToroidalAveragerCore::set_every_steps(long every_steps) {
  AveragerConfig c = config_;
  c.every_steps = every_steps;
  c.validate();
  config_.every_steps = every_steps;
}

void ToroidalAveragerCore::check_ready(const ParticleSnapshot& ps, const ContactSnapshot& cs) const {
  Violations e(kOwner);
  if (!config_.wedge_set())
    e.add_message("wedge is not set: pass wedge= (the engine takes the scene's at its first snapshot)");
  const std::size_t n = ps.size();
  auto check_size = [&](const char* what, std::size_t got, std::size_t want) {
    if (got != want)
      e.add_message(std::string("snapshot ") + what + " has " + std::to_string(got) + " entries, expected " +
                    std::to_string(want));
  };
  check_size("particles.position", ps.position.size(), n);
  check_size("particles.velocity", ps.velocity.size(), n);
  check_size("particles.radius", ps.radius.size(), n);
  check_size("particles.mass", ps.mass.size(), n);
  check_size("particles.kind", ps.kind.size(), n);
  const std::size_t m = cs.size();
  check_size("contacts.id_j", cs.id_j.size(), m);
  check_size("contacts.position_i", cs.position_i.size(), m);
  check_size("contacts.position_j", cs.position_j.size(), m);
  check_size("contacts.point", cs.point.size(), m);
  check_size("contacts.normal", cs.normal.size(), m);
  check_size("contacts.force", cs.force.size(), m);
  check_size("contacts.partner", cs.partner.size(), m);
  e.throw_if_any();
}

void ToroidalAveragerCore::deposit(const ParticleSnapshot& ps, const ContactSnapshot& cs,
                                   double* grid) const {
  const AveragerConfig& cfg = config_;
  const double wedge = cfg.wedge;
  const double w = cfg.width, c = cfg.cutoff();
  const double dr = cfg.dr(), dz = cfg.dz();
  const long nr = cfg.nr, nz = cfg.nz;

  // ---- particle sources (free particles only) --------------------------------------------------
  if (!scratch_) scratch_ = std::make_unique<DepositScratch>();
  Sources& parts = scratch_->parts;
  parts.clear();
  parts.reserve(ps.size());
  for (std::size_t p = 0; p < ps.size(); ++p) {
    if (ps.kind[p] != static_cast<std::uint8_t>(BodyKind::Free)) continue;
    const Vec3& x = ps.position[p];
    const CylBasis basis(x);
    const Vec3 v = basis.apply(ps.velocity[p]);
    const double m = ps.mass[p], a = ps.radius[p];
    double* o = parts.push(std::hypot(x.x(), x.y()), x.z());
    o[kVolumeFraction] = (4.0 / 3.0) * M_PI * a * a * a;
    o[kDensity] = m;
    for (int q = 0; q < 3; ++q) o[kMomentum + q] = m * v[q];
    o[kKinetic + 0] = m * v[0] * v[0];
    o[kKinetic + 1] = m * v[0] * v[1];
    o[kKinetic + 2] = m * v[0] * v[2];
    o[kKinetic + 3] = m * v[1] * v[1];
    o[kKinetic + 4] = m * v[1] * v[2];
    o[kKinetic + 5] = m * v[2] * v[2];
  }

  // ---- contact sources: quadrature points (or bin pieces) of each branch -----------------------
  Sources& branch = scratch_->branch;
  branch.clear();
  branch.reserve(cs.size() * GaussLegendre4::n);
  const KindLookup kind_of(ps);
  std::vector<double>& cuts = scratch_->cuts;
  for (std::size_t q = 0; q < cs.size(); ++q) {
    const int ki = kind_of(cs.id_i[q]);
    if (ki < 0) {
      Violations e(kOwner);
      e.add_message("contact " + std::to_string(q) + ": id_i = " + std::to_string(cs.id_i[q]) +
                    " is not among the particle ids");
      e.throw_if_any();
    }
    if (ki != static_cast<int>(BodyKind::Free)) continue;  // wall particle – wall particle
    const Vec3& n = cs.normal[q];
    const Vec3 f =
        cfg.stress_forces == StressForces::Normal ? Vec3(cs.force[q].dot(n) * n) : Vec3(cs.force[q]);
    // Mobile pair: branch from the centre of j (its image) to the centre of i, b = x_i − x_j.
    // Wall particle or wall: from the contact point to the centre of i, b = x_i − c.
    const Vec3& start =
        cs.partner[q] == static_cast<std::uint8_t>(PartnerKind::Mobile) ? cs.position_j[q] : cs.point[q];
    const Vec3 b = cs.position_i[q] - start;
    if (cfg.kernel == KernelType::Bin) {
      push_binned_segment(branch, start, b, f, cfg, cuts);
    } else {
      for (int g = 0; g < GaussLegendre4::n; ++g)
        push_dyad(branch, start + GaussLegendre4::node[g] * b, GaussLegendre4::weight[g], f, b);
    }
  }

  // ---- binning: each source into the one bin holding it ----------------------------------------
  if (cfg.kernel == KernelType::Bin) {
    std::vector<double> inv_volume(static_cast<std::size_t>(nr));
    for (long k = 0; k < nr; ++k) inv_volume[k] = 1.0 / bin_volume(r_[k], dr, dz, wedge);
    auto bin = [&](const Sources& s, int offset) {
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double fk = std::floor((s.r[i] - cfg.r_min) / dr + 0.5);
        const double fm = std::floor((s.z[i] - cfg.z_min) / dz + 0.5);
        if (!(fk >= 0 && fk < nr && fm >= 0 && fm < nz)) continue;
        const long k = static_cast<long>(fk), m = static_cast<long>(fm);
        double* cell = grid + (k * nz + m) * kNumPrimary + offset;
        const double* v = s.v.data() + i * s.nv;
        for (int t = 0; t < s.nv; ++t) cell[t] += inv_volume[k] * v[t];
      }
    };
    bin(parts, 0);
    bin(branch, kContactStress);
    return;
  }

  // ---- smooth kernels: row-parallel deposition over the points within the cut-off -------------
  SpreadGrid g;
  g.r = r_.data();
  g.z = z_.data();
  g.nr = nr;
  g.nz = nz;
  g.r_min = cfg.r_min;
  g.z_min = cfg.z_min;
  g.dr = dr;
  g.dz = dz;
  g.cutoff = c;
  g.width = w;
  g.wedge = wedge;
  g.gauss = cfg.kernel == KernelType::Gauss;
  spread<kNumParticleValues>(parts, 0, g, scratch_->buffers, grid);
  spread<kNumContactValues>(branch, kContactStress, g, scratch_->buffers, grid);
}

std::vector<double> ToroidalAveragerCore::snapshot_primary(const ParticleSnapshot& ps,
                                                           const ContactSnapshot& cs) const {
  check_ready(ps, cs);
  std::vector<double> grid(n_points() * kNumPrimary, 0.0);
  deposit(ps, cs, grid.data());
  return grid;
}

bool ToroidalAveragerCore::accumulate(const ParticleSnapshot& ps, const ContactSnapshot& cs, double time) {
  if (!in_window(time)) return false;
  check_ready(ps, cs);
  const std::size_t stride = n_points() * kNumPrimary;
  std::size_t b;
  if (std::isfinite(config_.t_end)) {
    const double u = (time - config_.t_start) / (config_.t_end - config_.t_start);
    const long nb = config_.n_blocks;
    b = static_cast<std::size_t>(std::min(nb - 1, std::max(0L, static_cast<long>(std::floor(u * nb)))));
  } else {
    b = static_cast<std::size_t>(current_bucket_);
  }
  deposit(ps, cs, sums_.data() + b * stride);
  ++counts_[b];
  ++n_snapshots_;
  if (n_snapshots_ == 1) t_first_ = time;
  t_last_ = time;
  if (!std::isfinite(config_.t_end) && counts_[b] == block_size_) {
    ++current_bucket_;
    if (current_bucket_ == static_cast<long>(counts_.size())) {
      // All 2 n_blocks buckets are full: merge pairs into the first n_blocks, double the size.
      const std::size_t half = counts_.size() / 2;
      for (std::size_t k = 0; k < half; ++k) {
        double* dst = sums_.data() + k * stride;
        const double* a = sums_.data() + (2 * k) * stride;
        const double* c = sums_.data() + (2 * k + 1) * stride;
        for (std::size_t t = 0; t < stride; ++t) dst[t] = a[t] + c[t];
        counts_[k] = counts_[2 * k] + counts_[2 * k + 1];
      }
      std::fill(sums_.begin() + half * stride, sums_.end(), 0.0);
      std::fill(counts_.begin() + half, counts_.end(), 0L);
      block_size_ *= 2;
      current_bucket_ = static_cast<long>(half);
    }
  }
  return true;
}

// ------------------------------------------------------------------------------------------------
// Derived fields
// ------------------------------------------------------------------------------------------------

std::vector<FieldArray> ToroidalAveragerCore::derive(const double* sums, long count) const {
  const std::size_t nr = r_.size(), nz = z_.size(), np = nr * nz;
  auto make = [&](const char* name, std::vector<std::size_t> comps) {
    FieldArray a;
    a.name = name;
    a.unit = field_unit(name);
    a.components = std::move(comps);
    a.data.assign(np * a.n_components(), kNaN);
    return a;
  };
  FieldArray nu = make("volume_fraction", {}), rho = make("density", {}), mom = make("momentum", {3}),
             vr = make("v_r", {}), vphi = make("v_phi", {}), vz = make("v_z", {}), om = make("omega", {}),
             sig = make("sigma", {3, 3}), sigc = make("sigma_contact", {3, 3}),
             sigk = make("sigma_kinetic", {3, 3}), p = make("p", {}), tau = make("tau", {});
  if (count > 0) {
    const double inv = 1.0 / static_cast<double>(count);
    for (std::size_t i = 0; i < nr; ++i) {
      for (std::size_t m = 0; m < nz; ++m) {
        const std::size_t q = i * nz + m;
        const double* s = sums + q * kNumPrimary;
        const double rho_q = s[kDensity] * inv;
        nu.data[q] = s[kVolumeFraction] * inv;
        rho.data[q] = rho_q;
        double j[3], V[3];
        for (int t = 0; t < 3; ++t) {
          j[t] = s[kMomentum + t] * inv;
          mom.data[3 * q + t] = j[t];
          V[t] = rho_q > 0 ? j[t] / rho_q : kNaN;  // ratio of time averages
        }
        vr.data[q] = V[0];
        vphi.data[q] = V[1];
        vz.data[q] = V[2];
        om.data[q] = r_[i] > 0 ? V[1] / r_[i] : kNaN;
        // Kinetic stress ⟨k⟩ − ⟨j⟩⟨j⟩/⟨ρ⟩ (zero where no mass ever came).
        static const int sym[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
        double trace = 0;
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) {
            const double kab = s[kKinetic + sym[a][b]] * inv;
            const double ska = rho_q > 0 ? kab - j[a] * j[b] / rho_q : 0.0;
            const double sca = s[kContactStress + 3 * a + b] * inv;
            sigk.data[9 * q + 3 * a + b] = ska;
            sigc.data[9 * q + 3 * a + b] = sca;
            sig.data[9 * q + 3 * a + b] = sca + ska;
          }
          trace += sig.data[9 * q + 4 * a];
        }
        p.data[q] = trace / 3.0;
        // |τ| from the symmetrised (r,φ) and (z,φ) components (docs/PHYSICS.md §5).
        const double* S = sig.data.data() + 9 * q;
        const double t_rphi = 0.5 * (S[1] + S[3]), t_zphi = 0.5 * (S[7] + S[5]);
        tau.data[q] = std::sqrt(t_rphi * t_rphi + t_zphi * t_zphi);
      }
    }
  }
  FieldArray gd = make("strain_rate", {});
  if (count > 0) gd.data = strain_rate(r_, z_, vphi.data, config_.strain_rate_half);
  std::vector<FieldArray> out;
  for (FieldArray* a : {&nu, &rho, &mom, &vr, &vphi, &vz, &om, &gd, &sig, &sigc, &sigk, &p, &tau})
    out.push_back(std::move(*a));
  return out;
}

FieldSet ToroidalAveragerCore::finalize() const {
  const std::size_t stride = n_points() * kNumPrimary;
  std::vector<double> total(stride, 0.0);
  for (std::size_t b = 0; b < counts_.size(); ++b) {
    const double* s = sums_.data() + b * stride;
    for (std::size_t t = 0; t < stride; ++t) total[t] += s[t];
  }
  FieldSet out;
  out.r = r_;
  out.z = z_;
  out.arrays = derive(total.data(), n_snapshots_);

  // Block standard errors: SE² = B/(B−1) Σ_b w_b² (X_b − X)², w_b = n_b/N (equal blocks:
  // the usual s²/B), over the B non-empty blocks; NaN with fewer than two.
  std::vector<std::vector<FieldArray>> blocks;
  std::vector<double> weight;
  for (std::size_t b = 0; b < counts_.size(); ++b) {
    if (counts_[b] == 0) continue;
    blocks.push_back(derive(sums_.data() + b * stride, counts_[b]));
    weight.push_back(static_cast<double>(counts_[b]) / static_cast<double>(n_snapshots_));
  }
  const std::size_t B = blocks.size();
  const std::size_t n_fields = out.arrays.size();
  for (std::size_t f = 0; f < n_fields; ++f) {
    FieldArray err = out.arrays[f];
    err.name += "_err";
    for (std::size_t t = 0; t < err.data.size(); ++t) {
      if (B < 2) {
        err.data[t] = kNaN;
        continue;
      }
      const double x = out.arrays[f].data[t];
      double s2 = 0;
      for (std::size_t b = 0; b < B; ++b) {
        const double dx = blocks[b][f].data[t] - x;
        s2 += weight[b] * weight[b] * dx * dx;
      }
      err.data[t] = std::sqrt(s2 * static_cast<double>(B) / static_cast<double>(B - 1));
    }
    out.arrays.push_back(std::move(err));
  }

  auto& md = out.metadata;
  md.emplace_back("t_start", config_.t_start);
  md.emplace_back("t_end", config_.t_end);
  md.emplace_back("t_first", t_first_);
  md.emplace_back("t_last", t_last_);
  md.emplace_back("n_snapshots", n_snapshots_);
  md.emplace_back("kernel", std::string(kernel_name(config_.kernel)));
  md.emplace_back("width", config_.width);
  md.emplace_back("cutoff", config_.kernel == KernelType::Bin ? 0.0 : config_.cutoff());
  md.emplace_back("wedge_angle", config_.wedge);
  md.emplace_back("stress_forces", std::string(stress_forces_name(config_.stress_forces)));
  md.emplace_back("strain_rate_half", config_.strain_rate_half);
  md.emplace_back("n_blocks", static_cast<long>(B));
  return out;
}

// ------------------------------------------------------------------------------------------------
// State (bitwise restart)
// ------------------------------------------------------------------------------------------------

AveragerState ToroidalAveragerCore::state() const {
  AveragerState s;
  s.config = config_;
  s.n_snapshots = n_snapshots_;
  s.block_size = block_size_;
  s.current_bucket = current_bucket_;
  s.t_first = t_first_;
  s.t_last = t_last_;
  s.counts = counts_;
  s.sums = sums_;
  return s;
}

void ToroidalAveragerCore::set_state(const AveragerState& s) {
  Violations e(kOwner);
  const auto& sp = AveragerConfig::specs();
  for (int f = 0; f < AveragerConfig::kNumFields; ++f) {
    if (f == AveragerConfig::kEverySteps) continue;  // the snapshot interval may change
    const double mine = config_.get(static_cast<AveragerConfig::Field>(f));
    const double theirs = s.config.get(static_cast<AveragerConfig::Field>(f));
    if (f == AveragerConfig::kWedge && (!config_.wedge_set() || !s.config.wedge_set())) continue;
    if (!(mine == theirs))
      e.add(sp[f].name, mine, "differs from " + number_text(theirs) + " in the restored state");
  }
  if (config_.kernel != s.config.kernel)
    e.add_message(std::string("kernel = \"") + kernel_name(config_.kernel) + "\" differs from \"" +
                  kernel_name(s.config.kernel) + "\" in the restored state");
  if (config_.stress_forces != s.config.stress_forces)
    e.add_message(std::string("stress_forces = \"") + stress_forces_name(config_.stress_forces) +
                  "\" differs from \"" + stress_forces_name(s.config.stress_forces) +
                  "\" in the restored state");
  if (s.counts.size() != counts_.size() || s.sums.size() != sums_.size())
    e.add_message("restored state has " + std::to_string(s.counts.size()) + " buckets of " +
                  std::to_string(s.counts.size() ? s.sums.size() / s.counts.size() : 0) +
                  " values, expected " + std::to_string(counts_.size()) + " of " +
                  std::to_string(n_points() * kNumPrimary));
  long total = 0;
  for (long c : s.counts) total += c;
  if (total != s.n_snapshots)
    e.add_message("restored state: bucket counts sum to " + std::to_string(total) +
                  ", n_snapshots = " + std::to_string(s.n_snapshots));
  e.throw_if_any();
  if (!config_.wedge_set() && s.config.wedge_set()) config_.wedge = s.config.wedge;
  n_snapshots_ = s.n_snapshots;
  block_size_ = s.block_size;
  current_bucket_ = s.current_bucket;
  t_first_ = s.t_first;
  t_last_ = s.t_last;
  counts_ = s.counts;
  sums_ = s.sums;
}

}  // namespace averaging

// ------------------------------------------------------------------------------------------------
// Engine
// ------------------------------------------------------------------------------------------------

ToroidalAverager::ToroidalAverager(const averaging::AveragerConfig& config) : core(config) {
  every_steps = core.config().every_steps;
}

void ToroidalAverager::action(Scene& scene) {
  if (!due(scene.step) || !core.in_window(scene.time)) return;
  if (!core.config().wedge_set()) core.set_wedge(scene.wedge_angle());
  scene.particle_snapshot(particles_);
  scene.contact_snapshot(contacts_);
  core.accumulate(particles_, contacts_, scene.time);
}

}  // namespace yade_ext
