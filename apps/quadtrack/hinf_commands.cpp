// `quadtrack gains` and `quadtrack l2gain`: the H∞ design of a scenario and a measured check of its L2-gain
// promise (eq. 20).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "control/cascade_pid.hpp"
#include "control/geometric_se3.hpp"
#include "control/hinf_synthesis.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "model/lagrangian.hpp"
#include "sim/l2gain.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

nlohmann::json rows(const Matrix4d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return j;
}

std::vector<std::complex<double>> cubic_poles(double kd, double kp, double ki) {
  Eigen::Matrix3d c;
  c << -kd, -kp, -ki, 1, 0, 0, 0, 1, 0;
  const Eigen::Vector3cd ev = c.eigenvalues();
  std::vector<std::complex<double>> p(ev.data(), ev.data() + 3);
  std::sort(p.begin(), p.end(), [](auto a, auto b) { return a.real() < b.real(); });
  return p;
}

}  // namespace

// `gains` for the field controllers: every gain their bandwidth rule derives, and for the cascade the poles
// of each loop's design model.
static int field_controller_gains(const Scenario& s, bool json) {
  nlohmann::json j;
  std::ostringstream os;
  j["controller"] = to_string(s.controller);
  if (s.controller == ControllerType::cascade_pid) {
    const CascadePidGains g = cascade_pid_gains(s.cascade);
    j["bandwidth_radps"] = s.cascade.bandwidth_radps;
    j["position_kp"] = g.position;
    j["attitude_kp"] = g.attitude;
    os << s.name << ": cascade_pid from bandwidth " << s.cascade.bandwidth_radps << " rad/s\n\nposition P "
       << g.position << " 1/s, attitude P " << g.attitude << " 1/s\n\n"
       << "loop          K_p        K_i        K_d      tau_f [s]  design lag [s]  closed-loop poles [rad/s]\n";
    const struct {
      const char* name;
      const PidGains& g;
      double lag;
    } loops[] = {{"velocity_xy", g.velocity_xy, g.velocity_xy_lag_s}, {"velocity_z", g.velocity_z, g.velocity_z_lag_s},
                 {"rate", g.rate, g.rate_lag_s}};
    for (const auto& l : loops) {
      nlohmann::json poles = nlohmann::json::array();
      char line[160];
      std::snprintf(line, sizeof line, "%-12s %9.4g %10.4g %10.4g %10.4g %12.4g    ", l.name, l.g.kp, l.g.ki, l.g.kd,
                    l.g.filter_s, l.lag);
      os << line;
      for (const auto& p : pid_loop_poles(l.g, l.lag)) {
        poles.push_back({p.real(), p.imag()});
        std::snprintf(line, sizeof line, " %.4g%+.4gi", p.real(), p.imag());
        os << line;
      }
      os << "\n";
      j["loops"][l.name] = {{"K_p", l.g.kp}, {"K_i", l.g.ki}, {"K_d", l.g.kd}, {"tau_f_s", l.g.filter_s},
                            {"design_lag_s", l.lag}, {"poles", poles}};
    }
    os << "\nRate-loop gains are normalised by the inertia (tau_B = J (...)); velocity-loop gains by the mass.\n";
  } else {
    const GeometricSe3Gains g = geometric_se3_gains(s.vehicle, s.se3);
    j["attitude_bandwidth_radps"] = s.se3.attitude_bandwidth_radps;
    j["position_bandwidth_radps"] = s.se3.position_bandwidth_radps;
    j["k_x"] = g.kx;
    j["k_v"] = g.kv;
    j["k_i"] = g.ki;
    j["k_R"] = g.kR;
    j["k_Omega"] = g.kW;
    os << s.name << ": geometric_se3 from bandwidths " << s.se3.attitude_bandwidth_radps << " (attitude), "
       << s.se3.position_bandwidth_radps << " (position) rad/s\n\nk_x = " << g.kx << " N/m, k_v = " << g.kv
       << " N s/m, k_i = " << g.ki << " N/(m s)" << (s.se3.integral ? "" : " (integral off)") << "\nk_R = " << g.kR
       << ", k_Omega = " << g.kW << " (normalised by J: tau_B = J (-k_R e_R - k_Omega e_Omega) + ...)\n";
  }
  std::cout << (json ? j.dump(2) + "\n" : os.str());
  return 0;
}

int cmd_gains(const std::string& file, const std::vector<std::string>& sets, bool json) {
  const Scenario s = load_scenario(file, sets);
  if (s.controller == ControllerType::cascade_pid || s.controller == ControllerType::geometric_se3)
    return field_controller_gains(s, json);
  const HinfDesign d = inner_design(s.inner);
  // The Theorem's conditions for the weights in use (the ω3 = 0 ablation does not meet them).
  std::string theorem = "all conditions of the Theorem hold";
  double residual = 0.0;
  try {
    const HinfSynthesis syn = synthesize_hinf(s.inner.general ? *s.inner.general : eq28_weights(s.inner.weights));
    residual = syn.residual;
  } catch (const HinfInfeasible& e) {
    theorem = std::string("outside the Theorem: ") + e.what();
  }
  const PartitionedModel pm = partitioned_model(VehicleState{}, s.vehicle);
  const HinfGains k = hinf_gains(d, pm.I_aa, pm.C_aa);
  const char* names[4] = {"z", "phi", "theta", "psi"};
  const bool coupled = (k.K_D - Matrix4d(k.K_D.diagonal().asDiagonal())).norm() > 1e-9 * k.K_D.norm() ||
                       (k.K_P - Matrix4d(k.K_P.diagonal().asDiagonal())).norm() > 1e-9 * k.K_P.norm() ||
                       (k.K_I - Matrix4d(k.K_I.diagonal().asDiagonal())).norm() > 1e-9 * (1 + k.K_I.norm());
  // Closed-loop poles of ë = −K_D ė − K_P e − K_I ∫e (all 12; per channel when the gains are diagonal).
  Eigen::Matrix<double, 12, 12> A = Eigen::Matrix<double, 12, 12>::Zero();
  A.block<4, 4>(0, 0) = -k.K_D;
  A.block<4, 4>(0, 4) = -k.K_P;
  A.block<4, 4>(0, 8) = -k.K_I;
  A.block<4, 4>(4, 0).setIdentity();
  A.block<4, 4>(8, 4).setIdentity();
  const Eigen::Matrix<std::complex<double>, 12, 1> all = A.eigenvalues();
  if (json) {
    nlohmann::json j;
    j["gamma"] = d.gamma;
    Eigen::Matrix<double, 4, 12> T;
    T << d.T1, d.T2, d.T3;
    nlohmann::json t = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) {
      nlohmann::json row = nlohmann::json::array();
      for (int c = 0; c < 12; ++c) row.push_back(T(r, c));
      t.push_back(row);
    }
    j["T"] = t;
    j["X"] = rows(d.X);
    j["Y"] = rows(d.Y);
    j["Z"] = rows(d.Z);
    j["theorem"] = theorem;
    j["eq25_residual"] = residual;
    j["coupled"] = coupled;
    for (int i = 0; i < 4; ++i) {
      nlohmann::json poles = nlohmann::json::array();
      for (const auto& p : cubic_poles(k.K_D(i, i), k.K_P(i, i), k.K_I(i, i))) poles.push_back({p.real(), p.imag()});
      j["channels"][names[i]] = {{"K_D", k.K_D(i, i)}, {"K_P", k.K_P(i, i)}, {"K_I", k.K_I(i, i)}, {"poles", poles}};
    }
    nlohmann::json ap = nlohmann::json::array();
    for (int i = 0; i < 12; ++i) ap.push_back({all[i].real(), all[i].imag()});
    j["all_poles"] = ap;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << s.name << ": " << (s.inner.general ? "general weights (eq. 25 solved numerically)" : "eq. 28 weights (closed form)")
            << ", gamma = " << d.gamma << "; " << theorem << "\n\nT1 =\n" << d.T1 << "\nT2 =\n" << d.T2 << "\nT3 =\n" << d.T3
            << "\nX =\n" << d.X << "\nY =\n" << d.Y << "\nZ =\n" << d.Z << "\n\nhover gains (nominal vehicle, eta = eta_dot = 0)"
            << (coupled ? " — the gains couple the channels; per-channel poles use the diagonal only" : "") << ":\n"
            << "channel      K_D        K_P        K_I    closed-loop poles [rad/s]\n";
  for (int i = 0; i < 4; ++i) {
    char line[160];
    std::snprintf(line, sizeof line, "%-7s %10.4g %10.5g %10.5g   ", names[i], k.K_D(i, i), k.K_P(i, i), k.K_I(i, i));
    std::cout << line;
    for (const auto& p : cubic_poles(k.K_D(i, i), k.K_P(i, i), k.K_I(i, i))) {
      std::snprintf(line, sizeof line, " %.4g%s", p.real(), std::abs(p.imag()) > 1e-9 ? "±j·" : "");
      std::cout << line;
      if (std::abs(p.imag()) > 1e-9) std::cout << std::abs(p.imag());
    }
    std::cout << "\n";
  }
  return 0;
}

int cmd_l2gain(const L2Options& o) {
  const Scenario s = load_scenario(o.scenario, o.sets);
  AtomicDirectory out(o.out_dir, "l2gain");  // refuses a directory that is not ours before measuring
  out.manifest()["scenario"] = s.name;
  L2GainOptions opt;
  opt.seed = o.seed;
  const L2GainReport r = measure_l2_gain(s.vehicle, s.inner, opt);
  std::ostringstream csv, md, sig;
  csv << "setting,family,signal,frequency_radps,gain,gamma,gain_over_gamma\n";
  for (const L2Measurement& m : r.measurements)
    csv << m.setting << "," << m.family << ",\"" << m.signal << "\"," << m.frequency_radps << "," << m.gain << "," << m.gamma
        << "," << m.gain / m.gamma << "\n";
  sig << "frequency_radps,sigma_max\n";
  for (const auto& [w, v] : r.sigma_max_a) sig << w << "," << v << "\n";
  auto worst = [&](const std::string& setting) {
    double g = 0;
    for (const L2Measurement& m : r.measurements)
      if (m.setting == setting && std::isfinite(m.gain)) g = std::max(g, m.gain);
    return g;
  };
  char buf[1024];
  md << "| setting | family | signal | ω [rad/s] | measured gain | γ | gain/γ |\n|---|---|---|---:|---:|---:|---:|\n";
  for (const L2Measurement& m : r.measurements) {
    std::snprintf(buf, sizeof buf, "| %s | %s | %s | %s | %.4f | %.4g | %.3f |\n", m.setting.c_str(), m.family.c_str(),
                  m.signal.c_str(), m.frequency_radps > 0 ? std::to_string(m.frequency_radps).substr(0, 7).c_str() : "—",
                  m.gain, m.gamma, m.gain / m.gamma);
    md << buf;
  }
  std::ostringstream summary;
  std::snprintf(buf, sizeof buf,
                "| setting | worst measured gain | γ | worst/γ |\n|---|---:|---:|---:|\n"
                "| (a) error dynamics at hover | %.4f | %.4g | %.3f |\n"
                "| (a′) error dynamics along an attitude motion | %.4f | %.4g | %.3f |\n"
                "| (b) nonlinear loop, nominal model | %.4f | %.4g | %.3f |\n\n"
                "H∞ norm of (a) from its frequency response: %.4f at ω = %.4g rad/s.\n",
                worst("a"), r.gamma, worst("a") / r.gamma, worst("a'"), r.gamma, worst("a'") / r.gamma, worst("b"), r.gamma,
                worst("b") / r.gamma, r.hinf_norm_a, r.hinf_norm_frequency_radps);
  summary << buf;
  // How the (a) system's H∞ norm moves with γ (the gains K do not; T, hence d = T1 δ_a and u, do).
  if (!s.inner.general) {
    summary << "\nThe (a) system's H∞ norm as γ varies (frequency domain, same ω weights; the gains K_D, K_P, K_I "
               "do not change with γ):\n\n| γ / ωu | γ | H∞ norm of (a) | norm/γ |\n|---:|---:|---:|---:|\n";
    for (double f : {1.05, 1.5, 2.0, 3.0, 5.0, 10.0}) {
      InnerParams ip = s.inner;
      ip.weights.gamma = f * s.inner.weights.omega_u;
      const double nrm = hinf_norm_at_hover(s.vehicle, ip);
      std::snprintf(buf, sizeof buf, "| %.2f | %.4g | %.4f | %.3f |\n", f, ip.weights.gamma, nrm, nrm / ip.weights.gamma);
      summary << buf;
    }
  }
  std::cout << summary.str();

  write_file_atomic(out.staging() / "l2gain.csv", csv.str());
  write_file_atomic(out.staging() / "sigma_max.csv", sig.str());
  write_file_atomic(out.staging() / "l2gain.md", summary.str() + "\n" + md.str());
  bool figure = false;
  if (!o.no_figures) {
    figure = run_python_tool(o.tools_dir + "/plot_l2gain.py", {out.staging().string()});
    if (!figure) std::cerr << "warning: the L2-gain figure was not drawn (needs python3-matplotlib)\n";
  }
  out.commit();
  if (!o.docs_dir.empty()) {
    const fs::path docs(o.docs_dir);
    fs::create_directories(docs / "figures");
    if (figure) {
      copy_file_atomic(fs::path(o.out_dir) / "l2gain.png", docs / "figures" / "l2gain.png");
    }
    const std::string generated = "Measured by `quadtrack l2gain " + o.scenario + " --out " + o.out_dir + " --docs " +
                                  o.docs_dir + "` (seed " + std::to_string(o.seed) + ").\n\n" + summary.str() + "\n" +
                                  (figure ? "![measured gain vs frequency](figures/l2gain.png)\n\n" : "") + md.str();
    write_from_template(o.tools_dir + "/HINF.template.md", "<!-- L2GAIN -->", generated, docs / "HINF.md");
  }
  std::cout << "wrote " << o.out_dir << "/{l2gain.csv,l2gain.md,sigma_max.csv" << (figure ? ",l2gain.png" : "") << "}"
            << (o.docs_dir.empty() ? "" : " and " + o.docs_dir + "/HINF.md") << "\n";
  return 0;
}

}  // namespace quadtrack
