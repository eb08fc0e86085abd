// The lane arithmetic of the four-contact path (contact/lanes_avx2.hpp) against the scalar path's
// (contact/lanes.hpp, Eigen's Vec3), bit for bit, lane by lane, on the values where IEEE semantics
// matter: ±0, ±∞, NaN, subnormals. The laws are written once on these operations, so that each lane
// gives the scalar bits (test_law_batch.cpp checks the laws themselves).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "yade_ext/contact/lanes.hpp"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define TEST_LANES_AVX2 1
#include <immintrin.h>
#endif

namespace yade_ext {
namespace {

constexpr int kValueOps = 10, kMaskOps = 7;

/// Operation k of the value table, one lane.
Real scalar_value_op(int k, Real a, Real b) {
  switch (k) {
    case 0: return a + b;
    case 1: return a - b;
    case 2: return a * b;
    case 3: return a / b;
    case 4: return -a;
    case 5: return lane_sqrt(a);
    case 6: return lane_abs(a);
    case 7: return std::min(a, b);
    case 8: return std::max(a, b);
    default: return a < b ? a : b;
  }
}

bool scalar_mask_op(int k, Real a, Real b) {
  switch (k) {
    case 0: return a < b;
    case 1: return a <= b;
    case 2: return a > b;
    case 3: return a >= b;
    case 4: return !(a < b);
    case 5: return (a < b) && (b <= a);
    default: return (a < b) || (a > b);
  }
}

bool same_bits(Real a, Real b) { return std::memcmp(&a, &b, sizeof(Real)) == 0; }
/// Same bits, or both NaN: a NaN's sign and payload after several operations depend on the operand
/// order the compiler picks for a commutative operation (any NaN trips the blow-up guard).
bool same_value(Real a, Real b) { return same_bits(a, b) || (std::isnan(a) && std::isnan(b)); }

std::vector<Real> special_values() {
  const Real inf = std::numeric_limits<Real>::infinity();
  return {0.0,
          -0.0,
          1.0,
          -1.0,
          0.5,
          -2.5,
          3e-310,
          -3e-310,
          1e308,
          -1e-300,
          inf,
          -inf,
          std::numeric_limits<Real>::quiet_NaN()};
}

#if defined(TEST_LANES_AVX2)
#pragma GCC push_options
#pragma GCC target("avx2")
}  // namespace
}  // namespace yade_ext

#include "yade_ext/contact/lanes_avx2.hpp"

namespace yade_ext {
namespace {

using avx2::Lanes4;

struct LaneResults {
  alignas(32) Real value[kValueOps][4];
  int mask[kMaskOps];
  bool all, any;
};

__attribute__((flatten)) void lane_ops(const Real (&a)[4], const Real (&b)[4], LaneResults& r) {
  const Lanes4 x = Lanes4::set(a[0], a[1], a[2], a[3]), y = Lanes4::set(b[0], b[1], b[2], b[3]);
  const Lanes4 v[kValueOps] = {
      x + y,        x - y,       x * y,          x / y,          -x,
      lane_sqrt(x), lane_abs(x), lane_min(x, y), lane_max(x, y), select(x < y, x, y)};
  for (int k = 0; k < kValueOps; ++k) _mm256_store_pd(r.value[k], v[k].v);
  const avx2::Mask4 m[kMaskOps] = {
      (x < y), (x <= y), (x > y), (x >= y), !(x < y), (x < y) && (y <= x), (x < y) || (x > y)};
  for (int k = 0; k < kMaskOps; ++k) r.mask[k] = _mm256_movemask_pd(m[k].m);
  r.all = all_lanes(x < y);
  r.any = any_lane(x < y);
}

struct VectorResults {
  alignas(32) Real value[7][3][4];  // a + b, a − b, −a, s a, a s, a / s, a × b
  alignas(32) Real dot[4], norm[4];
};

__attribute__((flatten)) void vector_ops(const Vec3 (&a)[4], const Vec3 (&b)[4], const Real (&s)[4],
                                         VectorResults& r) {
  auto lanes = [](const Vec3(&v)[4]) {
    return LaneVec3<Lanes4>{Lanes4::set(v[0].x(), v[1].x(), v[2].x(), v[3].x()),
                            Lanes4::set(v[0].y(), v[1].y(), v[2].y(), v[3].y()),
                            Lanes4::set(v[0].z(), v[1].z(), v[2].z(), v[3].z())};
  };
  const LaneVec3<Lanes4> x = lanes(a), y = lanes(b);
  const Lanes4 t = Lanes4::set(s[0], s[1], s[2], s[3]);
  LaneVec3<Lanes4> projected = x;
  projected -= projected.dot(y) * y;
  const LaneVec3<Lanes4> v[7] = {x + y, projected, -x, t * x, x * t, x / t, x.cross(y)};
  for (int k = 0; k < 7; ++k) {
    _mm256_store_pd(r.value[k][0], v[k].x.v);
    _mm256_store_pd(r.value[k][1], v[k].y.v);
    _mm256_store_pd(r.value[k][2], v[k].z.v);
  }
  _mm256_store_pd(r.dot, x.dot(y).v);
  _mm256_store_pd(r.norm, x.norm().v);
}

#pragma GCC pop_options

bool avx2_cpu() { return __builtin_cpu_supports("avx2"); }

TEST(Lanes, OperationsGiveTheScalarBitsOnSpecialValues) {
  if (!avx2_cpu()) GTEST_SKIP() << "no AVX2 on this CPU";
  const std::vector<Real> values = special_values();
  std::vector<Real> as, bs;  // every ordered pair, four per call
  for (Real a : values)
    for (Real b : values) {
      as.push_back(a);
      bs.push_back(b);
    }
  while (as.size() % 4 != 0) {
    as.push_back(1.0);
    bs.push_back(2.0);
  }
  for (std::size_t c = 0; c < as.size(); c += 4) {
    const Real a[4] = {as[c], as[c + 1], as[c + 2], as[c + 3]};
    const Real b[4] = {bs[c], bs[c + 1], bs[c + 2], bs[c + 3]};
    LaneResults r;
    lane_ops(a, b, r);
    bool all = true, any = false;
    for (int l = 0; l < 4; ++l) {
      for (int k = 0; k < kValueOps; ++k)
        EXPECT_TRUE(same_bits(r.value[k][l], scalar_value_op(k, a[l], b[l])))
            << "value op " << k << " of " << a[l] << ", " << b[l] << ": " << r.value[k][l] << " vs "
            << scalar_value_op(k, a[l], b[l]);
      for (int k = 0; k < kMaskOps; ++k)
        EXPECT_EQ((r.mask[k] >> l) & 1, scalar_mask_op(k, a[l], b[l]) ? 1 : 0)
            << "mask op " << k << " of " << a[l] << ", " << b[l];
      all = all && a[l] < b[l];
      any = any || a[l] < b[l];
    }
    EXPECT_EQ(r.all, all);
    EXPECT_EQ(r.any, any);
  }
}

TEST(Lanes, VectorsGiveEigensBits) {
  if (!avx2_cpu()) GTEST_SKIP() << "no AVX2 on this CPU";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<Real> u(-1, 1);
  const std::vector<Real> values = special_values();
  for (int trial = 0; trial < 200; ++trial) {
    Vec3 a[4], b[4];
    Real s[4];
    for (int l = 0; l < 4; ++l) {
      // Mostly ordinary vectors, with a special value in some components.
      auto component = [&](int k) {
        const Real x = u(rng) * std::pow(10.0, 6 * u(rng));
        return (trial + k) % 7 == 0 ? values[(trial + k + l) % values.size()] : x;
      };
      a[l] = Vec3(component(0), component(1), component(2));
      b[l] = Vec3(component(3), component(4), component(5));
      s[l] = component(6);
    }
    VectorResults r;
    vector_ops(a, b, s, r);
    for (int l = 0; l < 4; ++l) {
      Vec3 projected = a[l];
      projected -= projected.dot(b[l]) * b[l];
      const Vec3 expected[7] = {a[l] + b[l], projected,   -a[l],           s[l] * a[l],
                                a[l] * s[l], a[l] / s[l], a[l].cross(b[l])};
      for (int k = 0; k < 7; ++k)
        for (int c = 0; c < 3; ++c)
          EXPECT_TRUE(same_value(r.value[k][c][l], expected[k][c]))
              << "vector op " << k << ", trial " << trial;
      EXPECT_TRUE(same_value(r.dot[l], a[l].dot(b[l]))) << "dot, trial " << trial;
      EXPECT_TRUE(same_value(r.norm[l], a[l].norm())) << "norm, trial " << trial;
    }
  }
}

#endif  // TEST_LANES_AVX2

TEST(Lanes, ScalarMinMaxAreStdMinMax) {
  // lane_min/lane_max keep std::min/std::max's choice where the arguments are unordered or equal
  // (NaN, +0 and −0): the scalar path of a law that used std::min keeps its bits.
  const std::vector<Real> values = special_values();
  for (Real a : values)
    for (Real b : values) {
      EXPECT_TRUE(same_bits(lane_min(a, b), std::min(a, b))) << a << ", " << b;
      EXPECT_TRUE(same_bits(lane_max(a, b), std::max(a, b))) << a << ", " << b;
    }
}

}  // namespace
}  // namespace yade_ext
