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
     << " × nominal), inertia " << fmt(s.plant.inertia_scale[0]) << " × nominal with cross terms xy/xz/yz = "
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

namespace quadtrack {

std::array<double, 6> ise_ratios(const ComparisonCase& c) {
  std::array<double, 6> r{};
  for (int i = 0; i < 6; ++i) r[i] = c.baseline->metrics.ise[i] / c.proposed->metrics.ise[i];
  return r;
}

std::string table2_markdown(const std::vector<ComparisonCase>& cases) {
  std::ostringstream os;
  os << "| state | paper: proposed | paper: baseline | paper ratio |";
  for (const ComparisonCase& c : cases) os << " ours " << c.label << ": proposed | baseline | ratio |";
  os << "\n|---|---:|---:|---:|";
  for (std::size_t i = 0; i < cases.size(); ++i) os << "---:|---:|---:|";
  os << "\n";
  for (int i = 0; i < 6; ++i) {
    os << "| " << kStateNames[i] << " | " << fmt(kPaperTable2Proposed[i], "%.4f") << " | "
       << fmt(kPaperTable2Baseline[i], "%.4f") << " | "
       << fmt(kPaperTable2Baseline[i] / kPaperTable2Proposed[i], "%.3f") << " |";
    for (const ComparisonCase& c : cases) {
      os << " " << fmt(c.proposed->metrics.ise[i]) << " | " << fmt(c.baseline->metrics.ise[i]) << " | **"
         << fmt(ise_ratios(c)[i], "%.3f") << "** |";
    }
    os << "\n";
  }
  os << "\nRatio = baseline ISE / proposed ISE (> 1: the proposed controller is better). ISE = ∫e²dt over "
        "0–40 s from the full-rate record; the paper's normalisation is unknown, so compare ratios, not "
        "absolute values.\n";
  return os.str();
}

RatioSpread ratio_spread(const std::vector<ComparisonCase>& cases) {
  RatioSpread s;
  std::array<std::vector<std::pair<double, std::string>>, 6> v;
  for (const ComparisonCase& c : cases) {
    if (c.proposed->sim.status.code != ExitCode::ok || c.baseline->sim.status.code != ExitCode::ok) {
      ++s.failed;
      continue;
    }
    ++s.cases;
    const std::array<double, 6> r = ise_ratios(c);
    for (int i = 0; i < 6; ++i) v[i].emplace_back(r[i], c.label);
  }
  for (int i = 0; i < 6 && s.cases > 0; ++i) {
    std::sort(v[i].begin(), v[i].end());
    s.worst[i] = v[i].front().first;
    s.worst_label[i] = v[i].front().second;
    s.best[i] = v[i].back().first;
    const std::size_t n = v[i].size();
    s.median[i] = n % 2 ? v[i][n / 2].first : 0.5 * (v[i][n / 2 - 1].first + v[i][n / 2].first);
  }
  return s;
}

std::string circle_report(const std::vector<ComparisonCase>& cases, const BaselineTuning& t, double shipped_R_z,
                          const RatioSpread& vertices, const std::string& figures, const std::string& figure_note) {
  std::ostringstream os;
  os << "## The comparison: circle experiment and Table 2 (paper section 6, Figs 8–13)\n\n"
        "Scenarios: `scenarios/paper_circle.yaml` (proposed: MPCxy + underactuated NL H∞) and "
        "`scenarios/paper_circle_baseline.yaml` (baseline: MPCxyz + fully actuated NL H∞, the paper's "
        "reference [29] as reconstructed in docs/reproduction.md). Both have the same ω's, Q, R, N2, Nu, Δt "
        "and the helix disturbance schedule. Plant cases: _nominal_ = exactly the nominal model (scales 1, "
        "no cross inertia); _+40 %_ (the paper's headline row) and _−40 %_ = mass and inertia × 1.4 or × 0.6, "
        "with the cross inertia terms.\n\n";

  os << "### Tuning the baseline's altitude weights\n\n"
        "`quadtrack tune-baseline scenarios/paper_circle.yaml scenarios/paper_circle_baseline.yaml` "
        "(run again by `reproduce`): on the nominal plant, search R_z over ["
     << fmt(t.R_min) << ", " << fmt(t.R_max) << "] (4 points per decade, then bisection) with Q_z = ["
     << fmt(t.Q_z_diag[0]) << ", " << fmt(t.Q_z_diag[1]) << ", " << fmt(t.Q_z_diag[2])
     << "], for the baseline's z ISE to match the proposed controller's within " << fmt(100 * t.tolerance)
     << " %.\n\n"
     << "| target (proposed, nominal) z ISE | chosen R_z | baseline z ISE there | gap | smallest z ISE in the range "
        "(the floor) | matched? |\n|---:|---:|---:|---:|---:|---|\n"
     << "| " << fmt(t.target_ise_z) << " | " << fmt(t.chosen_R_z) << " | " << fmt(t.achieved_ise_z) << " | "
     << fmt(100 * t.relative_gap(), "%+.1f") << " % | " << fmt(t.floor_ise_z) << " | "
     << (t.matched ? "yes" : "**no**") << " |\n\n";
  if (!t.matched) {
    os << "No weight in the range reaches the match: the baseline's thrust is computed by the MPC every "
          "Δt and held in between, so its altitude error has a floor that smaller R_z cannot remove (the "
          "ISE flattens at "
       << fmt(t.floor_ise_z) << " as R_z → " << fmt(t.R_min)
       << "), while the proposed controller's H∞ z channel acts at the inner rate. As the protocol says, we "
          "take the closest weight and report the gap; the baseline's structure is not changed.\n\n";
  }
  const bool frozen_ok = std::abs(shipped_R_z / t.chosen_R_z - 1.0) < 1e-6;
  os << "The shipped baseline scenario has R_z = " << fmt(shipped_R_z, "%.6g") << (frozen_ok ? " (= the protocol's result)." : " — **this differs from what the protocol gives now; update the scenario file**.") << "\n\n";

  os << "### Table 2\n\n" << table2_markdown(cases) << "\n";

  // Row-by-row discussion.
  const ComparisonCase* headline = nullptr;
  const ComparisonCase* nominal = nullptr;
  for (const ComparisonCase& c : cases) {
    if (c.label == "+40 %") headline = &c;
    if (c.label == "nominal") nominal = &c;
  }
  if (headline && nominal) {
    const std::array<double, 6> h = ise_ratios(*headline), n = ise_ratios(*nominal);
    os << "| state | paper ratio | ours (+40 %) | ours (nominal) | agrees with the paper? | likely cause |\n"
          "|---|---:|---:|---:|---|---|\n";
    for (int i = 0; i < 6; ++i) {
      const double p = kPaperTable2Baseline[i] / kPaperTable2Proposed[i];
      const bool paper_better = p > 1.05, ours_better = h[i] > 1.05, ours_same = std::abs(h[i] - 1) <= 0.05;
      const bool paper_same = std::abs(p - 1) <= 0.05;
      const bool agrees = (paper_better && ours_better) || (paper_same && ours_same);
      std::string cause;
      if (i >= 3) {
        cause = "The two structures share their attitude law: the torque rows of eq. 29 are exactly "
                "τ_η = M·η̈_c + C·η̇ with the same gains (test `Baseline.AttitudeLawEqualsTheUnderactuatedTorqueRows`). "
                "Angle errors differ only through the different trajectories, so the ratio stays near 1; "
                "the paper's 2–3× in φ and θ cannot come from this structure.";
      } else if (i == 2) {
        cause = "The only place the structures differ: the proposed z channel is the H∞ law at 1 kHz, the "
                "baseline's is the MPC's thrust held for Δt, with an ISE floor (above). The +40 % mass is "
                "rejected by both integrators.";
      } else {
        cause = "x and y are flown by the same MPC in both; they differ through the thrust (held vs 1 kHz) "
                "that scales the xy dynamics and through the altitude transients.";
      }
      os << "| " << kStateNames[i] << " | " << fmt(p, "%.3f") << " | " << fmt(h[i], "%.3f") << " | "
         << fmt(n[i], "%.3f") << " | " << (agrees ? "yes" : "**no**") << " | " << cause << " |\n";
    }
    os << "\nThe paper's claim — the proposed structure has clearly lower ISE in x, y, z, φ, θ with 40 % "
          "uncertainty and similar ISE with nominal parameters — ";
    std::string better;
    int agree = 0;
    for (int i = 0; i < 5; ++i) {
      if (h[i] > 1.05) {
        better += std::string(better.empty() ? "" : ", ") + kStateNames[i];
        ++agree;
      }
    }
    os << (agree == 5 ? std::string("held in our reproduction.")
                      : "did not hold in our reproduction: at +40 % the proposed controller's ISE is more than 5 % "
                        "lower only in " + (better.empty() ? std::string("none of them") : better) + ".")
       << " With nominal parameters the ratios are " ;
    for (int i = 0; i < 6; ++i) os << kStateNames[i] << " " << fmt(n[i], "%.2f") << (i < 5 ? ", " : ".\n\n");
  }

  os << "### Beyond the paper's single run: all 16 vertices of the ±40 % box\n\n"
        "Plant mass and each of Ixx, Iyy, Izz at 0.6 or 1.4 × nominal (cross terms kept), both controllers, "
        "the same circle and disturbances. Ratio baseline/proposed per state; best = largest (the proposed "
        "controller's biggest advantage), worst = smallest.\n\n"
        "| state | best | median | worst | worst at (m, Ixx, Iyy, Izz) |\n|---|---:|---:|---:|---|\n";
  for (int i = 0; i < 6; ++i) {
    os << "| " << kStateNames[i] << " | " << fmt(vertices.best[i], "%.3f") << " | " << fmt(vertices.median[i], "%.3f")
       << " | " << fmt(vertices.worst[i], "%.3f") << " | " << vertices.worst_label[i] << " |\n";
  }
  os << "\n" << vertices.cases << " vertices compared";
  if (vertices.failed) os << "; " << vertices.failed << " left out because a run did not end `ok`";
  os << ".\n\n";

  os << "### Figures (+40 % case, both controllers)\n\n";
  if (figures.empty()) {
    os << "_Figures were not drawn: " << figure_note << "_\n\n";
  } else {
    const char* figs[6][2] = {{"path3d", "Fig. 8 — path following"},
                              {"positions", "Fig. 9 — position (x, y, z)"},
                              {"position_errors", "Fig. 10 — position error"},
                              {"angles", "Fig. 11 — orientation (φ, θ, ψ)"},
                              {"angle_errors", "Fig. 12 — orientation error"},
                              {"inputs", "Fig. 13 — control inputs (U1, τ_φ, τ_θ, τ_ψ)"}};
    for (const auto& f : figs) os << "**" << f[1] << "**\n\n![" << f[1] << "](" << figures << "_" << f[0] << ".png)\n\n";
  }
  return os.str();
}

}  // namespace quadtrack
