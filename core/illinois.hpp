// The root search every event location uses: the Illinois variant of regula falsi.
#pragma once

namespace jumpsim {

// A zero of g in [lo, hi], where g(lo) = g_lo > 0 >= g(hi) = g_hi: narrows the bracket until
// it is at most `tolerance` wide and returns its upper end, the earliest time found at or
// below zero (hi itself if g never reaches zero before it). On each side that holds twice in a
// row the other end's value is halved, which keeps the convergence superlinear where plain
// regula falsi would stall on one end.
template <class G>
double illinois(G&& g, double lo, double g_lo, double hi, double g_hi, double tolerance) {
  int side = 0;
  while (hi - lo > tolerance && g_lo > 0) {
    double t = hi - g_hi * (hi - lo) / (g_hi - g_lo);
    if (!(t > lo && t < hi)) t = 0.5 * (lo + hi);
    const double value = g(t);
    if (value > 0) {
      lo = t, g_lo = value;
      if (side == -1) g_hi *= 0.5;
      side = -1;
    } else {
      hi = t, g_hi = value;
      if (side == +1) g_lo *= 0.5;
      side = +1;
    }
  }
  return hi;
}

}  // namespace jumpsim
