// Sine and cosine of the body angles, one evaluation for all bodies at once.
//
// glibc's sincos is a call per angle with branches on the argument's range; the right-hand
// side and the guards need all bodies' angles at every evaluation, 9 % of a jump's time.
// This is fdlibm's kernel (Cody-Waite reduction by pi/2 in three parts, its minimax
// polynomials on [-pi/4, pi/4]) without branches, so that a loop over the bodies compiles to
// vector instructions. Within 1 ulp of the correctly rounded result for |x| <= kReducedRange
// (tests/test_trig.cpp); beyond, std::sin and std::cos. The scalar and the vector forms do
// the same operations on each element, so they agree bit for bit.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace jumpsim {

constexpr double kReducedRange = 1e5;  // rad; k pi/2 with k < 2^20 is exact in the first part

struct SinCos {
  double s, c;
};

inline SinCos sin_cos_kernel(double x) {
  constexpr double two_over_pi = 6.36619772367581382433e-01;
  constexpr double pio2_1 = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double pio2_2 = 6.07710050630396597660e-11;  // next 33 bits
  constexpr double pio2_3 = 2.02226624871116645580e-21;  // the next 53
  constexpr double round_shift = 6755399441055744.0;     // 1.5 * 2^52: adding it rounds to an integer
  const double shifted = x * two_over_pi + round_shift;
  const double k = shifted - round_shift;  // nearest integer to x 2 / pi
  const std::uint64_t quadrant = std::bit_cast<std::uint64_t>(shifted) & 3;
  // x - k pi/2 = r + e, |r| <= pi/4: t and k pio2_2 are exact (k < 2^20), e is what the
  // rounding of r lost and the third part; both kernels take it as a first-order correction.
  const double t = x - k * pio2_1, w2 = k * pio2_2;
  const double r = t - w2;
  const double e = ((t - r) - w2) - k * pio2_3;
  const double z = r * r;
  // fdlibm __kernel_sin and __kernel_cos; sin(r + e) = sin r + e cos r, cos(r + e) = cos r - e sin r.
  // Their degree-5 polynomials in z by Estrin's scheme, (a0 + a1 z) + z^2 (a2 + a3 z) +
  // z^4 (a4 + a5 z): three independent pairs instead of Horner's chain of five multiply-adds,
  // whose latency (four angles in one vector) bounded the evaluation. The terms past a0 are
  // below 1e-2 of it, so the different rounding stays far inside the polynomials' error.
  const double hz = 0.5 * z, z2 = z * z, z4 = z2 * z2;
  const double sin_poly = (-1.66666666666666324348e-01 + z * 8.33333333332248946124e-03) +
                          z2 * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06) +
                          z4 * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);
  const double sin_r = r + (e * (1.0 - hz) + r * z * sin_poly);
  const double cos_poly = z * ((4.16666666666666019037e-02 + z * -1.38888888888741095749e-03) +
                               z2 * (2.48015872894767294178e-05 + z * -2.75573143513906633035e-07) +
                               z4 * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11));
  const double w = 1.0 - hz;
  const double cos_r = w + (((1.0 - w) - hz) + (z * cos_poly - r * e));
  // x = k pi/2 + r: quadrant 1 swaps sine and cosine, 2 negates both, 3 both.
  const bool swap = quadrant & 1;
  const double s = swap ? cos_r : sin_r, c = swap ? sin_r : cos_r;
  return {(quadrant & 2) ? -s : s, ((quadrant + 1) & 2) ? -c : c};
}

inline SinCos sin_cos(double x) {
  if (!(std::abs(x) <= kReducedRange)) return {std::sin(x), std::cos(x)};
  return sin_cos_kernel(x);
}

// s[i], c[i] = sin, cos of x[i * stride] for i < n.
void sin_cos(const double* x, int stride, int n, double* s, double* c);

}  // namespace jumpsim
