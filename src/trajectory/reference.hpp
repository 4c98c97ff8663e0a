#pragma once
// Reference trajectories (paper section 3, "Trajectory Generator"): position and yaw with analytic
// time derivatives up to 4th order. All types share one interface; `sample` is pure and allocation-free.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace quadtrack {

struct ReferenceSample {
  std::array<Eigen::Vector3d, 5> position;  ///< ξ_d and its 1st..4th derivatives [m, m/s, ... m/s⁴]
  std::array<double, 5> yaw;                ///< ψ_d and its 1st..4th derivatives [rad, rad/s, ...]
};

enum class ReferenceType { helix, circle3d, lemniscate, hover, waypoints };

struct Waypoint {
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;  ///< the point's yaw, added to ReferenceParams::yaw_rad (RotorPy's MinSnap yaw_angles)
};

/// The waypoints' spline (reference.spline): minimising the integral of the squared jerk (quintics, C⁴,
/// at rest at both ends with the jerk free) or snap (septics, C⁶, also zero jerk at both ends: RotorPy's
/// MinSnap).
enum class SplineOrder { minimum_jerk, minimum_snap };

/// Parameters of every reference type (only the fields of `type` are used).
class Reference;

struct ReferenceParams {
  ReferenceType type = ReferenceType::hover;
  double yaw_rad = 0.0;  ///< constant yaw, all types
  /// A yaw swing on top of every type's yaw: ψ_d(t) = yaw_rad + A sin(ω_ψ t) (plus the spline through the
  /// points' yaw_rad for waypoints), with its analytic derivatives A ω_ψ^k sin(ω_ψ t + kπ/2). A = 0 (the default): no swing.
  double yaw_swing_rad = 0.0;         ///< A [rad]
  double yaw_swing_rate_radps = 0.0;  ///< ω_ψ [rad/s]
  // helix: x = cx + r cos(ωt + φ0), y = cy + r sin(ωt + φ0), z = z0 + c t
  // circle3d: x = cx + r cos(ωt), y = cy + r sin(ωt), z = z0 − a cos(ωt)
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double radius_m = 0.5;
  double angular_rate_radps = 0.5;
  double phase_rad = 0.0;
  double z0_m = 1.0;
  double climb_rate_mps = 0.0;
  double z_amplitude_m = 0.0;
  // lemniscate: x = cx + ax sin(ωt), y = cy + ay sin(2ωt), z = cz
  Eigen::Vector3d center3_m = Eigen::Vector3d(0.0, 0.0, 1.0);
  Eigen::Vector2d amplitude_m = Eigen::Vector2d(1.0, 0.5);
  // hover
  Eigen::Vector3d position_m = Eigen::Vector3d(0.0, 0.0, 1.0);
  // waypoints: a spline through timed points, held outside. minimum_jerk: C⁴ from the first to the last,
  // at rest at both (zero velocity and acceleration; the jerk is free there, so it steps to 0 where the
  // hold begins). minimum_snap: C⁶, also zero jerk at both (the snap steps there).
  std::vector<Waypoint> points;
  bool points_yaw_given = false;  ///< the points give their yaw_rad (all of them: the loader refuses some)
  SplineOrder spline = SplineOrder::minimum_jerk;

  void validate() const;  ///< throws std::invalid_argument naming the parameter

  /// The spline built from `points` (make_reference's cache): copies of these parameters share it, so a
  /// sweep's samples do not solve the same spline again. Rebuilt when the points or yaw change.
  mutable std::shared_ptr<const Reference> built_spline;
  mutable std::vector<Waypoint> built_points;
  mutable double built_yaw_rad = 0.0;
  mutable SplineOrder built_order = SplineOrder::minimum_jerk;
};

class Reference {
 public:
  virtual ~Reference() = default;
  virtual ReferenceSample sample(double t_s) const = 0;
};

/// The reference `params` describe (validated first; throws std::invalid_argument naming the key). A
/// waypoint spline is solved once per set of points and shared (ReferenceParams::built_spline).
std::shared_ptr<const Reference> make_reference(const ReferenceParams& params);

/// The period after which the reference's horizontal path repeats [s]: 2π/ω for the helix, the circle and
/// the lemniscate; 0 for a path that does not repeat (hover, waypoints) or a rate of 0.
double reference_period_s(const ReferenceParams& params);

std::string to_string(ReferenceType type);

}  // namespace quadtrack
