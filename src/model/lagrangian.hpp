#pragma once
// The nominal Lagrangian model of the paper (section 2.3, eqs. 6–10), used by the controllers.
//
// Generalised coordinates q = [x y z φ θ ψ]; passive q_p = [x y], active q_a = [z φ θ ψ] (section 4).
// J = diag(Ixx, Iyy, Izz). All functions are pure and allocation-free.
#include <Eigen/Dense>

#include "math/rotations.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

using Matrix2d = Eigen::Matrix2d;
using Matrix4d = Eigen::Matrix4d;
using Matrix24d = Eigen::Matrix<double, 2, 4>;
using Matrix42d = Eigen::Matrix<double, 4, 2>;
using Vector2d = Eigen::Vector2d;

/// M(η) = Wᵀ J W (eq. 7), symmetric positive definite away from cos θ = 0.
Matrix3d inertia_matrix(const Vector3d& euler_rad, const Vector3d& inertia_diag_kgm2);

/// The Coriolis matrix C(η, η̇) exactly as printed under eq. 7. It differs from the Christoffel form
/// by a(η)·S(η̇) with S(η̇)·η̇ = 0 (IMPLEMENTATION_NOTES §1): same C·η̇, and Ṁ − 2C skew-symmetric.
Matrix3d coriolis_matrix(const Vector3d& euler_rad, const Vector3d& euler_rate_radps,
                         const Vector3d& inertia_diag_kgm2);

Matrix3d inertia_matrix(const EulerTrig& t, const Vector3d& inertia_diag_kgm2);
Matrix3d coriolis_matrix(const EulerTrig& t, const Vector3d& euler_rate_radps, const Vector3d& inertia_diag_kgm2);

/// Translational model, eq. 8: ξ̈ = (R_IB e3 U1 + A)/m − g e3, A = [A_x A_y A_z] inertial forces [N].
Vector3d translational_acceleration(const Vector3d& euler_rad, double thrust_n, const Vector3d& force_n,
                                    const VehicleParams& p);

/// Rotational model, eq. 9: η̈ = M⁻¹ (τ_η − C η̇).
Vector3d rotational_acceleration(const Vector3d& euler_rad, const Vector3d& euler_rate_radps,
                                 const Vector3d& tau_eta_nm, const VehicleParams& p);

/// The partitioned form of eq. 10 at (q, q̇). C_pp, C_pa and C_ap are zero for this vehicle and are
/// kept as members so eq. 29 can be written in its general form.
struct PartitionedModel {
  Matrix2d I_pp;
  Matrix24d I_pa;
  Matrix42d I_ap;
  Matrix4d I_aa;
  Matrix2d C_pp;
  Matrix24d C_pa;
  Matrix42d C_ap;
  Matrix4d C_aa;
  Vector2d G_p;
  Vector4d G_a;
  EulerTrig trig;  ///< the sines and cosines of η it was built from (for the caller's W, R_IB)
};

PartitionedModel partitioned_model(const VehicleState& s, const VehicleParams& p);

}  // namespace quadtrack
