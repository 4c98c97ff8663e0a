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
#include "experiments/controllers.hpp"
#include "experiments/gains.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "model/lagrangian.hpp"
#include "sim/l2gain.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

int cmd_gains(const std::string& file, const std::vector<std::string>& sets, bool json) {
  const Scenario s = load_scenario(file, sets);
  const ControllerEntry& e = controller_entry(s.controller);
  if (!e.gains) {
    std::cout << s.name << ": " << s.controller << " has no gains to print\n";
    return 0;
  }
  const GainsReport r = e.gains(s);
  std::cout << (json ? r.json.dump(2) + "\n" : r.text);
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
