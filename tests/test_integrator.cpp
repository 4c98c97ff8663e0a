// RK4 convergence order on a known ODE.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/simulator.hpp"

namespace quadtrack {
namespace {

TEST(Integrator, Rk4IsFourthOrderOnTheHarmonicOscillator) {
  // ẍ = −ω² x, x(0) = 1, ẋ(0) = 0: x(t) = cos ωt. Global error ∝ h⁴: halving h divides it by 16.
  const double w = 3.0, T = 2.0;
  auto f = [w](double, const Eigen::Vector2d& x) { return Eigen::Vector2d(x[1], -w * w * x[0]); };
  auto error = [&](int n) {
    const double h = T / n;
    Eigen::Vector2d x(1.0, 0.0);
    for (int k = 0; k < n; ++k) x = rk4_step(f, k * h, x, h);
    return std::hypot(x[0] - std::cos(w * T), x[1] + w * std::sin(w * T));
  };
  const double e1 = error(50), e2 = error(100), e3 = error(200);
  const double order1 = std::log2(e1 / e2), order2 = std::log2(e2 / e3);
  // The asymptotic ratio is 2⁴; at these step sizes the observed order is within 0.1 of 4.
  EXPECT_NEAR(order1, 4.0, 0.1);
  EXPECT_NEAR(order2, 4.0, 0.1);
}

TEST(Integrator, Rk4IsExactForACubicInTime) {
  // ẋ = 3t² integrates to t³ with no error: Simpson's rule is exact for cubics.
  auto f = [](double t, const Eigen::Matrix<double, 1, 1>& x) {
    (void)x;
    return Eigen::Matrix<double, 1, 1>(3 * t * t);
  };
  Eigen::Matrix<double, 1, 1> x(0.0);
  for (int k = 0; k < 10; ++k) x = rk4_step(f, k * 0.1, x, 0.1);
  EXPECT_NEAR(x[0], 1.0, 1e-14);
}

}  // namespace
}  // namespace quadtrack
