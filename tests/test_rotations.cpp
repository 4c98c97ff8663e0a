// Rotations and Euler kinematics (section 2.2).
#include <gtest/gtest.h>

#include <numbers>

#include "math/rotations.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

// Orthonormality is exact up to a few ulps of the trig functions.
constexpr double kExact = 1e-13;

TEST(Rotations, RotationIsOrthonormalWithUnitDeterminant) {
  for (int i = 0; i < 200; ++i) {
    const Matrix3d r = rotation_body_to_inertial(test::random_euler());
    EXPECT_LT((r.transpose() * r - Matrix3d::Identity()).norm(), kExact);
    EXPECT_NEAR(r.determinant(), 1.0, kExact);
  }
}

TEST(Rotations, RotationIsZyxComposition) {
  const Vector3d e(0.3, -0.4, 1.1);
  const Matrix3d expected = (Eigen::AngleAxisd(e.z(), Vector3d::UnitZ()) * Eigen::AngleAxisd(e.y(), Vector3d::UnitY()) *
                             Eigen::AngleAxisd(e.x(), Vector3d::UnitX()))
                                .toRotationMatrix();
  EXPECT_LT((rotation_body_to_inertial(e) - expected).norm(), kExact);
}

TEST(Rotations, RollPitchOfInvertsTheRotation) {
  // random_euler keeps |φ|, |θ| ≤ 1.2 rad, away from the θ = ±π/2 singularity, so asin/atan2 recover
  // them to rounding (1e-12 allows the conditioning of asin at |sin θ| ≈ 0.93).
  for (int i = 0; i < 200; ++i) {
    const Vector3d e = test::random_euler();
    const Eigen::Vector2d rp = roll_pitch_of(rotation_body_to_inertial(e));
    EXPECT_NEAR(rp.x(), e.x(), 1e-12);
    EXPECT_NEAR(rp.y(), e.y(), 1e-12);
  }
}

TEST(Rotations, InverseOfWIsEquation3) {
  for (int i = 0; i < 200; ++i) {
    const Vector3d e = test::random_euler();
    const Matrix3d prod = euler_rate_to_body_rate(e) * body_rate_to_euler_rate(e);
    // cos θ ≥ cos 1.2 ≈ 0.36, so the 1/cos θ entries stay O(3): a few ulps of error.
    EXPECT_LT((prod - Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST(Rotations, BodyRatesMatchTheRotationMatrixDerivative) {
  // [ω_B]× = R_IBᵀ Ṙ_IB, with Ṙ by central differences along η̇.
  for (int i = 0; i < 50; ++i) {
    const Vector3d e = test::random_euler(), ed = test::random_vector(-2, 2);
    const double h = 1e-6;
    const Matrix3d rdot = (rotation_body_to_inertial(e + h * ed) - rotation_body_to_inertial(e - h * ed)) / (2 * h);
    const Matrix3d wx = rotation_body_to_inertial(e).transpose() * rdot;
    const Vector3d w(wx(2, 1), wx(0, 2), wx(1, 0));
    // Central difference error O(h²)·|R'''| ≈ 1e-12, plus rounding 1e-16/h = 1e-10.
    EXPECT_LT((w - euler_rate_to_body_rate(e) * ed).norm(), 1e-8);
  }
}

TEST(Rotations, WDotMatchesFiniteDifference) {
  for (int i = 0; i < 50; ++i) {
    const Vector3d e = test::random_euler(), ed = test::random_vector(-2, 2);
    const double h = 1e-6;
    const Matrix3d fd = (euler_rate_to_body_rate(e + h * ed) - euler_rate_to_body_rate(e - h * ed)) / (2 * h);
    EXPECT_LT((fd - euler_rate_to_body_rate_dot(e, ed)).norm(), 1e-8);
  }
}

TEST(Rotations, WrapAngle) {
  constexpr double pi = std::numbers::pi;
  EXPECT_NEAR(wrap_angle(3 * pi / 2), -pi / 2, kExact);
  EXPECT_NEAR(wrap_angle(-3 * pi / 2), pi / 2, kExact);
  EXPECT_NEAR(wrap_angle(0.3), 0.3, kExact);
  EXPECT_NEAR(wrap_angle(-pi), pi, kExact);  // (−π, π]
  EXPECT_NEAR(wrap_angle(7 * pi + 0.1), -pi + 0.1, 1e-12);
}

}  // namespace
}  // namespace quadtrack
