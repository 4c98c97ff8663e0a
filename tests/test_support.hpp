#pragma once
// Shared helpers for the tests: seeded random states (deterministic), tolerances explained at use.
#include <random>

#include <Eigen/Dense>

#include "model/vehicle.hpp"

namespace quadtrack::test {

/// Deterministic generator: every test run draws the same "random" states.
inline std::mt19937& rng() {
  static std::mt19937 g(20111213u);
  return g;
}

inline double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }

inline Eigen::Vector3d random_vector(double lo, double hi) {
  return Eigen::Vector3d(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi));
}

/// Euler angles away from the θ = ±π/2 singularity: |φ|, |θ| < 1.2 rad, ψ anywhere.
inline Eigen::Vector3d random_euler() {
  return Eigen::Vector3d(uniform(-1.2, 1.2), uniform(-1.2, 1.2), uniform(-3.1, 3.1));
}

inline VehicleState random_state() {
  VehicleState s;
  s.position_m = random_vector(-2, 2);
  s.velocity_mps = random_vector(-1, 1);
  s.euler_rad = random_euler();
  s.euler_rate_radps = random_vector(-2, 2);
  return s;
}

}  // namespace quadtrack::test
