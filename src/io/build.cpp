#include "io/build.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>

#include "control/cascade.hpp"

namespace quadtrack {

std::unique_ptr<Controller> make_controller(const Scenario& s, const Reference& reference) {
  switch (s.controller) {
    case ControllerType::underactuated_hinf:
      return std::make_unique<UnderactuatedHinfCascade>(s.vehicle, s.inner, s.outer, reference);
    case ControllerType::fully_actuated_hinf_mpcxyz:
      return std::make_unique<FullyActuatedHinfMpcXyz>(s.vehicle, s.inner, s.outer, s.outer_z, reference);
    case ControllerType::cascade_pid: return std::make_unique<CascadePid>(s.vehicle, s.cascade, reference);
    case ControllerType::geometric_se3: return std::make_unique<GeometricSe3>(s.vehicle, s.se3, reference);
  }
  return nullptr;
}

RunOutput run_scenario(const Scenario& s, bool keep_record) {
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
  if (!keep_record) {
    out.sim.record.clear();
    out.sim.record.shrink_to_fit();
  }
  return out;
}

std::vector<RunOutput> run_scenarios(const std::vector<Scenario>& scenarios, int threads, bool keep_record) {
  std::vector<RunOutput> out(scenarios.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i = next++; i < scenarios.size(); i = next++) {
      try {
        out[i] = run_scenario(scenarios[i], keep_record);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(scenarios.size())));
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return out;
}

Scenario nominal_plant(Scenario s) {
  s.plant.mass_scale = 1.0;
  s.plant.inertia_scale = Vector3d::Ones();
  s.plant.cross_inertia_kgm2.setZero();
  return s;
}

Scenario scaled_plant(Scenario s, double mass_scale, const Vector3d& inertia_scale) {
  s.plant.mass_scale = mass_scale;
  s.plant.inertia_scale = inertia_scale;
  return s;
}

}  // namespace quadtrack
