#include "experiments/env_batch.hpp"

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "experiments/runner.hpp"

namespace quadtrack {

// ---------------------------------------------------------------------------------------------------
// ChunkPool

ChunkPool::ChunkPool(int threads) {
  if (threads < 1 || threads > 256)
    throw std::invalid_argument("num_threads: got " + std::to_string(threads) + ", expected 1..256");
  check_thread_count(threads, "num_threads");
  errors_.resize(static_cast<std::size_t>(threads));
  for (int c = 1; c < threads; ++c) {
    try {
      workers_.emplace_back([this, c] { work(c); });
    } catch (const std::system_error& e) {
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        quit_.store(true);
      }
      wake_.notify_all();
      for (std::thread& t : workers_) t.join();
      throw ResourceExhausted("cannot start thread " + std::to_string(c + 1) + " of " + std::to_string(threads) + ": " +
                              e.code().message() + "; use fewer num_threads");
    }
  }
}

ChunkPool::~ChunkPool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    quit_.store(true);
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

namespace {

/// How long a thread waits for the next job (a worker) or for the others to finish (the caller) by
/// polling before it sleeps: a wake-up through the kernel costs 5–50 µs on a loaded machine, against
/// ~0.5 µs of work per copy, and a learner's next call often comes sooner than that.
constexpr auto kSpin = std::chrono::microseconds(50);

template <class Done>
bool spin_until(Done done) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (int k = 0;; ++k) {
    if (done()) return true;
    if ((k & 63) == 63 && std::chrono::steady_clock::now() > until) return false;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
}

}  // namespace

void ChunkPool::work(int c) {
  long seen = 0;
  for (;;) {
    const auto fresh = [&] { return quit_.load(std::memory_order_acquire) || generation_.load(std::memory_order_acquire) != seen; };
    if (!spin_until(fresh)) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, fresh);
    }
    if (quit_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    try {
      if (c < chunks_) job_.call(job_.fn, c);
    } catch (...) {
      errors_[static_cast<std::size_t>(c)] = std::current_exception();
    }
    if (running_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      const std::lock_guard<std::mutex> lock(mutex_);  // the caller tests running_ under it: no lost wake-up
      finished_.notify_one();
    }
  }
}

void ChunkPool::run_job(Job job, int chunks) {
  std::fill(errors_.begin(), errors_.end(), nullptr);
  if (chunks <= 1 || workers_.empty()) {  // one chunk: no other thread to wake
    job.call(job.fn, 0);
    return;
  }
  job_ = job;
  chunks_ = chunks;
  running_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  try {
    job.call(job.fn, 0);
  } catch (...) {
    errors_[0] = std::current_exception();
  }
  const auto done = [&] { return running_.load(std::memory_order_acquire) == 0; };
  if (!spin_until(done)) {
    std::unique_lock<std::mutex> lock(mutex_);
    finished_.wait(lock, done);
  }
  for (const std::exception_ptr& e : errors_)
    if (e) std::rethrow_exception(e);
}

// ---------------------------------------------------------------------------------------------------
// EnvBatch

namespace {

/// Copies [begin, end) of chunk c out of `chunks` over n copies: fixed and contiguous, so that which
/// thread steps a copy never changes its arithmetic.
std::pair<long, long> chunk_range(long n, int chunks, int c) {
  if (c >= chunks) return {n, n};
  const auto at = [&](int k) { return static_cast<long>((static_cast<long double>(n) * k) / chunks); };
  return {at(c), at(c + 1)};
}

/// What this process can still allocate: MemAvailable (/proc/meminfo) and, under an address-space limit
/// (RLIMIT_AS, `ulimit -v`), what is left of it; the smaller, with the reason. Empty if neither is known.
std::optional<std::pair<double, std::string>> available_memory() {
  std::optional<std::pair<double, std::string>> best;
  {
    std::ifstream meminfo("/proc/meminfo");
    std::string key;
    double kib = 0;
    std::string unit;
    while (meminfo >> key >> kib >> unit)
      if (key == "MemAvailable:") {
        best = std::make_pair(kib * 1024.0, std::string("MemAvailable in /proc/meminfo"));
        break;
      }
  }
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
    double used = 0;
    std::ifstream statm("/proc/self/statm");
    double pages = 0;
    if (statm >> pages) used = pages * static_cast<double>(::sysconf(_SC_PAGESIZE));
    const double left = std::max(0.0, static_cast<double>(as.rlim_cur) - used);
    if (!best || left < best->first) best = std::make_pair(left, std::string("what RLIMIT_AS (`ulimit -v`) leaves this process"));
  }
  return best;
}

/// Bytes per copy besides EnvCore's own heap: its slot in the batch's vectors, its factors, its share of
/// two live draws, and the Python side's result arrays (observation, reward, flags, infos, two action rows).
double bookkeeping_bytes(int obs_size, std::size_t parameters) {
  const double arrays = 8.0 * obs_size + 8 + 1 + 1 + 8 + 24 + 8 + 1 + 2 * 32;
  const double batch = sizeof(std::optional<EnvCore>) + sizeof(std::unique_ptr<Scenario>) + 1 + 1 + 1 + sizeof(long) +
                       sizeof(std::optional<unsigned long>) + 8.0 * parameters +
                       2 * (sizeof(UncertaintySample) + 8.0 * parameters);
  return arrays + batch;
}

/// Refuses a batch that would not fit before anything of it is built.
const Scenario& checked(const Scenario& s, const EnvBatchOptions& o) {
  if (o.num_envs < 1 || o.num_envs > INT_MAX)
    throw std::invalid_argument("num_envs: got " + std::to_string(o.num_envs) + ", expected an integer in [1, " +
                                std::to_string(INT_MAX) + "]");
  if (o.redraw_on_reset && s.uncertainty.empty())
    throw std::invalid_argument("redraw='reset': needs the scenario's uncertainty section (the plan the plants are drawn "
                                "from), and this scenario has none");
  if (o.redraw_on_reset && s.uncertainty.sampling == Sampling::vertices)
    throw std::invalid_argument("redraw='reset' with uncertainty.sampling: vertices: the vertices are one fixed set of plants, "
                                "a redraw would draw the same; use lhs or monte_carlo to redraw on reset");
  const double per_copy = EnvBatch::copy_bytes(s, o.speeds) +
                          bookkeeping_bytes(s.plant.actuator.mode == ActuatorMode::rotors ? 16 : 12, s.uncertainty.names.size());
  const double need = per_copy * static_cast<double>(o.num_envs);
  if (const auto avail = available_memory(); avail && need > avail->first) {
    char msg[500];
    std::snprintf(msg, sizeof msg,
                  "num_envs: %ld copies need about %.4g MiB (%.4g KiB each: the plant, controller, sensors and "
                  "result arrays of one copy), over the %.4g MiB this process can still take (%s); use num_envs "
                  "%ld or fewer",
                  o.num_envs, need / 1048576.0, per_copy / 1024.0, avail->first / 1048576.0, avail->second.c_str(),
                  static_cast<long>(avail->first / per_copy));
    throw ResourceError(msg);
  }
  return s;
}

}  // namespace

double EnvBatch::copy_bytes(const Scenario& s, bool speeds) {
  // A first copy also makes what the process makes once (lazily built tables): the second is measured.
  const EnvCore first(s, speeds);
  const struct mallinfo2 before = ::mallinfo2();
  double heap = 0;
  {
    const EnvCore one(s, speeds);
    const struct mallinfo2 after = ::mallinfo2();
    heap = static_cast<double>(after.uordblks + after.hblkhd) - static_cast<double>(before.uordblks + before.hblkhd);
  }
  return std::max(heap, 0.0) + static_cast<double>(sizeof(EnvCore));
}

EnvBatch::EnvBatch(const Scenario& s, const EnvBatchOptions& options)
    : s_(checked(s, options)), u_(s.uncertainty), options_(options), pool_(options.threads) {
  const long n = options_.num_envs;
  copies_.resize(static_cast<std::size_t>(n));
  pending_.resize(static_cast<std::size_t>(n));
  reset_due_.assign(static_cast<std::size_t>(n), 0);
  fresh_.assign(static_cast<std::size_t>(n), 1);
  episode_.assign(static_cast<std::size_t>(n), 0);
  sensor_seed_.assign(static_cast<std::size_t>(n), std::nullopt);
  factors_.assign(static_cast<std::size_t>(n) * u_.names.size(), 0.0);
  if (!u_.empty()) plan(0);
  // Built on the pool. A copy whose drawn plant fails validation (which the sweep counts invalid_config
  // and does not fly) is refused: by its index, the lowest (each chunk keeps its first), and a count.
  struct Failed {
    long first = -1, count = 0;
    std::string why;
  };
  std::vector<Failed> failed(static_cast<std::size_t>(pool_.threads()));
  pool_.run([&](int c) {
    const auto [begin, end] = chunk_range(n, pool_.threads(), c);
    Failed& mine = failed[static_cast<std::size_t>(c)];
    for (long i = begin; i < end; ++i) {
      try {
        const Scenario si = copy_scenario(i, 0);
        si.plant_params().validate();
        if (mine.count > 0) continue;  // refused anyway: only count the rest
        copies_[static_cast<std::size_t>(i)].emplace(si, options_.speeds, options_.clip_actions);
        if (!u_.empty()) {
          const std::vector<double>& f = drawn(i, 0).factors;
          std::copy(f.begin(), f.end(), factors_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(i) * f.size()));
        }
      } catch (const std::invalid_argument& e) {
        if (mine.count++ == 0) mine.first = i, mine.why = e.what();
      }
    }
  }, pool_.threads());
  Failed all;
  for (const Failed& f : failed) {
    if (f.count > 0 && all.count == 0) all.first = f.first, all.why = f.why;
    all.count += f.count;
  }
  if (all.count > 0) {
    std::string which = "copy " + std::to_string(all.first);
    if (all.count > 1) which += " (and " + std::to_string(all.count - 1) + " more of the " + std::to_string(n) + ")";
    throw std::invalid_argument(which + ": " +
                                (u_.empty() ? all.why
                                            : "its drawn plant (uncertainty sample " + std::to_string(all.first) + "): " + all.why +
                                                  "; narrow uncertainty.parameters (a sweep counts such samples invalid_config "
                                                  "and does not fly them; a VectorEnv copy has to fly)"));
  }
}

int EnvBatch::chunks() const {
  const long wanted = (size() + kMinCopiesPerChunk - 1) / kMinCopiesPerChunk;
  return static_cast<int>(std::min<long>(pool_.threads(), std::max<long>(1, wanted)));
}

const std::vector<UncertaintySample>& EnvBatch::plan(long episode) {
  auto it = plans_.find(episode);
  if (it != plans_.end()) return it->second;
  UncertaintySet v = u_;
  if (v.sampling != Sampling::vertices) v.samples = static_cast<int>(options_.num_envs);
  // The construction's draw is the sweep's own (seed unchanged); a redraw for a later episode is the
  // same plan seeded apart by a large odd stride, so that neighbouring seeds' episodes do not coincide.
  v.seed = u_.seed + 1000003ul * static_cast<unsigned long>(episode);
  return plans_.emplace(episode, draw_samples(v)).first->second;
}

Scenario EnvBatch::copy_scenario(long i, long episode) const {
  UncertaintySample x{static_cast<int>(i), {}};
  if (!u_.empty()) x.factors = drawn(i, episode).factors;
  return apply_sample(s_, u_, x);
}

const UncertaintySample& EnvBatch::drawn(long i, long episode) const {
  const std::vector<UncertaintySample>& p = plans_.at(options_.redraw_on_reset ? episode : 0);
  return p[static_cast<std::size_t>(i) % p.size()];
}

void EnvBatch::rebuild(long i, long episode) {
  const auto at = static_cast<std::size_t>(i);
  copies_[at].emplace(*pending_[at], options_.speeds, options_.clip_actions);
  pending_[at].reset();
  const std::vector<double>& f = drawn(i, episode).factors;
  std::copy(f.begin(), f.end(), factors_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(i) * f.size()));
}

void EnvBatch::prepare(long i, long episode, const char* what) {
  plan(episode);
  Scenario si = copy_scenario(i, episode);
  try {
    si.plant_params().validate();
  } catch (const std::invalid_argument& e) {
    for (auto& p : pending_) p.reset();
    throw std::invalid_argument("copy " + std::to_string(i) + ", episode " + std::to_string(episode) + ": its drawn plant: " +
                                e.what() + "; narrow uncertainty.parameters (nothing was " + what + ")");
  }
  pending_[static_cast<std::size_t>(i)] = std::make_unique<Scenario>(std::move(si));
}

void EnvBatch::write_info(long i, const BatchOutputs& out) const {
  const EnvCore& e = *copies_[static_cast<std::size_t>(i)];
  out.time_s[i] = e.time_s();
  const std::array<double, 4> ref = e.reference_now();
  for (int k = 0; k < 3; ++k) out.position_ref[3 * i + k] = ref[static_cast<std::size_t>(k)];
  out.yaw_ref[i] = ref[3];
  out.saturated[i] = e.saturated();
}

namespace {

/// The reward of a step that only started a new episode (nothing was flown): 0, or NaN without a
/// reference, as every reward of such a scenario is (EnvCore::position_reward): never a number made up.
double reset_reward(const EnvCore& e) { return e.has_reference() ? 0.0 : std::numeric_limits<double>::quiet_NaN(); }

}  // namespace

void EnvBatch::reset(std::optional<unsigned long> seed, const BatchOutputs& out) {
  const long n = size();
  const int k = observation_size();
  // A reset starts a new episode for the copies that stepped since their last; a seeded one restarts the
  // count at 0 for all. The copies that then fly another plant have it made here, on this thread (the
  // draws are shared), and built below.
  const auto next = [&](std::size_t at) { return seed ? 0 : fresh_[at] ? episode_[at] : episode_[at] + 1; };
  if (options_.redraw_on_reset)
    for (long i = 0; i < n; ++i) {
      const auto at = static_cast<std::size_t>(i);
      if (next(at) != episode_[at]) prepare(i, next(at), "reset");
    }
  pool_.run([&](int c) {
    const auto [begin, end] = chunk_range(n, chunks(), c);
    for (long i = begin; i < end; ++i) {
      const auto at = static_cast<std::size_t>(i);
      if (seed) sensor_seed_[at] = *seed + static_cast<unsigned long>(i);
      episode_[at] = next(at);
      if (pending_[at]) rebuild(i, episode_[at]);
      copies_[at]->reset(sensor_seed_[at]);
      reset_due_[at] = 0;
      fresh_[at] = 1;
      copies_[at]->observation(out.observation + i * k);
      out.reward[i] = reset_reward(*copies_[at]);
      out.terminated[i] = out.truncated[i] = false;
      write_info(i, out);
    }
  }, chunks());
  if (options_.redraw_on_reset) {  // drop the draws no copy flies any more
    const long lowest = *std::min_element(episode_.begin(), episode_.end());
    plans_.erase(plans_.begin(), plans_.lower_bound(lowest));
  }
}

std::optional<BatchActionProblem> EnvBatch::action_problem(const double* actions) const {
  for (long i = 0; i < size(); ++i) {
    if (reset_due_[static_cast<std::size_t>(i)]) continue;
    const std::array<double, 4> a{actions[4 * i], actions[4 * i + 1], actions[4 * i + 2], actions[4 * i + 3]};
    if (const auto p = copies_[static_cast<std::size_t>(i)]->action_problem(a)) return BatchActionProblem{i, p->entry, p->what};
  }
  return std::nullopt;
}

void EnvBatch::step(const double* actions, const BatchOutputs& out) {
  const long n = size();
  const int k = observation_size();
  if (options_.redraw_on_reset)
    for (long i = 0; i < n; ++i)
      if (reset_due_[static_cast<std::size_t>(i)]) prepare(i, episode_[static_cast<std::size_t>(i)] + 1, "stepped");
  pool_.run([&](int c) {
    const auto [begin, end] = chunk_range(n, chunks(), c);
    for (long i = begin; i < end; ++i) {
      const auto at = static_cast<std::size_t>(i);
      if (reset_due_[at]) {  // next-step autoreset: the action is ignored
        ++episode_[at];
        if (pending_[at]) rebuild(i, episode_[at]);
        copies_[at]->reset(sensor_seed_[at]);
        reset_due_[at] = 0;
        fresh_[at] = 1;
        out.reward[i] = reset_reward(*copies_[at]);
        out.terminated[i] = out.truncated[i] = false;
      } else {
        EnvCore& e = *copies_[at];
        const EnvStepResult r = e.step({actions[4 * i], actions[4 * i + 1], actions[4 * i + 2], actions[4 * i + 3]});
        fresh_[at] = 0;
        out.reward[i] = e.position_reward();
        out.terminated[i] = r.terminated;
        out.truncated[i] = r.truncated;
        reset_due_[at] = e.ended() ? 1 : 0;
      }
      copies_[at]->observation(out.observation + i * k);
      write_info(i, out);
    }
  }, chunks());
  if (options_.redraw_on_reset) {
    const long lowest = *std::min_element(episode_.begin(), episode_.end());
    plans_.erase(plans_.begin(), plans_.lower_bound(lowest));
  }
}

void EnvBatch::controller_actions(double* actions) {
  const long n = size();
  pool_.run([&](int c) {
    const auto [begin, end] = chunk_range(n, chunks(), c);
    for (long i = begin; i < end; ++i) {
      const auto at = static_cast<std::size_t>(i);
      if (reset_due_[at]) {
        std::fill(actions + 4 * i, actions + 4 * i + 4, 0.0);
        continue;
      }
      const std::array<double, 4>& a = copies_[at]->controller_action();
      std::copy(a.begin(), a.end(), actions + 4 * i);
    }
  }, chunks());
}

}  // namespace quadtrack
