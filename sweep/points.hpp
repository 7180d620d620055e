// The points of a study: axes, how their values are generated, and the map from a point's
// index to its axis values. Everything here is a pure function of the study and the index,
// so a point's values never depend on which thread (or which shard) computes it.
//
// Modes:
//   grid    cartesian product; the first axis varies slowest (index = ((i0 n1) + i1) n2 + i2 ...)
//   zip     point i takes the i-th value of every axis (all axes have the same length)
//   random  `samples` independent draws; each axis a distribution
//   lhs     Latin hypercube: `samples` points; on every axis each of the `samples` equal-
//           probability strata holds exactly one point
//
// Random streams: point i draws from its own std::mt19937_64 seeded with
//   point_seed(seed, i) = splitmix64(splitmix64(seed) + i)
// (SplitMix64, Steele et al. 2014, the generator Java's SplittableRandom uses), one 64-bit
// draw per axis in axis order, turned into u in (0, 1) by unit_open(). LHS permutes the strata
// of axis a with permute(., samples, axis_key(seed, a)), axis_key(seed, a) =
// splitmix64(splitmix64(seed) - 1 - a): a seeded bijection of [0, samples) computed per
// index (no table, so memory does not grow with `samples`); point i lies in stratum
// permute(i) of axis a, at (stratum + u) / samples. A draw u becomes a value through the
// axis' inverse CDF (normal: Acklam's rational approximation refined by one Halley step on
// std::erfc, accurate to ~1e-15). None of this uses std::*_distribution, whose algorithms
// differ between standard libraries.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace jumpsim::sweep {

enum class Mode { grid, zip, random, lhs };
const char* mode_name(Mode m);
inline bool is_sampled(Mode m) { return m == Mode::random || m == Mode::lhs; }

struct Axis {
  enum class Kind { values, linspace, logspace, range, uniform, normal };
  std::string name;   // CSV column
  std::string param;  // JSON pointer into the model
  bool boolean = false;  // the model's value is a boolean; values are 0 (false) and 1 (true)
  Kind kind = Kind::values;
  std::vector<double> values;  // Kind::values
  // linspace, logspace: first a, last b, n values (logspace: geometric, a, b > 0);
  // range: a, a + step, ... up to b inclusive (n derived); uniform: [a, b]; normal: mean a, sd b.
  double a = 0, b = 0, step = 0;
  std::uint64_t n = 0;

  std::uint64_t size() const;             // number of values (values, linspace, logspace, range)
  double value(std::uint64_t k) const;    // the k-th value, k < size()
  double quantile(double u) const;        // inverse CDF at u in (0, 1) (uniform, normal)
};
const char* kind_name(Axis::Kind k);

// Values of range [a, b, step]: a + k step for k = 0 .. floor((b - a) / step + 1e-9); 0 if
// the step points away from b or is zero.
std::uint64_t range_count(double a, double b, double step);

std::uint64_t splitmix64(std::uint64_t x);
std::uint64_t point_seed(std::uint64_t seed, std::uint64_t index);
std::uint64_t axis_key(std::uint64_t seed, std::uint64_t axis);
// A bijection of [0, n) chosen by key: an invertible mix (xor, odd multiply, xorshift; four
// rounds) on the smallest power of two >= n, cycle-walked back into [0, n).
std::uint64_t permute(std::uint64_t i, std::uint64_t n, std::uint64_t key);
double unit_open(std::uint64_t bits);  // ((bits >> 12) + 0.5) / 2^52, strictly inside (0, 1)
double normal_quantile(double u);      // standard normal inverse CDF

// Which points a shard computes: the global indices i with i % count == index (round robin,
// so that expensive regions of a grid are spread over all shards).
struct Shard {
  std::uint64_t index = 0, count = 1;
  std::uint64_t size(std::uint64_t total) const { return index < total ? (total - index - 1) / count + 1 : 0; }
  std::uint64_t global(std::uint64_t k) const { return index + k * count; }
  bool operator==(const Shard&) const = default;
};

class PointSet {
 public:
  PointSet() = default;
  // The axes are validated (load_study): kinds fit the mode, zip axes have equal sizes, and
  // the grid's product fits (points_of() returns 0 on overflow).
  PointSet(Mode mode, std::vector<Axis> axes, std::uint64_t samples, std::uint64_t seed);

  std::uint64_t size() const { return size_; }
  const std::vector<Axis>& axes() const { return axes_; }
  // The axis values of point `index` (< size()), one per axis, into out.
  void values(std::uint64_t index, double* out) const;

 private:
  Mode mode_ = Mode::grid;
  std::vector<Axis> axes_;
  std::uint64_t samples_ = 0, seed_ = 0, size_ = 0;
};

// Number of points: the grid's product (0 if it exceeds kMaxPoints), zip's common length,
// `samples` for random and lhs.
inline constexpr std::uint64_t kMaxPoints = std::uint64_t{1} << 50;
std::uint64_t points_of(Mode mode, const std::vector<Axis>& axes, std::uint64_t samples);

}  // namespace jumpsim::sweep
