// Pass 1 of the engine's pair loop (core/touching_pairs.hpp), independent of the contact model: the
// four-pairs-at-a-time AVX2 pass and the scalar pass give the lists of the touching test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/core/touching_pairs.hpp"

namespace yade_ext {
namespace {

// Pass 1 (find_touching_pairs, and find_touching_pairs_scalar) against the touching test of
// ig2_sphere_sphere, with seam pairs, pairs that opened since their last evaluation, a range that is
// not a multiple of four, and equal spheres exactly at contact distance (d² = (2a)², not touching).
TEST(TouchingPairs, FourAtATimeAgreesWithTheScalarTest) {
  if (!touching_batch_available()) GTEST_SKIP() << "no AVX2 pass 1 in this build or CPU";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<Real> u(0, 1);
  const int n = 500, pairs = 3001;
  std::vector<Vec3> pos(n);
  std::vector<Real> radius(n);
  for (int k = 0; k < n; ++k) {
    pos[k] = Vec3(u(rng), u(rng), u(rng)) * 0.01;
    radius[k] = 1e-3 * (0.8 + 0.4 * u(rng));
  }
  radius[0] = radius[1] = std::ldexp(1.0, -10);  // powers of two: d = 2a exactly
  pos[0] = Vec3(std::ldexp(1.0, -7), 0.005, 0.005);
  pos[1] = pos[0] + Vec3(2 * radius[0], 0, 0);
  Mat3 rot[7];
  for (int k = 0; k < 7; ++k) rot[k] = rotation_z((k - 3) * 0.1);
  std::vector<std::int32_t> pi(pairs), pj(pairs);
  std::vector<std::int8_t> img(pairs);
  std::vector<std::uint8_t> active(pairs), active_before(pairs);
  for (int c = 0; c < pairs; ++c) {
    pi[c] = static_cast<std::int32_t>(rng() % n);
    pj[c] = static_cast<std::int32_t>(rng() % n);
    img[c] = static_cast<std::int8_t>(rng() % 40 == 0 ? (rng() % 2 ? 1 : -1) : 0);
    active[c] = active_before[c] = static_cast<std::uint8_t>(rng() % 2);
  }
  pi[7] = 0, pj[7] = 1, img[7] = 0;  // exactly at contact distance
  const PairListView view{pos.data(), radius.data(), pi.data(), pj.data(), img.data(), rot};
  std::vector<std::int32_t> touching(pairs), opened(pairs);
  const long begin = 3, end = pairs;
  const TouchingCounts counts =
      find_touching_pairs(view, begin, end, active.data(), touching.data(), opened.data());
  std::vector<std::int32_t> want_touching, want_opened;
  for (long c = begin; c < end; ++c) {
    const Vec3 xj = img[c] != 0 ? Vec3(rot[img[c] + 3] * pos[pj[c]]) : pos[pj[c]];
    ContactGeometry g;
    const bool touch = ig2_sphere_sphere(pos[pi[c]], radius[pi[c]], Vec3::Zero(), Vec3::Zero(), xj,
                                         radius[pj[c]], Vec3::Zero(), Vec3::Zero(), g, false);
    if (touch) want_touching.push_back(static_cast<std::int32_t>(c));
    if (active_before[c] && !touch) want_opened.push_back(static_cast<std::int32_t>(c));
    ASSERT_EQ(active[c], touch ? 1 : 0) << "pair " << c;
  }
  EXPECT_EQ(active[0], active_before[0]);  // outside the range: untouched
  ASSERT_EQ(counts.touching, want_touching.size());
  ASSERT_EQ(counts.opened, want_opened.size());
  EXPECT_GT(want_touching.size(), 20u);
  EXPECT_GT(want_opened.size(), 20u);
  EXPECT_TRUE(std::equal(want_touching.begin(), want_touching.end(), touching.begin()));
  EXPECT_TRUE(std::equal(want_opened.begin(), want_opened.end(), opened.begin()));
  EXPECT_EQ(active[7], 0);
  // The scalar pass 1 (CPUs without AVX2, Scene.batch_kernel = False) gives the same lists.
  std::vector<std::uint8_t> active_scalar = active_before;
  std::vector<std::int32_t> touching_scalar(pairs), opened_scalar(pairs);
  const TouchingCounts scalar = find_touching_pairs_scalar(view, begin, end, active_scalar.data(),
                                                           touching_scalar.data(), opened_scalar.data());
  ASSERT_EQ(scalar.touching, counts.touching);
  ASSERT_EQ(scalar.opened, counts.opened);
  EXPECT_TRUE(std::equal(want_touching.begin(), want_touching.end(), touching_scalar.begin()));
  EXPECT_TRUE(std::equal(want_opened.begin(), want_opened.end(), opened_scalar.begin()));
  EXPECT_EQ(active_scalar, active);
}

}  // namespace
}  // namespace yade_ext
