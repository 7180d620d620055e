#include "trig.hpp"

#include <algorithm>
#include <array>

namespace jumpsim {

namespace {

// Compiled for AVX2 and for the baseline (as core/vector_ops.cpp): four angles a vector.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define JUMPSIM_TRIG_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define JUMPSIM_TRIG_CLONES
#endif

constexpr int kBlock = 16;

JUMPSIM_TRIG_CLONES void kernel_block(const double* x, int n, double* s, double* c) {
  for (int i = 0; i < n; ++i) {
    const SinCos r = sin_cos_kernel(x[i]);
    s[i] = r.s;
    c[i] = r.c;
  }
}

}  // namespace

void sin_cos(const double* x, int stride, int n, double* s, double* c) {
  std::array<double, kBlock> packed;
  for (int first = 0; first < n; first += kBlock) {
    const int count = std::min(kBlock, n - first);
    bool reducible = true;
    for (int i = 0; i < count; ++i) {
      packed[i] = x[(first + i) * stride];
      reducible &= std::abs(packed[i]) <= kReducedRange;
    }
    kernel_block(packed.data(), count, s + first, c + first);
    if (reducible) continue;
    for (int i = 0; i < count; ++i)
      if (!(std::abs(packed[i]) <= kReducedRange)) s[first + i] = std::sin(packed[i]), c[first + i] = std::cos(packed[i]);
  }
}

}  // namespace jumpsim
