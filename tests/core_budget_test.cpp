// The budget solver against totals whose root is worked out by hand.
#include "core/budget.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

// The total a budget mode spends: sum of min(lo + k x, hi).
double clamped_total(const std::vector<double>& x, double k, double lo = 1, double hi = 16) {
  double s = 0;
  for (double v : x) s += std::min(lo + k * v, hi);
  return s;
}

}  // namespace

// x = {0, 0.5, 1}, mean 6: 1 + (1 + k/2) + (1 + k) = 18 gives k = 10, below every clamp.
TEST(BudgetScale, FindsTheRootOnALinearPiece) {
  const std::vector<double> x = {0, 0.5, 1};
  const double k = sel::budget_scale([&](double s) { return clamped_total(x, s); }, 18, 0, 1e6);
  EXPECT_NEAR(k, 10.0, 1e-12);
}

// x = {0, 0.5, 1}, mean 10: the top pixel is at 16 from k = 15, so 1 + (1 + k/2) + 16 = 30 gives
// k = 24. A root past a kink, found from a bracket of k = 1, 4, 16, 64.
TEST(BudgetScale, FindsTheRootPastAKink) {
  const std::vector<double> x = {0, 0.5, 1};
  const double k = sel::budget_scale([&](double s) { return clamped_total(x, s); }, 30, 0, 1e6);
  EXPECT_NEAR(k, 24.0, 1e-12);
}

// The tolerance is in samples: the answer's total is at or above the goal, by at most tol.
TEST(BudgetScale, StopsWithinTheToleranceAboveTheGoal) {
  std::vector<double> x(1000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::pow(double(i) / 999.0, 3.0);
  const double goal = 4.0 * 1000;
  const double k = sel::budget_scale([&](double s) { return clamped_total(x, s); }, goal, 1e-3,
                                     1e6);
  const double reached = clamped_total(x, k);
  EXPECT_GE(reached, goal);
  EXPECT_LE(reached, goal + 1e-3);
}

// A goal reached at k = 0 gives 0; one that no k reaches gives k_max.
TEST(BudgetScale, EdgesOfTheBracket) {
  const std::vector<double> x = {0, 1};
  auto total = [&](double s) { return clamped_total(x, s); };
  EXPECT_EQ(sel::budget_scale(total, 2, 0, 1e6), 0.0);    // both pixels at lo = 1
  EXPECT_EQ(sel::budget_scale(total, 20, 0, 1e6), 1e6);   // at most 1 + 16 = 17
  EXPECT_EQ(sel::budget_scale(total, 20, 0, 0x1p40), 0x1p40);
}
