#include "io/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "control/hinf_gains.hpp"

namespace quadtrack {

namespace {

std::string fmt(double v, const char* f = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Disturbance steps of a scenario, in time order, with what they act on.
struct Step {
  double t;
  std::string what;
  int state;     // the state the paper expects to see it in most (index into kStateNames)
  double value;  // N or N·m
};

std::vector<Step> steps_of(const Scenario& s) {
  static const char* names[6] = {"A_x (force x)", "A_y (force y)", "A_z (force z)",
                                 "A_p (roll moment)", "A_q (pitch moment)", "A_r (yaw moment)"};
  std::vector<Step> out;
  for (const Disturbance& d : s.disturbances) {
    for (int i = 0; i < 6; ++i) {
      const double v = i < 3 ? d.force_n[i] : d.moment_nm[i - 3];
      if (v != 0.0) out.push_back({d.t_s, names[i], i, v});
    }
  }
  std::sort(out.begin(), out.end(), [](const Step& a, const Step& b) { return a.t < b.t; });
  return out;
}

}  // namespace

WindowStats window_stats(const std::vector<Sample>& record, int state, double t0, double t1) {
  WindowStats w;
  long n = 0;
  for (const Sample& s : record) {
    if (s.t < t0 - 1e-9 || s.t > t1 + 1e-9) continue;
    const double e = tracking_errors(s)[state];
    w.mean += e;
    w.max_abs = std::max(w.max_abs, std::abs(e));
    ++n;
  }
  if (n > 0) w.mean /= n;
  return w;
}

double mean_attitude_setpoint(const std::vector<Sample>& record, int axis, double t0, double t1) {
  double sum = 0.0;
  long n = 0;
  for (const Sample& s : record) {
    if (s.t < t0 - 1e-9 || s.t > t1 + 1e-9) continue;
    sum += s.euler_ref[axis];
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

std::string metrics_table(const std::vector<const RunOutput*>& runs, const std::vector<std::string>& labels) {
  std::ostringstream os;
  os << "| metric | state |";
  for (const std::string& l : labels) os << " " << l << " |";
  os << "\n|---|---|";
  for (std::size_t i = 0; i < labels.size(); ++i) os << "---:|";
  os << "\n";
  const char* units[6] = {"m", "m", "m", "rad", "rad", "rad"};
  struct Row {
    const char* name;
    const char* unit_fmt;
    const std::array<double, 6> TrackingMetrics::*field;
  };
  const Row rows[4] = {{"ISE", "%s²·s", &TrackingMetrics::ise},
                       {"IAE", "%s·s", &TrackingMetrics::iae},
                       {"RMSE", "%s", &TrackingMetrics::rmse},
                       {"max abs", "%s", &TrackingMetrics::max_abs_error}};
  for (const Row& r : rows) {
    for (int i = 0; i < 6; ++i) {
      char unit[16];
      std::snprintf(unit, sizeof unit, r.unit_fmt, units[i]);
      os << "| " << r.name << " [" << unit << "] | " << kStateNames[i] << " |";
      for (const RunOutput* run : runs) os << " " << fmt((run->metrics.*r.field)[i]) << " |";
      os << "\n";
    }
  }
  return os.str();
}

std::string helix_report(const RunOutput& on, const RunOutput& off, const std::string& figures,
                         const std::string& figure_note) {
  const Scenario& s = on.scenario;
  std::ostringstream os;
  os << "## The helix experiment (paper section 6, Figs 3–7)\n\n";
  os << "Scenarios: `scenarios/" << on.scenario.name << ".yaml` (ω3 = " << on.scenario.inner.weights.omega3
     << ") and `scenarios/" << off.scenario.name << ".yaml` (ω3 = " << off.scenario.inner.weights.omega3
     << ", the paper's ablation). Plant: mass " << fmt(on.plant.mass_kg) << " kg (" << fmt(s.plant.mass_scale)
     << " × nominal), inertia " << fmt(s.plant.inertia_scale) << " × nominal with cross terms xy/xz/yz = "
     << fmt(s.plant.cross_inertia_kgm2[0]) << "/" << fmt(s.plant.cross_inertia_kgm2[1]) << "/"
     << fmt(s.plant.cross_inertia_kgm2[2]) << " kg·m², actuator `wrench` with U1 ∈ ["
     << fmt(s.plant.actuator.thrust_min_n) << ", " << fmt(s.plant.actuator.thrust_max_n) << "] N and |τ| ≤ "
     << fmt(s.plant.actuator.torque_max_nm[0]) << " N·m. RK4 at " << fmt(s.sim_dt_s * 1e3)
     << " ms, inner loop at " << fmt(s.inner.rate_hz) << " Hz, MPC every " << fmt(s.outer.dt_s)
     << " s. Status: " << to_string(on.sim.status.code) << " / " << to_string(off.sim.status.code) << ".\n\n";

  os << "### Metrics (full-rate record, " << fmt(on.metrics.t_start_s) << "–" << fmt(on.metrics.t_end_s)
     << " s)\n\n"
     << metrics_table({&on, &off}, {"ω3 = " + fmt(on.scenario.inner.weights.omega3),
                                     "ω3 = " + fmt(off.scenario.inner.weights.omega3)})
     << "\nφ and θ errors are taken against the prefiltered setpoints φ_d, θ_d that the inner loop "
        "tracks; ψ against ψ_d = π/3.\n\n";

  os << "### Figures\n\n";
  if (figures.empty()) {
    os << "_Figures were not drawn: " << figure_note << "_\n\n";
  } else {
    const char* figs[6][2] = {{"path3d", "Fig. 3 — path following"},
                              {"positions", "Fig. 4 — position (x, y, z)"},
                              {"position_errors", "Fig. 5 — position error"},
                              {"angles", "Fig. 6 — orientation (φ, θ, ψ)"},
                              {"angle_errors", "Fig. 7 — orientation error"},
                              {"inputs", "control inputs (U1, τ_φ, τ_θ, τ_ψ) — not a paper figure for the helix"}};
    for (const auto& f : figs) os << "**" << f[1] << "**\n\n![" << f[1] << "](" << figures << "_" << f[0] << ".png)\n\n";
  }

  // Settled errors before each next disturbance.
  const std::vector<Step> steps = steps_of(s);
  const double end = on.sim.record.empty() ? 0.0 : on.sim.record.back().t;
  os << "### Disturbance rejection\n\n"
        "Mean tracking error over the last second before the next disturbance (or the end of the run), "
        "after each step. Units m for x, y, z and rad for φ, θ, ψ.\n\n"
        "| step | at [s] | window [s] | run | x | y | z | φ | θ | ψ |\n|---|---:|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const double t_next = k + 1 < steps.size() ? steps[k + 1].t : end;
    const double t0 = t_next - 1.0, t1 = t_next;
    for (const RunOutput* r : {&on, &off}) {
      os << "| " << steps[k].what << " = " << fmt(steps[k].value) << " | " << fmt(steps[k].t) << " | "
         << fmt(t0) << "–" << fmt(t1) << " | ω3 = " << fmt(r->scenario.inner.weights.omega3) << " |";
      for (int i = 0; i < 6; ++i) os << " " << fmt(window_stats(r->sim.record, i, t0, t1).mean, "%+.2e") << " |";
      os << "\n";
    }
  }

  // Predicted steady offsets without integral action (hover approximation, nominal-model gains):
  // z: m_n (g − K_P e) = m_p g − A_z  →  e = ((m_n − m_p) g + A_z)/(m_n K_P,z), K_P,z = (ω2/ω1)/(m_n ωu²)
  // angles: τ = −M K_P e balances the moment M_d → e = M_d ωu² ω1/ω2 (independent of the inertia).
  const HinfWeights& w0 = off.scenario.inner.weights;
  const double mn = s.vehicle.mass_kg, mp = off.plant.mass_kg, g = s.vehicle.gravity_mps2;
  const double kpz = (w0.omega2 / w0.omega1) / (mn * w0.omega_u * w0.omega_u);
  double a_z = 0.0, t_az = 0.0;
  for (const Step& st : steps)
    if (st.state == 2) { a_z = st.value; t_az = st.t; }
  const double z_before = (mn - mp) * g / (mn * kpz);
  const double z_after = ((mn - mp) * g + a_z) / (mn * kpz);
  const double angle_offset = w0.omega_u * w0.omega_u * w0.omega1 / w0.omega2;
  auto settled = [&](const RunOutput& r, int state, double t_from) {
    return window_stats(r.sim.record, state, t_from, end).mean;
  };
  double t_roll = 0, t_pitch = 0, t_yaw = 0;
  for (const Step& st : steps) {
    if (st.state == 3) t_roll = st.t;
    if (st.state == 4) t_pitch = st.t;
    if (st.state == 5) t_yaw = st.t;
  }
  const double xy_max_on = std::max(window_stats(on.sim.record, 0, end - 5, end).max_abs,
                                    window_stats(on.sim.record, 1, end - 5, end).max_abs);
  const double xy_max_off = std::max(window_stats(off.sim.record, 0, end - 5, end).max_abs,
                                     window_stats(off.sim.record, 1, end - 5, end).max_abs);
  double worst_on_angle = 0.0, worst_on_z = 0.0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const double t_next = k + 1 < steps.size() ? steps[k + 1].t : end;
    for (int i = 3; i < 6; ++i)
      worst_on_angle = std::max(worst_on_angle, std::abs(window_stats(on.sim.record, i, t_next - 1, t_next).mean));
    worst_on_z = std::max(worst_on_z, std::abs(window_stats(on.sim.record, 2, t_next - 1, t_next).mean));
  }
  const double phi_shift = mean_attitude_setpoint(off.sim.record, 0, t_roll + 3, end) -
                           mean_attitude_setpoint(on.sim.record, 0, t_roll + 3, end);
  const double theta_shift = mean_attitude_setpoint(off.sim.record, 1, t_pitch + 3, end) -
                             mean_attitude_setpoint(on.sim.record, 1, t_pitch + 3, end);

  os << "\n### Against the paper's text\n\n"
        "The paper gives the helix results only as figures and prose; each claim is checked against a number "
        "computed from our runs (the analytic predictions use the nominal-model gains at hover).\n\n"
        "| paper (section 6) | ours | agrees? |\n|---|---|---|\n";
  auto verdict = [](bool ok) { return ok ? "yes" : "**no**"; };
  os << "| Figs 3–7: excellent tracking with disturbances on all six DOF (ω3 = 9) | after every step the mean "
        "error in the last second before the next one is at most "
     << fmt(worst_on_z, "%.1e") << " m in z and " << fmt(worst_on_angle, "%.1e")
     << " rad in φ, θ, ψ; max abs x, y error over the last 5 s " << fmt(xy_max_on, "%.1e") << " m | "
     << verdict(worst_on_z < 5e-3 && worst_on_angle < 5e-3 && xy_max_on < 1e-2) << " |\n";
  os << "| Fig. 5: the MPC's integral action gives null xy error under sustained xy disturbances, also with "
        "ω3 = 0 | max abs x, y error over the last 5 s with ω3 = 0: "
     << fmt(xy_max_off, "%.1e") << " m | " << verdict(xy_max_off < 1e-2) << " |\n";
  const double z_meas_before = window_stats(off.sim.record, 2, t_az - 2, t_az).mean;
  const double z_meas_after = settled(off, 2, end - 5);
  os << "| Fig. 5: with ω3 = 0 the altitude keeps a constant offset during the whole trajectory | z error "
     << fmt(z_meas_before, "%+.3f") << " m before A_z (predicted " << fmt(z_before, "%+.3f")
     << " m from the 40 % mass error alone), " << fmt(z_meas_after, "%+.3f") << " m after it (predicted "
     << fmt(z_after, "%+.3f") << " m) | "
     << verdict(std::abs(z_meas_after) > 0.05 && std::abs(z_meas_after - z_after) < 0.1 * std::abs(z_after)) << " |\n";
  const double phi_off = settled(off, 3, t_roll + 3), theta_off = settled(off, 4, t_pitch + 3),
               psi_off = settled(off, 5, t_yaw + 3);
  os << "| Figs 6–7: with ω3 = 0 the Euler angles keep steady-state errors | settled errors φ "
     << fmt(phi_off, "%+.3f") << ", θ " << fmt(theta_off, "%+.3f") << ", ψ " << fmt(psi_off, "%+.3f")
     << " rad after their moment steps (predicted ±" << fmt(angle_offset, "%.3f") << " rad each) | "
     << verdict(std::abs(phi_off) > 0.02 && std::abs(theta_off) > 0.02 && std::abs(psi_off) > 0.02) << " |\n";
  os << "| Figs 6–7: with ω3 = 0 the outer loop compensates by changing the φ and θ references | mean φ_d "
        "shifted by "
     << fmt(phi_shift, "%+.3f") << " rad and θ_d by " << fmt(theta_shift, "%+.3f")
     << " rad relative to the ω3 = 9 run, about minus the attitude offsets, so that the attitude the xy "
        "motion needs is still reached. The paper says the references are _increased_; we see them shifted "
        "opposite to the offset, which is larger or smaller in magnitude depending on the sign convention "
        "of the moment | "
     << verdict(std::abs(phi_shift + phi_off) < 0.3 * std::abs(phi_off) &&
                std::abs(theta_shift + theta_off) < 0.3 * std::abs(theta_off))
     << " (compensation) |\n";
  os << "| Figs 4–5: smooth convergence from the initial offset, since the MPC knows the future reference | "
        "initial x error "
     << fmt(window_stats(on.sim.record, 0, 0, 0).mean, "%+.2f") << " m; max abs x error over 2–5 s "
     << fmt(window_stats(on.sim.record, 0, 2, 5).max_abs, "%.3f") << " m; see Fig. 5 | qualitative |\n\n";
  return os.str();
}

}  // namespace quadtrack
