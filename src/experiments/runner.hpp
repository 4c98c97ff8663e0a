#pragma once
// From a validated Scenario to a finished run: builds the reference, plant and controller, simulates,
// and accumulates the metrics from every step as the run goes (metrics/metrics.hpp), whatever is kept.
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "control/controller.hpp"
#include "experiments/scenario.hpp"
#include "metrics/metrics.hpp"

namespace quadtrack {

/// The scenario's controller (its type, its nominal model, its parameters). It samples no reference:
/// the simulator hands it setpoints.
std::unique_ptr<Controller> make_controller(const Scenario& s);

struct RunOutput {
  Scenario scenario;
  PlantParams plant;
  SimResult sim;
  TrackingMetrics metrics;  ///< over the scenario's metrics window
  Settling settling;        ///< converged or merely bounded, over the run's final window
  double wall_time_s = 0.0;
};

/// What a run keeps in RunOutput::sim.record. The metrics never depend on it.
enum class Record {
  none,       ///< nothing: memory O(1) in the duration (campaigns, --no-log)
  log_rate,   ///< the rows trajectory.csv holds (every 1/log_rate_hz, and the last)
  full_rate,  ///< every integration step (reports that look inside windows, tests)
};

/// A kept record may use at most this much memory; a longer one is refused before the run
/// (ResourceError) instead of failing with bad_alloc part-way. [bytes]
inline constexpr double kRecordBudgetBytes = 2.0 * 1024 * 1024 * 1024;

/// A request the machine cannot serve within a stated budget (a user's choice to change: exit 2).
class ResourceError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The machine could not give what a command needed (a thread, memory): not the user's request but the
/// environment's failure (exit 1). The message says what failed and what to lower.
class ResourceExhausted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The memory a run keeping `record` holds for it: rows × sizeof(Sample). [bytes]
double record_bytes(const Scenario& s, Record record);

/// How many threads this process can still start, bounded by its address-space limit (RLIMIT_AS,
/// `ulimit -v`): each thread reserves its stack (pthread's default, which follows RLIMIT_STACK), and half
/// of what is left is kept for the runs' own memory. Empty when the address space is unlimited.
/// `why` (if given) says how the bound follows from the limit.
std::optional<long> thread_limit(std::string* why = nullptr);

/// Why `threads` is above thread_limit() ("256 threads do not fit: …; use --threads 61 or fewer, …"),
/// naming `option` as what to lower; empty when it fits. A count above
/// std::thread::hardware_concurrency() is allowed: results do not depend on it.
std::optional<std::string> thread_count_problem(long threads, const std::string& option = "--threads");
/// Throws ResourceError ("--threads: " + thread_count_problem) when `threads` does not fit.
void check_thread_count(long threads, const std::string& option = "--threads");

/// The stride between trajectory.csv rows, in integration steps.
long log_every(const Scenario& s);

/// Runs a scenario (validated by the loader; a diverged run is a normal result). Every step also goes
/// to `log` when given (e.g. a CSV writer that streams to a file). Throws ResourceError if the kept
/// record would exceed kRecordBudgetBytes.
/// `timer` (may be null) times the controller's updates and loops (`quadtrack run --timing`).
/// `controller` (may be null) flies instead of the scenario's own, e.g. the firmware core processor-in-the-
/// loop (`quadtrack pil`); it is reset by the simulator as the scenario's would be.
RunOutput run_scenario(const Scenario& s, Record record = Record::full_rate, StepSink* log = nullptr,
                       LoopTimer* timer = nullptr, Controller* controller = nullptr);

/// Calls body(i) for i = 0 … n − 1 on up to `threads` threads (the caller's among them), each index
/// once. Stops handing out indices when `stop` (if given) becomes true or a body throws; the first
/// exception is rethrown here, after every worker has joined. Throws ResourceError (before starting any)
/// if the threads it would start are above thread_limit(), and ResourceExhausted if the system still
/// refuses one (then the started ones are stopped and joined first: never std::terminate).
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& body,
                  const std::atomic<bool>* stop = nullptr);

/// Runs independent scenarios on up to `threads` threads. Results are in input order and identical to
/// running them one by one (each run is deterministic and shares nothing). An exception in any run is
/// rethrown here, after every worker has stopped.
std::vector<RunOutput> run_scenarios(const std::vector<Scenario>& scenarios, int threads, Record record);

/// The same scenario with the plant made exactly the nominal model: scales 1, no cross inertia.
Scenario nominal_plant(Scenario s);
/// The same scenario with plant mass and inertia scales set (cross terms kept).
Scenario scaled_plant(Scenario s, double mass_scale, const Vector3d& inertia_scale);

}  // namespace quadtrack
