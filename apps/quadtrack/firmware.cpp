// `quadtrack export` and `quadtrack pil`: the firmware core's parameter blob, and the core flown
// processor-in-the-loop under QEMU against this process's plant.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <regex>
#include <sstream>

#include "commands.hpp"
#include "control/cascade_f32.hpp"
#include "control/core_params.hpp"
#include "experiments/compare.hpp"
#include "experiments/controllers.hpp"
#include "experiments/report_data.hpp"
#include "experiments/runner.hpp"
#include "io/outputs.hpp"
#include "io/pil.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"

namespace quadtrack {

namespace {

/// The core's blob for a scenario of the paper's cascade (either precision), at its horizons.
CoreExport scenario_core_export(const Scenario& s, const std::string& file) {
  if (s.controller != "underactuated_hinf" && s.controller != "underactuated_hinf_f32")
    throw std::invalid_argument(file + ": controller.type = " + s.controller +
                                ": the firmware core is the paper's cascade (underactuated_hinf or underactuated_hinf_f32)");
  try {
    return firmware_core_export(s);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(file + ": " + e.what());
  }
}

std::string hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "%08x", v);
  return b;
}

nlohmann::json blob_json(const Scenario& s, const CoreExport& p) {
  const std::vector<std::uint8_t>& blob = p.blob;
  std::uint32_t crc = 0;
  std::memcpy(&crc, blob.data() + 12, 4);
  return {{"scenario", s.name},
          {"format", "qt_core parameter blob (firmware/core/include/qt_core/blob.hpp)"},
          {"version", qt_core::kBlobVersion},
          {"bytes", blob.size()},
          {"crc32", hex32(crc)},
          {"horizon_N2", p.horizon_N2},
          {"control_horizon_Nu", p.control_horizon_Nu},
          {"inner_period_us", p.inner_period_us},
          {"outer_period_us", p.outer_period_us},
          {"rotor_authority", p.rotor_authority},
          {"prefilter", p.prefilter},
          {"files", {"qt_params.bin", "qt_params.h"}}};
}

/// The sizes of a Cortex-M image's sections, from arm-none-eabi-size -A: flash (vector table, code, read-only
/// data, the parameter section, the data image) and RAM (data, bss; the stack apart).
std::pair<long, long> image_sizes(const std::string& elf) {
  std::string out;
  ProcessOptions po;
  po.output = &out;
  if (run_process({"arm-none-eabi-size", "-A", elf}, po) != 0)
    throw PilError("pil: arm-none-eabi-size -A " + elf + " failed: " + out);
  long flash = 0, ram = 0;
  std::istringstream in(out);
  std::string name;
  long size = 0, addr = 0;
  for (std::string line; std::getline(in, line);) {
    std::istringstream l(line);
    if (!(l >> name >> size >> addr)) continue;
    if (name == ".isr_vector" || name == ".text" || name == ".qt_params" || name == ".ARM.exidx" ||
        name == ".init_array" || name == ".data")
      flash += size;
    if (name == ".data" || name == ".bss") ram += size;
  }
  return {flash, ram};
}

std::string symbol_table(const std::string& elf) {
  std::string out;
  ProcessOptions po;
  po.output = &out;
  if (run_process({"arm-none-eabi-nm", elf}, po) != 0) throw PilError("pil: arm-none-eabi-nm " + elf + " failed: " + out);
  return out;
}

/// The soft-double helpers (__aeabi_d*, the float/int ↔ double conversions) an image links.
std::vector<std::string> soft_double_symbols(const std::string& elf) {
  static const std::regex soft(R"(^(__aeabi_d\w*|__aeabi_(f|i|l|ui|ul)2d)$)");
  std::vector<std::string> found;
  std::istringstream in(symbol_table(elf));
  for (std::string line; std::getline(in, line);) {
    const std::string sym = line.substr(line.find_last_of(' ') + 1);
    if (std::regex_match(sym, soft)) found.push_back(sym);
  }
  return found;
}

/// The stack an image was linked with: _estack − _sstack (firmware/ld/*.ld), from its symbol table.
std::uint32_t linked_stack_bytes(const std::string& elf) {
  std::optional<unsigned long> start, end;
  std::istringstream in(symbol_table(elf));
  for (std::string line; std::getline(in, line);) {
    std::istringstream l(line);
    std::string address, type, name;
    if (!(l >> address >> type >> name) || (name != "_sstack" && name != "_estack")) continue;
    (name == "_sstack" ? start : end) = std::stoul(address, nullptr, 16);
  }
  if (!start || !end || *end <= *start || *end - *start > 0xFFFFFFFFul)
    throw PilError("pil: " + elf + " has no stack between _sstack and _estack (not a quadtrack PIL image)");
  return static_cast<std::uint32_t>(*end - *start);
}

/// An instruction-count summary for the closing lines: its median and p99, or "none" for no update.
std::string counts_text(const nlohmann::json& c) {
  if (c.is_null()) return "none";
  std::ostringstream os;
  os << "p50 " << c["p50"] << " p99 " << c["p99"];
  return os.str();
}

double position_ise(const RunOutput& r) { return r.metrics.ise[0] + r.metrics.ise[1] + r.metrics.ise[2]; }

nlohmann::json ise_json(const RunOutput& r) {
  return {{"x", r.metrics.ise[0]}, {"y", r.metrics.ise[1]}, {"z", r.metrics.ise[2]}, {"position", position_ise(r)},
          {"status", to_string(r.sim.status.code)}, {"outcome", outcome(r)}};
}

}  // namespace

int cmd_export_horizons(const std::string& file, const std::vector<std::string>& sets) {
  const Scenario s = load_scenario(file, sets);
  try {
    check_core_horizons(s.outer.horizon_N2, s.outer.control_horizon_Nu);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(file + ": " + e.what());
  }
  std::cout << s.outer.horizon_N2 << " " << s.outer.control_horizon_Nu << "\n";
  return 0;
}

int cmd_export(const std::string& file, const std::vector<std::string>& sets, const std::string& out) {
  const Scenario s = load_scenario(file, sets);
  const CoreExport p = scenario_core_export(s, file);
  const std::vector<std::uint8_t>& blob = p.blob;
  AtomicDirectory target(out, "export", {file});
  write_file_atomic(target.staging() / "qt_params.bin", std::string(blob.begin(), blob.end()));
  write_file_atomic(target.staging() / "qt_params.h", core_blob_header(blob, "qt_params", "scenario " + s.name));
  const nlohmann::json j = blob_json(s, p);
  write_file_atomic(target.staging() / "export.json", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  target.manifest()["scenario"] = s.name;
  target.commit();
  std::cout << s.name << ": " << blob.size() << " bytes, CRC-32 " << j["crc32"].get<std::string>() << ", N2 = " << p.horizon_N2
            << ", Nu = " << p.control_horizon_Nu << "\n  wrote " << out << "/{qt_params.bin,qt_params.h,export.json}\n";
  return 0;
}

namespace {

/// The stack's side of a flight through a hook, from the options, checked against the scenario.
PilStackOptions stack_options(const PilCommandOptions& o, const Scenario& s, PilHook hook) {
  PilStackOptions st;
  st.hook = hook;
  st.crazyflie_output = o.cf_output == "force" ? QT_CF_FORCE : QT_CF_FORCE_TORQUE;
  {
    std::istringstream in(o.px4_rates);
    char c1 = 0, c2 = 0;
    double g = 0, a = 0, l = 0;
    if (!(in >> g >> c1 >> a >> c2 >> l) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() || !(g > 0) || !(a > 0) || !(l > 0) ||
        !std::isfinite(g) || !std::isfinite(a) || !std::isfinite(l))
      throw std::invalid_argument("--px4-rates " + o.px4_rates + ": expected three positive rates GYRO,ATTITUDE,POSITION [Hz]");
    for (double r : {a, l})
      if (std::abs(g / r - std::round(g / r)) > 1e-9 * (g / r) || g / r < 1.0 - 1e-12)
        throw std::invalid_argument("--px4-rates " + o.px4_rates + ": the attitude's and local position's rates must divide the gyro's");
    st.px4_gyro_hz = g, st.px4_attitude_hz = a, st.px4_position_hz = l;
  }
  st.px4_jitter_us = o.px4_jitter_us;
  const PlantParams plant = s.plant_params();
  const bool rotors = plant.actuator.mode == ActuatorMode::rotors;
  if (hook == PilHook::px4 && !rotors)
    throw std::invalid_argument(o.scenario + ": --hook px4 normalises by the rotors' authority, and plant.actuator.mode is "
                                "wrench (no rotor table): fly a scenario with rotors (e.g. scenarios/rotor_helix.yaml)");
  if (hook == PilHook::crazyflie && st.crazyflie_output == QT_CF_FORCE && !rotors)
    throw std::invalid_argument(o.scenario + ": --cf-output force mixes to the rotors, and plant.actuator.mode is wrench "
                                "(no rotor table): fly a scenario with rotors, or --cf-output force_torque");
  if (hook == PilHook::crazyflie) {
    const double ticks = 1e6 / s.inner.rate_hz / QT_CF_TICK_US;
    if (std::abs(ticks - std::round(ticks)) > 1e-9 * ticks || ticks < 1.0 - 1e-12) {
      std::ostringstream os;
      os << o.scenario << ": controller.inner.rate_hz = " << s.inner.rate_hz
         << ": the Crazyflie hook runs the core at whole 1 ms stabilizer ticks (1000 Hz, 500 Hz, ...)";
      throw std::invalid_argument(os.str());
    }
  }
  if (rotors) {
    const Actuator actuator(plant.actuator, plant.arm_length_m);  // the exported vehicle's rotor table
    st.rotors.allocation = actuator.allocation_inverse().inverse();
    st.rotors.rotor_min_n = actuator.rotor_thrust_min();
    st.rotors.rotor_max_n = actuator.rotor_thrust_max();
  }
  return st;
}

}  // namespace

int cmd_pil(const PilCommandOptions& o) {
  Scenario s = load_scenario(o.scenario, o.sets);
  const CoreExport p = scenario_core_export(s, o.scenario);
  const PilHook hook = o.hook == "crazyflie" ? PilHook::crazyflie : o.hook == "px4" ? PilHook::px4 : PilHook::core;
  if (o.hook != "core" && hook == PilHook::core) throw std::invalid_argument("--hook " + o.hook + ": expected core, crazyflie or px4");
  for (const auto& [what, path] : {std::pair<const char*, const std::string&>{"--firmware", o.firmware}, {"--core-image", o.core_image}})
    if (!std::filesystem::is_regular_file(path))
      throw std::invalid_argument(std::string(what) + " " + path + ": no such file (scripts/pil.sh builds the images)");
  const PilStackOptions stack_opts = stack_options(o, s, hook);
  s.controller = "underactuated_hinf_f32";  // what the image flies
  const std::vector<std::uint8_t>& blob = p.blob;
  AtomicDirectory target(o.out, "pil", {o.scenario, o.firmware, o.core_image});

  // The references: the double controller, and the same float32 core on this host, each with the reference
  // information the flight's core gets: through a hook, what the stack's setpoint carries (no preview, no
  // jerk or snap: the present acceleration held); through the core's interface, the preview and the
  // setpoint to snap. With the full preview the double run is flown too, for what a hook's missing
  // preview costs.
  const bool carried = hook != PilHook::core;
  const Scenario host_s = with_controller(s, "underactuated_hinf");
  auto comparator = [&](const Scenario& sc) {
    if (!carried) return run_scenario(sc, Record::none);
    CarriedSetpointController c(make_controller(sc));
    return run_scenario(sc, Record::none, nullptr, nullptr, &c);
  };
  const RunOutput host = comparator(host_s);
  const RunOutput host_f32 = comparator(s);
  const std::optional<RunOutput> host_full =
      carried ? std::optional<RunOutput>(run_scenario(host_s, Record::none)) : std::nullopt;

  const auto [flash, ram] = image_sizes(o.core_image);
  std::vector<std::string> soft = soft_double_symbols(o.core_image);
  for (const std::string& sym : soft_double_symbols(o.firmware)) soft.push_back(sym);

  PilOptions po;
  po.qemu = o.qemu;
  po.image = o.firmware;
  po.timeout_s = o.timeout_s;
  PilSession session(po);
  const int init = hook == PilHook::core ? session.init(blob)
                                         : session.hook_init(hook == PilHook::crazyflie ? 1u : 2u,
                                                             static_cast<std::uint32_t>(stack_opts.crazyflie_output), blob);
  // A calibration the emulator cannot give would make every count wrong: refused before the flight.
  if (const std::string why = pil_report_problem(session.report(), {0, flash, ram}); !why.empty()) throw PilError("pil: " + why);
  if (init != QT_CORE_OK)
    throw PilError(std::string("pil: ") + (hook == PilHook::core ? "qt_core_init" : hook == PilHook::crazyflie ? "qt_cf_init" : "qt_px4_init") +
                   " on the target: " + qt_core_error_string(init) +
                   (init == QT_CORE_WRONG_HORIZON || init == QT_CORE_BAD_SIZE
                        ? " (the image is built for other horizons: scripts/pil.sh builds one per (N2, Nu))"
                        : ""));
  const auto authority = rotor_authority(s.plant.actuator);
  const double hover = s.vehicle.mass_kg * s.vehicle.gravity_mps2;
  PilController core_controller(session, 1.0 / s.inner.rate_hz, s.outer.dt_s, hover, authority.has_value(),
                                s.outer.feedforward_lead_s, p.horizon_N2, p.control_horizon_Nu);
  HookPilController hook_controller(session, blob, stack_opts, hover);
  Controller& controller = hook == PilHook::core ? static_cast<Controller&>(core_controller) : hook_controller;
  std::optional<CsvLogSink> csv;
  csv.emplace(target.staging() / "trajectory.csv", log_every(s));
  const RunOutput pil = run_scenario(s, Record::none, &*csv, nullptr, &controller);
  csv->close();
  const auto stack = session.finish();
  // Nothing the image reported is written before all of it is known to be possible.
  PilImageFacts facts;
  facts.linked_stack_bytes = linked_stack_bytes(o.firmware);
  facts.flash_bytes = flash;
  facts.ram_bytes = ram;
  if (const std::string why = pil_report_problem(session.report(), facts); !why.empty()) throw PilError("pil: " + why);
  write_run_files(target.staging(), pil, false);

  const double per_tick = session.instructions_per_tick();
  const double ise_fw = position_ise(pil), ise_host = position_ise(host);
  const double diff = ise_host > 0 ? std::abs(ise_fw - ise_host) / ise_host : std::abs(ise_fw - ise_host);
  nlohmann::json j;
  j["quadtrack"] = build_identity();
  j["scenario"] = s.name;
  j["status"] = to_string(pil.sim.status.code);
  j["status_reason"] = pil.sim.status.reason;
  j["outcome"] = outcome(pil);  // docs/conventions.md, "Outcomes"
  // The share of the flight's steps with the tilt clamp active (metrics.json's tilt_clamped_fraction): with
  // the constrained QP, the steps whose QP fell back to the clamp. The core's flags mark a clamp, not the
  // QP's active set, so how often its constraints bind is not recorded.
  j["tilt_clamped_fraction"] =
      pil.sim.steps > 0 ? static_cast<double>(pil.sim.tilt_clamped_steps) / static_cast<double>(pil.sim.steps) : 0.0;
  j["blob_bytes"] = blob.size();
  j["blob_crc32"] = blob_json(s, p)["crc32"];
  j["horizon_N2"] = p.horizon_N2;
  j["control_horizon_Nu"] = p.control_horizon_Nu;
  j["hook"] = to_string(hook);
  if (hook == PilHook::crazyflie)
    j["stack"] = {{"calls", "controllerOutOfTree at 1 kHz from tick 1"},
                  {"output", stack_opts.crazyflie_output == QT_CF_FORCE ? "controlModeForce" : "controlModeForceTorque"}};
  if (hook == PilHook::px4)
    j["stack"] = {{"calls", "one qt_px4_update per vehicle_angular_velocity sample"},
                  {"gyro_hz", stack_opts.px4_gyro_hz}, {"attitude_hz", stack_opts.px4_attitude_hz},
                  {"local_position_hz", stack_opts.px4_position_hz}, {"timestamp_jitter_us", stack_opts.px4_jitter_us}};
  j["machine"] = "QEMU mps2-an386 (Cortex-M4 with FPU), -icount shift=0";
  j["flash_bytes"] = flash;
  j["ram_bytes"] = ram;
  j["sizes_from"] = "the core image linked for the STM32F405 (" + std::filesystem::path(o.core_image).filename().string() + ")";
  j["stack_bytes"] = stack[0];
  j["stack_size_bytes"] = stack[1];
  j["stack_measured"] = "painted: the deepest word of the PIL image's stack no longer holding the paint, after the flight";
  j["soft_double_symbols"] = soft;
  // A flight runs one tilt handling: its MPC steps count as `mpc` (clamp) or `mpc_constrained` (the QP).
  const bool constrained = s.outer.tilt_handling == TiltHandling::constrained;
  const bool via_hook = hook != PilHook::core;
  const InstructionCounts& mpc_c = via_hook ? hook_controller.mpc_updates() : core_controller.mpc_updates();
  const InstructionCounts& inner_c = via_hook ? hook_controller.inner_updates() : core_controller.inner_updates();
  const InstructionCounts& every_c = via_hook ? hook_controller.every_call() : core_controller.every_call();
  const nlohmann::json mpc_counts = mpc_c.summary(per_tick);
  j["instructions"] = {{"every_update", every_c.summary(per_tick)},
                       {"inner", inner_c.summary(per_tick)},
                       {"mpc", constrained ? nlohmann::json(nullptr) : mpc_counts},
                       {"mpc_constrained", constrained ? mpc_counts : nlohmann::json(nullptr)}};
  j["tilt_handling"] = constrained ? "constrained" : "clamp";
  j["schedule"] = s.outer.schedule == OuterSchedule::spread ? "spread" : "immediate";
  // spread: the MPC instants whose step had not ended when they came (none when every update is called).
  j["outer_late_updates"] = via_hook ? hook_controller.outer_late_updates() : core_controller.outer_late_updates();
  j["instructions_note"] = std::string(via_hook ? "per hook call (qt_cf_update, or qt_px4_update with the allocator status "
                                                   "before it when one came), counted with SysTick around it (resolution: one "
                                                   "tick); every_update: every call the stack makes, whether it runs the core "
                                                   "or not; inner, mpc and mpc_constrained: the calls that ran it; "
                                                 : "per qt_core_update call, counted with SysTick around it (resolution: one "
                                                   "tick); every_update: all of them; ") +
                           "mpc and "
                           "mpc_constrained: the updates that ran the MPC (the inner law included), with the tilt clamp or "
                           "the QP; the other is null (a flight runs one; set controller.outer.tilt_handling for the other)";
  j["instructions_per_tick"] = per_tick;
  j["ise_firmware"] = ise_json(pil);
  j["ise_host"] = ise_json(host);
  j["ise_host_f32"] = ise_json(host_f32);
  j["position_ise_difference"] = diff;
  // What the comparators (ise_host, ise_host_f32) were given, and, through a hook, the double run with the
  // full preview: what the stack's missing preview costs, apart from the float32 and conversion difference.
  j["comparator_reference"] = carried ? "setpoint_carried" : "full_preview";
  j["comparator_reference_note"] =
      carried ? "the stack's setpoint as the hook gets it: position, velocity, acceleration, yaw and yaw rate; no jerk, "
                "snap, yaw acceleration or preview, so the MPC's horizon and the feedforward lead see the present "
                "acceleration held, as in the hook"
              : "the reference's preview at each MPC step and the setpoint to snap (the lead's Taylor series), as "
                "qt_core's interface takes them";
  if (host_full) {
    const double full = position_ise(*host_full);
    j["ise_host_full_preview"] = ise_json(*host_full);
    j["missing_preview_ise_change"] = full > 0 ? (ise_host - full) / full : 0.0;
  } else {
    j["ise_host_full_preview"] = nullptr;
    j["missing_preview_ise_change"] = nullptr;
  }
  j["targets"] = {
      {"inner_p99_instructions", 5000}, {"mpc_p99_instructions", 50000}, {"mpc_constrained_p99_instructions", 150000},
      {"flash_bytes", 65536}, {"ram_bytes", 16384}, {"stack_bytes", 4096}, {"position_ise_difference", 0.01}};
  write_file_atomic(target.staging() / "pil.json", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  target.manifest() = run_manifest(pil, "pil");
  target.commit();

  // A flight that ended early (diverged at its first update: no inner-only update) has counts of none.
  std::cout << s.name << " on QEMU mps2-an386 (" << to_string(hook) << ", N2 = " << p.horizon_N2 << ", Nu = "
            << p.control_horizon_Nu << "): " << j["outcome"].get<std::string>();
  if (!pil.sim.status.reason.empty()) std::cout << " (" << pil.sim.status.reason << " at t = " << pil.sim.status.time_s << " s)";
  std::cout << "\n  position ISE: firmware " << ise_fw
            << ", host double " << ise_host << " (difference " << 100.0 * diff << " %), host float32 " << position_ise(host_f32);
  if (host_full)
    std::cout << " (the hosts flew the stack's setpoint; the double run with the full preview: " << position_ise(*host_full) << ")";
  std::cout
            << "\n  instructions per update: every " << counts_text(j["instructions"]["every_update"]) << " max "
            << (j["instructions"]["every_update"].is_null() ? nlohmann::json("none") : j["instructions"]["every_update"]["max"])
            << "; inner " << counts_text(j["instructions"]["inner"]) << "; with the MPC "
            << counts_text(mpc_counts) << "\n  flash " << flash << " B, RAM " << ram << " B, stack " << stack[0]
            << " of " << stack[1] << " B, soft-double symbols " << soft.size() << "\n  wrote " << o.out
            << "/{pil.json,trajectory.csv,metrics.json,scenario.yaml}\n";
  return 0;
}

}  // namespace quadtrack
