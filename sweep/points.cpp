#include "points.hpp"

#include <bit>
#include <cmath>
#include <random>

namespace jumpsim::sweep {

const char* mode_name(Mode m) {
  switch (m) {
    case Mode::grid: return "grid";
    case Mode::zip: return "zip";
    case Mode::random: return "random";
    case Mode::lhs: return "lhs";
  }
  return "?";
}

const char* kind_name(Axis::Kind k) {
  switch (k) {
    case Axis::Kind::values: return "values";
    case Axis::Kind::linspace: return "linspace";
    case Axis::Kind::logspace: return "logspace";
    case Axis::Kind::range: return "range";
    case Axis::Kind::uniform: return "uniform";
    case Axis::Kind::normal: return "normal";
  }
  return "?";
}

std::uint64_t range_count(double a, double b, double step) {
  if (!(step != 0) || !std::isfinite(step)) return 0;
  const double q = (b - a) / step;
  if (!(q > -1e-9) || !std::isfinite(q)) return 0;
  const double n = std::floor(q + 1e-9) + 1;
  return n >= static_cast<double>(kMaxPoints) ? kMaxPoints : static_cast<std::uint64_t>(n);
}

std::uint64_t Axis::size() const {
  switch (kind) {
    case Kind::values: return values.size();
    case Kind::linspace:
    case Kind::logspace:
    case Kind::range: return n;
    case Kind::uniform:
    case Kind::normal: return 0;
  }
  return 0;
}

double Axis::value(std::uint64_t k) const {
  const double t = n > 1 ? static_cast<double>(k) / static_cast<double>(n - 1) : 0.0;
  switch (kind) {
    case Kind::values: return values[k];
    // Both ends exact. Where b - a or b / a overflows (bounds near +-1.8e308, a ratio beyond it)
    // the same values are blended instead, which cannot overflow.
    case Kind::linspace:
      if (k + 1 == n && n > 1) return b;
      return std::isfinite(b - a) ? a + (b - a) * t : a * (1 - t) + b * t;
    case Kind::logspace:
      if (k + 1 == n && n > 1) return b;
      if (k == 0) return a;
      return std::isfinite(b / a) ? a * std::pow(b / a, t) : std::exp(std::log(a) * (1 - t) + std::log(b) * t);
    case Kind::range: return a + static_cast<double>(k) * step;
    case Kind::uniform:
    case Kind::normal: break;
  }
  return std::nan("");
}

double Axis::quantile(double u) const {
  if (kind == Kind::uniform) return a + (b - a) * u;
  if (kind == Kind::normal) return a + b * normal_quantile(u);
  return std::nan("");
}

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t point_seed(std::uint64_t seed, std::uint64_t index) { return splitmix64(splitmix64(seed) + index); }

std::uint64_t axis_key(std::uint64_t seed, std::uint64_t axis) { return splitmix64(splitmix64(seed) - 1 - axis); }

std::uint64_t permute(std::uint64_t i, std::uint64_t n, std::uint64_t key) {
  if (n <= 1) return 0;
  const int bits = std::bit_width(n - 1);
  const std::uint64_t mask = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
  const int shift = (bits + 1) / 2;
  std::uint64_t keys[4];
  for (int r = 0; r < 4; ++r) keys[r] = splitmix64(key + static_cast<std::uint64_t>(r));
  std::uint64_t x = i;
  do {  // each step is a bijection of [0, 2^bits); walking the cycle until x < n is one of [0, n)
    for (const std::uint64_t k : keys) {
      x = (x ^ k) & mask;
      x = (x * (k | 1)) & mask;
      x ^= x >> shift;
    }
  } while (x >= n);
  return x;
}

double unit_open(std::uint64_t bits) { return (static_cast<double>(bits >> 12) + 0.5) * 0x1p-52; }

double normal_quantile(double p) {
  // P. J. Acklam's rational approximation (relative error < 1.15e-9) ...
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  if (!(p > 0 && p < 1)) return p == 0 ? -INFINITY : p == 1 ? INFINITY : std::nan("");
  constexpr double p_low = 0.02425;
  double x;
  if (p < p_low || p > 1 - p_low) {
    const double q = std::sqrt(-2 * std::log(p < p_low ? p : 1 - p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    if (p > 1 - p_low) x = -x;
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  // ... refined by one step of Halley's method on the exact CDF.
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

std::uint64_t points_of(Mode mode, const std::vector<Axis>& axes, std::uint64_t samples) {
  if (is_sampled(mode)) return samples;
  if (axes.empty()) return 0;
  if (mode == Mode::zip) return axes.front().size();
  std::uint64_t total = 1;
  for (const Axis& a : axes) {
    const std::uint64_t s = a.size();
    if (s == 0) return 0;
    if (total > kMaxPoints / s) return 0;
    total *= s;
  }
  return total;
}

PointSet::PointSet(Mode mode, std::vector<Axis> axes, std::uint64_t samples, std::uint64_t seed)
    : mode_(mode), axes_(std::move(axes)), samples_(samples), seed_(seed), size_(points_of(mode_, axes_, samples_)) {}

void PointSet::values(std::uint64_t index, double* out) const {
  const std::size_t n = axes_.size();
  switch (mode_) {
    case Mode::grid: {
      std::uint64_t rest = index;
      for (std::size_t a = n; a-- > 0;) {  // the last axis varies fastest
        const std::uint64_t s = axes_[a].size();
        out[a] = axes_[a].value(rest % s);
        rest /= s;
      }
      return;
    }
    case Mode::zip:
      for (std::size_t a = 0; a < n; ++a) out[a] = axes_[a].value(index);
      return;
    case Mode::random:
    case Mode::lhs: {
      std::mt19937_64 gen(point_seed(seed_, index));
      for (std::size_t a = 0; a < n; ++a) {
        double u = unit_open(gen());
        if (mode_ == Mode::lhs) {
          const std::uint64_t stratum = permute(index, samples_, axis_key(seed_, a));
          u = (static_cast<double>(stratum) + u) / static_cast<double>(samples_);
          if (u >= 1) u = std::nextafter(1.0, 0.0);
        }
        out[a] = axes_[a].quantile(u);
      }
      return;
    }
  }
}

}  // namespace jumpsim::sweep
