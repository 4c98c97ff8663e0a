#pragma once
// External disturbances: forces in the inertial frame [N], moments about the body axes [N·m].
//   step:  full value for t ≥ t_s (the paper's persistent steps, section 6)
//   ramp:  rises linearly from 0 at t_s to the full value at t_s + duration_s, then holds
//   pulse: full value for t_s ≤ t < t_s + duration_s
//   one_minus_cosine: a discrete gust, value·½(1 − cos(2π (t − t_s)/duration_s)) for t_s ≤ t ≤ t_s + duration_s
//   dryden: continuous turbulence (MIL-F-8785C / MIL-HDBK-1797 low-altitude Dryden forms), a wind velocity
//           [m/s] that acts through the plant's linear drag (plant.linear_drag_nspm): see model/wind.hpp
#include <vector>

#include <Eigen/Dense>

namespace quadtrack {

using Vector6d = Eigen::Matrix<double, 6, 1>;  ///< [F_x F_y F_z (inertial) M_x M_y M_z (body)]

enum class DisturbanceType { step, ramp, pulse, one_minus_cosine, dryden };

struct Disturbance {
  DisturbanceType type = DisturbanceType::step;
  double t_s = 0.0;
  double duration_s = 0.0;  ///< ramp, pulse
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment_nm = Eigen::Vector3d::Zero();
  // dryden only
  double airspeed_mps = 5.0;         ///< V, the mean airspeed that converts the spatial spectra to time
  double altitude_m = 3.0;           ///< h, sets the low-altitude scale lengths
  double wind_speed_20ft_mps = 5.0;  ///< W20, the wind speed at 6 m (20 ft) that sets the intensities
  unsigned long seed = 1;

  void validate() const;
};

/// Sum of all disturbances acting at time t. Allocation-free.
Vector6d disturbance_at(const std::vector<Disturbance>& schedule, double t);

}  // namespace quadtrack
