#pragma once
// Processor-in-the-loop: the firmware core runs in QEMU's mps2-an386 (a Cortex-M4 with FPU),
// the plant runs here, and every control period the estimate and setpoint go out and the command comes back
// over two named pipes the image opens by semihosting (firmware/src/pil_main.cpp has the protocol).
//
// PilSession owns the QEMU process and its private directory (mkdtemp, mode 0700, holding the two pipes,
// QEMU's log and an `owner` record): nothing in it can be planted by another user, and it is removed, QEMU
// killed, on every way out but SIGKILL; the next session reaps what a killed one left (reap_stale_pil_dirs).
// Every read waits at most `timeout_s`, polls the stop flag (Ctrl-C), and notices QEMU's exit; a failure
// throws PilError with QEMU's own last words.
//
// Every value the image reports about itself (its SysTick counts, its stack) is collected in a PilReport
// and checked by pil_report_problem against what the emulated hardware and the linked image can produce,
// before any of it is written.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <qt_core.h>

#include "control/controller.hpp"
#include "io/pil_stacks.hpp"

namespace quadtrack {

class PilError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The SysTick counter is 24 bits wide (ARMv7-M ARM, B3.3.3: SYST_RVR.RELOAD is bits 23:0) and the image
/// loads RELOAD = 0xFFFFFF, so a difference of two readings modulo 2^24 is at most this many ticks.
inline constexpr std::uint32_t kSysTickMaxTicks = 0x00FFFFFFu;
/// Instructions per SysTick tick on mps2-an386 under -icount shift=0: one instruction per virtual
/// nanosecond, and the SysTick counts the board's 25 MHz system clock.
inline constexpr double kInstructionsPerTick = 40.0;
/// The STM32F405xG the core image is linked for (firmware/ld/stm32f405.ld; RM0090): 1 MiB of flash and
/// 128 KiB of SRAM for .data and .bss (the stack sits in the 64 KiB CCM).
inline constexpr long kPartFlashBytes = 1024L * 1024L;
inline constexpr long kPartSramBytes = 128L * 1024L;

/// What the image reported about itself during a flight, as decoded from its replies (the commands it
/// flies go to the plant; only their finiteness and flags are kept here).
struct PilReport {
  std::uint32_t calibration_instructions = 0;  ///< init: the instructions of the calibration loop ...
  std::uint32_t calibration_ticks = 0;         ///< ... and the SysTick ticks it took
  std::uint64_t updates = 0;                   ///< update replies decoded
  std::uint32_t max_update_ticks = 0;          ///< the most ticks one qt_core_update took ...
  std::uint64_t max_update_at = 0;             ///< ... at this update (1-based; 0: no update)
  std::uint64_t nonfinite_command_at = 0;      ///< the first update whose command was not finite (0: none)
  std::uint64_t unknown_flags_at = 0;          ///< the first update whose command had flags qt_core.h lacks ...
  std::uint32_t unknown_flags = 0;             ///< ... and those flags
  bool finished = false;                       ///< the finish reply was decoded
  std::uint32_t stack_used_bytes = 0;          ///< finish: the painted stack's deepest use ...
  std::uint32_t stack_size_bytes = 0;          ///< ... and the stack's size, as the image reports them

  /// Each decodes one reply's payload (its size checked: PilError), records what it reports and returns
  /// what the flight needs from it.
  int on_init(const std::vector<std::uint8_t>& payload);
  int on_update(const std::vector<std::uint8_t>& payload, qt_command& out, std::uint32_t& ticks);
  /// A hook call's reply: its result, the stack's output (`stack_bytes` into `stack_out`, its floats from
  /// byte `floats_from` on checked finite), the hook's last qt_command and the ticks.
  int on_hook_call(const std::vector<std::uint8_t>& payload, void* stack_out, std::size_t stack_bytes, std::size_t floats_from,
                   qt_command& out, std::uint32_t& ticks);
  void on_finish(const std::vector<std::uint8_t>& payload);
  /// Instructions per tick from the calibration (0 before init).
  double instructions_per_tick() const;
};

/// What the ELF files say the images are (read by the host, not reported by the running image).
struct PilImageFacts {
  std::uint32_t linked_stack_bytes = 0;  ///< the PIL image's _estack − _sstack
  long flash_bytes = 0, ram_bytes = 0;   ///< the core image's flash and RAM sections
};

/// Empty when every value is one the hardware and the image can produce; otherwise one sentence naming
/// the first impossible field, its value and the bound, e.g. "the image reported stack_used_bytes 8192,
/// more than its 4096-byte stack: the report is corrupt". Bounds: SysTick counts within 24 bits,
/// instructions per tick within 1 % of kInstructionsPerTick, finite commands with known flags (the core
/// holds its last good command rather than emit a non-finite one), a stack size equal to the linked one
/// and a use within it (a whole number of words, above zero), flash in (0, kPartFlashBytes], RAM in
/// [0, kPartSramBytes]. Checks what has been decoded so far (a report before finish: its calibration and
/// updates).
std::string pil_report_problem(const PilReport& report, const PilImageFacts& facts);

/// Removes the private directories of PIL sessions whose process is gone (killed with SIGKILL, or on a
/// crashed machine's earlier boot) from `tmpdir`, and returns their paths. A directory is removed only
/// when all of these hold: its name is exactly quadtrack-pil-XXXXXX (six letters or digits, mkdtemp's), it
/// is a directory and not a symbolic link, owned by this user, and its `owner` record names this host and
/// either an earlier boot of it, or this boot and PID namespace and a pid that is not running or runs
/// another process (its start time differs: the pid was reused). Anything unknown — no record, another
/// host or namespace, /proc unreadable — keeps the directory.
std::vector<std::filesystem::path> reap_stale_pil_dirs(const std::filesystem::path& tmpdir);
/// The `owner` record of this process, as a session writes it.
std::string pil_owner_record();

struct PilOptions {
  std::string qemu = "qemu-system-arm";
  std::filesystem::path image;  ///< the mps2-an386 PIL image (qt_pil_an386.elf)
  double timeout_s = 20.0;      ///< the longest wait for one reply, and for QEMU's start
};

class PilSession {
 public:
  explicit PilSession(const PilOptions& options);
  ~PilSession();
  PilSession(const PilSession&) = delete;
  PilSession& operator=(const PilSession&) = delete;

  /// qt_core_init on the target; returns its code. Also reads the SysTick calibration.
  int init(const std::vector<std::uint8_t>& blob);
  int reset(const qt_estimate& e);
  /// One update: the core's code, its command and the SysTick ticks qt_core_update took. `setpoint`: the
  /// image's qt_setpoint (CoreSetpoint::pack for its horizons).
  int update(const qt_estimate& e, const std::vector<float>& setpoint, std::int64_t t_us, std::uint32_t allocation,
             qt_command& out, std::uint32_t& ticks);

  /// Loads the blob into a hook on the target (1: qt_cf_init with `output`, 2: qt_px4_init); returns its code.
  int hook_init(std::uint32_t hook, std::uint32_t output, const std::vector<std::uint8_t>& blob);
  /// What a hook call gave back: its result, the hook's last command (for the log and flags) and the ticks
  /// the call took.
  struct HookReply {
    int result = 0;
    qt_command command{};
    std::uint32_t ticks = 0;
  };
  /// One Crazyflie stabilizer tick: qt_cf_update on the target.
  HookReply crazyflie_tick(const stacks::CrazyflieInputs& in, std::uint32_t tick, qt_cf_control_t& control);
  /// One PX4 gyro sample: qt_px4_update (after qt_px4_allocator_status when `status` has bit 3).
  HookReply px4_sample(const stacks::Px4Inputs& in, std::uint32_t status, qt_px4_thrust_setpoint& thrust,
                       qt_px4_torque_setpoint& torque);
  /// Ends the image; returns {stack bytes used (painted), stack size}. The session is closed after it.
  std::array<std::uint32_t, 2> finish();

  /// Instructions per SysTick tick, measured at init (40 on mps2-an386 under -icount shift=0).
  double instructions_per_tick() const { return report_.instructions_per_tick(); }
  /// What the image has reported so far.
  const PilReport& report() const { return report_; }

 private:
  void start();  ///< the pipes, QEMU, and the wait for the image to open its channel
  std::vector<std::uint8_t> exchange(std::uint32_t type, const void* payload, std::uint32_t bytes);
  void read_exact(void* to, std::size_t n);
  [[noreturn]] void fail(const std::string& what);
  void close();

  PilOptions options_;
  std::filesystem::path dir_;
  int pid_ = -1, to_image_ = -1, from_image_ = -1;
  std::uint32_t sequence_ = 0;
  PilReport report_;
};

/// A percentile summary {p50, p99, max} of per-update instruction counts, with bounded memory: a count of
/// each tick value below 65,536 ticks (2.6 million instructions), the rest in one overflow bucket.
class InstructionCounts {
 public:
  void add(std::uint32_t ticks);
  std::uint64_t count() const { return n_; }
  /// {p50, p99, max} in instructions (ticks × per_tick); null when nothing was counted.
  nlohmann::json summary(double per_tick) const;

 private:
  std::vector<std::uint64_t> histogram_ = std::vector<std::uint64_t>(65536, 0);
  std::uint64_t n_ = 0, overflow_ = 0;
  std::uint32_t max_ = 0;
};

/// The paper's cascade on the target: a Controller whose update is an exchange with the image.
class PilController final : public Controller {
 public:
  /// `feedforward_lead_s`: the exported blob's lead, for the preview's entry 0 (core_setpoint); (n2, nu): the
  /// image's horizons.
  PilController(PilSession& session, double inner_period_s, double outer_dt_s, double hover_thrust_n, bool rotors,
                double feedforward_lead_s, int n2, int nu);

  void reset(const VehicleState& s, double t_s) override;
  PreviewRequest preview_wanted(double t_s) const override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  void allocation_result(const AllocationFeedback& feedback) override;
  double period_s() const override { return inner_period_s_; }
  std::string name() const override { return "underactuated_hinf_f32"; }

  /// Instructions per update: all of them, with the MPC, and the inner law's alone.
  const InstructionCounts& every_call() const { return every_; }
  const InstructionCounts& mpc_updates() const { return mpc_; }
  const InstructionCounts& inner_updates() const { return inner_; }
  /// schedule: spread: the MPC instants whose step had not ended, which flew the fallback (QT_CMD_OUTER_LATE).
  std::uint64_t outer_late_updates() const { return outer_late_; }

 private:
  PilSession& session_;
  double inner_period_s_, outer_dt_s_, hover_thrust_n_;
  std::int64_t outer_period_us_;
  bool rotors_;
  double lead_s_ = 0.0;
  int n2_, nu_;
  std::vector<float> packed_;  ///< the image's qt_setpoint, packed for its horizons
  std::int64_t last_period_ = INT64_MIN;
  std::uint32_t allocation_ = 0;
  CommandHold hold_;
  InstructionCounts every_, mpc_, inner_;
  std::uint64_t outer_late_ = 0;
};

/// A controller flown with only what a stack's setpoint carries (stacks::carried_setpoint, and no
/// preview): the host's comparator of a flight through a hook, so that the double run and the hook's core
/// have the same reference information and their ISE difference is float32 and the hook's conversions.
class CarriedSetpointController final : public Controller {
 public:
  explicit CarriedSetpointController(std::unique_ptr<Controller> inner) : inner_(std::move(inner)) {}
  void reset(const VehicleState& estimate, double t_s) override { inner_->reset(estimate, t_s); }
  PreviewRequest preview_wanted(double) const override { return {}; }
  ControlOutput update(const VehicleState& estimate, const Setpoint& setpoint, const SetpointPreview*, double t_s) override {
    return inner_->update(estimate, stacks::carried_setpoint(setpoint), nullptr, t_s);
  }
  void allocation_result(const AllocationFeedback& feedback) override { inner_->allocation_result(feedback); }
  double period_s() const override { return inner_->period_s(); }
  std::string name() const override { return inner_->name(); }

 private:
  std::unique_ptr<Controller> inner_;
};

/// Which side of the image a flight drives: the core's C interface, or a flight stack's hook.
enum class PilHook { core, crazyflie, px4 };
/// "core", "crazyflie", "px4".
const char* to_string(PilHook h);

/// How the host plays the stack in a flight through a hook.
struct PilStackOptions {
  PilHook hook = PilHook::crazyflie;
  /// Crazyflie: QT_CF_FORCE_TORQUE (controlModeForceTorque) or QT_CF_FORCE (controlModeForce).
  int crazyflie_output = QT_CF_FORCE_TORQUE;
  /// PX4: vehicle_angular_velocity's rate [Hz] (the controller's call rate), and the rates vehicle_attitude
  /// and vehicle_local_position are refreshed at (each a whole divisor of the gyro's).
  double px4_gyro_hz = 1000.0, px4_attitude_hz = 250.0, px4_position_hz = 250.0;
  /// PX4: the largest deviation of a gyro sample's timestamp from its nominal time [µs] (uniform, seeded).
  /// With the gyro at the core's inner rate a jittered sample can land in its predecessor's period, which
  /// the hook then skips (it counts periods from the first sample); give the gyro a faster rate with jitter.
  int px4_jitter_us = 0;
  /// The exported vehicle's rotor table, for the stack's outputs (Force mode, PX4's normalisation).
  stacks::RotorTable rotors;
};

/// The paper's cascade behind a flight stack's hook on the target, called as the stack calls it: the
/// Crazyflie's stabilizer at 1 kHz from tick 1, or PX4's module once per gyro sample with the attitude and
/// local position at their own rates. The plant is driven by the hook's outputs, converted back with the
/// exported vehicle's rotor table; commands between the hook's updates are the stack's last.
class HookPilController final : public Controller {
 public:
  HookPilController(PilSession& session, const std::vector<std::uint8_t>& blob, const PilStackOptions& options,
                    double hover_thrust_n);

  void reset(const VehicleState& s, double t_s) override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  void allocation_result(const AllocationFeedback& feedback) override;
  double period_s() const override;
  std::string name() const override { return "underactuated_hinf_f32"; }

  /// Instructions of every hook call, and of those that ran the core: with the MPC, and the inner law's alone.
  const InstructionCounts& every_call() const { return every_; }
  const InstructionCounts& mpc_updates() const { return mpc_; }
  const InstructionCounts& inner_updates() const { return inner_; }
  /// schedule: spread: the MPC instants whose step had not ended, which flew the fallback (QT_CMD_OUTER_LATE).
  std::uint64_t outer_late_updates() const { return outer_late_; }

 private:
  PilSession& session_;
  std::vector<std::uint8_t> blob_;
  PilStackOptions options_;
  Eigen::Vector4d authority_;
  double hover_thrust_n_;
  std::uint32_t tick_ = 0;   ///< the Crazyflie's stabilizer tick of the last call
  std::uint64_t sample_ = 0; ///< PX4: gyro samples sent
  std::uint32_t status_ = 0; ///< PX4: the allocator's flags for the next sample (bit 3: one arrived)
  std::uint64_t jitter_state_ = 0;
  stacks::Px4Inputs px4_last_{};  ///< the attitude and local position last published
  qt_cf_control_t cf_control_{};
  qt_px4_thrust_setpoint thrust_{};
  qt_px4_torque_setpoint torque_{};
  ControlOutput last_;
  InstructionCounts every_, mpc_, inner_;
  std::uint64_t outer_late_ = 0;
};

}  // namespace quadtrack
