#include "io/outputs.hpp"

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/scenario_writer.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

const std::string& trajectory_csv_header() {
  static const std::string h =
      "t,x,y,z,phi,theta,psi,vx,vy,vz,phi_dot,theta_dot,psi_dot,x_ref,y_ref,z_ref,phi_ref,theta_ref,psi_ref,"
      "U1_cmd,tau_phi_cmd,tau_theta_cmd,tau_psi_cmd,U1,tau_phi,tau_theta,tau_psi,"
      "dist_fx,dist_fy,dist_fz,dist_mx,dist_my,dist_mz,rotor_1,rotor_2,rotor_3,rotor_4,saturated,tilt_clamped";
  return h;
}

void write_trajectory_csv(std::ostream& os, const SimResult& sim, long every) {
  os << trajectory_csv_header() << '\n';
  // std::to_chars (shortest round-trip algorithms, no locale) is several times faster than printf.
  char buf[64];
  auto put = [&](double v) {
    buf[0] = ',';
    const auto res = std::to_chars(buf + 1, buf + sizeof buf, v, std::chars_format::general, 9);
    os.write(buf, res.ptr - buf);
  };
  const std::size_t n = sim.record.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (i % static_cast<std::size_t>(every) != 0 && i + 1 != n) continue;
    const Sample& s = sim.record[i];
    const auto res = std::to_chars(buf, buf + sizeof buf, s.t, std::chars_format::fixed, 6);
    os.write(buf, res.ptr - buf);
    for (int k = 0; k < 3; ++k) put(s.state.position_m[k]);
    for (int k = 0; k < 3; ++k) put(s.state.euler_rad[k]);
    for (int k = 0; k < 3; ++k) put(s.state.velocity_mps[k]);
    for (int k = 0; k < 3; ++k) put(s.state.euler_rate_radps[k]);
    for (int k = 0; k < 3; ++k) put(s.position_ref[k]);
    for (int k = 0; k < 3; ++k) put(s.euler_ref[k]);
    for (int k = 0; k < 4; ++k) put(s.command[k]);
    for (int k = 0; k < 4; ++k) put(s.applied[k]);
    for (int k = 0; k < 6; ++k) put(s.disturbance[k]);
    for (int k = 0; k < 4; ++k) put(s.rotor_thrust_n[k]);
    os << ',' << int(s.saturated) << ',' << int(s.tilt_clamped) << '\n';
  }
}

nlohmann::json metrics_json(const RunOutput& run) {
  using nlohmann::json;
  auto per_state = [](const std::array<double, 6>& v) {
    json j = json::object();
    for (int i = 0; i < 6; ++i) j[kStateNames[i]] = v[i];
    return j;
  };
  json j;
  j["scenario"] = run.scenario.name;
  j["controller"] = to_string(run.scenario.controller);
  j["status"] = to_string(run.sim.status.code);
  j["status_reason"] = run.sim.status.reason;
  j["status_time_s"] = run.sim.status.time_s;
  j["duration_s"] = run.sim.record.empty() ? 0.0 : run.sim.record.back().t;
  j["metrics_window_s"] = {run.metrics.t_start_s, run.metrics.t_end_s};
  j["ise"] = per_state(run.metrics.ise);
  j["iae"] = per_state(run.metrics.iae);
  j["rmse"] = per_state(run.metrics.rmse);
  j["max_abs_error"] = per_state(run.metrics.max_abs_error);
  json inertia = json::array();
  for (int r = 0; r < 3; ++r)
    inertia.push_back({run.plant.inertia_kgm2(r, 0), run.plant.inertia_kgm2(r, 1), run.plant.inertia_kgm2(r, 2)});
  j["plant"] = {{"mass_kg", run.plant.mass_kg}, {"inertia_kgm2", inertia}};
  const double steps = static_cast<double>(run.sim.record.size());
  j["saturated_fraction"] = steps > 0 ? run.sim.saturated_steps / steps : 0.0;
  j["tilt_clamped_fraction"] = steps > 0 ? run.sim.tilt_clamped_steps / steps : 0.0;
  j["wall_time_s"] = run.wall_time_s;
  return j;
}

AtomicDirectory::AtomicDirectory(fs::path target) : target_(std::move(target)) {
  if (target_.filename().empty()) target_ = target_.parent_path();
  const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  fs::create_directories(parent);
  std::string name = target_.filename().string();
  name.insert(0, 1, '.');
  name.append(".partial-").append(std::to_string(::getpid()));
  staging_ = parent / name;
  fs::remove_all(staging_);
  fs::create_directory(staging_);
}

AtomicDirectory::~AtomicDirectory() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void AtomicDirectory::commit() {
  const fs::path old = staging_.string() + ".old";
  std::error_code ec;
  fs::remove_all(old, ec);
  const bool had = fs::exists(target_);
  if (had) fs::rename(target_, old);
  fs::rename(staging_, target_);
  committed_ = true;
  if (had) fs::remove_all(old, ec);
}

void write_file_atomic(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary);
    f << content;
    f.close();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot write " + path.string());
    }
  }
  fs::rename(tmp, path);
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void copy_file_atomic(const fs::path& from, const fs::path& to) { write_file_atomic(to, read_file(from)); }

void write_from_template(const fs::path& template_file, const std::string& marker, const std::string& body,
                         const fs::path& to) {
  std::string text = read_file(template_file);
  const auto pos = text.find(marker);
  if (pos == std::string::npos) throw std::runtime_error(template_file.string() + " has no " + marker + " marker");
  text.replace(pos, marker.size(), body);
  write_file_atomic(to, text);
}

void write_run_files(const fs::path& dir, const RunOutput& run, bool with_log) {
  const long every = std::max(1L, std::lround(1.0 / (run.scenario.log_rate_hz * run.scenario.sim_dt_s)));
  if (with_log) {
    std::ofstream f(dir / "trajectory.csv", std::ios::binary);
    std::vector<char> buffer(1 << 20);
    f.rdbuf()->pubsetbuf(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    write_trajectory_csv(f, run.sim, every);
    f.close();
    if (!f) throw std::runtime_error("cannot write " + (dir / "trajectory.csv").string());
  }
  write_file_atomic(dir / "metrics.json", metrics_json(run).dump(2) + "\n");
  write_file_atomic(dir / "scenario.yaml", scenario_to_yaml(run.scenario));
}

void write_run_directory(const fs::path& dir, const RunOutput& run, bool with_log) {
  AtomicDirectory out(dir);
  write_run_files(out.staging(), run, with_log);
  out.commit();
}

}  // namespace quadtrack
