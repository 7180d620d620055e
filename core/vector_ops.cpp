#include "vector_ops.hpp"

#include <nvector/nvector_serial.h>

#include <cmath>

namespace jumpsim {

namespace {

double* data(N_Vector v) { return NV_DATA_S(v); }
long length(N_Vector v) { return static_cast<long>(NV_LENGTH_S(v)); }

// The element-wise loops are compiled twice, for AVX2 and for the baseline x86-64 (SSE2),
// and the loader picks one for the CPU. AVX2 without FMA: the same operations on each
// element, so the same results bit for bit (a reduction is vectorised only where its
// summation order is written out, as in weighted_square_sum). `GCC ivdep`: CVODE passes the same vector as input and
// output (the predictor's z = x + y with z = x) but never partly overlapping ones, so the
// loops carry no dependence; without it GCC falls back to its scalar loop whenever z
// is the same vector as an input (its run-time overlap check cannot tell the two apart).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define JUMPSIM_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define JUMPSIM_VECTOR_CLONES
#endif

// SUNDIALS' special cases a = b and a = -b factor the coefficient out, which rounds
// differently from a x + b y; every other case (a or b = +-1, x or y aliasing z) is
// a x + b y exactly.
JUMPSIM_VECTOR_CLONES void linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  const long n = length(x);
  if (a == b) {
#pragma GCC ivdep
    for (long i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
  } else if (a == -b) {
#pragma GCC ivdep
    for (long i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
  } else {
#pragma GCC ivdep
    for (long i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

JUMPSIM_VECTOR_CLONES void scale(realtype c, N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
#pragma GCC ivdep
  for (long i = 0, n = length(x); i < n; ++i) zd[i] = c * xd[i];
}

JUMPSIM_VECTOR_CLONES void constant(realtype c, N_Vector z) {
  double* zd = data(z);
  for (long i = 0, n = length(z); i < n; ++i) zd[i] = c;
}

JUMPSIM_VECTOR_CLONES void absolute(N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
#pragma GCC ivdep
  for (long i = 0, n = length(x); i < n; ++i) zd[i] = std::abs(xd[i]);
}

JUMPSIM_VECTOR_CLONES void inverse(N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
#pragma GCC ivdep
  for (long i = 0, n = length(x); i < n; ++i) zd[i] = 1.0 / xd[i];
}

JUMPSIM_VECTOR_CLONES void add_constant(N_Vector x, realtype b, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
#pragma GCC ivdep
  for (long i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] + b;
}

JUMPSIM_VECTOR_CLONES void product(N_Vector x, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
#pragma GCC ivdep
  for (long i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] * yd[i];
}

JUMPSIM_VECTOR_CLONES void divide(N_Vector x, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
#pragma GCC ivdep
  for (long i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] / yd[i];
}

// Four interleaved partial sums (entries i, i + 4, ...; then (s0 + s1) + (s2 + s3) and the
// tail in order): one sequential chain of 25 additions is latency-bound, four chains of six
// overlap. Not SUNDIALS' summation order, so the norm differs from its own by rounding (a few
// ulp); the same on every CPU (the clones do the same operations in the same order).
JUMPSIM_VECTOR_CLONES realtype weighted_square_sum(N_Vector x, N_Vector w) {
  const double *xd = data(x), *wd = data(w);
  const long n = length(x);
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  long i = 0;
  for (; i + 4 <= n; i += 4) {
    const double p0 = xd[i] * wd[i], p1 = xd[i + 1] * wd[i + 1], p2 = xd[i + 2] * wd[i + 2], p3 = xd[i + 3] * wd[i + 3];
    s0 += p0 * p0;
    s1 += p1 * p1;
    s2 += p2 * p2;
    s3 += p3 * p3;
  }
  double sum = (s0 + s1) + (s2 + s3);
  for (; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

realtype wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_square_sum(x, w) / static_cast<double>(length(x)));
}

realtype max_norm(N_Vector x) {
  const double* xd = data(x);
  double max = 0;
  for (long i = 0, n = length(x); i < n; ++i)
    if (std::abs(xd[i]) > max) max = std::abs(xd[i]);
  return max;
}

realtype minimum(N_Vector x) {
  const double* xd = data(x);
  double min = xd[0];
  for (long i = 1, n = length(x); i < n; ++i)
    if (xd[i] < min) min = xd[i];
  return min;
}

// z = c0 X0 + sum c_i X_i, accumulated vector by vector (SUNDIALS' fallback: a scale, then
// one linear sum per further vector).
JUMPSIM_VECTOR_CLONES int linear_combination(int nvec, realtype* c, N_Vector* X, N_Vector z) {
  double* zd = data(z);
  const long n = length(z);
  const double* x0 = data(X[0]);
#pragma GCC ivdep
  for (long j = 0; j < n; ++j) zd[j] = c[0] * x0[j];
  for (int i = 1; i < nvec; ++i) {
    const double* xd = data(X[i]);
#pragma GCC ivdep
    for (long j = 0; j < n; ++j) zd[j] = c[i] * xd[j] + zd[j];
  }
  return 0;
}

// Z_i = a_i x + Y_i.
JUMPSIM_VECTOR_CLONES int scale_add_multi(int nvec, realtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const double* xd = data(x);
  const long n = length(x);
  for (int i = 0; i < nvec; ++i) {
    const double* yd = data(Y[i]);
    double* zd = data(Z[i]);
#pragma GCC ivdep
    for (long j = 0; j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

int scale_vector_array(int nvec, realtype* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) scale(c[i], X[i], Z[i]);
  return 0;
}

}  // namespace

JUMPSIM_VECTOR_CLONES void error_weights(double rtol, N_Vector atol, N_Vector y, N_Vector w) {
  const double *ad = data(atol), *yd = data(y);
  double* wd = data(w);
#pragma GCC ivdep
  for (long i = 0, n = length(y); i < n; ++i) wd[i] = 1.0 / (rtol * std::abs(yd[i]) + ad[i]);
}

void use_fast_vector_ops(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linear_sum;
  ops->nvscale = scale;
  ops->nvconst = constant;
  ops->nvabs = absolute;
  ops->nvinv = inverse;
  ops->nvaddconst = add_constant;
  ops->nvprod = product;
  ops->nvdiv = divide;
  ops->nvwrmsnorm = wrms_norm;
  ops->nvwsqrsumlocal = weighted_square_sum;
  ops->nvmaxnorm = max_norm;
  ops->nvmaxnormlocal = max_norm;
  ops->nvmin = minimum;
  ops->nvminlocal = minimum;
  ops->nvlinearcombination = linear_combination;
  ops->nvscaleaddmulti = scale_add_multi;
  ops->nvscalevectorarray = scale_vector_array;
}

}  // namespace jumpsim
