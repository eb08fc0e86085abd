// Microbenchmarks of the averaging engine: the cost of one snapshot of a ~11k-particle
// packing in the reduced preset's geometry (30° wedge, r from 15 to 110 mm, 40 mm deep), on the
// preset's grid (Δr = Δz = w = 1.1 mm, 87 × 48 points), for each kernel and 1 or 2 threads.
//   BM_Accumulate:  ToroidalAveragerCore::accumulate of a prepared snapshot (the coarse-graining);
//   BM_EngineAction: ToroidalAverager::action on a scene (snapshot extraction + accumulate).
// The packing is a simple cubic lattice of 1.1 mm spheres, spacing 2.19 mm (every neighbour pair
// in contact: 3 pairs per particle, as in a settled bed), plus the floor contacts; one step of the
// engine makes the contact list. Run: build/bench/bench_averaging
// The fraction of the run time is time(snapshot) / (every_steps × time(step)); see
// BM_StepSettledPacking in bench_engine for the step.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "yade_ext/averaging/toroidal_averager.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

using namespace yade_ext;
using namespace yade_ext::averaging;

namespace {

constexpr double kTheta = M_PI / 6, kR0 = 0.01467, kR1 = 0.11, kDepth = 0.04, kA = 1.1e-3;

std::shared_ptr<Scene> lattice_scene() {
  static std::shared_ptr<Scene> s;
  if (s) return s;
  s = std::make_shared<Scene>();
  s->add_material(HystereticAdhesiveMat());
  s->set_wedge(kTheta);
  s->add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 0});
  s->add_wall(Wall{Wall::Type::Cylinder, kR0, +1, 0, 0});
  s->add_wall(Wall{Wall::Type::Cylinder, kR1, -1, 0, 0});
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  const double h = 2.19e-3, jitter = 5e-6;
  for (double z = kA - 1e-5; z < kDepth; z += h)
    for (double x = 0.5 * h; x < kR1; x += h)
      for (double y = 0.5 * h; y < kR1; y += h) {
        const double r = std::hypot(x, y), phi = std::atan2(y, x);
        if (r < kR0 + kA || r > kR1 - kA || phi > kTheta - h / r) continue;
        s->add_sphere(Vec3(x + jitter * u(rng), y + jitter * u(rng), z), kA, 0, BodyKind::Free);
      }
  s->dt = 4e-6;
  s->engines = {std::make_shared<ForceResetter>(),    std::make_shared<VerletCollider>(),
                std::make_shared<InteractionLoop>(),  std::make_shared<GravityEngine>(),
                std::make_shared<NewtonIntegrator>(), std::make_shared<KinematicMotion>()};
  s->run(1);  // contact list and forces
  return s;
}

AveragerConfig preset_grid(KernelType kernel) {
  AveragerConfig c;
  c.r_min = kR0;
  c.r_max = kR1;
  c.nr = static_cast<long>(std::round((kR1 - kR0) / kA)) + 1;
  c.z_min = 0;
  c.z_max = 1.3 * kDepth;
  c.nz = static_cast<long>(std::round(c.z_max / kA)) + 1;
  c.width = kA;
  c.kernel = kernel;
  c.wedge = kTheta;
  c.every_steps = 1;
  return c;
}

void BM_Accumulate(benchmark::State& state) {
  auto s = lattice_scene();
  ParticleSnapshot ps;
  ContactSnapshot cs;
  s->particle_snapshot(ps);
  s->contact_snapshot(cs);
  const auto kernel = static_cast<KernelType>(state.range(0));
  ToroidalAveragerCore core(preset_grid(kernel));
  ThreadScope threads(static_cast<int>(state.range(1)));
  for (auto _ : state) core.accumulate(ps, cs, 0.0);
  state.SetLabel(kernel_name(kernel));
  state.counters["particles"] = static_cast<double>(ps.size());
  state.counters["contacts"] = static_cast<double>(cs.size());
  state.counters["grid_points"] = static_cast<double>(core.n_points());
}
BENCHMARK(BM_Accumulate)
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->ArgNames({"kernel", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_EngineAction(benchmark::State& state) {
  auto s = lattice_scene();
  ToroidalAverager engine(preset_grid(KernelType::Gauss));
  s->threads = static_cast<int>(state.range(0));
  ThreadScope threads(s->threads);
  for (auto _ : state) engine.action(*s);
  state.counters["particles"] = static_cast<double>(s->size());
  state.counters["contacts"] = static_cast<double>(s->contact_count());
}
BENCHMARK(BM_EngineAction)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
