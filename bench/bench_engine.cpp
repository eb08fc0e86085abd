// Microbenchmarks of the engine: the law kernel (ns per contact), the neighbour-list
// build, and a full step of a settled polydisperse packing. Run: build/bench/bench_engine
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

using namespace yade_ext;

namespace {

// A settled packing of n particles (radii uniform in [0.55, 1.65] mm) in a 30° periodic wedge on
// a smooth floor; settled once per n and cached.
std::shared_ptr<Scene> settled_packing(int n) {
  static std::map<int, std::shared_ptr<Scene>> cache;
  auto& s = cache[n];
  if (s) return s;
  s = std::make_shared<Scene>();
  s->add_material(HystereticAdhesiveMat());
  const double theta = M_PI / 6, r0 = 0.015, r1 = 0.11;
  s->set_wedge(theta);
  s->add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 0});
  s->add_wall(Wall{Wall::Type::Cylinder, r0, +1, 0, 0});
  s->add_wall(Wall{Wall::Type::Cylinder, r1, -1, 0, 0});
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  // Lattice sites 3.4 mm apart (> the largest diameter 3.3 mm), odd layers shifted by half a site
  // and every site jittered by up to ±0.04 mm horizontally, so that the grains do not settle in
  // columns (an unshifted grid gave ≈ 1 Verlet pair per particle, unlike a real packing).
  const double h = 3.4e-3, jitter = 0.04e-3;
  int placed = 0;
  for (int layer = 0; placed < n; ++layer) {
    const double shift = (layer % 2) * 0.5 * h;
    for (double x = shift; x < r1 && placed < n; x += h)
      for (double y = shift; y < r1 && placed < n; y += h) {
        const double r = std::hypot(x, y), phi = std::atan2(y, x);
        if (r < r0 + h || r > r1 - h || phi < 0.05 || phi > theta - 0.05) continue;
        const double dx = jitter * (2 * u(rng) - 1), dy = jitter * (2 * u(rng) - 1);
        s->add_sphere(Vec3(x + dx, y + dy, 2e-3 + layer * h), 1.1e-3 * (0.5 + u(rng)), 0, BodyKind::Free);
        ++placed;
      }
  }
  s->dt = 4e-6;
  s->engines = {std::make_shared<ForceResetter>(),    std::make_shared<VerletCollider>(),
                std::make_shared<InteractionLoop>(),  std::make_shared<GravityEngine>(),
                std::make_shared<NewtonIntegrator>(), std::make_shared<KinematicMotion>()};
  std::static_pointer_cast<NewtonIntegrator>(s->engines[4])->damping = 0.3;
  s->run(100000);  // 0.4 s of settling
  std::static_pointer_cast<NewtonIntegrator>(s->engines[4])->damping = 0.0;
  return s;
}

void BM_LawKernelNormalOnly(benchmark::State& state) {
  HystereticAdhesivePhys p;
  p.tangential_stiffness = 20;
  p.static_friction = p.dynamic_friction = 0;
  HystereticAdhesiveHistory h;
  ContactGeometry g;
  g.normal = Vec3(0, 0, 1);
  g.contact_radius = 1.1e-3;
  g.branch_i = g.branch_j = 1.09e-3;
  g.relative_velocity = Vec3(0, 0, -1e-3);
  // A precomputed overlap cycle (load/unload) so that the loop measures the kernel only.
  std::vector<double> cycle(1024);
  for (std::size_t k = 0; k < cycle.size(); ++k) cycle[k] = 2e-5 + 1e-6 * std::sin(0.01 * k);
  std::size_t k = 0;
  for (auto _ : state) {
    g.overlap = cycle[k++ & 1023];
    auto out = hysteretic_adhesive_force(p, h, g, 4e-6);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LawKernelNormalOnly);

void BM_LawKernelWithTangential(benchmark::State& state) {
  HystereticAdhesivePhys p;
  p.adhesion_stiffness = 200;
  HystereticAdhesiveHistory h;
  ContactGeometry g;
  g.normal = Vec3(0, 0, 1);
  g.contact_radius = 1.1e-3;
  g.branch_i = g.branch_j = 1.09e-3;
  g.relative_velocity = Vec3(1e-3, 2e-4, -1e-4);
  g.angular_velocity_i = Vec3(0.1, 0.2, 0.3);
  // A precomputed overlap cycle (load/unload) so that the loop measures the kernel only.
  std::vector<double> cycle(1024);
  for (std::size_t k = 0; k < cycle.size(); ++k) cycle[k] = 2e-5 + 1e-6 * std::sin(0.01 * k);
  std::size_t k = 0;
  for (auto _ : state) {
    g.overlap = cycle[k++ & 1023];
    auto out = hysteretic_adhesive_force(p, h, g, 4e-6);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LawKernelWithTangential);

void BM_NeighbourListBuild(benchmark::State& state) {
  auto s = settled_packing(static_cast<int>(state.range(0)));
  VerletCollider c;
  for (auto _ : state) {
    s->force_rebuild = true;
    c.rebuild(*s);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(s->size()));
  state.counters["pairs_per_particle"] = double(s->interactions.pairs()) / s->size();
}
BENCHMARK(BM_NeighbourListBuild)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_StepSettledPacking(benchmark::State& state) {
  auto s = settled_packing(static_cast<int>(state.range(0)));
  s->threads = static_cast<int>(state.range(1));
  for (auto& e : s->engines) e->seconds = 0;
  for (auto _ : state) s->run(100);
  double total = 0;
  for (auto& e : s->engines) total += e->seconds;
  for (auto& e : s->engines) state.counters["frac_" + e->name().substr(0, 12)] = e->seconds / total;
  state.SetItemsProcessed(state.iterations() * 100 * static_cast<long>(s->size()));
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(double(state.iterations()) * 100 * s->size(), benchmark::Counter::kIsRate);
  state.counters["contacts_per_particle"] = double(s->contact_count()) / s->size();
}
BENCHMARK(BM_StepSettledPacking)
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
