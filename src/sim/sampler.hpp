#pragma once
// The sampler stage of the pipeline: Reference ──sample(t)──▶ Setpoint (and the preview a predicting
// controller asks for). The only place where a trajectory meets a controller.
#include "control/setpoint.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {

/// The reference at t as a setpoint (position to snap, yaw to its acceleration).
Setpoint setpoint_at(const Reference& reference, double t_s);

/// Fills `preview` with the setpoints at t + k·request.dt_s, k = 0 … request.count − 1 (at most the
/// preview's capacity). Allocation-free.
void fill_preview(const Reference& reference, double t_s, const PreviewRequest& request, SetpointPreview& preview);

}  // namespace quadtrack
