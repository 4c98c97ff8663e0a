// General H∞ synthesis (eq. 25) against the closed form, a coupled example, and the infeasible cases.
#include <gtest/gtest.h>

#include <cmath>

#include "control/hinf_synthesis.hpp"
#include "math/care.hpp"
#include "model/lagrangian.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

TEST(Care, ScalarAndMatrixSolutionsAreStabilising) {
  // a x + x a − g x² + q = 0: x = (a + √(a² + g q))/g.
  const double a = 0.7, g = 2.0, q = 3.0;
  const CareResult r = solve_care(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, g),
                                  Eigen::MatrixXd::Constant(1, 1, q));
  EXPECT_NEAR(r.X(0, 0), (a + std::sqrt(a * a + g * q)) / g, 1e-12);
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(4, 4), B = Eigen::MatrixXd::Random(4, 2);
  const Eigen::MatrixXd G = B * B.transpose(), Q = Eigen::MatrixXd::Identity(4, 4);
  const CareResult m = solve_care(A, G, Q);
  EXPECT_LT(m.residual, 1e-10);
  const Eigen::VectorXcd ev = (A - G * m.X).eigenvalues();
  for (int i = 0; i < 4; ++i) EXPECT_LT(ev[i].real(), 0.0);
}

HinfWeights random_weights() {
  HinfWeights w;
  w.omega1 = test::uniform(0.05, 0.5);
  w.omega2 = test::uniform(1.0, 5.0);
  w.omega3 = test::uniform(0.5, 10.0);
  w.omega_u = test::uniform(0.5, 3.0);
  w.gamma = w.omega_u * test::uniform(1.05, 10.0);
  return w;
}

TEST(HinfSynthesis, NumericalSynthesisEqualsTheAnalyticSolutionForEq28Weights) {
  for (int i = 0; i < 300; ++i) {
    const HinfWeights w = random_weights();
    const HinfSynthesis s = synthesize_hinf(eq28_weights(w));
    const HinfDesign a = analytic_hinf_design(w);
    // Riccati solutions by the sign function converge to ~1e-13 relative; the blocks are O(1–100).
    const double tol = 1e-9;
    for (const auto& [num, ana] : {std::pair{&s.design.T1, &a.T1}, {&s.design.T2, &a.T2}, {&s.design.T3, &a.T3},
                                   {&s.design.X, &a.X}, {&s.design.Y, &a.Y}, {&s.design.Z, &a.Z}})
      EXPECT_LT((*num - *ana).norm(), tol * (1 + ana->norm())) << "sample " << i;
    const PartitionedModel pm = partitioned_model(test::random_state(), VehicleParams{});
    const HinfGains gn = hinf_gains(s.design, pm.I_aa, pm.C_aa), ga = analytic_eq28_gains(w, pm.I_aa, pm.C_aa);
    const double scale = 1 + ga.K_I.norm() + ga.K_P.norm();
    EXPECT_LT((gn.K_D - ga.K_D).norm(), 1e-9 * scale);
    EXPECT_LT((gn.K_P - ga.K_P).norm(), 1e-9 * scale);
    EXPECT_LT((gn.K_I - ga.K_I).norm(), 1e-9 * scale);
  }
}

// Weights whose blocks share eigenvectors V: non-diagonal Q, non-zero S, non-diagonal R.
HinfGeneralWeights coupled_weights() {
  const Matrix4d V = Eigen::HouseholderQR<Matrix4d>(Matrix4d::Random()).householderQ();
  auto rot = [&](const Vector4d& d) { return Matrix4d(V * d.asDiagonal() * V.transpose()); };
  HinfGeneralWeights w;
  w.Q.setZero();
  w.Q.block<4, 4>(0, 0) = rot(Vector4d(0.02, 0.01, 0.03, 0.015));
  w.Q.block<4, 4>(4, 4) = rot(Vector4d(9, 6, 12, 4));
  w.Q.block<4, 4>(8, 8) = rot(Vector4d(80, 60, 100, 40));
  w.Q.block<4, 4>(0, 4) = w.Q.block<4, 4>(4, 0) = rot(Vector4d(0.05, 0.02, 0.04, 0.01));
  w.Q.block<4, 4>(4, 8) = w.Q.block<4, 4>(8, 4) = rot(Vector4d(2, 1, 3, 0.5));
  w.S.block<4, 4>(0, 0) = rot(Vector4d(0.01, 0.02, 0.005, 0.01));
  w.S.block<4, 4>(4, 0) = rot(Vector4d(0.3, 0.1, 0.2, 0.1));
  w.S.block<4, 4>(8, 0) = rot(Vector4d(0.5, 0.2, 0.4, 0.3));
  w.R = rot(Vector4d(2.25, 1.5, 3.0, 2.0));
  w.gamma = 4.0;
  return w;
}

TEST(HinfSynthesis, CoupledWeightsGiveASolutionOfEq25AndMeetTheTheoremsConditions) {
  const HinfGeneralWeights w = coupled_weights();
  const Matrix4d q22 = w.Q.block<4, 4>(4, 4);
  ASSERT_GT(q22.cwiseAbs().minCoeff(), 0.0);  // every entry non-zero: not diagonal
  ASSERT_GT(w.S.norm(), 0.0);
  const HinfSynthesis s = synthesize_hinf(w);
  EXPECT_LT(eq25_lhs(s.design, w).norm(), 1e-9);
  EXPECT_GT(s.min_eig_X, 0);
  EXPECT_GT(s.min_eig_Y, 0);
  EXPECT_GT(s.min_eig_Z, 0);
  EXPECT_GT(s.min_eig_coupling, 0);
  EXPECT_GT(s.min_eig_Q_minus_SRS, 0);
  // Symmetric X, Y, Z as the Theorem requires.
  EXPECT_LT((s.design.X - s.design.X.transpose()).norm(), 1e-12 * s.design.X.norm());
  EXPECT_LT((s.design.Z - s.design.Z.transpose()).norm(), 1e-12 * s.design.Z.norm());
}

std::string message(const HinfGeneralWeights& w) {
  try {
    synthesize_hinf(w);
  } catch (const HinfInfeasible& e) {
    return e.what();
  }
  return "";
}

TEST(HinfSynthesis, InfeasibleWeightsAreRejectedNamingTheCondition) {
  HinfWeights base;
  HinfGeneralWeights w = eq28_weights(base);
  w.gamma = 1.4;  // ≤ ωu = 1.5
  EXPECT_NE(message(w).find("gamma > sqrt(sigma_max(R))"), std::string::npos) << message(w);
  w = eq28_weights(base);
  w.S.block<4, 4>(8, 0) = 20 * Matrix4d::Identity();  // S R⁻¹ Sᵀ dominates Q
  EXPECT_NE(message(w).find("Q - S R^-1 S' > 0"), std::string::npos) << message(w);
  w = eq28_weights(base);
  w.R(0, 1) = 0.3;  // not symmetric
  EXPECT_NE(message(w).find("R must be symmetric"), std::string::npos) << message(w);
  HinfWeights no_integral = base;
  no_integral.omega3 = 0;  // the paper's ablation: outside the Theorem (Q is only semidefinite, X = Z = 0)
  EXPECT_NE(message(eq28_weights(no_integral)).find("Q - S R^-1 S' > 0"), std::string::npos)
      << message(eq28_weights(no_integral));
  HinfWeights slow = base;
  slow.omega1 = 2.0;  // s = √(9 + 36) = 6.7 < 2 ω1 = 4? no: make s < 2 ω1
  slow.omega2 = 0.5;
  slow.omega3 = 0.05;
  EXPECT_NE(message(eq28_weights(slow)).find("Z > 0"), std::string::npos) << message(eq28_weights(slow));
  // Generic (non-commuting) blocks: eq. 25 has no solution of the Theorem's form.
  w = eq28_weights(base);
  const Matrix4d A = Matrix4d::Random(), B = Matrix4d::Random();
  w.Q.block<4, 4>(0, 0) += 0.01 * A * A.transpose();
  w.Q.block<4, 4>(8, 8) += B * B.transpose();
  EXPECT_NE(message(w).find("commute"), std::string::npos) << message(w);
}

}  // namespace
}  // namespace quadtrack
