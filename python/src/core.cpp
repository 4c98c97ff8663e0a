// quadtrack._core: the C++ library behind `import quadtrack` (python/quadtrack/__init__.py holds the
// Python-facing API, its docstrings and its dict/array conversions). This layer stays thin: it loads and
// runs scenarios with the same functions as the CLI, so a Python result is the CLI's result, and it
// hands numbers across as lists, flat arrays and JSON text.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "control/cascade.hpp"
#include "experiments/campaign.hpp"
#include "experiments/controllers.hpp"
#include "experiments/env_batch.hpp"
#include "experiments/runner.hpp"
#include "io/campaign_files.hpp"
#include "io/outputs.hpp"
#include "io/scenario_loader.hpp"
#include "experiments/schema.hpp"
#include "io/scenario_writer.hpp"
#include "math/number_text.hpp"
#include "model/presets.hpp"
#include "model/wind.hpp"
#include "sim/interrupt.hpp"
#include "sim/sampler.hpp"

namespace py = pybind11;
namespace qt = quadtrack;

namespace {

/// The 12 numbers of a state in trajectory.csv order: x y z, φ θ ψ, ẋ ẏ ż, φ̇ θ̇ ψ̇.
using State12 = std::array<double, 12>;
/// The entries of a State12, for messages.
constexpr const char* kStateNames12[12] = {"x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz",
                                          "phi_dot", "theta_dot", "psi_dot"};

qt::VehicleState to_state(const State12& v) {
  qt::VehicleState s;
  for (int i = 0; i < 3; ++i) {
    s.position_m[i] = v[i];
    s.euler_rad[i] = v[3 + i];
    s.velocity_mps[i] = v[6 + i];
    s.euler_rate_radps[i] = v[9 + i];
  }
  return s;
}

State12 from_state(const qt::VehicleState& s) {
  State12 v{};
  for (int i = 0; i < 3; ++i) {
    v[i] = s.position_m[i];
    v[3 + i] = s.euler_rad[i];
    v[6 + i] = s.velocity_mps[i];
    v[9 + i] = s.euler_rate_radps[i];
  }
  return v;
}

/// A setpoint as 18 numbers: position, velocity, acceleration, jerk, snap (3 each), yaw, its rate and
/// acceleration.
using Setpoint18 = std::array<double, 18>;

qt::Setpoint to_setpoint(const Setpoint18& v) {
  qt::Setpoint p;
  for (int i = 0; i < 3; ++i) {
    p.position_m[i] = v[i];
    p.velocity_mps[i] = v[3 + i];
    p.acceleration_mps2[i] = v[6 + i];
    p.jerk_mps3[i] = v[9 + i];
    p.snap_mps4[i] = v[12 + i];
  }
  p.yaw_rad = v[15];
  p.yaw_rate_radps = v[16];
  p.yaw_acceleration_radps2 = v[17];
  return p;
}

Setpoint18 from_setpoint(const qt::Setpoint& p) {
  Setpoint18 v{};
  for (int i = 0; i < 3; ++i) {
    v[i] = p.position_m[i];
    v[3 + i] = p.velocity_mps[i];
    v[6 + i] = p.acceleration_mps2[i];
    v[9 + i] = p.jerk_mps3[i];
    v[12 + i] = p.snap_mps4[i];
  }
  v[15] = p.yaw_rad;
  v[16] = p.yaw_rate_radps;
  v[17] = p.yaw_acceleration_radps2;
  return v;
}

/// The command columns of trajectory.csv that end in _cmd, in column order.
std::array<double, 7> command_columns(const qt::ControlOutput& out) {
  return {out.generalized[0], out.generalized[1], out.generalized[2], out.generalized[3],
          out.command.torque_nm[0], out.command.torque_nm[1], out.command.torque_nm[2]};
}

bool rotors_mode(const qt::Scenario& s) { return s.plant.actuator.mode == qt::ActuatorMode::rotors; }

/// A plant's rotor table: (4 positions [m], 4 directions, 4 k_F [N/(rad/s)²] (0 without the speed model)).
py::tuple rotor_table_of(const qt::QuadrotorPlant& plant) {
  std::vector<std::array<double, 3>> pos;
  std::vector<int> dir;
  std::vector<double> kf;
  for (const qt::Rotor& r : plant.actuator().rotors()) {
    pos.push_back({r.position_m.x(), r.position_m.y(), r.position_m.z()});
    dir.push_back(r.direction);
    kf.push_back(r.thrust_coefficient);
  }
  return py::make_tuple(pos, dir, kf);
}

struct PyScenario {
  qt::Scenario s;
};

PyScenario load_file(const std::string& path, const std::vector<std::string>& overrides, bool reference_optional) {
  return {qt::load_scenario(path, overrides, false, reference_optional)};
}
PyScenario load_text(const std::string& text, const std::string& label, const std::vector<std::string>& overrides,
                     bool reference_optional) {
  return {qt::load_scenario_text(text, label, overrides, false, reference_optional)};
}

/// A run or a sweep flies the scenario's reference: one loaded without it is refused.
void require_reference(const qt::Scenario& s, const char* what) {
  if (!s.reference_given)
    throw qt::ConfigError(s.source_file + ": reference: nothing: expected a reference with a type (" + what +
                          " flies the scenario's path; only make_controller, Env and VectorEnv take a scenario without one)");
}

/// Runs `work` (which touches no Python object) on a thread of its own while this thread, with the GIL,
/// looks for a signal every kSignalPollS: a Ctrl-C raises KeyboardInterrupt here within that, after the
/// work has stopped (the simulator polls the stop flag every 256 steps, a sweep's workers between and
/// inside runs), and nothing of it is returned. The CLI's rule, for the module's long calls.
constexpr double kSignalPollS = 0.05;

/// A stop that reached the work (Ctrl-C in the main thread while this one ran) as Python's KeyboardInterrupt.
[[noreturn]] void rethrow_as_python(std::exception_ptr e) {
  try {
    std::rethrow_exception(e);
  } catch (const qt::Interrupted&) {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
}

/// The long calls in flight, on any thread. A Ctrl-C's stop flag stays up until every one of them has ended:
/// cleared when only the main thread's own call was left, a sweep on another thread that had not yet polled
/// the flag ran on to the end and returned a whole campaign.
std::atomic<int>& calls_in_flight() {
  static std::atomic<int> n{0};
  return n;
}

/// Counts one call in flight for as long as it lives.
struct InFlight {
  InFlight() { calls_in_flight().fetch_add(1); }
  ~InFlight() { calls_in_flight().fetch_sub(1); }
  InFlight(const InFlight&) = delete;
  InFlight& operator=(const InFlight&) = delete;
};

bool on_main_thread() {
  const py::module_ threading = py::module_::import("threading");
  return threading.attr("get_ident")().equal(threading.attr("main_thread")().attr("ident"));
}

template <class Work>
auto interruptible(Work work) -> decltype(work()) {
  using Result = decltype(work());
  if (!on_main_thread()) {
    // Python runs signal handlers in the main thread only: here the work runs on this thread. The GIL is
    // taken back by a plain call, not a destructor: at interpreter exit Python ends such a thread there,
    // and an unwind out of a destructor would abort the process.
    std::optional<Result> r;
    std::exception_ptr e;
    PyThreadState* saved = PyEval_SaveThread();
    try {
      const InFlight counted;
      r.emplace(work());
    } catch (...) {
      e = std::current_exception();
    }
    PyEval_RestoreThread(saved);
    if (e) rethrow_as_python(e);
    return std::move(*r);
  }
  std::future<Result> done = std::async(std::launch::async, [work = std::move(work)]() mutable {
    const InFlight counted;
    return work();
  });
  for (;;) {
    bool ready = false;
    {
      const py::gil_scoped_release release;
      ready = done.wait_for(std::chrono::duration<double>(kSignalPollS)) == std::future_status::ready;
    }
    if (ready) break;
    if (PyErr_CheckSignals() != 0) {  // the handler raised (KeyboardInterrupt, or the user's own)
      qt::interrupt_signal().store(SIGINT);
      {
        const py::gil_scoped_release release;
        done.wait();
        // Every other call in flight sees the stop too (each polls it within a few ms) before it is cleared.
        while (calls_in_flight().load() > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      qt::interrupt_signal().store(0);  // the module stops only when asked: the next call runs
      throw py::error_already_set();
    }
  }
  try {
    return done.get();
  } catch (...) {
    rethrow_as_python(std::current_exception());
  }
}

/// One run, as the CLI's `run` makes it: (metrics.json text, the logged rows as an n × 45 array).
py::tuple run(const PyScenario& sc, bool log) {
  require_reference(sc.s, "run");
  const qt::Scenario s = sc.s;
  qt::RunOutput out = interruptible([s, log] { return qt::run_scenario(s, log ? qt::Record::log_rate : qt::Record::none); });
  const std::size_t n = out.sim.record.size();
  py::array_t<double> rows({n, static_cast<std::size_t>(qt::kTrajectoryColumns)});
  auto r = rows.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i) {
    const qt::TrajectoryRow v = qt::trajectory_row(out.sim.record[i]);
    for (int k = 0; k < qt::kTrajectoryColumns; ++k) r(static_cast<py::ssize_t>(i), k) = v[static_cast<std::size_t>(k)];
  }
  return py::make_tuple(qt::metrics_json(out).dump(), rows);
}

/// A campaign, as `quadtrack sweep` makes it: (runs.csv text, summary.json text). Negative or empty
/// arguments keep the scenario's own values.
py::tuple sweep(const PyScenario& sc, int samples, const std::string& sampling, long seed, int threads) {
  require_reference(sc.s, "sweep");
  qt::Scenario s = sc.s;
  qt::UncertaintySet& u = s.uncertainty;
  if (u.empty())
    throw qt::ConfigError(s.source_file + ": no uncertainty section; add e.g. `uncertainty: {parameters: {mass: [0.6, 1.4]}, "
                          "sampling: lhs, samples: 100, seed: 1}`");
  if (samples > 0) u.samples = samples;
  if (!sampling.empty()) {
    if (sampling == "vertices") u.sampling = qt::Sampling::vertices;
    else if (sampling == "lhs") u.sampling = qt::Sampling::lhs;
    else if (sampling == "monte_carlo") u.sampling = qt::Sampling::monte_carlo;
    else throw qt::ConfigError("sampling: got '" + sampling + "', expected vertices, lhs or monte_carlo");
  }
  if (seed >= 0) u.seed = static_cast<unsigned long>(seed);
  if (threads < 1 || threads > 256) throw qt::ConfigError("threads: got " + std::to_string(threads) + ", expected 1..256");
  const auto [runs, summary] = interruptible([s, u, threads] {
    const std::vector<qt::UncertaintySample> drawn = qt::draw_samples(u);
    if (const auto why = qt::no_sample_flies(s, u, drawn)) throw qt::ConfigError(s.source_file + ": uncertainty: " + *why);
    const std::atomic<bool> stop{false};
    std::atomic<int> progress{0};
    const std::vector<qt::SweepRow> rows = qt::run_sweep(s, u, drawn, threads, 0, 1, stop, progress);
    // Stopped by a Ctrl-C that reached it from another thread's call: an interrupt, never a short campaign.
    if (rows.size() != drawn.size()) throw qt::Interrupted(SIGINT);
    return std::make_pair(qt::runs_csv(u, rows), qt::summary_json(qt::summarise(rows), rows, false));
  });
  return py::make_tuple(runs, summary);
}

/// A quaternion attitude off unit norm by more than this is refused, naming its key and norm (a scaled,
/// zero or NaN quaternion is not an attitude); within it, it is normalised. RotorPy integrates its q and
/// renormalises it, so its drift is far inside. The one rule for every quaternion the module takes (a
/// state dict's and the RotorPy adapter's q: python/quadtrack/rotorpy.py reads it from here).
constexpr double kQuaternionNormTolerance = 1e-3;

/// The state a controller sees from a quaternion attitude: Euler angles and their rates as the plant
/// reports them (QuadrotorPlant::observe). `key`: the name the caller gave the quaternion,
/// quaternion_wxyz or quaternion_xyzw, which messages name and show its entries in (q_wxyz is scalar first).
State12 state_from_quaternion(const std::array<double, 3>& p, const std::array<double, 3>& v,
                              const std::array<double, 4>& q_wxyz, const std::array<double, 3>& body_rate,
                              const std::string& key) {
  if (key != "quaternion_wxyz" && key != "quaternion_xyzw")
    throw py::value_error("state_from_quaternion: key '" + key + "': expected quaternion_wxyz or quaternion_xyzw");
  qt::PlantVector x = qt::PlantVector::Zero();
  for (int i = 0; i < 3; ++i) x[i] = p[i], x[3 + i] = v[i], x[10 + i] = body_rate[i];
  for (const auto& [name, value] : {std::pair{"position_m", p}, std::pair{"velocity_mps", v}, std::pair{"body_rate_radps", body_rate}})
    for (const double c : value)
      if (!std::isfinite(c)) throw py::value_error(std::string("state: ") + name + ": expected finite numbers");
  const bool xyzw = key == "quaternion_xyzw";
  std::string shown;
  for (int i = 0; i < 4; ++i) shown += (i ? ", " : "") + qt::exact_number(q_wxyz[xyzw ? (i + 1) % 4 : i]);
  Eigen::Vector4d q(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]);
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance))  // NaN fails this too
    throw py::value_error("state: " + key + " = [" + shown + "] has norm " + qt::exact_number(norm) + ", not 1 (within " +
                          qt::exact_number(kQuaternionNormTolerance) + "): expected a unit quaternion" +
                          (xyzw ? " [x, y, z, w]" : " [w, x, y, z]"));
  x.segment<4>(6) = q / norm;
  return from_state(qt::QuadrotorPlant::observe(x));
}

/// A scenario's controller for the user's own loop. With `allocate`, each command also goes through
/// the scenario's allocator (at the estimated attitude) and what it gave up is reported back to the
/// controller, as in quadtrack's own runs (its anti-windup reads it).
class PyController {
 public:
  PyController(const PyScenario& sc, bool allocate)
      : s_(sc.s), reference_(qt::make_reference(s_.reference)), controller_(qt::make_controller(s_)),
        plant_(s_.plant_params()), allocate_(allocate) {}

  void reset(const State12& state, double t) {
    if (!std::isfinite(t)) throw py::value_error("reset: t = " + std::to_string(t) + " s: expected a finite time");
    controller_->reset(to_state(state), t);
    last_act_ = {};
    last_t_ = t;
    updated_ = false;
    allocated_ = false;
  }

  /// Updates come every period_s, to within kPeriodTolerance of it: the controller schedules its slower
  /// loops and integrates its integral states by that period, so a caller at another rate would fly a
  /// different (often unstable) controller without a word. The first update after reset may come at
  /// the reset's time or one period later.
  static constexpr double kPeriodTolerance = 0.01;

  /// (the 7 _cmd values, the 18 setpoint values, the law's failure reason or "")
  py::tuple update(const State12& state, double t, const std::optional<Setpoint18>& setpoint) {
    if (!std::isfinite(t)) throw py::value_error("update: t = " + std::to_string(t) + " s: expected a finite time");
    if (t < last_t_) {
      char msg[200];
      std::snprintf(msg, sizeof msg, "update: t = %.17g s is before the previous update's %.17g s: time may not go "
                    "backwards (call reset to start again)", t, last_t_);
      throw py::value_error(msg);
    }
    const double period = controller_->period_s(), step = t - last_t_;
    if (last_t_ == -std::numeric_limits<double>::infinity()) throw py::value_error("update: call reset(state, t) first");
    const bool on_period = std::abs(step - period) <= kPeriodTolerance * period;
    const bool at_reset = !updated_ && std::abs(step) <= kPeriodTolerance * period;
    // The schedule as a whole, too: update n after the first is due at first + n·period. Steps each within
    // 1 % but all 0.9 % long would drift a whole period away in 111 updates.
    if (updated_ && on_period) {
      const double due = first_t_ + static_cast<double>(count_) * period;
      if (std::abs(t - due) > kPeriodTolerance * period) {
        char msg[400];
        std::snprintf(msg, sizeof msg,
                      "update: t = %.9g s is %.9g s from the controller's schedule (update %ld after the first, at "
                      "%.9g s, is due at %.9g s; the period is %.9g s, the tolerance 1 %% of it): each step was "
                      "within 1 %%, but they add up; call at the controller's rate, or reset to start a new schedule",
                      t, t - due, count_, first_t_, due, period);
        throw py::value_error(msg);
      }
    }
    if (!on_period && !at_reset) {
      char msg[400];
      std::snprintf(msg, sizeof msg,
                    "update: t = %.9g s comes %.9g s after the previous %s at %.9g s, but the controller's period is "
                    "%.9g s: expected updates every %.9g s (within 1 %%; the controller's slower loops and integrators "
                    "run on that period: set the scenario's controller period to your loop's, or call at its rate)",
                    t, step, updated_ ? "update" : "reset", last_t_, period, period);
      throw py::value_error(msg);
    }
    if (!setpoint && !s_.reference_given)
      throw py::value_error("update: the scenario has no reference, so every update needs a setpoint "
                            "(a dict with position_m, ...)");
    // A non-finite estimate or setpoint would come back as a zero command (motors off): refused instead.
    for (std::size_t i = 0; i < state.size(); ++i)
      if (!std::isfinite(state[i]))
        throw py::value_error("update: state entry " + std::to_string(i) + " (" + std::string(kStateNames12[i]) +
                              ") is not finite: expected a finite state");
    if (setpoint)
      for (std::size_t i = 0; i < setpoint->size(); ++i)
        if (!std::isfinite((*setpoint)[i]))
          throw py::value_error("update: setpoint entry " + std::to_string(i) + " is not finite: expected a finite setpoint");
    if (!updated_) first_t_ = t, count_ = 0;
    ++count_;
    last_t_ = t;
    updated_ = true;
    const qt::VehicleState est = to_state(state);
    qt::ControlOutput out;
    qt::Setpoint sp;
    if (setpoint) {
      sp = to_setpoint(*setpoint);
      out = controller_->update(est, sp, nullptr, t);  // no preview: a predicting law extrapolates
    } else {
      sp = qt::setpoint_at(*reference_, t);
      const qt::PreviewRequest wanted = controller_->preview_wanted(t);
      if (wanted.count > 0) qt::fill_preview(*reference_, t, wanted, preview_);
      out = controller_->update(est, sp, wanted.count > 0 ? &preview_ : nullptr, t);
    }
    euler_ref_ = {out.euler_ref.x(), out.euler_ref.y(), out.euler_ref.z()};
    if (allocate_) {
      last_act_ = plant_.actuator().command(out.command, est.euler_rad);
      controller_->allocation_result(qt::allocation_feedback(last_act_));
      allocated_ = true;
    }
    return py::make_tuple(command_columns(out), from_setpoint(sp), std::string(out.law_failure ? out.law_failure : ""),
                          out.input_rejected);
  }

  /// (rotor thrust commands [N], saturated, thrust_limited, roll_pitch_limited, yaw_limited) of the
  /// last allocation.
  py::tuple last_allocation() const {
    if (!allocated_)
      throw py::value_error(allocate_ ? "last_allocation: nothing allocated yet: call update first"
                                      : "last_allocation: this controller was made with allocate=False, so nothing is allocated");
    return py::make_tuple(std::array<double, 4>{last_act_.rotor_thrust_cmd_n[0], last_act_.rotor_thrust_cmd_n[1],
                                                last_act_.rotor_thrust_cmd_n[2], last_act_.rotor_thrust_cmd_n[3]},
                          last_act_.saturated, last_act_.thrust_limited, last_act_.roll_pitch_limited,
                          last_act_.yaw_limited);
  }
  /// The rotor table as the allocation uses it: (positions [m], directions, k_F or 0 per rotor).
  py::tuple rotor_table() const { return rotor_table_of(plant_); }
  bool rotors() const { return rotors_mode(s_); }
  /// [φ_d θ_d ψ_d] [rad] the last update gave its attitude loop (the phi_ref.. log columns).
  std::array<double, 3> euler_ref() const { return euler_ref_; }

  double period_s() const { return controller_->period_s(); }
  std::string name() const { return controller_->name(); }

 private:
  double last_t_ = -std::numeric_limits<double>::infinity();  ///< the last update's (or reset's) time
  bool updated_ = false;    ///< an update came since the last reset
  double first_t_ = 0.0;    ///< the first update's time since the last reset [s]
  long count_ = 0;          ///< updates since the last reset
  bool allocated_ = false;  ///< an update since the last reset was allocated (last_act_ holds it)
  qt::Scenario s_;
  std::shared_ptr<const qt::Reference> reference_;
  std::unique_ptr<qt::Controller> controller_;
  qt::QuadrotorPlant plant_;
  bool allocate_;
  qt::SetpointPreview preview_;
  qt::ActuatorCommand last_act_;
  std::array<double, 3> euler_ref_{};
};

/// The scenario's closed loop cut open at the actuator (experiments/env.hpp), for `quadtrack.Env`.
/// The scenario an Env or VectorEnv flies (with a reference, or without: open loop), refused (ConfigError)
/// when asked for rotor speeds without the speed model.
const qt::Scenario& env_scenario(const PyScenario& sc, bool speeds) {
  if (speeds && !sc.s.plant.actuator.speed_model())
    throw qt::ConfigError("action='rotor_speeds' needs the speed model (plant.actuator.mode: rotors "
                          "with thrust_coefficient_n_s2, or a preset that has it); this plant takes rotor thrusts");
  return sc.s;
}

/// The plant's state: (position, velocity, quaternion w x y z body → inertial, body rate, rotor thrusts
/// [N] (0 in wrench mode), rotor speeds [rad/s] (the speed model; empty otherwise)).
py::tuple env_state(const qt::EnvCore& e) {
  const qt::PlantVector& x = e.plant_state();
  auto three = [&](int at) { return std::array<double, 3>{x[at], x[at + 1], x[at + 2]}; };
  const qt::Vector4d f = e.rotors() ? e.plant().rotor_thrust(x) : qt::Vector4d::Zero();
  std::vector<double> speed;
  if (e.scenario().plant.actuator.speed_model()) speed.assign(x.data() + 13, x.data() + 17);
  return py::make_tuple(three(0), three(3), std::array<double, 4>{x[6], x[7], x[8], x[9]}, three(10),
                        std::array<double, 4>{f[0], f[1], f[2], f[3]}, speed);
}

class EnvCore {
 public:
  EnvCore(const PyScenario& sc, bool speeds, bool clip) : e_(env_scenario(sc, speeds), speeds, clip) {}

  void reset(std::optional<unsigned long> seed) { e_.reset(seed); }
  /// The true state (12 numbers in trajectory.csv order, then the 4 acting rotor thrusts in rotors mode).
  std::vector<double> observation() const {
    std::vector<double> obs(static_cast<std::size_t>(e_.observation_size()));
    e_.observation(obs.data());
    return obs;
  }
  std::array<double, 4> controller_action() { return e_.controller_action(); }
  /// Applies `action` for one controller period. Returns (terminated, truncated, reason).
  py::tuple step(const std::array<double, 4>& action) {
    const qt::EnvStepResult r = e_.step(action);
    return py::make_tuple(r.terminated, r.truncated, e_.reason());
  }
  py::tuple state() const { return env_state(e_); }
  py::tuple rotor_table() const { return rotor_table_of(e_.plant()); }
  double time_s() const { return e_.time_s(); }
  double period_s() const { return e_.period_s(); }
  double duration_s() const { return e_.duration_s(); }
  bool rotors() const { return e_.rotors(); }
  bool saturated() const { return e_.saturated(); }
  std::array<double, 4> reference_now() const { return e_.reference_now(); }
  std::array<double, 6> disturbance_now() const { return e_.disturbance_now(); }
  bool has_reference() const { return e_.has_reference(); }
  bool ended() const { return e_.ended(); }
  /// (entry, why) for the first entry of `action` step() would refuse, or None.
  std::optional<py::tuple> action_problem(const std::array<double, 4>& action) const {
    if (const auto p = e_.action_problem(action)) return py::make_tuple(p->entry, p->what);
    return std::nullopt;
  }
  py::tuple action_range(int i) const {
    const auto [lo, hi] = e_.action_range(i);
    return py::make_tuple(lo, hi);
  }

 private:
  qt::EnvCore e_;
};

/// Many copies in one call (experiments/env_batch.hpp), for `quadtrack.VectorEnv`. The result arrays are
/// made once here and written in place by every call, without the GIL; Python holds views of them.
class VectorEnvCore {
 public:
  VectorEnvCore(const PyScenario& sc, long num_envs, bool speeds, bool redraw, int threads, bool clip)
      : batch_(env_scenario(sc, speeds), qt::EnvBatchOptions{num_envs, speeds, redraw, threads, clip}) {
    const auto n = static_cast<py::ssize_t>(batch_.size());
    const auto k = static_cast<py::ssize_t>(batch_.observation_size());
    obs_ = py::array_t<double>({n, k});
    reward_ = py::array_t<double>(n);
    terminated_ = py::array_t<bool>(n);
    truncated_ = py::array_t<bool>(n);
    time_ = py::array_t<double>(n);
    position_ref_ = py::array_t<double>({n, py::ssize_t{3}});
    yaw_ref_ = py::array_t<double>(n);
    saturated_ = py::array_t<bool>(n);
    controller_actions_ = py::array_t<double>({n, py::ssize_t{4}});
    const auto p = static_cast<py::ssize_t>(batch_.parameter_names().size());
    factors_ = py::array_t<double>({n, p});
    out_ = {obs_.mutable_data(), reward_.mutable_data(), terminated_.mutable_data(), truncated_.mutable_data(),
            time_.mutable_data(), position_ref_.mutable_data(), yaw_ref_.mutable_data(), saturated_.mutable_data()};
    const py::gil_scoped_release release;
    batch_.reset(std::nullopt, out_);
    copy_factors();
  }

  void reset(std::optional<unsigned long> seed) {
    const py::gil_scoped_release release;
    batch_.reset(seed, out_);
    copy_factors();
  }

  /// Steps every copy with `actions` (num_envs × 4, float64, C order: the Python side converts), or
  /// steps nothing and returns (copy, entry, why) for the first entry it refuses.
  std::optional<py::tuple> step(const py::array_t<double, py::array::c_style>& actions) {
    if (actions.ndim() != 2 || actions.shape(0) != static_cast<py::ssize_t>(batch_.size()) || actions.shape(1) != 4)
      throw py::value_error("actions: expected shape (num_envs, 4)");
    const double* a = actions.data();
    std::optional<qt::BatchActionProblem> problem;
    {
      const py::gil_scoped_release release;
      problem = batch_.action_problem(a);
      if (!problem) {
        batch_.step(a, out_);
        copy_factors();
      }
    }
    if (problem) return py::make_tuple(problem->copy, problem->entry, problem->what);
    return std::nullopt;
  }

  /// Every copy's scenario-controller action, into the array controller_actions holds.
  void controller_actions() {
    const py::gil_scoped_release release;
    batch_.controller_actions(controller_actions_.mutable_data());
  }

  std::vector<std::string> reasons() const {
    std::vector<std::string> r;
    r.reserve(static_cast<std::size_t>(batch_.size()));
    for (long i = 0; i < batch_.size(); ++i) r.push_back(batch_.copy(i).reason());
    return r;
  }
  py::tuple state(long i) const { return env_state(batch_.copy(checked_index(i))); }
  std::vector<long> episodes() const { return batch_.episodes(); }

  long size() const { return batch_.size(); }
  int threads() const { return batch_.threads(); }
  double period_s() const { return batch_.period_s(); }
  bool rotors() const { return batch_.copy(0).rotors(); }
  bool has_reference() const { return batch_.copy(0).has_reference(); }
  std::vector<std::string> parameter_names() const { return batch_.parameter_names(); }

  py::array_t<double> obs_, reward_, time_, position_ref_, yaw_ref_, controller_actions_, factors_;
  py::array_t<bool> terminated_, truncated_, saturated_;

 private:
  long checked_index(long i) const {
    if (i < 0 || i >= batch_.size())
      throw py::index_error("copy " + std::to_string(i) + ": expected 0 <= copy < num_envs = " + std::to_string(batch_.size()));
    return i;
  }
  void copy_factors() {
    const std::vector<double>& f = batch_.factors();
    std::copy(f.begin(), f.end(), factors_.mutable_data());
  }

  qt::EnvBatch batch_;
  qt::BatchOutputs out_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "quadtrack's C++ core; use the `quadtrack` package, not this module.";
  static py::exception<qt::ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const qt::ConfigError& e) {
      config_error(e.what());
    } catch (const qt::ResourceError& e) {  // a budget the request exceeds: the user's choice to change
      config_error(e.what());
    }
  });

  m.attr("version") = qt::quadtrack_version();
  m.attr("describe") = qt::quadtrack_describe();
  m.attr("build_commit") = qt::quadtrack_build_commit();
  m.attr("trajectory_columns") = qt::trajectory_csv_header();

  py::class_<PyScenario>(m, "Scenario")
      .def("yaml", [](const PyScenario& s) { return qt::scenario_to_yaml(s.s); })
      .def_property_readonly("name", [](const PyScenario& s) { return s.s.name; })
      .def_property_readonly("controller", [](const PyScenario& s) { return s.s.controller; })
      .def_property_readonly("duration_s", [](const PyScenario& s) { return s.s.duration_s; })
      .def_property_readonly("rotors", [](const PyScenario& s) { return rotors_mode(s.s); })
      .def_property_readonly("source", [](const PyScenario& s) { return s.s.source_file; })
      .def_property_readonly("reference_given", [](const PyScenario& s) { return s.s.reference_given; })
      .def_property_readonly("speed_model", [](const PyScenario& s) { return s.s.plant.actuator.speed_model(); });
  m.def("load_file", &load_file);
  m.def("load_text", &load_text);
  m.def("run", &run);
  m.def("sweep", &sweep);
  m.def("controllers_json", [] { return qt::controllers_json().dump(); });
  m.def("schema_json", [] { return qt::schema_json_text(); });
  // (name, source) of every vehicle preset, in the registry's order (`quadtrack presets`).
  m.def("preset_sources", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const qt::VehiclePreset& p : qt::vehicle_presets()) out.emplace_back(p.name, p.source);
    return out;
  });
  // An argument checked against a scenario key's declared range, with the CLI's wording: "samples: got
  // '0', expected an integer in [1, 10000000]". Booleans and non-numbers are refused, not converted.
  // A number argument as strict as the CLI's: numbers.Real (numpy scalars included) for a number key,
  // numbers.Integral for an integer key (3.0 is not a sample count), never a bool or a string; an int too
  // large for a double (10**400) is out of range, not a cast error.
  m.def("check_value", [](const std::string& option, const std::string& key, const py::object& value) {
    const qt::Field& f = qt::field(key);
    const std::string shown = py::str(py::repr(value));
    const py::module_ numbers = py::module_::import("numbers");
    const bool integral = py::isinstance(value, numbers.attr("Integral"));
    const bool numeric = !py::isinstance<py::bool_>(value) && !py::isinstance(value, py::module_::import("numpy").attr("bool_")) &&
                         py::isinstance(value, numbers.attr("Real")) &&
                         (f.range.kind != qt::Range::Kind::integer || integral);
    bool admitted = false;
    if (numeric) {
      const py::object as_float = py::module_::import("builtins").attr("float");
      try {
        admitted = f.range.admits(as_float(value).cast<double>());
      } catch (const py::error_already_set&) {  // OverflowError: beyond any double
        admitted = false;
      }
    }
    if (!admitted) throw qt::ConfigError(option + ": got '" + shown + "', expected " + f.range.expected(f.unit));
  });
  m.def("state_from_quaternion", &state_from_quaternion);
  m.attr("quaternion_norm_tolerance") = kQuaternionNormTolerance;

  py::class_<PyController>(m, "Controller")
      .def(py::init<const PyScenario&, bool>())
      .def("reset", &PyController::reset)
      .def("update", &PyController::update)
      .def("last_allocation", &PyController::last_allocation)
      .def("rotor_table", &PyController::rotor_table)
      .def_property_readonly("rotors", &PyController::rotors)
      .def_property_readonly("euler_ref", &PyController::euler_ref)
      .def_property_readonly("period_s", &PyController::period_s)
      .def_property_readonly("name", &PyController::name);

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init<const PyScenario&, bool, bool>())
      .def("reset", &EnvCore::reset, py::arg("seed") = py::none())
      .def("state", &EnvCore::state)
      .def("rotor_table", &EnvCore::rotor_table)
      .def("observation", &EnvCore::observation)
      .def("controller_action", &EnvCore::controller_action)
      .def("step", &EnvCore::step)
      .def("reference_now", &EnvCore::reference_now)
      .def("disturbance_now", &EnvCore::disturbance_now)
      .def_property_readonly("time_s", &EnvCore::time_s)
      .def_property_readonly("period_s", &EnvCore::period_s)
      .def_property_readonly("duration_s", &EnvCore::duration_s)
      .def_property_readonly("rotors", &EnvCore::rotors)
      .def_property_readonly("saturated", &EnvCore::saturated)
      .def_property_readonly("has_reference", &EnvCore::has_reference)
      .def_property_readonly("ended", &EnvCore::ended)
      .def("action_range", &EnvCore::action_range)
      .def("action_problem", &EnvCore::action_problem);

  py::class_<VectorEnvCore>(m, "VectorEnvCore")
      .def(py::init<const PyScenario&, long, bool, bool, int, bool>())
      .def("reset", &VectorEnvCore::reset, py::arg("seed") = py::none())
      .def("step", &VectorEnvCore::step)
      .def("controller_actions", &VectorEnvCore::controller_actions)
      .def("reasons", &VectorEnvCore::reasons)
      .def("state", &VectorEnvCore::state)
      .def("episodes", &VectorEnvCore::episodes)
      .def_readonly("obs", &VectorEnvCore::obs_)
      .def_readonly("reward", &VectorEnvCore::reward_)
      .def_readonly("terminated", &VectorEnvCore::terminated_)
      .def_readonly("truncated", &VectorEnvCore::truncated_)
      .def_readonly("time_s", &VectorEnvCore::time_)
      .def_readonly("position_ref", &VectorEnvCore::position_ref_)
      .def_readonly("yaw_ref", &VectorEnvCore::yaw_ref_)
      .def_readonly("saturated", &VectorEnvCore::saturated_)
      .def_readonly("actions", &VectorEnvCore::controller_actions_)
      .def_readonly("factors", &VectorEnvCore::factors_)
      .def_property_readonly("num_envs", &VectorEnvCore::size)
      .def_property_readonly("has_reference", &VectorEnvCore::has_reference)
      .def_property_readonly("threads", &VectorEnvCore::threads)
      .def_property_readonly("period_s", &VectorEnvCore::period_s)
      .def_property_readonly("rotors", &VectorEnvCore::rotors)
      .def_property_readonly("parameter_names", &VectorEnvCore::parameter_names)
      .def_static("copy_bytes", [](const PyScenario& sc, bool speeds) {
        return qt::EnvBatch::copy_bytes(env_scenario(sc, speeds), speeds);
      });
}
