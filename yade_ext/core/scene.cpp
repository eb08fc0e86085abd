#include "yade_ext/core/scene.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "yade_ext/core/parallel.hpp"

namespace yade_ext {

Scene::Scene() { set_wedge(0.0); }

Id Scene::add_sphere(const Vec3& position, Real r, int mat, BodyKind k, Real angular_velocity) {
  Violations errors("Scene.add_sphere");
  check_sphere(errors, position, r, mat, k, angular_velocity);
  errors.throw_if_any();
  return add_sphere_unchecked(position, r, mat, k, angular_velocity);
}

void Scene::check_sphere(Violations& errors, const Vec3& position, Real r, int mat, BodyKind k,
                         Real angular_velocity) const {
  if (!(r > 0) || !std::isfinite(r)) errors.add("radius", r, "must be > 0");
  if (mat < 0 || mat >= static_cast<int>(materials.size())) {
    errors.add(
        "material", mat,
        "must be a material index in [0, " + std::to_string(static_cast<int>(materials.size()) - 1) + "]");
  }
  if (!position.allFinite()) errors.add_message("position must be finite");
  if (!std::isfinite(angular_velocity)) errors.add("angular_velocity", angular_velocity, "must be finite");
  if (k != BodyKind::Kinematic && angular_velocity != 0) {
    errors.add("angular_velocity", angular_velocity, "must be 0 unless kind is 'kinematic'");
  }
}

Id Scene::add_sphere_unchecked(const Vec3& position, Real r, int mat, BodyKind k, Real angular_velocity) {
  const Real m = EngineModel::density(materials[mat]) * 4.0 / 3.0 * M_PI * r * r * r;
  pos.push_back(position);
  vel.push_back(Vec3::Zero());
  angvel.push_back(Vec3::Zero());
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(r);
  mass.push_back(m);
  const bool mobile = k == BodyKind::Free;
  inv_mass.push_back(mobile ? 1.0 / m : 0.0);
  inv_inertia.push_back(mobile ? 1.0 / (0.4 * m * r * r) : 0.0);
  material.push_back(mat);
  kind.push_back(k);
  kin_omega.push_back(angular_velocity);
  kin_origin.push_back(position);
  wrap.push_back(0);
  const Id new_id = static_cast<Id>(id.size());
  id.push_back(new_id);
  ref_pos.push_back(position);
  index_of_id.push_back(static_cast<Index>(pos.size() - 1));
  if (k == BodyKind::Kinematic) {
    vel.back() = Vec3(-angular_velocity * position.y(), angular_velocity * position.x(), 0);
    angvel.back() = Vec3(0, 0, angular_velocity);
  }
  force_rebuild = true;
  return new_id;
}

int Scene::add_material(const Material& m) {
  EngineModel::validate(m);
  materials.push_back(m);
  try {
    refresh_phys_table();
  } catch (...) {  // a refused pair: the scene as it was
    materials.pop_back();
    refresh_phys_table();
    throw;
  }
  return static_cast<int>(materials.size()) - 1;
}

void Scene::set_material(int index, const Material& m) {
  if (index < 0 || index >= static_cast<int>(materials.size())) {
    Violations e("Scene.set_material");
    e.add("index", index, "must be an existing material index");
    e.throw_if_any();
  }
  EngineModel::validate(m);
  const Material old = materials[index];
  materials[index] = m;
  try {
    refresh_phys_table();
  } catch (...) {  // a refused pair: the scene as it was
    materials[index] = old;
    refresh_phys_table();
    throw;
  }
  // Masses follow the density.
  for (std::size_t p = 0; p < size(); ++p) {
    if (material[p] != index) continue;
    const Real r = radius[p];
    mass[p] = EngineModel::density(m) * 4.0 / 3.0 * M_PI * r * r * r;
    if (kind[p] == BodyKind::Free) {
      inv_mass[p] = 1.0 / mass[p];
      inv_inertia[p] = 1.0 / (0.4 * mass[p] * r * r);
    }
  }
}

void Scene::refresh_phys_table() {
  // Built aside and swapped in: a pair the model refuses (EngineModel::ip2 throws) leaves the
  // table as it was.
  const int n = static_cast<int>(materials.size());
  std::vector<Phys> table;
  table.reserve(static_cast<std::size_t>(n * n));
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) table.push_back(EngineModel::ip2(materials[a], materials[b]));
  }
  phys_table_.swap(table);
  n_materials_ = n;
  range_table_.resize(phys_table_.size());
  Real max_range = 0;
  for (std::size_t k = 0; k < phys_table_.size(); ++k) {
    range_table_[k] = EngineModel::interaction_range(phys_table_[k]);
    max_range = std::max(max_range, range_table_[k]);
  }
  // A longer reach than the pair lists were built with: they are rebuilt at the next step.
  if (max_range > max_range_) force_rebuild = true;
  max_range_ = max_range;
}

int Scene::add_wall(const Wall& w) {
  Violations errors("Wall");
  if (w.material < 0 || w.material >= static_cast<int>(materials.size())) {
    errors.add("material", w.material, "must be an existing material index");
  }
  if (w.side != 1 && w.side != -1) errors.add("side", w.side, "must be +1 or -1");
  if (!std::isfinite(w.position)) errors.add("position", w.position, "must be finite");
  if (w.type == Wall::Type::Cylinder && !(w.position > 0)) {
    errors.add("position", w.position, "must be > 0 (cylinder radius)");
  }
  if (!std::isfinite(w.angular_velocity))
    errors.add("angular_velocity", w.angular_velocity, "must be finite");
  errors.throw_if_any();
  walls.push_back(w);
  force_rebuild = true;
  return static_cast<int>(walls.size()) - 1;
}

void Scene::set_wedge(Real angle) {
  if (!(angle >= 0) || !(angle <= 2 * M_PI + 1e-12)) {
    Violations e("Scene");
    e.add("wedge", angle, "must be in [0, 2 pi] rad (0 = not periodic; 0 < Theta <= 360 deg)");
    e.throw_if_any();
  }
  wedge_ = angle;
  for (int s = -3; s <= 3; ++s) image_rot_[s + 3] = rotation_z(s * angle);
  force_rebuild = true;
}

Real Scene::critical_dt(Real fraction) const {
  if (!(fraction > 0) || !std::isfinite(fraction)) {
    throw ParameterError("Scene.critical_dt: fraction = " + num(fraction) + " is invalid: must be > 0");
  }
  // t_c = π / sqrt(k / m12) with the stiffest spring k and the lightest pair (m12 = m/2 for two
  // smallest free particles, m12 = m for a free particle on a wall); docs/PHYSICS.md §3.4,
  // MercuryDPM's rule.
  Real k_max = 0;
  for (int a = 0; a < n_materials_; ++a)
    for (int b = 0; b < n_materials_; ++b)
      k_max = std::max(k_max, EngineModel::critical_stiffness(phys(a, b)));
  Real m_min = std::numeric_limits<Real>::infinity();
  for (std::size_t p = 0; p < size(); ++p)
    if (kind[p] == BodyKind::Free) m_min = std::min(m_min, mass[p]);
  if (!(k_max > 0) || !std::isfinite(m_min)) return 0;
  const Real m12 = 0.5 * m_min;
  return fraction * M_PI / std::sqrt(k_max / m12);
}

void Scene::rebuild_index_of_id() {
  index_of_id.assign(size(), -1);
  for (std::size_t p = 0; p < size(); ++p)
    index_of_id[static_cast<std::size_t>(id[p])] = static_cast<Index>(p);
}

void Scene::check() const {
  Violations errors("Scene");
  int colliders = 0, loops = 0, integrators = 0;
  for (const auto& e : engines) {
    if (!e) {
      errors.add_message("engines contains None");
      continue;
    }
    switch (e->role()) {
      case Engine::Role::Collider: ++colliders; break;
      case Engine::Role::InteractionLoop: ++loops; break;
      case Engine::Role::Integrator: ++integrators; break;
      default: break;
    }
  }
  if (colliders != 1)
    errors.add_message("engines must contain exactly one collider (VerletCollider), found " +
                       std::to_string(colliders));
  if (loops != 1)
    errors.add_message("engines must contain exactly one InteractionLoop, found " + std::to_string(loops));
  if (integrators != 1)
    errors.add_message("engines must contain exactly one integrator (NewtonIntegrator), found " +
                       std::to_string(integrators));
  if (!(dt > 0) || !std::isfinite(dt)) errors.add("dt", dt, "must be > 0 (see Scene.critical_dt())");
  if (materials.empty()) errors.add_message("no material: call add_material first");
  if (static_cast<int>(phys_table_.size()) != n_materials_ * n_materials_) {
    errors.add_message("contact physics missing for some material pair");
  }
  for (std::size_t p = 0; p < size(); ++p) {
    if (material[p] < 0 || material[p] >= n_materials_) {
      errors.add_message("particle " + std::to_string(id[p]) + " has no valid material");
      break;
    }
  }
  if (!gravity.allFinite()) errors.add_message("gravity must be finite");
  errors.throw_if_any();
}

void Scene::run(long n, long progress_every, const std::function<bool()>& interrupt) {
  if (n < 0) {
    Violations e("Scene.run");
    e.add("steps", static_cast<double>(n), "must be >= 0");
    e.throw_if_any();
  }
  check();
  // threads = 0: the governor picks the team size (thread_governor.hpp); its state carries over
  // from one run() call to the next, so that a run made of many short calls is measured as one.
  const bool governed = threads == 0;
  if (governed && thread_governor.max_threads() != available_threads())
    thread_governor.reset(available_threads(), thread_governor.options);
  ThreadScope thread_scope(governed ? thread_governor.threads() : threads);
  int team = governed ? thread_governor.threads() : threads;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_poll = t0;
  auto last_line = t0;
  const long step0 = step;
  long line_step = step;
  const long end_step = progress.end_step > step ? progress.end_step : step + n;
  for (long k = 0; k < n; ++k) {
    const auto step_start = std::chrono::steady_clock::now();
    auto te = step_start;
    for (auto& e : engines) {
      if (e->dead) continue;
      e->action(*this);
      const auto done = std::chrono::steady_clock::now();
      e->seconds += std::chrono::duration<double>(done - te).count();
      te = done;
    }
    time += dt;
    ++step;
    if (governed) {
      thread_governor.record_step(std::chrono::duration<double>(te - step_start).count(), step);
      if (thread_governor.threads() != team) {
        team = thread_governor.threads();
        set_team_size(team);
      }
    }
    // Poll for an interrupt (Ctrl-C from Python) on wall time, so that a long run stops promptly
    // whatever its progress interval; one clock read per step is already paid above.
    if (interrupt && te - last_poll > std::chrono::milliseconds(200)) {
      last_poll = te;
      if (interrupt()) break;
    }
    if (progress_every > 0 && (step - step0) % progress_every == 0) {
      // The rate since the previous line (the team size may have changed), the ETA of the phase.
      const auto now = std::chrono::steady_clock::now();
      const double rate =
          (step - line_step) / std::max(std::chrono::duration<double>(now - last_line).count(), 1e-9);
      last_line = now;
      line_step = step;
      const double eta_end = (end_step - step) / std::max(rate, 1e-9);
      const double eta_call = (n - k - 1) / std::max(rate, 1e-9);
      const char* label = progress.label.empty() ? "run" : progress.label.c_str();
      std::printf(
          "%s: step %ld of %ld (%.1f %%)  t = %.6g s  ETA %s %.0f s (next stop %.0f s)  %.0f steps/s  "
          "%.3g particle-steps/s  %d thread%s  Ekin = %.4g J  contacts = %zu\n",
          label, step, end_step, 100.0 * step / std::max(end_step, 1L), time, label, eta_end, eta_call, rate,
          rate * size(), team, team == 1 ? "" : "s", kinetic_energy(), contact_count());
      std::fflush(stdout);
      if (interrupt && interrupt()) break;
    }
  }
}

Real Scene::kinetic_energy() const {
  Real e = 0;
  for (std::size_t p = 0; p < size(); ++p) {
    if (kind[p] != BodyKind::Free) continue;
    e += 0.5 * mass[p] * vel[p].squaredNorm() +
         0.5 * (0.4 * mass[p] * radius[p] * radius[p]) * angvel[p].squaredNorm();
  }
  return e;
}

Real Scene::elastic_energy() const {
  // Summed in pair order, then wall order; an open contact contributes exactly 0.
  const Interactions& I = interactions;
  Real e = 0;
  for (std::size_t c = 0; c < I.pairs(); ++c) {
    const NormalSpringState& sp = I.pair_spring[c];
    if (sp.stiffness > 0)
      e += EngineModel::elastic_energy(phys(material[I.pair_i[c]], material[I.pair_j[c]]), I.pair_history[c],
                                       sp.spring_force, sp.stiffness);
  }
  for (std::size_t c = 0; c < I.wall_particle.size(); ++c) {
    const NormalSpringState& sp = I.wall_spring[c];
    if (sp.stiffness > 0)
      e += EngineModel::elastic_energy(
          phys(material[I.wall_particle[c]], walls[static_cast<std::size_t>(I.wall_index[c])].material),
          I.wall_history[c], sp.spring_force, sp.stiffness);
  }
  return e;
}

std::size_t Scene::contact_count() const {
  std::size_t c = 0;
  for (const auto& h : interactions.pair_history) c += EngineModel::in_contact(h);
  for (const auto& h : interactions.wall_history) c += EngineModel::in_contact(h);
  return c;
}

void Scene::particle_snapshot(ParticleSnapshot& out) const {
  const std::size_t n = size();
  out.id.resize(n);
  out.position.resize(n);
  out.velocity.resize(n);
  out.angular_velocity.resize(n);
  out.radius.resize(n);
  out.mass.resize(n);
  out.kind.resize(n);
  out.phi_unwrapped.resize(n);
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t p = static_cast<std::size_t>(index_of_id[q]);
    out.id[q] = id[p];
    out.position[q] = pos[p];
    out.velocity[q] = vel[p];
    out.angular_velocity[q] = angvel[p];
    out.radius[q] = radius[p];
    out.mass[q] = mass[p];
    out.kind[q] = static_cast<std::uint8_t>(kind[p]);
    out.phi_unwrapped[q] = std::atan2(pos[p].y(), pos[p].x()) + wrap[p] * wedge_;
  }
}

void Scene::contact_snapshot(ContactSnapshot& out) const {
  out.clear();
  const Interactions& I = interactions;
  // The forces are those of the last step: a state just restored (set_state) has none yet.
  if (I.pair_out.size() != I.pairs() || I.wall_force.size() != I.wall_particle.size()) {
    throw std::runtime_error(
        "contacts(): no forces evaluated since the contact list was set (set_state); "
        "run at least one step first");
  }
  out.reserve(I.pairs() / 2 + I.wall_particle.size());
  // With an interaction range, also the pairs apart that carry a force (overlap < 0).
  const bool ranged = max_range_ > 0;
  for (std::size_t c = 0; c < I.pairs(); ++c) {
    const auto& h = I.pair_history[c];
    if (!EngineModel::in_contact(h) && !(ranged && I.pair_out[c].force != Vec3::Zero())) continue;
    Index i = I.pair_i[c], j = I.pair_j[c];
    // A box image is a translation (periodic_box.hpp); a wedge image a rotation.
    const Mat3& R = box.enabled ? image_rotation(0) : image_rotation(I.pair_image[c]);
    Vec3 xi = pos[i], xj = box.enabled ? Vec3(pos[j] + box.image_shift(I.pair_image[c])) : Vec3(R * pos[j]);
    Vec3 f = I.pair_out[c].force;
    const bool i_free = kind[i] == BodyKind::Free, j_free = kind[j] == BodyKind::Free;
    if (!i_free && j_free) {
      // Report the mobile body as i: express in j's frame.
      const Mat3 Rt = R.transpose();
      const Vec3 xi_j = box.enabled ? Vec3(xi - box.image_shift(I.pair_image[c])) : Vec3(Rt * xi);
      xi = pos[j];
      xj = xi_j;
      f = -(Rt * f);
      std::swap(i, j);
    }
    const Vec3 rij = xi - xj;
    const Real d = rij.norm();
    const Vec3 nrm = rij / d;
    const Real overlap = radius[i] + radius[j] - d;
    out.id_i.push_back(id[i]);
    out.id_j.push_back(id[j]);
    out.position_i.push_back(xi);
    out.position_j.push_back(xj);
    out.point.push_back(xi - (radius[i] - 0.5 * overlap) * nrm);
    out.normal.push_back(nrm);
    out.force.push_back(f);
    out.normal_force.push_back(f.dot(nrm));
    out.overlap.push_back(overlap);
    out.max_overlap.push_back(EngineModel::max_overlap(h));
    out.partner.push_back(static_cast<std::uint8_t>((kind[i] == BodyKind::Free && kind[j] == BodyKind::Free)
                                                        ? PartnerKind::Mobile
                                                        : PartnerKind::WallParticle));
  }
  for (std::size_t c = 0; c < I.wall_particle.size(); ++c) {
    const auto& h = I.wall_history[c];
    if (!EngineModel::in_contact(h) && !(ranged && I.wall_force[c] != Vec3::Zero())) continue;
    const Index i = I.wall_particle[c];
    const Wall& w = walls[static_cast<std::size_t>(I.wall_index[c])];
    Vec3 nrm;
    const Real dist = w.distance(pos[i], nrm);
    const Real overlap = radius[i] - dist;
    const Vec3 point = pos[i] - (radius[i] - 0.5 * overlap) * nrm;
    out.id_i.push_back(id[i]);
    out.id_j.push_back(-1 - I.wall_index[c]);
    out.position_i.push_back(pos[i]);
    out.position_j.push_back(pos[i] - dist * nrm);  // surface point
    out.point.push_back(point);
    out.normal.push_back(nrm);
    out.force.push_back(I.wall_force[c]);
    out.normal_force.push_back(I.wall_force[c].dot(nrm));
    out.overlap.push_back(overlap);
    out.max_overlap.push_back(EngineModel::max_overlap(h));
    out.partner.push_back(static_cast<std::uint8_t>(PartnerKind::Wall));
  }
}

}  // namespace yade_ext
