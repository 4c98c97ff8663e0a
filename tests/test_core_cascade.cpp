// The firmware core's whole cascade (firmware/core/include/qt_core/): in double it is the double
// controller; in float32, through its C interface and its exported blob, it flies the paper's experiments
// within its rounding budget; the blob refuses every edit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <regex>
#include <utility>

#include <qt_core.h>
#include <qt_core/blob.hpp>

#include "control/cascade.hpp"
#include "control/core_params.hpp"
#include "experiments/compare.hpp"
#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"
#include "experiments/controllers.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";
using Core = qt_core::Cascade<double, QT_CORE_N2, QT_CORE_NU>;

Scenario scenario(const std::string& name) { return load_scenario(kScenarios + name + ".yaml"); }

CoreParams params_of(const Scenario& s) {
  return firmware_core_params(s);
}

struct Draw {
  VehicleState s;
  Setpoint r;
  SetpointPreview preview;
};

/// States, setpoints and previews across the paper's envelope: errors to 1 m, tilts to 0.5 rad, reference
/// accelerations to 3 m/s² (tilts the MPC's clamp reaches).
Draw draw(std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Draw d;
  d.s.position_m = Vector3d(u(gen), u(gen), 1 + u(gen));
  d.s.velocity_mps = Vector3d(u(gen), u(gen), u(gen));
  d.s.euler_rad = Vector3d(0.5 * u(gen), 0.5 * u(gen), 3.0 * u(gen));
  d.s.euler_rate_radps = Vector3d(u(gen), u(gen), u(gen));
  d.r.position_m = Vector3d(u(gen), u(gen), 1 + u(gen));
  d.r.velocity_mps = Vector3d(u(gen), u(gen), u(gen));
  d.r.acceleration_mps2 = 3.0 * Vector3d(u(gen), u(gen), u(gen));
  d.r.yaw_rad = 3.0 * u(gen), d.r.yaw_rate_radps = u(gen), d.r.yaw_acceleration_radps2 = u(gen);
  d.preview.count = QT_CORE_N2;
  d.preview.dt_s = 0.1;
  for (int j = 0; j < QT_CORE_N2; ++j) {
    d.preview.at[static_cast<std::size_t>(j)] = d.r;
    if (j > 0) d.preview.at[static_cast<std::size_t>(j)].acceleration_mps2 = 3.0 * Vector3d(u(gen), u(gen), u(gen));
  }
  return d;
}

qt_core::Estimate<double> estimate_of(const VehicleState& s) {
  qt_core::Estimate<double> e;
  e.position_m = s.position_m, e.velocity_mps = s.velocity_mps, e.euler_rad = s.euler_rad, e.euler_rate_radps = s.euler_rate_radps;
  return e;
}

qt_core::Reference<double, QT_CORE_N2> reference_of(const Draw& d) {
  qt_core::Reference<double, QT_CORE_N2> r;
  r.position_m = d.r.position_m, r.velocity_mps = d.r.velocity_mps, r.acceleration_mps2 = d.r.acceleration_mps2;
  r.yaw_rad = d.r.yaw_rad, r.yaw_rate_radps = d.r.yaw_rate_radps, r.yaw_acceleration_radps2 = d.r.yaw_acceleration_radps2;
  for (int j = 0; j < QT_CORE_N2; ++j) r.preview_acceleration_mps2[j] = d.preview.at[static_cast<std::size_t>(j)].acceleration_mps2;
  return r;
}

// In double the core's cascade is the simulator's controller: the same commands, MPC steps and flags over
// 1,000 updates (10 MPC steps) of random states, on the paper's wrench mode and on rotors (whose authority
// limits and anti-windup flags then act). The two form the MPC differently (Ā, B̄ against the exported Φ and
// G_k; LDLT against LLT) and eq. 29 differently, so they agree to rounding: 1e-9 of the command's size (the
// products are of numbers of order 1–100 in double, 1e-16 each; 1e-9 leaves four decades for the Hessian's
// conditioning, which the terminal weight raises to about 1e4).
TEST(CoreCascade, DoubleIsTheHostCascade) {
  // schedule: spread too (the core spreads each step over the inner updates, the double solves it at once).
  for (std::string name : {"paper_helix", "hover_rotors", "constrained", "constrained_rate", "constrained_lead",
                           "spread_paper_helix", "spread_hover_rotors", "spread_constrained_rate", "spread_constrained_lead"}) {
    const bool spread = name.rfind("spread_", 0) == 0;
    if (spread) name = name.substr(7);
    Scenario sc = scenario(std::string(name).rfind("constrained", 0) == 0 ? "paper_helix" : name);
    if (spread) sc.outer.schedule = OuterSchedule::spread;
    // The feedforward lead: u_d(0) from the acceleration 0.25 s ahead by the setpoint's jerk and snap, which
    // the core is given in the preview's entry 0.
    const double lead = std::string(name) == "constrained_lead" ? 0.25 : 0.0;
    sc.outer.feedforward_lead_s = lead;
    if (std::string(name).rfind("constrained", 0) == 0) {
      // The QP with the tilt polygon (and, second, a rate limit): the draws bind both.
      sc.outer.tilt_handling = TiltHandling::constrained;
      sc.outer.max_tilt_rad = 0.3;
      if (std::string(name) == "constrained_rate") sc.outer.max_accel_rate_mps3 = 20.0;
    }
    const auto authority = rotor_authority(sc.plant.actuator);
    UnderactuatedHinfCascade host(sc.vehicle, sc.inner, sc.outer, authority);
    Core core(params_of(sc));
    std::mt19937_64 gen(31);
    const Draw first = draw(gen);
    host.reset(first.s, 0.0);
    core.reset(estimate_of(first.s));
    int mpc_steps = 0, clamped = 0, bound = 0;
    for (int k = 0; k < 1000; ++k) {
      Draw d = draw(gen);
      qt_core::Reference<double, QT_CORE_N2> ref = reference_of(d);
      if (lead > 0) {  // a jerk and snap from the draw's own numbers (no new draws: the others' streams stay)
        d.r.jerk_mps3 = 4.0 * d.r.velocity_mps, d.r.snap_mps4 = 8.0 * d.s.velocity_mps;
        for (int j = 1; j < QT_CORE_N2; ++j) {
          Setpoint& at = d.preview.at[static_cast<std::size_t>(j)];
          at.jerk_mps3 = 4.0 * at.velocity_mps, at.snap_mps4 = -8.0 * d.s.velocity_mps;
        }
        for (int j = 0; j < QT_CORE_NU; ++j)
          ref.lead_acceleration_mps2[j] = (j == 0 ? d.r : d.preview.at[static_cast<std::size_t>(j)]).extrapolated(lead).acceleration_mps2;
      }
      const double t = k * 1e-3;
      const ControlOutput h = host.update(d.s, d.r, &d.preview, t);
      const qt_core::Command<double> c = core.update(estimate_of(d.s), ref, k * 1000);
      const double scale = 1.0 + h.generalized.cwiseAbs().maxCoeff();
      ASSERT_EQ(h.outer_updated, (c.flags & qt_core::kOuterUpdated) != 0) << name << " " << k;
      ASSERT_EQ(h.tilt_clamped, (c.flags & qt_core::kTiltClamped) != 0) << name << " " << k;
      EXPECT_NEAR(c.thrust_n, h.command.thrust_n, 1e-9 * scale) << name << " " << k;
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(c.torque_body_nm[i], h.command.torque_nm[i], 1e-9 * scale) << name << " " << k << " " << i;
        EXPECT_NEAR(c.euler_ref_rad[i], h.euler_ref[i], 1e-9) << name << " " << k << " " << i;
      }
      mpc_steps += h.outer_updated;
      clamped += h.tilt_clamped;
      // On the polygon (constrained): the MPC's own tilt target within 10 % of the limit.
      const double tilt = std::acos(std::cos(h.euler_ref_unfiltered.x()) * std::cos(h.euler_ref_unfiltered.y()));
      bound += h.outer_updated && tilt >= 0.9 * sc.outer.max_tilt_rad;
      for (int c = 0; c < 2; ++c)  // the anti-windup's decisions, which follow the QP's active set
        EXPECT_NEAR(core.outer().integral()[c], host.outer().integral()[c], 1e-12) << name << " " << k;
      AllocationFeedback fb;
      fb.thrust_limited = k % 7 == 0, fb.roll_pitch_limited = k % 11 == 0, fb.yaw_limited = k % 13 == 0;
      host.allocation_result(fb);
      core.allocation_result(fb.thrust_limited, fb.roll_pitch_limited, fb.yaw_limited);
    }
    EXPECT_EQ(mpc_steps, 10) << name;
    if (sc.outer.tilt_handling == TiltHandling::clamp)
      EXPECT_GT(clamped, 0) << name << ": the draw should reach the tilt clamp, so that it is compared too";
    else
      EXPECT_GT(bound, 2) << name << ": the draw should reach the polygon, so that the QP's active set is compared too";
  }
}

// The float32 core, loaded from its blob through qt_core.h, flies the paper's helix and circle, a rotor
// helix of ours and the constrained loop on aggressive_circle with a position ISE within 1e-4 of the double
// controller's (the target is 1 %). Measured: 0.9e-6 to 1.4e-6, and 7e-5 for the constrained loop. The budget: float32 rounds each value to 6e-8 relative; the gains and
// matrices are rounded once when exported, and every update rounds its state and products; the closed
// loop's error is the sum of those perturbations, attenuated by the loop, so it stays near a few ulps of
// the tracking error times the loop's sensitivity (order 10): 1e-4 is 100x the measurement and 1e6x the ulp.
TEST(CoreF32, PositionIseWithinItsRoundingBudgetOfTheDoubleController) {
  for (const char* name : {"paper_helix", "paper_circle", "rotor_helix", "aggressive_circle"}) {
    Scenario sc = scenario(name);
    // The constrained loop, its tilt on the polygon for most of the circle: the float core's polygon is
    // 6e-5 further inside (qt_core/outer.hpp), which moves this ISE by 7e-5.
    if (std::string(name) == "aggressive_circle") sc.outer.tilt_handling = TiltHandling::constrained;
    const RunOutput d = run_scenario(with_controller(sc, "underactuated_hinf"), Record::none);
    const RunOutput f = run_scenario(with_controller(sc, "underactuated_hinf_f32"), Record::none);
    ASSERT_EQ(f.sim.status.code, ExitCode::ok) << name;
    const double ise_d = d.metrics.ise[0] + d.metrics.ise[1] + d.metrics.ise[2];
    const double ise_f = f.metrics.ise[0] + f.metrics.ise[1] + f.metrics.ise[2];
    EXPECT_NEAR(ise_f, ise_d, 1e-4 * ise_d) << name;
    EXPECT_NE(ise_f, ise_d) << name << ": bit-identical ISE would mean the float core was not what flew";
  }
}

std::vector<std::uint8_t> paper_blob() { return core_blob(params_of(scenario("paper_helix"))); }

TEST(CoreBlob, RoundTripsToTheFloatValues) {
  const CoreParams p = params_of(scenario("hover_rotors"));
  const std::vector<std::uint8_t> blob = core_blob(p);
  ASSERT_EQ(blob.size(), qt_core_blob_bytes());
  ASSERT_EQ(blob.size(), static_cast<std::size_t>(QT_CORE_BLOB_BYTES));
  using FloatParams = qt_core::Params<float, QT_CORE_N2, QT_CORE_NU>;
  FloatParams back;
  ASSERT_EQ(qt_core::read_blob(blob.data(), blob.size(), back), qt_core::BlobError::ok);
  std::vector<double> want;
  std::vector<float> got;
  CoreParams copy = p;
  qt_core::visit_values(copy, [&](double& v) { want.push_back(v); });
  qt_core::visit_values(back, [&](float& v) { got.push_back(v); });
  const std::size_t count = qt_core::blob_value_count<QT_CORE_N2, QT_CORE_NU>();
  ASSERT_EQ(want.size(), count);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(got[i], static_cast<float>(want[i])) << i;
  EXPECT_TRUE(back.authority.enabled);
  EXPECT_EQ(back.inner_period_us, 1000);
  EXPECT_EQ(back.outer_period_us, 100000);
}

// Every single-byte edit anywhere in the blob is refused (the header's words are checked directly, the
// rest by the CRC-32, which detects every burst of up to 32 bits), and so is every truncation.
TEST(CoreBlob, RefusesEveryOneByteEditAndEveryTruncation) {
  const std::vector<std::uint8_t> blob = paper_blob();
  qt_core::Params<float, QT_CORE_N2, QT_CORE_NU> p;
  for (std::size_t i = 0; i < blob.size(); ++i)
    for (std::uint8_t mask : {std::uint8_t{0x01}, std::uint8_t{0x80}, std::uint8_t{0xFF}}) {
      std::vector<std::uint8_t> edited = blob;
      edited[i] ^= mask;
      EXPECT_NE(qt_core::read_blob(edited.data(), edited.size(), p), qt_core::BlobError::ok) << "byte " << i;
    }
  for (std::size_t n = 0; n < blob.size(); ++n)
    EXPECT_EQ(qt_core::read_blob(blob.data(), n, p), qt_core::BlobError::too_short) << n;
  EXPECT_EQ(qt_core::read_blob(nullptr, blob.size(), p), qt_core::BlobError::too_short);
}

TEST(CoreBlob, ExportNamesANanAsANanAndAnOverflowAsTooLarge) {
  // A design whose arithmetic failed (omega1 = 1e-80: T1⁻¹ overflows, the gains are NaN). The loader refuses
  // it; set past the loader, export must call the NaN a NaN, not a number beyond float32's range.
  Scenario s = scenario("paper_helix");
  s.inner.weights.omega1 = 1e-80;
  try {
    (void)params_of(s);
    ADD_FAILURE() << "a NaN design was exported";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is NaN"), std::string::npos) << e.what();
  }
  // A finite value beyond float32 (a mass of 1e39 kg is refused by the loader, not by this arithmetic):
  // still "does not fit float32".
  Scenario big = scenario("paper_helix");
  big.vehicle.mass_kg = 1e39;
  try {
    (void)params_of(big);
    ADD_FAILURE() << "a value beyond float32 was exported";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit float32"), std::string::npos) << e.what();
  }
}

TEST(CoreBlob, NamesWhatIsWrong) {
  qt_core::Params<float, QT_CORE_N2, QT_CORE_NU> p;
  std::vector<std::uint8_t> blob = paper_blob();
  auto recrc = [](std::vector<std::uint8_t>& b) {
    const std::uint32_t c = qt_core::crc32(b.data() + 16, b.size() - 16);
    std::memcpy(b.data() + 12, &c, 4);
  };
  // CRC-32's check value (the nine digits "123456789"): 0xCBF43926, as zlib's crc32 gives.
  EXPECT_EQ(qt_core::crc32(reinterpret_cast<const std::uint8_t*>("123456789"), 9), 0xCBF43926u);
  {
    std::vector<std::uint8_t> b = blob;
    b[4] = 99;  // version 99
    EXPECT_EQ(qt_core::read_blob(b.data(), b.size(), p), qt_core::BlobError::bad_version);
  }
  {
    std::vector<std::uint8_t> b = blob;
    const float inf = std::numeric_limits<float>::infinity();
    std::memcpy(b.data() + qt_core::kBlobHeaderBytes, &inf, 4);  // T1(0, 0), with a checksum to match
    recrc(b);
    EXPECT_EQ(qt_core::read_blob(b.data(), b.size(), p), qt_core::BlobError::bad_value);
  }
  {
    std::vector<std::uint8_t> b = blob;
    const std::uint32_t outer = 100500;  // 100.5 ms: not a whole number of 1 ms inner periods
    std::memcpy(b.data() + 32, &outer, 4);
    recrc(b);
    EXPECT_EQ(qt_core::read_blob(b.data(), b.size(), p), qt_core::BlobError::bad_value);
  }
  {
    std::vector<std::uint8_t> b = blob;
    b.push_back(0);  // a byte beyond the stated size
    EXPECT_EQ(qt_core::read_blob(b.data(), b.size(), p), qt_core::BlobError::bad_size);
  }
  // Values that make no sense, each with a checksum recomputed to match: still refused.
  auto value_edit = [&](std::size_t index, float v) {
    std::vector<std::uint8_t> b = blob;
    std::memcpy(b.data() + qt_core::kBlobHeaderBytes + 4 * index, &v, 4);
    recrc(b);
    return qt_core::read_blob(b.data(), b.size(), p);
  };
  {
    CoreParams q = params_of(scenario("paper_helix"));
    std::size_t i = 0, mass = 0, dt = 0, tilt = 0, limit = 0;
    qt_core::visit_values(q, [&](double& v) {
      if (&v == &q.inner.mass_kg) mass = i;
      if (&v == &q.outer.dt_s) dt = i;
      if (&v == &q.outer.sin_max_tilt) tilt = i;
      if (&v == &q.inner.error_limit[0]) limit = i;
      ++i;
    });
    EXPECT_EQ(value_edit(mass, -0.74f), qt_core::BlobError::bad_value);
    EXPECT_EQ(value_edit(mass, 1e-40f), qt_core::BlobError::bad_value);  // a denormal mass
    EXPECT_EQ(value_edit(dt, 5.0f), qt_core::BlobError::bad_value);      // not the header's 0.1 s
    EXPECT_EQ(value_edit(tilt, 7.0f), qt_core::BlobError::bad_value);    // a sine above 1
    EXPECT_EQ(value_edit(limit, -1.0f), qt_core::BlobError::bad_value);
    EXPECT_EQ(value_edit(mass, 0.8f), qt_core::BlobError::ok);  // a plausible edit passes: only sense is checked
  }
  {
    std::vector<std::uint8_t> b = blob;
    b[24] |= 0x80;  // an unknown flag
    recrc(b);
    EXPECT_EQ(qt_core::read_blob(b.data(), b.size(), p), qt_core::BlobError::bad_flags);
  }
  {
    // A blob for N2 = 5 read by the N2 = 6 build: the horizons named, not only a size mismatch.
    qt_core::Params<double, 5, 3> other;
    std::vector<std::uint8_t> b(qt_core::blob_bytes<5, 3>());
    qt_core::write_blob(other, b.data());
    EXPECT_EQ(qt_core::read_blob(b.data(), b.size(), p), qt_core::BlobError::wrong_horizon);
  }
}

TEST(CoreBlob, TheCHeaderHoldsTheSameBytes) {
  const std::vector<std::uint8_t> blob = paper_blob();
  const std::string h = core_blob_header(blob, "qt_params", "test");
  std::vector<std::uint8_t> parsed;
  const std::regex byte("0x([0-9A-F]{2}),");
  for (auto it = std::sregex_iterator(h.begin(), h.end(), byte); it != std::sregex_iterator(); ++it)
    parsed.push_back(static_cast<std::uint8_t>(std::stoul((*it)[1].str(), nullptr, 16)));
  EXPECT_EQ(parsed, blob);
  EXPECT_NE(h.find("#define QT_PARAMS_BYTES " + std::to_string(blob.size()) + "u"), std::string::npos);
}

TEST(CoreExport, RefusesWhatTheCoreCannotFlyNamingTheKey) {
  auto refusal = [](Scenario s) {
    try {
      params_of(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Scenario s = scenario("paper_helix");
  s.outer.horizon_N2 = 10;
  EXPECT_NE(refusal(s).find("controller.outer.horizon_N2 = 10"), std::string::npos) << refusal(s);
  s = scenario("paper_helix");
  s.outer.tilt_handling = TiltHandling::constrained;
  s.outer.tilt_faces = 32;
  EXPECT_NE(refusal(s).find("controller.outer.tilt_faces = 32"), std::string::npos) << refusal(s);
  s.outer.tilt_faces = 16;
  EXPECT_EQ(refusal(s), "");
  s = scenario("paper_helix");
  s.inner.rate_hz = 300;  // 3333.3 us
  EXPECT_NE(refusal(s).find("controller.inner.rate_hz = 300"), std::string::npos) << refusal(s);
  s = scenario("paper_helix");
  s.inner.rate_hz = 400;  // 2500 us: whole
  EXPECT_EQ(refusal(s), "");
  s = scenario("paper_helix");
  s.outer.feedforward_lead_s = 0.25;  // the blob carries the lead
  EXPECT_EQ(refusal(s), "");
  EXPECT_DOUBLE_EQ(params_of(s).outer.lead_s, 0.25);
  // Rate limits just below and at the float32 QP's resolution (Δu = 1e-4 at 0.01 m/s³); 0 is none.
  s = scenario("paper_helix");
  s.outer.tilt_handling = TiltHandling::constrained;
  s.outer.max_accel_rate_mps3 = 0.0099;
  EXPECT_NE(refusal(s).find("controller.outer.max_accel_rate_mps3 = 0.0099"), std::string::npos) << refusal(s);
  s.outer.max_accel_rate_mps3 = 0.01;
  EXPECT_EQ(refusal(s), "");
  s.outer.max_accel_rate_mps3 = 0.0;
  EXPECT_EQ(refusal(s), "");
}

// The float32 core's tilt polygon sits inside the disk by more than its QP's tolerance at any limit: at
// 0.01 rad (where a relative inset of 6e-5 is 6e-7, below the tolerance's 1e-5) the constrained hover
// steps are never clamped afterwards, as in double (the hover itself cannot hold its disturbance steps at
// that limit and diverges either way). Before the absolute floor, 10 % of its steps were clamped.
TEST(CoreF32, TheConstrainedLoopIsNeverClampedAtATinyTiltLimit) {
  for (const char* controller : {"underactuated_hinf", "underactuated_hinf_f32"}) {
    const Scenario sc = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/hover_steps.yaml",
                                      {"controller.type=" + std::string(controller), "controller.outer.tilt_handling=constrained",
                                       "controller.outer.max_tilt_rad=0.01"});
    const RunOutput r = run_scenario(sc, Record::none);
    EXPECT_EQ(r.sim.tilt_clamped_steps, 0) << controller;
  }
}

TEST(CoreCApi, RefusesMisuseWithACode) {
  qt_core_t c{};
  qt_estimate e{};
  qt_setpoint s{};
  qt_command out{};
  EXPECT_EQ(qt_core_update(&c, &e, &s, 0, &out), QT_CORE_NOT_INITIALISED);
  EXPECT_EQ(qt_core_last_error(&c), QT_CORE_NOT_INITIALISED);
  EXPECT_EQ(qt_core_outer_due(&c, 0), -1);
  EXPECT_EQ(qt_core_init(nullptr, nullptr, 0), QT_CORE_NULL_ARGUMENT);
  EXPECT_EQ(qt_core_init(&c, nullptr, 100), QT_CORE_TOO_SHORT);
  const std::vector<std::uint8_t> blob = paper_blob();
  std::vector<std::uint8_t> bad = blob;
  bad[100] ^= 1;
  EXPECT_EQ(qt_core_init(&c, bad.data(), bad.size()), QT_CORE_BAD_CHECKSUM);
  EXPECT_EQ(qt_core_update(&c, &e, &s, 0, &out), QT_CORE_NOT_INITIALISED);  // a refused init leaves it unusable
  ASSERT_EQ(qt_core_init(&c, blob.data(), blob.size()), QT_CORE_OK);
  EXPECT_EQ(qt_core_update(&c, nullptr, &s, 0, &out), QT_CORE_NULL_ARGUMENT);
  // At rest at the hover setpoint of its own position the command is the hover thrust m g (Table 1: 0.74 kg).
  s.position_m[2] = e.position_m[2] = 1.0f;
  ASSERT_EQ(qt_core_reset(&c, &e), QT_CORE_OK);
  ASSERT_EQ(qt_core_update(&c, &e, &s, 0, &out), QT_CORE_OK);
  EXPECT_TRUE(out.flags & QT_CMD_OUTER_UPDATED);
  EXPECT_NEAR(out.thrust_n, 0.74f * 9.81f, 1e-5f);  // float32 rounding of m g ≈ 7.26: a few ulps
  e.position_m[0] = std::numeric_limits<float>::quiet_NaN();
  ASSERT_EQ(qt_core_update(&c, &e, &s, 1000, &out), QT_CORE_OK);
  EXPECT_TRUE(out.flags & QT_CMD_INPUT_REJECTED);
  EXPECT_NEAR(out.thrust_n, 0.74f * 9.81f, 1e-5f);  // the last good command, held
  for (int code = 0; code <= 10; ++code) EXPECT_STRNE(qt_core_error_string(code), "unknown error") << code;
  // A refused blob leaves a flying instance as it was.
  EXPECT_EQ(qt_core_init(&c, bad.data(), bad.size()), QT_CORE_BAD_CHECKSUM);
  e.position_m[0] = 0.0f;
  EXPECT_EQ(qt_core_update(&c, &e, &s, 2000, &out), QT_CORE_OK);
  EXPECT_FALSE(out.flags & QT_CMD_INPUT_REJECTED);
}

// One input the arithmetic cannot hold (a finite float whose square overflows, or a free-fall setpoint
// that leaves the virtual vehicle no thrust, U1d = 0) is rejected at that update only: the state is left as
// it was, and the next good input flies on from it, with the command the uninterrupted run would give.
TEST(CoreCApi, AnInputThatOverflowsIsHeldOnceNotForever) {
  const std::vector<std::uint8_t> blob = paper_blob();
  qt_core_t a{}, b{};
  ASSERT_EQ(qt_core_init(&a, blob.data(), blob.size()), QT_CORE_OK);
  ASSERT_EQ(qt_core_init(&b, blob.data(), blob.size()), QT_CORE_OK);
  qt_estimate e{};
  qt_setpoint s{};
  e.position_m[2] = 1.0f, s.position_m[2] = 1.2f, e.position_m[0] = 0.1f;
  qt_core_reset(&a, &e), qt_core_reset(&b, &e);
  qt_command ca{}, cb{};
  for (int k = 0; k < 400; ++k) {
    const std::int64_t t = 1000LL * k;
    if (k == 100 || k == 200) {  // MPC steps: one with a huge velocity, one with a free-fall setpoint
      qt_estimate bad = e;
      qt_setpoint bad_s = s;
      if (k == 100) bad.velocity_mps[0] = 3e38f;
      else bad_s.acceleration_mps2[2] = -9.81f;
      ASSERT_EQ(qt_core_update(&b, &bad, &bad_s, t, &cb), QT_CORE_OK);
      EXPECT_TRUE(cb.flags & QT_CMD_INPUT_REJECTED) << k;
      continue;  // a skips the sample too: a rejected sample and a missing one are alike
    }
    ASSERT_EQ(qt_core_update(&a, &e, &s, t, &ca), QT_CORE_OK);
    ASSERT_EQ(qt_core_update(&b, &e, &s, t, &cb), QT_CORE_OK);
    EXPECT_FALSE(cb.flags & QT_CMD_INPUT_REJECTED) << k;
    EXPECT_EQ(ca.thrust_n, cb.thrust_n) << k;  // bit for bit: nothing of the rejected update remained
    for (int i = 0; i < 3; ++i) EXPECT_EQ(ca.torque_body_nm[i], cb.torque_body_nm[i]) << k;
  }
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

// Every controller holds the same line as the core: a setpoint the arithmetic cannot serve (free fall: the
// paper's virtual vehicle has U1d = 0, so u_d = 0/0) at an MPC step is rejected at that update only, with
// the state left as it was, and the next good setpoint is flown as if the bad one had never come. (Before,
// the paper's two structures kept the NaN in their prefilter and held their command for the rest of the run.)
TEST(CoreCascade, EveryControllerHoldsOneBadSetpointNotForever) {
  for (const std::string& c : controller_names()) {
    Scenario sc = scenario("paper_helix");
    sc.controller = c;
    auto a = make_controller(sc), b = make_controller(sc);
    VehicleState x;
    x.position_m = Vector3d(0.1, 0, 1);
    a->reset(x, 0.0), b->reset(x, 0.0);
    Setpoint r;
    r.position_m = Vector3d(0, 0, 1.2);
    for (int k = 0; k < 400; ++k) {
      const double t = k * 1e-3;
      if (k == 100 || k == 200) {
        // 100: free fall, which the MPC cannot serve; 200 (also an MPC step): an estimate whose Euler rate
        // the MPC never reads but the attitude law overflows on (1e200 rad/s: finite, its square is not).
        Setpoint fall = r;
        VehicleState spin = x;
        if (k == 100) fall.acceleration_mps2.z() = -sc.vehicle.gravity_mps2;
        else spin.euler_rate_radps = Vector3d(1e200, -1e200, 1e200);
        const ControlOutput held = b->update(spin, fall, t);
        if (k == 200) {
          EXPECT_TRUE(held.input_rejected) << c;
        }
        if (!held.input_rejected) {  // a law that serves free fall (the field's): then a must see it too
          a->update(spin, fall, t);
          continue;
        }
        continue;
      }
      const ControlOutput oa = a->update(x, r, t), ob = b->update(x, r, t);
      ASSERT_FALSE(ob.input_rejected) << c << " at " << k;
      EXPECT_EQ(oa.command.thrust_n, ob.command.thrust_n) << c << " at " << k;
      EXPECT_EQ(oa.command.torque_nm, ob.command.torque_nm) << c << " at " << k;
    }
  }
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

// The core's mixer is the host allocator's priority mixer: the same rotor thrusts and flags for commands
// inside the rotors' authority and far outside it (each part scaled back in turn), on the paper's rotors
// and on each preset's table. 1e-12 N: the same arithmetic in the same order, up to the exported inverse.
TEST(CoreMixer, IsTheHostAllocatorsPriorityMixer) {
  for (const char* name : {"hover_rotors", "rotor_helix"}) {
    Scenario sc = scenario(name);
    const CoreParams p = params_of(sc);
    ASSERT_TRUE(p.mixer.enabled) << name;
    const PlantParams plant = sc.plant_params();
    const Actuator actuator(plant.actuator, plant.arm_length_m);
    std::mt19937_64 gen(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int limited = 0;
    for (int k = 0; k < 2000; ++k) {
      BodyCommand cmd;
      cmd.thrust_n = 12.0 * (1.0 + u(gen));  // 0 to 24 N: beyond the collective range at both ends
      cmd.torque_nm = Vector3d(u(gen), u(gen), 0.3 * u(gen)) * (k % 2 ? 0.05 : 2.0);
      const ActuatorCommand h = actuator.command(cmd, Vector3d::Zero());
      const qt_core::Mix<double> m = qt_core::mix(p.mixer, cmd.thrust_n, Eigen::Vector3d(cmd.torque_nm));
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(m.rotor_thrust_n[i], h.rotor_thrust_cmd_n[i], 1e-12) << name << " " << k;
      EXPECT_EQ(m.thrust_limited, h.thrust_limited) << k;
      EXPECT_EQ(m.roll_pitch_limited, h.roll_pitch_limited) << k;
      EXPECT_EQ(m.yaw_limited, h.yaw_limited) << k;
      limited += h.roll_pitch_limited + h.yaw_limited;
    }
    EXPECT_GT(limited, 100) << name << ": the draws should saturate, so that the priorities are compared";
  }
  // Without a rotor table there is no mixer to call.
  const std::vector<std::uint8_t> blob = paper_blob();
  qt_core_t c{};
  ASSERT_EQ(qt_core_init(&c, blob.data(), blob.size()), QT_CORE_OK);
  qt_command cmd{};
  float f[4];
  EXPECT_EQ(qt_core_mix(&c, &cmd, f, nullptr), QT_CORE_NO_MIXER);
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

qt_core::MixerGains<float> in_float(const qt_core::MixerGains<double>& g) {
  qt_core::MixerGains<float> f;
  f.enabled = g.enabled;
  f.allocation_inverse = g.allocation_inverse.cast<float>();
  f.rotor_min = g.rotor_min.cast<float>(), f.rotor_max = g.rotor_max.cast<float>();
  f.collective_min = static_cast<float>(g.collective_min), f.collective_max = static_cast<float>(g.collective_max);
  return f;
}

// At the collective's cap every rotor sits on its limit, so whether a torque "saturates" hangs on the last
// bit of A⁻¹·U1 unless an excess below kMixerRoundingShare of a rotor's range counts as rounding. The host's
// double allocator raised roll_pitch_limited on a torque of 1e-16 N·m there and the float core's mixer did
// not: the MPC's saturation hold then differed, and a Crazyflie hook flight's ISE by 4.5 % from the double
// run's. Both mixers now say the same on either side of the slack: half of it is rounding, twice it is
// saturation, in double and in float.
TEST(CoreMixer, AtTheCollectiveCapARoundingTorqueIsNotSaturation) {
  // The slack is at least 8 float ulps of the limits it compares with, also for a narrow range far from 0
  // (where 1e-6 of the range alone would be a tenth of an ulp), and 1e-6 of the range for reversible rotors.
  for (const auto& [lo, hi] : {std::pair{0.0f, 5.0f}, std::pair{4.0f, 4.01f}, std::pair{-5.0f, 5.0f}})
    EXPECT_GE(qt_core::mixer_slack(lo, hi), 8.0f * (std::nextafter(hi, 100.0f) - hi)) << lo << " " << hi;
  EXPECT_DOUBLE_EQ(qt_core::mixer_slack(-5.0, 5.0), 1e-5);
  for (const char* name : {"hover_rotors", "rotor_helix"}) {
    Scenario sc = scenario(name);
    const CoreParams p = params_of(sc);
    ASSERT_TRUE(p.mixer.enabled) << name;
    const qt_core::MixerGains<float> pf = in_float(p.mixer);
    const PlantParams plant = sc.plant_params();
    const Actuator actuator(plant.actuator, plant.arm_length_m);
    const double slack = qt_core::mixer_slack(p.mixer.rotor_min.minCoeff(), p.mixer.rotor_max.maxCoeff());
    ASSERT_EQ(slack, qt_core::kMixerRoundingShare * p.mixer.rotor_max.maxCoeff()) << "a range from 0: 1e-6 of the maximum";
    for (int axis = 0; axis < 3; ++axis) {
      // The torque on this axis whose largest rotor increment is `share` of the slack.
      const double per_nm = p.mixer.allocation_inverse.col(axis + 1).cwiseAbs().maxCoeff();
      for (const double share : {1e-10, 0.5, 2.0, 1e3}) {
        const bool saturates = share > 1.0;
        for (const double sign : {1.0, -1.0}) {
          BodyCommand cmd;
          cmd.thrust_n = 10.0 * p.mixer.collective_max;  // clamped to the cap: every rotor on its maximum
          cmd.torque_nm = Vector3d::Zero();
          cmd.torque_nm[axis] = sign * share * slack / per_nm;
          const ActuatorCommand h = actuator.command(cmd, Vector3d::Zero());
          const qt_core::Mix<double> md = qt_core::mix(p.mixer, cmd.thrust_n, Eigen::Vector3d(cmd.torque_nm));
          const qt_core::Mix<float> mf = qt_core::mix(pf, static_cast<float>(cmd.thrust_n), Eigen::Vector3f(cmd.torque_nm.cast<float>()));
          const bool host = axis < 2 ? h.roll_pitch_limited : h.yaw_limited;
          const bool core_d = axis < 2 ? md.roll_pitch_limited : md.yaw_limited;
          const bool core_f = axis < 2 ? mf.roll_pitch_limited : mf.yaw_limited;
          EXPECT_EQ(host, saturates) << name << " axis " << axis << " share " << share << " sign " << sign;
          EXPECT_EQ(core_d, saturates) << name << " axis " << axis << " share " << share;
          EXPECT_EQ(core_f, saturates) << name << " axis " << axis << " share " << share;
          EXPECT_TRUE(h.thrust_limited && md.thrust_limited && mf.thrust_limited);
          // Whatever the flag, no rotor leaves its range (the final clamp takes the rounding).
          for (int i = 0; i < 4; ++i) EXPECT_LE(h.rotor_thrust_cmd_n[i], p.mixer.rotor_max[i]) << name;
        }
      }
    }
  }
}

}  // namespace
}  // namespace quadtrack
