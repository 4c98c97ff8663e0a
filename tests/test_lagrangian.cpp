// The nominal Lagrangian model (eqs. 6–10) and its independent checks.
#include <gtest/gtest.h>

#include <cmath>

#include "control/underactuated_hinf.hpp"
#include "math/rotations.hpp"
#include "model/lagrangian.hpp"
#include "model/plant.hpp"
#include "sim/simulator.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

Vector3d random_inertia() { return Vector3d(test::uniform(0.002, 0.01), test::uniform(0.002, 0.01), test::uniform(0.004, 0.02)); }

TEST(Lagrangian, InertiaMatrixEqualsPrintedM) {
  for (int i = 0; i < 100; ++i) {
    const Vector3d e = test::random_euler(), J = random_inertia();
    const double cf = std::cos(e.x()), sf = std::sin(e.x()), ct = std::cos(e.y()), st = std::sin(e.y());
    const double Ixx = J.x(), Iyy = J.y(), Izz = J.z();
    Matrix3d printed;
    printed << Ixx, 0, -Ixx * st,  //
        0, Iyy * cf * cf + Izz * sf * sf, (Iyy - Izz) * cf * sf * ct,  //
        -Ixx * st, (Iyy - Izz) * cf * sf * ct, Ixx * st * st + Iyy * sf * sf * ct * ct + Izz * cf * cf * ct * ct;
    // Same algebra evaluated two ways: agreement to rounding of O(1e-2) entries.
    EXPECT_LT((inertia_matrix(e, J) - printed).norm(), 1e-16);
  }
}

TEST(Lagrangian, MdotEqualsCPlusCTransposeSoMdotMinus2CIsSkew) {
  for (int i = 0; i < 100; ++i) {
    const Vector3d e = test::random_euler(), ed = test::random_vector(-3, 3), J = random_inertia();
    const double h = 1e-6;
    const Matrix3d mdot = (inertia_matrix(e + h * ed, J) - inertia_matrix(e - h * ed, J)) / (2 * h);
    const Matrix3d c = coriolis_matrix(e, ed, J);
    // Central difference: O(h²) truncation ≈ 1e-14 and 1e-18/h rounding on entries of size 1e-2.
    EXPECT_LT((mdot - c - c.transpose()).norm(), 1e-9);
    const Matrix3d n = mdot - 2 * c;
    EXPECT_LT((n + n.transpose()).norm(), 1e-9);
  }
}

TEST(Lagrangian, CoriolisTimesRateEqualsNewtonEulerGyroscopicTerm) {
  // C η̇ = Wᵀ (J Ẇ η̇ + ω × J ω) with ω = W η̇ (IMPLEMENTATION_NOTES §1).
  for (int i = 0; i < 100; ++i) {
    const Vector3d e = test::random_euler(), ed = test::random_vector(-3, 3), J = random_inertia();
    const Matrix3d w = euler_rate_to_body_rate(e);
    const Vector3d om = w * ed;
    const Matrix3d Jm = J.asDiagonal();
    const Vector3d expected = w.transpose() * (Jm * euler_rate_to_body_rate_dot(e, ed) * ed + om.cross(Jm * om));
    EXPECT_LT((coriolis_matrix(e, ed, J) * ed - expected).norm(), 1e-14);
  }
}

// Lagrangian state [ξ ξ̇ η η̇].
using LagVector = Eigen::Matrix<double, 12, 1>;

TEST(Lagrangian, AgreesWithNewtonEulerPlantOverARandomOpenLoopInput) {
  VehicleParams p;
  PlantParams pp = PlantParams::from_nominal(p, 1.0, 1.0, Vector3d::Zero(), ActuatorParams{});
  const QuadrotorPlant plant(pp);
  // Smooth input: thrust near hover, small torques, sinusoids of random phase.
  const Vector4d phase(test::uniform(0, 6), test::uniform(0, 6), test::uniform(0, 6), test::uniform(0, 6));
  auto input = [&](double t) {
    Vector4d u;
    u[0] = p.mass_kg * p.gravity_mps2 * (1.0 + 0.2 * std::sin(2.0 * t + phase[0]));
    for (int i = 1; i < 4; ++i) u[i] = 2e-3 * std::sin((1.0 + i) * t + phase[i]);
    return u;
  };
  const Vector6d d = (Vector6d() << 0.1, -0.2, 0.3, 0, 0, 0).finished();
  auto lag = [&](double t, const LagVector& x) {
    const Vector4d u = input(t);
    LagVector dx;
    dx.segment<3>(0) = x.segment<3>(3);
    dx.segment<3>(3) = translational_acceleration(x.segment<3>(6), u[0], d.head<3>(), p);
    dx.segment<3>(6) = x.segment<3>(9);
    dx.segment<3>(9) = rotational_acceleration(x.segment<3>(6), x.segment<3>(9), u.tail<3>(), p);
    return dx;
  };
  auto ne = [&](double t, const PlantVector& x) {
    const Vector4d u = input(t);
    ActuatorCommand a;
    a.thrust_n = u[0];
    a.torque_body_nm = euler_rate_to_body_rate(QuadrotorPlant::observe(x).euler_rad).transpose().inverse() * u.tail<3>();
    return plant.derivative(x, a, d);
  };
  VehicleState s0;
  s0.euler_rad = Vector3d(0.1, -0.2, 0.4);
  s0.euler_rate_radps = Vector3d(0.2, 0.1, -0.3);
  LagVector xl;
  xl << s0.position_m, s0.velocity_mps, s0.euler_rad, s0.euler_rate_radps;
  PlantVector xn = QuadrotorPlant::from_state(s0, Vector4d::Zero());
  const double h = 1e-3;
  for (int k = 0; k < 2000; ++k) {
    xl = rk4_step(lag, k * h, xl, h);
    xn = rk4_step(ne, k * h, xn, h);
  }
  const VehicleState sn = QuadrotorPlant::observe(xn);
  // Both are RK4 solutions of the same ODE in different coordinates: they differ by the RK4 error
  // (O(h⁴) ≈ 1e-12 per unit time) amplified over 2 s, far below 1e-7.
  EXPECT_LT((sn.position_m - xl.segment<3>(0)).norm(), 1e-7);
  EXPECT_LT((sn.velocity_mps - xl.segment<3>(3)).norm(), 1e-7);
  EXPECT_LT((sn.euler_rad - xl.segment<3>(6)).norm(), 1e-7);
  EXPECT_LT((sn.euler_rate_radps - xl.segment<3>(9)).norm(), 1e-7);
  // The motion is not trivial: the state moved by more than a few centimetres / centiradians.
  EXPECT_GT((sn.euler_rad - s0.euler_rad).norm(), 0.05);
}

TEST(Lagrangian, HoverNeedsThrustEqualToWeight) {
  VehicleParams p;
  VehicleState s;
  s.euler_rad = Vector3d(0, 0, 0.7);  // any yaw
  const PartitionedModel pm = partitioned_model(s, p);
  const GeneralizedForce g = applied_forces_eq29(pm, s, Vector4d::Zero());
  EXPECT_NEAR(g[0], p.mass_kg * p.gravity_mps2, 1e-12);
  EXPECT_LT(g.tail<3>().norm(), 1e-15);
  EXPECT_LT(translational_acceleration(s.euler_rad, p.mass_kg * p.gravity_mps2, Vector3d::Zero(), p).norm(), 1e-14);
}

TEST(Lagrangian, Eq29EqualsItsClosedForm) {
  // IMPLEMENTATION_NOTES §2.4: U1 = m (z̈_c + g)/(cφ cθ), τ_η = M η̈_c + C η̇.
  VehicleParams p;
  for (int i = 0; i < 200; ++i) {
    const VehicleState s = test::random_state();
    const Vector4d qc = Vector4d::Random() * 5.0;
    const GeneralizedForce g = applied_forces_eq29(partitioned_model(s, p), s, qc);
    const double u1 = p.mass_kg * (qc[0] + p.gravity_mps2) / (std::cos(s.euler_rad.x()) * std::cos(s.euler_rad.y()));
    const Vector3d tau = inertia_matrix(s.euler_rad, p.inertia_kgm2) * qc.tail<3>() +
                         coriolis_matrix(s.euler_rad, s.euler_rate_radps, p.inertia_kgm2) * s.euler_rate_radps;
    // The general form inverts I_pp (condition ~1/(cφ cθ) ≤ 8 here): relative error ~1e-14.
    EXPECT_NEAR(g[0], u1, 1e-11 * std::abs(u1));
    EXPECT_LT((g.tail<3>() - tau).norm(), 1e-12);
  }
}

TEST(Lagrangian, PartitionedRowsReproduceTheTranslationalModel) {
  // With ξ̈ from eq. 8 (no disturbance) the passive rows of eq. 10 give Γ_p = 0 and the z row gives U1.
  VehicleParams p;
  for (int i = 0; i < 100; ++i) {
    const VehicleState s = test::random_state();
    const double u1 = test::uniform(2, 15);
    const Vector3d acc = translational_acceleration(s.euler_rad, u1, Vector3d::Zero(), p);
    const PartitionedModel pm = partitioned_model(s, p);
    Vector4d qa_dd;
    qa_dd << acc.z(), test::random_vector(-1, 1);
    const Vector2d gp = pm.I_pp * acc.head<2>() + pm.I_pa * qa_dd + pm.G_p;
    const double gz = (pm.I_ap * acc.head<2>() + pm.I_aa * qa_dd + pm.G_a)[0];
    EXPECT_LT(gp.norm(), 1e-12);
    EXPECT_NEAR(gz, u1, 1e-12);
  }
}

}  // namespace
}  // namespace quadtrack
