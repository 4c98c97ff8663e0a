#include "sim/sampler.hpp"

#include <algorithm>

namespace quadtrack {

Setpoint setpoint_at(const Reference& reference, double t) {
  const ReferenceSample r = reference.sample(t);
  Setpoint s;
  s.position_m = r.position[0];
  s.velocity_mps = r.position[1];
  s.acceleration_mps2 = r.position[2];
  s.jerk_mps3 = r.position[3];
  s.snap_mps4 = r.position[4];
  s.yaw_rad = r.yaw[0];
  s.yaw_rate_radps = r.yaw[1];
  s.yaw_acceleration_radps2 = r.yaw[2];
  return s;
}

void fill_preview(const Reference& reference, double t, const PreviewRequest& request, SetpointPreview& preview) {
  preview.count = std::clamp(request.count, 0, SetpointPreview::kCapacity);
  preview.dt_s = request.dt_s;
  for (int k = 0; k < preview.count; ++k)
    preview.at[static_cast<std::size_t>(k)] = setpoint_at(reference, t + k * request.dt_s);
}

}  // namespace quadtrack
