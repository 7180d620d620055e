// sweep/points: the values of every axis kind, the index -> point map of each mode, and the
// seeded random streams (reproducible, index-only, stratified for LHS).
#include "sweep/points.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

namespace jumpsim::sweep {
namespace {

Axis linspace(double a, double b, std::uint64_t n) {
  Axis x;
  x.kind = Axis::Kind::linspace;
  x.a = a, x.b = b, x.n = n;
  return x;
}
Axis values(std::vector<double> v) {
  Axis x;
  x.kind = Axis::Kind::values;
  x.values = std::move(v);
  return x;
}
Axis uniform(double lo, double hi) {
  Axis x;
  x.kind = Axis::Kind::uniform;
  x.a = lo, x.b = hi;
  return x;
}
Axis normal(double mean, double sd) {
  Axis x;
  x.kind = Axis::Kind::normal;
  x.a = mean, x.b = sd;
  return x;
}

std::vector<double> point(const PointSet& p, std::uint64_t i) {
  std::vector<double> v(p.axes().size());
  p.values(i, v.data());
  return v;
}

TEST(SweepPoints, SplitMix64MatchesTheReferenceSequence) {
  // The first outputs of SplitMix64 seeded with 0 (Vigna's splitmix64.c): state advances by
  // the golden gamma, so output k is splitmix64(k * gamma) in our (state -> output) form.
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(splitmix64(0x9E3779B97F4A7C15ull), 0x6E789E6AA1B965F4ull);
}

TEST(SweepPoints, PointSeedsDependOnSeedAndIndex) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t seed : {0ull, 1ull, 42ull})
    for (std::uint64_t i = 0; i < 1000; ++i) seen.insert(point_seed(seed, i));
  EXPECT_EQ(seen.size(), 3000u);
}

TEST(SweepPoints, PermuteIsABijectionForAnySize) {
  for (std::uint64_t n : {1ull, 2ull, 3ull, 5ull, 17ull, 64ull, 100ull, 1000ull, 4097ull}) {
    for (std::uint64_t key : {0ull, 7ull, 0xDEADBEEFull}) {
      std::vector<char> hit(n, 0);
      for (std::uint64_t i = 0; i < n; ++i) {
        const std::uint64_t j = permute(i, n, key);
        ASSERT_LT(j, n) << "n " << n << " key " << key;
        ASSERT_FALSE(hit[j]) << "n " << n << " key " << key << ": " << j << " hit twice";
        hit[j] = 1;
      }
    }
  }
}

TEST(SweepPoints, PermuteShufflesAndDependsOnTheKey) {
  const std::uint64_t n = 1000;
  int fixed = 0, same = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    fixed += permute(i, n, 1) == i;
    same += permute(i, n, 1) == permute(i, n, 2);
  }
  EXPECT_LT(fixed, 20);
  EXPECT_LT(same, 20);
}

TEST(SweepPoints, UnitOpenNeverReachesZeroOrOne) {
  EXPECT_GT(unit_open(0), 0.0);
  EXPECT_LT(unit_open(~std::uint64_t{0}), 1.0);
  EXPECT_EQ(unit_open(std::uint64_t{1} << 63), 0.5 + 0x1p-53);
}

TEST(SweepPoints, NormalQuantileIsAccurate) {
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(normal_quantile(0.8413447460685429), 1.0, 1e-13);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-10);
  for (double p : {1e-8, 0.01, 0.3, 0.7, 0.99})
    EXPECT_NEAR(normal_quantile(p), -normal_quantile(1 - p), 1e-9 * std::max(1.0, std::abs(normal_quantile(p)))) << p;
  for (double p : {1e-12, 0.001, 0.02425, 0.1, 0.5, 0.9, 0.97575, 0.999})
    EXPECT_NEAR(0.5 * std::erfc(-normal_quantile(p) / std::sqrt(2.0)), p, 1e-14 + 1e-12 * p) << p;
}

TEST(SweepPoints, LinspaceHitsBothEnds) {
  const Axis a = linspace(500, 3000, 51);
  ASSERT_EQ(a.size(), 51u);
  EXPECT_EQ(a.value(0), 500.0);
  EXPECT_EQ(a.value(1), 550.0);
  EXPECT_EQ(a.value(50), 3000.0);
  const Axis b = linspace(0.02, 0.06, 41);
  EXPECT_EQ(b.value(40), 0.06);
  EXPECT_EQ(linspace(7, 9, 1).value(0), 7.0);
}

TEST(SweepPoints, LogspaceIsGeometricBetweenItsEnds) {
  Axis a = linspace(100, 10000, 5);
  a.kind = Axis::Kind::logspace;
  EXPECT_EQ(a.value(0), 100.0);
  EXPECT_NEAR(a.value(1), 316.22776601683796, 1e-9);
  EXPECT_NEAR(a.value(2), 1000.0, 1e-9);
  EXPECT_EQ(a.value(4), 10000.0);
}

TEST(SweepPoints, EndsNearTheLargestDoubleGiveFiniteValues) {
  // b - a and b / a overflow: the values are still the evenly (geometrically) spaced ones.
  const Axis l = linspace(-1e308, 1e308, 3);
  EXPECT_EQ(l.value(0), -1e308);
  EXPECT_EQ(l.value(1), 0.0);
  EXPECT_EQ(l.value(2), 1e308);
  Axis g = linspace(1e-308, 1e308, 3);
  g.kind = Axis::Kind::logspace;
  EXPECT_EQ(g.value(0), 1e-308);
  EXPECT_NEAR(g.value(1), 1.0, 1e-12);
  EXPECT_EQ(g.value(2), 1e308);
  const Axis five = linspace(-1.5e308, 1.7e308, 5);
  for (std::uint64_t k = 0; k < 5; ++k) EXPECT_TRUE(std::isfinite(five.value(k))) << k;
}

TEST(SweepPoints, RangeIncludesTheLastValueOnTheStep) {
  EXPECT_EQ(range_count(0.02, 0.06, 0.002), 21u);  // (0.06 - 0.02) / 0.002 = 19.999999999999996
  EXPECT_EQ(range_count(0, 10, 3), 4u);            // 0 3 6 9
  EXPECT_EQ(range_count(10, 0, -5), 3u);
  EXPECT_EQ(range_count(0, 1, -1), 0u);
  EXPECT_EQ(range_count(1, 1, 0.5), 1u);
  Axis r;
  r.kind = Axis::Kind::range;
  r.a = 0.02, r.b = 0.06, r.step = 0.002, r.n = range_count(0.02, 0.06, 0.002);
  EXPECT_EQ(r.value(0), 0.02);
  EXPECT_NEAR(r.value(20), 0.06, 1e-15);
}

TEST(SweepPoints, GridVariesTheLastAxisFastest) {
  const PointSet p(Mode::grid, {values({1, 2}), values({10, 20, 30})}, 0, 0);
  ASSERT_EQ(p.size(), 6u);
  EXPECT_EQ(point(p, 0), (std::vector<double>{1, 10}));
  EXPECT_EQ(point(p, 1), (std::vector<double>{1, 20}));
  EXPECT_EQ(point(p, 3), (std::vector<double>{2, 10}));
  EXPECT_EQ(point(p, 5), (std::vector<double>{2, 30}));
}

TEST(SweepPoints, GridThatIsTooLargeHasNoPoints) {
  const Axis big = linspace(0, 1, std::uint64_t{1} << 30);
  EXPECT_EQ(points_of(Mode::grid, {big, big}, 0), 0u);
  EXPECT_EQ(points_of(Mode::grid, {big, linspace(0, 1, 1000)}, 0), (std::uint64_t{1} << 30) * 1000);
}

TEST(SweepPoints, ZipPairsTheIthValues) {
  const PointSet p(Mode::zip, {values({1, 2, 3}), linspace(10, 30, 3)}, 0, 0);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(point(p, 2), (std::vector<double>{3, 30}));
}

TEST(SweepPoints, RandomIsReproducibleAndDependsOnlyOnSeedAndIndex) {
  const PointSet p(Mode::random, {uniform(0, 1), normal(5, 2)}, 100, 42);
  const PointSet same(Mode::random, {uniform(0, 1), normal(5, 2)}, 100, 42);
  const PointSet other(Mode::random, {uniform(0, 1), normal(5, 2)}, 100, 43);
  for (std::uint64_t i = 100; i-- > 0;) {  // any order
    EXPECT_EQ(point(p, i), point(same, i));
    EXPECT_NE(point(p, i), point(other, i));
  }
  // The first axis' draw is the first output of the point's own generator.
  std::vector<double> v = point(p, 7);
  EXPECT_GT(v[0], 0);
  EXPECT_LT(v[0], 1);
}

TEST(SweepPoints, RandomNormalHasItsMeanAndSpread) {
  const std::uint64_t n = 20000;
  const PointSet p(Mode::random, {normal(1566, 47)}, n, 1);
  double sum = 0, sum2 = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    const double x = point(p, i)[0];
    sum += x, sum2 += x * x;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 1566, 4 * 47 / std::sqrt(double(n)));
  EXPECT_NEAR(sd, 47, 47 * 0.03);
}

TEST(SweepPoints, LhsPutsOnePointInEveryStratumOfEveryAxis) {
  const std::uint64_t n = 257;
  const PointSet p(Mode::lhs, {uniform(0, 1), uniform(-2, 2), normal(0, 1)}, n, 9);
  std::vector<std::vector<int>> hits(3, std::vector<int>(n, 0));
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::vector<double> v = point(p, i);
    hits[0][static_cast<std::size_t>(v[0] * n)]++;
    hits[1][static_cast<std::size_t>((v[1] + 2) / 4 * n)]++;
    hits[2][static_cast<std::size_t>(0.5 * std::erfc(-v[2] / std::sqrt(2.0)) * n)]++;
  }
  for (int a = 0; a < 3; ++a)
    for (std::uint64_t s = 0; s < n; ++s) ASSERT_EQ(hits[a][s], 1) << "axis " << a << " stratum " << s;
}

TEST(SweepPoints, LhsAxesArePermutedIndependently) {
  const std::uint64_t n = 200;
  const PointSet p(Mode::lhs, {uniform(0, 1), uniform(0, 1)}, n, 3);
  int same_stratum = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::vector<double> v = point(p, i);
    same_stratum += static_cast<int>(v[0] * n) == static_cast<int>(v[1] * n);
  }
  EXPECT_LT(same_stratum, 10);
}

TEST(SweepPoints, ShardsSplitTheIndicesRoundRobin) {
  const Shard s{2, 5};
  EXPECT_EQ(s.size(13), 3u);  // 2, 7, 12
  EXPECT_EQ(s.global(0), 2u);
  EXPECT_EQ(s.global(2), 12u);
  EXPECT_EQ((Shard{4, 5}.size(4)), 0u);
  std::uint64_t total = 0;
  for (std::uint64_t i = 0; i < 5; ++i) total += Shard{i, 5}.size(13);
  EXPECT_EQ(total, 13u);
}

}  // namespace
}  // namespace jumpsim::sweep
