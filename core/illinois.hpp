// The root search every event location uses: the Illinois variant of regula falsi.
#pragma once

#include <algorithm>
#include <cmath>

namespace jumpsim {

// A zero of g in [lo, hi], where g(lo) = g_lo > 0 >= g(hi) = g_hi: narrows the bracket until
// it is at most `tolerance` wide and returns its upper end, the earliest time found at or
// below zero (hi itself if g never reaches zero before it). On each side that holds twice in a
// row the other end's value is halved, which keeps the convergence superlinear where plain
// regula falsi would stall on one end. As in CVODE's cvRootfind, a trial closer than half the
// tolerance to an end (an end where g is exactly zero puts it there) moves to half the
// tolerance from that end: the bracket then closes on the next trial, which lands beyond the
// root, instead of the far end creeping in by bisection.
template <class G>
double illinois(G&& g, double lo, double g_lo, double hi, double g_hi, double tolerance) {
  int side = 0;
  while (hi - lo > tolerance && g_lo > 0) {
    double t = hi - g_hi * (hi - lo) / (g_hi - g_lo);
    const double inner_lo = lo + 0.5 * tolerance, inner_hi = hi - 0.5 * tolerance;
    if (std::isnan(t) || !(inner_lo < inner_hi)) t = 0.5 * (lo + hi);
    else t = std::min(std::max(t, inner_lo), inner_hi);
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
