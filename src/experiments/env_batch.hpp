#pragma once
// Many independent copies of a scenario's EnvCore stepped in one call (`quadtrack.VectorEnv`): the copies
// sit in one contiguous vector and are split into fixed contiguous chunks, one per thread, so every
// copy's arithmetic is the same whatever the thread count: results are bit-identical for any
// `threads`. Copy i flies the scenario as a sweep's sample i does (experiments/campaign.hpp): its
// Dryden and sensor seeds offset by i, and, when the scenario has an `uncertainty` section, its plant
// scaled by sample i of the sweep's own draw (draw_samples with `samples` = the number of copies).
//
// Episodes end per copy and restart on the copy's next step (Gymnasium's next-step autoreset): that step
// ignores the copy's action and gives its first observation, reward 0 (NaN without a reference, as every
// reward then), neither flag set.
#include <atomic>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "experiments/campaign.hpp"
#include "experiments/env.hpp"

namespace quadtrack {

/// A fixed set of threads that run chunk c = 0 … threads − 1 of a job, the caller's thread taking chunk
/// 0: started once, woken per job (cheaper than a thread per call at a millisecond per job). Throws
/// ResourceError (before starting any) for more threads than thread_limit() allows, ResourceExhausted if
/// the system refuses one.
class ChunkPool {
 public:
  explicit ChunkPool(int threads);
  ~ChunkPool();
  ChunkPool(const ChunkPool&) = delete;
  ChunkPool& operator=(const ChunkPool&) = delete;
  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  /// Calls chunk(c) for c = 0 … chunks − 1 (at most threads()), returning when all have; the first
  /// exception is rethrown here. `chunk` is called through a plain pointer, not wrapped in a
  /// std::function: a step makes no allocation.
  template <class Chunk>
  void run(const Chunk& chunk, int chunks) {
    run_job({&chunk, [](const void* f, int c) { (*static_cast<const Chunk*>(f))(c); }}, chunks);
  }

 private:
  struct Job {
    const void* fn;
    void (*call)(const void*, int);
  };
  void run_job(Job job, int chunks);
  void work(int c);
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::atomic<long> generation_{0};
  std::atomic<int> running_{0};
  std::atomic<bool> quit_{false};
  Job job_{nullptr, nullptr};
  int chunks_ = 0;  ///< the job's chunks: a worker whose index is beyond them has nothing to do
  std::vector<std::exception_ptr> errors_;
  std::vector<std::thread> workers_;
};

/// One number of a batch's actions that step() refuses: the copy, the entry and why.
struct BatchActionProblem {
  long copy = 0;
  int entry = 0;
  std::string what;
};

/// Where a batch writes its results: caller-owned arrays of num_envs rows (row-major), written in place.
struct BatchOutputs {
  double* observation = nullptr;   ///< num_envs × observation_size()
  double* reward = nullptr;        ///< num_envs: EnvCore::position_reward() [m²·s] (NaN without a reference); on a reset 0 (NaN without a reference)
  bool* terminated = nullptr;      ///< num_envs
  bool* truncated = nullptr;       ///< num_envs
  double* time_s = nullptr;        ///< num_envs: each copy's time in its episode [s]
  double* position_ref = nullptr;  ///< num_envs × 3: the reference position now [m] (NaN without a reference)
  double* yaw_ref = nullptr;       ///< num_envs: the reference yaw now [rad] (NaN without a reference)
  bool* saturated = nullptr;       ///< num_envs: the last step's actuator saturated
};

struct EnvBatchOptions {
  long num_envs = 1;
  bool speeds = false;             ///< actions are rotor speeds [rad/s] (EnvCore's `speeds`)
  bool redraw_on_reset = false;    ///< each new episode of a copy draws its plant again (needs uncertainty)
  int threads = 1;
  bool clip_actions = false;       ///< rotors mode: clip an action outside its rotor's range (EnvCore's), not refuse it
};

class EnvBatch {
 public:
  /// `s`: validated, with a reference or without (each copy then flies open loop: EnvCore). Throws ResourceError before building anything when the copies and
  /// their result arrays would not fit in the memory this process can still take (MemAvailable, and the
  /// address-space limit RLIMIT_AS), std::invalid_argument when a copy's drawn plant fails validation.
  EnvBatch(const Scenario& s, const EnvBatchOptions& options);

  long size() const { return static_cast<long>(copies_.size()); }
  /// A chunk is at least this many copies (~30 µs of stepping), so that a small batch is not split
  /// finer than a thread's wake-up is worth; the chunks depend only on num_envs and num_threads.
  static constexpr long kMinCopiesPerChunk = 64;
  /// How many chunks a call splits the copies into: min(threads, ⌈num_envs / kMinCopiesPerChunk⌉).
  int chunks() const;
  int observation_size() const { return copies_.front()->observation_size(); }
  int threads() const { return pool_.threads(); }
  double period_s() const { return copies_.front()->period_s(); }
  const EnvCore& copy(long i) const { return *copies_[static_cast<std::size_t>(i)]; }
  /// The uncertain parameters' names (the scenario's `uncertainty.parameters`, in file order; may be empty).
  const std::vector<std::string>& parameter_names() const { return u_.names; }
  /// Each copy's factors for its current episode, num_envs × parameter_names().size().
  const std::vector<double>& factors() const { return factors_; }
  /// Each copy's episodes since construction or the last seeded reset (0 for the first).
  const std::vector<long>& episodes() const { return episode_; }

  /// Every copy starts a new episode. With `seed`, copy i's sensor noise is reseeded seed + i (and kept
  /// for its later episodes) and the episode count restarts at 0 (with redraw_on_reset the plants are
  /// then the construction's draw again). Writes observations (rewards 0, NaN without a reference; flags
  /// false) and the infos.
  void reset(std::optional<unsigned long> seed, const BatchOutputs& out);

  /// The first entry of `actions` (num_envs × 4) that a step would refuse, skipping the copies whose
  /// next step is a reset (their action is ignored); nothing when all can be applied.
  std::optional<BatchActionProblem> action_problem(const double* actions) const;

  /// One step of every copy (a reset for those whose episode ended on the step before). Call
  /// action_problem() first: a refused action here throws std::invalid_argument after other copies may
  /// have stepped.
  void step(const double* actions, const BatchOutputs& out);

  /// Every copy's EnvCore::controller_action() into `actions` (num_envs × 4); zeros for the copies whose
  /// next step is a reset.
  void controller_actions(double* actions);

  /// The heap one copy of `s` takes (measured by building one), for the memory check. [bytes]
  static double copy_bytes(const Scenario& s, bool speeds);

 private:
  /// Copy i's scenario in the episode count `episode` (its plant drawn for that episode with redraw).
  Scenario copy_scenario(long i, long episode) const;
  /// Copy i's draw for that episode (the construction's without redraw).
  const UncertaintySample& drawn(long i, long episode) const;
  /// Makes and validates copy i's scenario for `episode` into pending_ (throwing, with every pending one
  /// dropped, when its plant fails: "nothing was `what`").
  void prepare(long i, long episode, const char* what);
  /// Builds copy i from its pending scenario and records its factors.
  void rebuild(long i, long episode);
  const std::vector<UncertaintySample>& plan(long episode);
  void write_info(long i, const BatchOutputs& out) const;

  Scenario s_;
  UncertaintySet u_;
  EnvBatchOptions options_;
  std::map<long, std::vector<UncertaintySample>> plans_;  ///< the draws by episode count (redraw)
  std::vector<std::optional<EnvCore>> copies_;
  std::vector<std::unique_ptr<Scenario>> pending_;  ///< a redrawn copy's next scenario, made before a step
  std::vector<char> reset_due_;                   ///< the copy's episode ended: its next step resets it
  std::vector<char> fresh_;                       ///< not stepped since its last reset
  std::vector<long> episode_;
  std::vector<std::optional<unsigned long>> sensor_seed_;
  std::vector<double> factors_;
  ChunkPool pool_;
};

}  // namespace quadtrack
