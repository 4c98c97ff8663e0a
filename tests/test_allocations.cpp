// No heap allocation inside the simulation loop.
//
// Method: a replaced global operator new counts allocations. simulate() allocates a fixed number of
// times before its loop (the record's reserve, the controller's setup happens before the call), so a
// run of 2 s and a run of 6 s must allocate exactly as often; any allocation inside the loop would make
// the count grow with the number of steps (4000 more steps, 40 more MPC solves).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "experiments/timing.hpp"
#include "experiments/runner.hpp"
#include "experiments/controllers.hpp"
#include "experiments/env_batch.hpp"
#include "io/scenario_loader.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  ++g_allocations;
  if (void* p = std::aligned_alloc(static_cast<std::size_t>(a), (n + static_cast<std::size_t>(a) - 1) /
                                                                      static_cast<std::size_t>(a) *
                                                                      static_cast<std::size_t>(a)))
    return p;
  throw std::bad_alloc();
}
// The replaced operator new above takes its memory from malloc, so free is the matching release; GCC 12
// cannot see that through the replacement and warns (-Wmismatched-new-delete, a known false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace quadtrack {
namespace {

long allocations_of_simulate(const Scenario& s, double duration, LoopTimer* timer = nullptr) {
  const auto reference = make_reference(s.reference);
  const auto controller = make_controller(s);
  const QuadrotorPlant plant(s.plant_params());
  SimConfig c = s.sim_config();
  c.duration_s = duration;
  c.loop_timer = timer;
  const long before = g_allocations.load();
  const SimResult r = simulate(plant, *controller, *reference, s.disturbances, s.initial_state, c);
  const long after = g_allocations.load();
  EXPECT_EQ(r.status.code, ExitCode::ok);
  return after - before;
}

TEST(Allocations, NoControllerAllocatesInTheLoop) {
  // The same check for each of the four controllers on the paper helix: a fair comparison includes being
  // usable in a real-time loop.
  for (const std::string& c : controller_names()) {  // every registered controller
    Scenario s = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml"));
    s.controller = c;
    const long short_run = allocations_of_simulate(s, 2.0);
    const long long_run = allocations_of_simulate(s, 6.0);
    EXPECT_EQ(long_run, short_run) << c;
    EXPECT_LE(short_run, 2) << c;
  }
}

// `--timing` too: the timer's histograms are fixed in size, so timing every loop allocates nothing.
TEST(Allocations, TimingTheLoopsDoesNotAllocate) {
  for (const std::string& c : controller_names()) {
    Scenario s = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml"));
    s.controller = c;
    const auto ctl = make_controller(s);
    UpdateTiming short_timer(ctl->loops(), ctl->period_s()), long_timer(ctl->loops(), ctl->period_s());
    const long short_run = allocations_of_simulate(s, 2.0, &short_timer);
    const long long_run = allocations_of_simulate(s, 6.0, &long_timer);
    EXPECT_EQ(long_run, short_run) << c;  // nothing per step
    // Before the loop, simulate asks the controller once for its loops (a vector, names beyond the
    // small-string buffer): at most one allocation per loop name and the vector, besides the record's.
    EXPECT_LE(short_run, 2 + 1 + static_cast<long>(ctl->loops().size())) << c;
    const std::size_t update = long_timer.loops().size() - 1;  // every update timed, in fixed memory
    EXPECT_GT(long_timer.histogram(update).count(), short_timer.histogram(update).count()) << c;
  }
}

TEST(Allocations, SimulationLoopDoesNotAllocate) {
  for (const char* f : {"paper_helix.yaml", "hover_rotors.yaml"}) {
    const Scenario s = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/") + f);
    const long short_run = allocations_of_simulate(s, 2.0);
    const long long_run = allocations_of_simulate(s, 6.0);
    EXPECT_EQ(long_run, short_run) << f;
    EXPECT_LE(short_run, 2) << f;  // the record's reserve; nothing per step
  }
}

// The constrained outer loop's QP works in storage sized by the controller's constructor.
TEST(Allocations, TheConstrainedMpcDoesNotAllocate) {
  const Scenario s = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/aggressive_circle.yaml"),
                                   {"controller.outer.tilt_handling=constrained", "controller.outer.max_accel_rate_mps3=20"});
  const long short_run = allocations_of_simulate(s, 2.0);
  const long long_run = allocations_of_simulate(s, 6.0);
  EXPECT_EQ(long_run, short_run);  // nothing per step, though the tilt limit binds in the first seconds
  EXPECT_LE(short_run, 2);
}

TEST(Allocations, TheConstrainedBaselineMpcDoesNotAllocate) {
  const Scenario s = load_scenario(std::string(QUADTRACK_SOURCE_DIR "/scenarios/aggressive_circle.yaml"),
                                   {"controller.type=fully_actuated_hinf_mpcxyz", "controller.outer.tilt_handling=constrained",
                                    "plant.actuator.thrust_max_n=11.6"});
  const long short_run = allocations_of_simulate(s, 2.0);
  const long long_run = allocations_of_simulate(s, 6.0);
  EXPECT_EQ(long_run, short_run);  // nothing per step, with the tilt and thrust bounds binding
  EXPECT_LE(short_run, 2);
}

// An Env's step (the plant over one period, the action's range check, a clip) and a VectorEnv's step
// allocate nothing, with a reference or without one (open loop).
TEST(Allocations, AnEnvAndAVectorEnvStepDoNotAllocateWithOrWithoutAReferenceOrClipping) {
  const std::string base = "name: a\nduration_s: 1\nvehicle: {preset: hummingbird}\n";
  const Scenario tracked = load_scenario_text(base + "reference: {type: hover, position_m: [0, 0, 1]}\n", "a.yaml");
  const Scenario open = load_scenario_text(base, "a.yaml", {}, false, true);
  ASSERT_FALSE(open.reference_given);
  for (const Scenario* s : {&tracked, &open})
    for (bool clip : {false, true}) {
      EnvCore env(*s, true, clip);
      env.reset(std::nullopt);
      const std::array<double, 4> a{470.0, 470.0, 470.0, clip ? 2000.0 : 1500.0};  // clipped to 1500 with clip
      env.step(a);
      const long before = g_allocations.load();
      for (int k = 0; k < 200; ++k) env.step(a);
      EXPECT_EQ(g_allocations.load() - before, 0) << "reference " << s->reference_given << ", clip " << clip;
      EXPECT_FALSE(env.ended());
    }
  for (const Scenario* s : {&tracked, &open}) {
    EnvBatchOptions o;
    o.num_envs = 3;
    o.speeds = true;
    o.clip_actions = true;
    EnvBatch batch(*s, o);
    const int k = batch.observation_size();
    std::vector<double> obs(static_cast<std::size_t>(3 * k)), reward(3), time(3), ref(9), yaw(3), actions(12, 470.0);
    bool terminated[3], truncated[3], saturated[3];
    const BatchOutputs out{obs.data(), reward.data(), terminated, truncated, time.data(), ref.data(), yaw.data(), saturated};
    actions[3] = -5.0;  // clipped to 0
    batch.reset(std::nullopt, out);
    batch.step(actions.data(), out);
    const long before = g_allocations.load();
    for (int step = 0; step < 200; ++step) {
      ASSERT_FALSE(batch.action_problem(actions.data()));
      batch.step(actions.data(), out);
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << "reference " << s->reference_given;
  }
}

}  // namespace
}  // namespace quadtrack
