// The outer-loop MPC (eqs. 36–46), DARE and the eq. 34 inversion.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "control/mpc.hpp"
#include "control/xy_mpc.hpp"
#include "math/dare.hpp"
#include "math/rotations.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

MpcProblem paper_problem(double dt, TerminalWeight t = TerminalWeight::dare, int N2 = 6, int Nu = 3) {
  OuterParams o;
  o.dt_s = dt;
  o.terminal = t;
  MpcProblem p;
  p.A = xy_error_model_A(dt);
  p.Q_diag = o.Q_diag;
  p.R_diag = o.R_diag;
  p.P = terminal_weight(t, p.A, xy_error_model_B(dt, 0.74 * 9.81, 0.74), p.Q_diag, p.R_diag);
  p.N2 = N2;
  p.Nu = Nu;
  return p;
}

TEST(Dare, ScalarCaseMatchesTheClosedForm) {
  // x' = a x + b u: X solves b² X² + (r − a² r − q b²) X − q r = 0 (positive root).
  const double a = 1.2, b = 0.5, q = 2.0, r = 3.0;
  const DareResult d = solve_dare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                  MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
  const double B = r - a * a * r - q * b * b;
  const double x = (-B + std::sqrt(B * B + 4 * b * b * q * r)) / (2 * b * b);
  EXPECT_NEAR(d.X(0, 0), x, 1e-12 * x);
  EXPECT_LT(std::abs(a - b * d.K(0, 0)), 1.0);  // the closed loop is stable
}

TEST(Dare, PaperErrorModelSolutionHasSmallResidualAndStableClosedLoop) {
  for (double dt : {0.01, 0.1, 0.3}) {
    const MatrixXd A = xy_error_model_A(dt), B = xy_error_model_B(dt, 0.74 * 9.81, 0.74);
    const VectorXd q = (VectorXd(6) << 5, 5, 10, 5, 5, 10).finished();
    const DareResult d = solve_dare(A, B, q.asDiagonal(), VectorXd::Constant(2, 65).asDiagonal());
    EXPECT_LT(d.residual, 1e-10);
    const Eigen::VectorXcd ev = (A - B * d.K).eigenvalues();
    for (int i = 0; i < ev.size(); ++i) EXPECT_LT(std::abs(ev[i]), 1.0);
  }
}

TEST(Mpc, PredictionMatrixReproducesADirectSimulationWithTimeVaryingB) {
  MpcProblem p = paper_problem(0.1, TerminalWeight::dare, 7, 3);
  TimeVaryingMpc<6, 2> mpc(p);
  std::vector<MatrixXd> B;
  for (int j = 0; j < p.N2; ++j) {
    B.push_back(xy_error_model_B(0.1, test::uniform(5, 10), 0.74));
    mpc.set_input_matrix(j, B.back());
  }
  const VectorXd x0 = VectorXd::Random(6);
  mpc.solve(Eigen::Matrix<double, 6, 1>(x0));
  const VectorXd u = VectorXd::Random(2 * p.Nu);
  const VectorXd stacked = mpc.prediction_matrix() * u;
  VectorXd x = x0;
  for (int i = 0; i < p.N2; ++i) {
    const int j = std::min(i, p.Nu - 1);  // the last move is held up to N2 (eq. 43 corrected)
    x = p.A * x + B[i] * u.segment(2 * j, 2);
    VectorXd free = x0;
    for (int k = 0; k <= i; ++k) free = p.A * free;
    EXPECT_LT((stacked.segment(6 * i, 6) + free - x).norm(), 1e-12) << "step " << i + 1;
  }
}

TEST(Mpc, SolutionIsTheMinimiserOfTheCost) {
  // KKT for an unconstrained QP: the gradient vanishes, so every perturbation raises the cost.
  const MpcProblem p = paper_problem(0.1);
  TimeVaryingMpc<6, 2> mpc(p);
  for (int j = 0; j < p.N2; ++j) mpc.set_input_matrix(j, xy_error_model_B(0.1, 7.0 + 0.1 * j, 0.74));
  const VectorXd x0 = (VectorXd(6) << 0.3, -0.1, 0.05, -0.2, 0.4, 0.0).finished();
  mpc.solve(Eigen::Matrix<double, 6, 1>(x0));
  const VectorXd best = mpc.moves();
  auto cost = [&](const VectorXd& u) {
    VectorXd x = x0;
    double J = 0;
    for (int i = 0; i < p.N2; ++i) {
      const int j = std::min(i, p.Nu - 1);
      x = p.A * x + xy_error_model_B(0.1, 7.0 + 0.1 * i, 0.74) * u.segment(2 * j, 2);
      J += x.dot(p.Q_diag.asDiagonal() * x);
    }
    J += x.dot(p.P * x);
    for (int j = 0; j < p.Nu; ++j) J += u.segment(2 * j, 2).dot(p.R_diag.asDiagonal() * u.segment(2 * j, 2));
    return J;
  };
  const double J0 = cost(best);
  for (int k = 0; k < 200; ++k) {
    const VectorXd d = VectorXd::Random(best.size()) * 1e-3;
    EXPECT_GT(cost(best + d), J0);
  }
  // Gradient by central differences is zero to rounding.
  for (int c = 0; c < best.size(); ++c) {
    VectorXd e = VectorXd::Zero(best.size());
    e[c] = 1e-6;
    EXPECT_NEAR((cost(best + e) - cost(best - e)) / 2e-6, 0.0, 1e-6 * (1 + J0));
  }
}

TEST(Mpc, WithDareTerminalAndTimeInvariantModelTheFirstMoveIsTheLqrGain) {
  // The DARE cost-to-go is exact, so any horizon with Nu = N2 gives u = −K x (an independent check).
  for (int N : {1, 3, 6}) {
    const MpcProblem p = paper_problem(0.1, TerminalWeight::dare, N, N);
    TimeVaryingMpc<6, 2> mpc(p);
    const MatrixXd B = xy_error_model_B(0.1, 0.74 * 9.81, 0.74);
    for (int j = 0; j < N; ++j) mpc.set_input_matrix(j, B);
    const DareResult d = solve_dare(p.A, B, p.Q_diag.asDiagonal(), p.R_diag.asDiagonal());
    const VectorXd x0 = VectorXd::Random(6);
    EXPECT_LT((mpc.solve(Eigen::Matrix<double, 6, 1>(x0)) + d.K * x0).norm(), 1e-9 * (1 + (d.K * x0).norm())) << "N = " << N;
  }
}

// dare_plus_q puts Q + X on the last predicted error (P = X, X the DARE solution): its P is dare's plus Q,
// and with N2 = Nu = 1 the move is the one-step optimum u = −(R + BᵀWB)⁻¹BᵀWA x with W = Q + X.
TEST(Mpc, DarePlusQTerminalWeighsTheLastErrorByQPlusX) {
  const MpcProblem dare = paper_problem(0.1, TerminalWeight::dare, 1, 1);
  const MpcProblem plus = paper_problem(0.1, TerminalWeight::dare_plus_q, 1, 1);
  const MatrixXd Q = dare.Q_diag.asDiagonal();
  // 1e-12 relative: the same DARE solution, one subtraction apart.
  EXPECT_LT((plus.P - dare.P - Q).norm(), 1e-12 * plus.P.norm());
  TimeVaryingMpc<6, 2> mpc(plus);
  const MatrixXd B = xy_error_model_B(0.1, 0.74 * 9.81, 0.74);
  mpc.set_input_matrix(0, B);
  const MatrixXd W = Q + plus.P;
  const MatrixXd R = plus.R_diag.asDiagonal();
  const VectorXd x0 = (VectorXd(6) << 0.3, -0.1, 0.05, -0.2, 0.4, 0.1).finished();
  const VectorXd expected = -(R + B.transpose() * W * B).ldlt().solve(B.transpose() * W * plus.A * x0);
  // 1e-9 relative: two factorisations of the same 2×2 system.
  EXPECT_LT((mpc.solve(Eigen::Matrix<double, 6, 1>(x0)) - expected).norm(), 1e-9 * expected.norm());
}

TEST(Mpc, ClosedLoopOnTheErrorModelConvergesToZero) {
  for (TerminalWeight t : {TerminalWeight::dare, TerminalWeight::Q}) {
    const MpcProblem p = paper_problem(0.1, t);
    TimeVaryingMpc<6, 2> mpc(p);
    const MatrixXd B = xy_error_model_B(0.1, 0.74 * 9.81, 0.74);
    for (int j = 0; j < p.N2; ++j) mpc.set_input_matrix(j, B);
    VectorXd x = (VectorXd(6) << 0.5, 0, 0, -0.3, 0.2, 0).finished();
    const int steps = t == TerminalWeight::dare ? 300 : 3000;  // 30 s with P = DARE; P = Q is far slower
    for (int k = 0; k < steps; ++k) x = p.A * x + B * mpc.solve(Eigen::Matrix<double, 6, 1>(x));
    EXPECT_LT(x.norm(), 1e-3) << (t == TerminalWeight::dare ? "dare" : "Q");
  }
}

TEST(AttitudeInversion, Eq34InversionRoundTrips) {
  for (int i = 0; i < 500; ++i) {
    const double phi = test::uniform(-0.5, 0.5), theta = test::uniform(-0.5, 0.5), psi = test::uniform(-3, 3);
    const Vector3d dir = rotation_body_to_inertial(Vector3d(phi, theta, psi)).col(2);  // [u_x u_y ·] of eq. 32
    const AttitudeSetpoint a = attitude_from_directions(dir.x(), dir.y(), psi, 1.2);
    EXPECT_FALSE(a.clamped);
    EXPECT_NEAR(a.roll_rad, phi, 1e-12);
    EXPECT_NEAR(a.pitch_rad, theta, 1e-12);
  }
}

TEST(AttitudeInversion, TiltBeyondTheLimitIsClampedAndFlagged) {
  const AttitudeSetpoint a = attitude_from_directions(0.9, 0.3, 0.2, 0.5);
  EXPECT_TRUE(a.clamped);
  const double tilt = std::acos(std::cos(a.roll_rad) * std::cos(a.pitch_rad));
  EXPECT_NEAR(tilt, 0.5, 1e-12);
  // Direction preserved: the horizontal thrust direction still points along (0.9, 0.3).
  const Vector3d dir = rotation_body_to_inertial(Vector3d(a.roll_rad, a.pitch_rad, 0.2)).col(2);
  EXPECT_NEAR(std::atan2(dir.y(), dir.x()), std::atan2(0.3, 0.9), 1e-12);
}

TEST(OuterParams, InvalidHorizonsAndWeightsAreRejected) {
  OuterParams o;
  o.horizon_N2 = 2;
  o.control_horizon_Nu = 3;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = OuterParams{};
  o.R_diag[1] = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = OuterParams{};
  o.max_tilt_rad = std::numbers::pi / 2;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace quadtrack
