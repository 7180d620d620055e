// The body angles' sines and cosines (core/trig): within 1 ulp of glibc's (which is within
// 1 ulp of the correctly rounded value) over the range the kernel reduces, glibc's own beyond
// it, and the same bits from the scalar and the vectorised forms.
#include "core/trig.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace jumpsim {
namespace {

// Distance in units in the last place of `reference` (0 if equal; a result near zero is
// measured against the ulp of the largest sine or cosine it could be confused with, 2^-53,
// since the reduction's absolute error is what matters there).
double ulps(double value, double reference) {
  if (value == reference) return 0;
  const double unit = std::max(std::abs(reference), 0x1p-30) * std::numeric_limits<double>::epsilon() / 2;
  return std::abs(value - reference) / (2 * unit);
}

struct Worst {
  double ulp = 0, at = 0;
  void take(double u, double x) {
    if (u > ulp) ulp = u, at = x;
  }
};

void expect_close_to_libm(const std::vector<double>& xs, double max_ulp) {
  Worst sine, cosine;
  for (double x : xs) {
    const SinCos r = sin_cos(x);
    sine.take(ulps(r.s, std::sin(x)), x);
    cosine.take(ulps(r.c, std::cos(x)), x);
  }
  EXPECT_LE(sine.ulp, max_ulp) << "sin at " << sine.at;
  EXPECT_LE(cosine.ulp, max_ulp) << "cos at " << cosine.at;
  testing::Test::RecordProperty("worst_sin_ulp", std::to_string(sine.ulp));
  testing::Test::RecordProperty("worst_cos_ulp", std::to_string(cosine.ulp));
}

TEST(Trig, WithinOneUlpOfLibmOverAJumpsAngles) {
  std::vector<double> xs;
  for (int i = -200000; i <= 200000; ++i) xs.push_back(i * 1e-4);  // [-20, 20] rad
  expect_close_to_libm(xs, 1.0);
}

TEST(Trig, WithinOneUlpOfLibmUpToTheReducedRange) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-kReducedRange, kReducedRange);
  std::vector<double> xs;
  for (int i = 0; i < 200000; ++i) xs.push_back(U(rng));
  expect_close_to_libm(xs, 1.0);
}

// Near the multiples of pi/2 one of the two is near zero, where the reduction must keep its
// digits: the three-part pi/2 leaves an absolute error of ~1e-25 at k ~ 1e5.
TEST(Trig, NearTheMultiplesOfHalfPi) {
  std::vector<double> xs;
  for (int k = -70000; k <= 70000; k += 7)
    for (double d : {0.0, 1e-12, -1e-9, 3e-6}) xs.push_back(std::nextafter(k * M_PI_2 + d, 0.0));
  expect_close_to_libm(xs, 1.0);
}

TEST(Trig, SpecialValues) {
  EXPECT_EQ(sin_cos(0.0).s, 0.0);
  EXPECT_EQ(sin_cos(0.0).c, 1.0);
  EXPECT_EQ(sin_cos(1e-300).s, 1e-300);
  EXPECT_EQ(sin_cos(-1e-300).c, 1.0);
  EXPECT_TRUE(std::isnan(sin_cos(std::numeric_limits<double>::quiet_NaN()).s));
  EXPECT_TRUE(std::isnan(sin_cos(std::numeric_limits<double>::infinity()).c));
  for (double x : {2e5, -3.7e7, 1e300}) {  // beyond the reduced range: glibc's own
    EXPECT_EQ(sin_cos(x).s, std::sin(x)) << x;
    EXPECT_EQ(sin_cos(x).c, std::cos(x)) << x;
  }
}

// The array form (strided, as the angles sit in q, and vectorised) gives the scalar form's
// bits, whatever the count and wherever an angle beyond the range sits.
TEST(Trig, TheArrayFormGivesTheScalarFormsBits) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(-30.0, 30.0);
  for (int n : {1, 3, 4, 5, 16, 17, 64}) {
    std::vector<double> q(3 * n);
    for (double& x : q) x = U(rng);
    if (n > 4) q[3 * 2 + 2] = 5e6;
    std::vector<double> s(n), c(n);
    sin_cos(q.data() + 2, 3, n, s.data(), c.data());
    for (int i = 0; i < n; ++i) {
      const SinCos r = sin_cos(q[3 * i + 2]);
      EXPECT_EQ(s[i], r.s) << "n " << n << ", i " << i;
      EXPECT_EQ(c[i], r.c) << "n " << n << ", i " << i;
    }
  }
}

}  // namespace
}  // namespace jumpsim
