#include "experiments/runner.hpp"

#include <pthread.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <mutex>
#include <system_error>
#include <thread>

#include "experiments/controllers.hpp"

namespace quadtrack {

std::unique_ptr<Controller> make_controller(const Scenario& s) { return controller_entry(s.controller).make(s); }

long log_every(const Scenario& s) { return std::max(1L, std::lround(1.0 / (s.log_rate_hz * s.sim_dt_s))); }

namespace {

long record_stride(const Scenario& s, Record record) {
  return record == Record::none ? 0 : record == Record::log_rate ? log_every(s) : 1;
}

double record_rows(const Scenario& s, long stride) { return s.duration_s / s.sim_dt_s / static_cast<double>(stride) + 2; }

}  // namespace

double record_bytes(const Scenario& s, Record record) {
  const long stride = record_stride(s, record);
  return stride == 0 ? 0.0 : record_rows(s, stride) * static_cast<double>(sizeof(Sample));
}

std::optional<long> thread_limit(std::string* why) {
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) != 0 || as.rlim_cur == RLIM_INFINITY) return std::nullopt;
  // What a new thread reserves: pthread's default stack, which glibc takes from RLIMIT_STACK.
  double stack = 8.0 * 1048576;
  pthread_attr_t attr;
  if (::pthread_attr_init(&attr) == 0) {
    std::size_t size = 0;
    if (::pthread_attr_getstacksize(&attr, &size) == 0 && size > 0) stack = static_cast<double>(size);
    ::pthread_attr_destroy(&attr);
  }
  // VmSize, the address space already mapped (first field of statm, in pages).
  double used = 0;
  {
    std::ifstream statm("/proc/self/statm");
    double pages = 0;
    if (statm >> pages) used = pages * static_cast<double>(::sysconf(_SC_PAGESIZE));
  }
  const double limit = static_cast<double>(as.rlim_cur);
  const double free = std::max(0.0, limit - used);
  // Half of what is free for stacks, half for what the runs allocate; the caller's thread has its stack.
  const long n = 1 + static_cast<long>(std::floor(0.5 * free / stack));
  if (why) {
    char text[400];
    std::snprintf(text, sizeof text,
                  "this process may map %.0f MiB (RLIMIT_AS, `ulimit -v`) and already maps %.0f MiB; each thread "
                  "reserves a stack of %.0f MiB and half of the rest is kept for the runs, so at most %ld threads fit",
                  limit / 1048576, used / 1048576, stack / 1048576, n);
    *why = text;
  }
  return n;
}

std::optional<std::string> thread_count_problem(long threads, const std::string& option) {
  std::string why;
  const std::optional<long> limit = thread_limit(&why);
  if (!limit || threads <= *limit) return std::nullopt;
  return std::to_string(threads) + " threads do not fit: " + why + "; use " + option + " " + std::to_string(*limit) +
         " or fewer, or raise the limit";
}

void check_thread_count(long threads, const std::string& option) {
  if (const auto problem = thread_count_problem(threads, option)) throw ResourceError(option + ": " + *problem);
}

RunOutput run_scenario(const Scenario& s, Record record, StepSink* log, LoopTimer* timer, Controller* given) {
  RunOutput out;
  out.scenario = s;
  out.plant = s.plant_params();
  SimConfig config = s.sim_config();
  config.loop_timer = timer;
  config.record_every = record_stride(s, record);
  if (config.record_every > 0) {
    const double rows = record_rows(s, config.record_every);
    const double bytes = record_bytes(s, record);
    if (bytes > kRecordBudgetBytes) {
      char msg[320];
      std::snprintf(msg, sizeof msg,
                    "%s: keeping this run's record (%.4g rows) needs %.4g MiB, over the %.4g MiB budget; shorten "
                    "duration_s, lower simulation.log_rate_hz, or run without a log (--no-log)",
                    s.name.c_str(), rows, bytes / 1048576.0, kRecordBudgetBytes / 1048576.0);
      throw ResourceError(msg);
    }
  }
  const auto reference = make_reference(s.reference);
  const auto own = given ? nullptr : make_controller(s);
  Controller* controller = given ? given : own.get();
  const QuadrotorPlant plant(out.plant);
  const double t_end = s.metrics_window_end_s > 0 ? s.metrics_window_end_s : 1e300;
  MetricsAccumulator metrics(s.metrics_window_start_s, t_end, s.metrics_attitude_reference);
  // The final window starts after the last disturbance has had settle_after_disturbance_s to act.
  double last_onset = -std::numeric_limits<double>::infinity();
  for (const Disturbance& d : s.disturbances)
    if (d.t_s < s.duration_s) last_onset = std::max(last_onset, d.t_s);  // one that starts at the end never acts
  const double earliest =
      std::isfinite(last_onset) && s.settle_after_disturbance_s > 0 ? last_onset + s.settle_after_disturbance_s : 0.0;
  SettleMonitor settle(s.duration_s, s.settle_window_fraction, s.settle_tolerance_m, earliest,
                       reference_period_s(s.reference));
  std::vector<StepSink*> sinks{&metrics, &settle};
  if (log) sinks.push_back(log);
  const auto start = std::chrono::steady_clock::now();
  out.sim = simulate(plant, *controller, *reference, s.disturbances, s.initial_state, config, sinks);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.metrics = metrics.result();
  out.settling = settle.result(out.sim.steps > 0 ? out.sim.last.t : 0.0, out.sim.status.code == ExitCode::ok);
  return out;
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& body,
                  const std::atomic<bool>* stop) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i = next++; i < n && !failed.load() && !(stop && stop->load()); i = next++) {
      try {
        body(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed.store(true);
      }
    }
  };
  const std::size_t workers = std::max<std::size_t>(1, std::min<std::size_t>(threads > 0 ? threads : 1, n));
  check_thread_count(static_cast<long>(workers));
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t t = 1; t < workers; ++t) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error& e) {
      // A joinable std::thread destroyed would std::terminate: stop the started ones and join them first.
      failed.store(true);
      for (std::thread& started : pool) started.join();
      throw ResourceExhausted("cannot start thread " + std::to_string(t + 1) + " of " + std::to_string(workers) + ": " +
                              e.code().message() + "; use fewer --threads");
    }
  }
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

std::vector<RunOutput> run_scenarios(const std::vector<Scenario>& scenarios, int threads, Record record) {
  std::vector<RunOutput> out(scenarios.size());
  parallel_for(scenarios.size(), threads, [&](std::size_t i) { out[i] = run_scenario(scenarios[i], record); });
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
