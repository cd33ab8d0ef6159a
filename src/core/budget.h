// The budget solver: the scale on a map at which a sample allocation spends a given total.
// The render's budget mode (selective/allocation.cpp) and the fixation metrics' model of it
// (eval/fixations.cpp) both call it, so the gain the metrics report is that of the counts the
// renderer would make.
#pragma once

#include <algorithm>

namespace sel {

// The smallest k in [0, k_max] with total(k) >= goal, for total continuous and non-decreasing
// in k (a sum of clamp(min + k S, min, max) over pixels is piecewise linear in k), to within
// total(k) - goal <= tol (samples) or a relative bracket of 1e-14, whichever comes first.
// Brackets by k = 1, 4, 16, ... (capped at k_max), then regula falsi with the Illinois halving:
// on a piecewise linear total it lands in a few passes where bisection to 1e-14 took about 50.
// Returns k_max when even total(k_max) < goal (the caller decides what to do with the rest).
template <class F>
double budget_scale(const F& total, double goal, double tol, double k_max) {
  double lo = 0.0, hi = std::min(1.0, k_max);
  double fhi = total(hi) - goal;
  while (fhi < 0 && hi < k_max) {
    lo = hi;
    hi = std::min(hi * 4.0, k_max);
    fhi = total(hi) - goal;
  }
  if (fhi < 0) return k_max;
  double flo = total(lo) - goal;
  if (flo >= 0) return lo;  // reached at k = 0 (or at the bracket's lower end)
  // The halving weights the stored end values; the stop tests the true one.
  double at_hi = fhi;
  int side = 0;
  for (int it = 0; it < 100 && at_hi > tol && hi - lo > 1e-14 * hi; ++it) {
    double mid = hi - fhi * (hi - lo) / (fhi - flo);
    if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
    const double fm = total(mid) - goal;
    if (fm < 0) {
      lo = mid;
      flo = fm;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = mid;
      fhi = at_hi = fm;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  return hi;
}

}  // namespace sel
