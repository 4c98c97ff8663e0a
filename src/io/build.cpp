#include "io/build.hpp"

#include <chrono>

#include "control/cascade.hpp"

namespace quadtrack {

std::unique_ptr<Controller> make_controller(const Scenario& s, const Reference& reference) {
  switch (s.controller) {
    case ControllerType::underactuated_hinf:
      return std::make_unique<UnderactuatedHinfCascade>(s.vehicle, s.inner, s.outer, reference);
  }
  return nullptr;
}

RunOutput run_scenario(const Scenario& s) {
  RunOutput out;
  out.scenario = s;
  out.plant = s.plant_params();
  const auto reference = make_reference(s.reference);
  const auto controller = make_controller(s, *reference);
  const QuadrotorPlant plant(out.plant);
  const auto start = std::chrono::steady_clock::now();
  out.sim = simulate(plant, *controller, *reference, s.disturbances, s.initial_state, s.sim_config());
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double t_end = s.metrics_window_end_s > 0 ? s.metrics_window_end_s : 1e300;
  out.metrics = compute_metrics(out.sim.record, s.metrics_window_start_s, t_end);
  return out;
}

}  // namespace quadtrack
