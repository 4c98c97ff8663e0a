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
#include "io/seal.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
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
  std::cout << (json ? r.json.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n" : r.text);
  return 0;
}

int cmd_design(const DesignOptions& o) {
  const Scenario s = load_scenario(o.scenario, o.sets);
  const ControllerEntry& e = controller_entry(s.controller);
  if (!e.design)
    throw std::invalid_argument(o.scenario + ": controller.type = " + s.controller +
                                ": has no H-infinity weights to design (underactuated_hinf and fully_actuated_hinf_mpcxyz have)");
  WeightDesignOptions w;
  w.envelope = Eigen::Vector4d(o.envelope[0], o.envelope[1], o.envelope[2], o.envelope[3]);
  w.authority_fraction = o.authority_fraction;
  w.lag_fraction = o.lag_fraction;
  w.rate_fraction = o.rate_fraction;
  // --write is checked before the design: a directory, a link, a missing folder, the input itself or a
  // user's file of that name (one without quadtrack's mark) is refused, and nothing is written.
  if (!o.write.empty())
    if (const std::string why = refusal_to_replace_file(o.write, "--write", {o.scenario}); !why.empty()) throw OutputError(why);
  DesignReport r = e.design(s, w);
  if (!o.write.empty()) {
    r.designed.name = s.name + "_designed";
    // Sealed (io/seal.hpp): a later design --write replaces this file only while its bytes are these.
    // The input's path, as a comment: one line, and never a seal token of its own (it would come first).
    std::string from;
    for (char ch : o.scenario) from += static_cast<unsigned char>(ch) < 0x20 ? '?' : ch;
    for (std::size_t at; (at = from.find(kSealTag)) != std::string::npos;) from[at + 2] = '_';
    const std::string yaml = std::string("# ") + kProvenance + " design " + from + " " + kSealPlaceholder +
                             ": the scenario resolved, with controller.inner.channel_weights designed for its vehicle; "
                             "a later design --write replaces this file only while it is unedited.\n" +
                             scenario_to_yaml(r.designed);
    const std::optional<std::string> sealed_yaml = seal_bytes(yaml);
    if (!sealed_yaml) throw std::logic_error("design --write: the mark lost its seal placeholder");
    load_scenario_text(*sealed_yaml, o.write);  // it loads back (the Theorem checked again) before it replaces anything
    write_file_atomic(o.write, *sealed_yaml);
    r.json["written"] = o.write;
  }
  std::cout << (o.json ? r.json.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n" : r.text + (o.write.empty() ? "" : "wrote " + o.write + "\n"));
  return 0;
}

int cmd_l2gain(const L2Options& o) {
  const Scenario s = load_scenario(o.scenario, o.sets);
  AtomicDirectory out(o.out_dir, "l2gain", {o.scenario});  // refuses a directory that is not ours before measuring
  const DocsDir docs(o.docs_dir, {"HINF.md", "figures/l2gain.png"}, o.out_dir);
  out.manifest()["scenario"] = s.name;
  L2GainOptions opt;
  opt.seed = o.seed;
  const L2GainReport r = measure_l2_gain(s.vehicle, s.inner, opt);
  std::ostringstream csv, sig;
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
  // The numbers once (l2gain.json); l2gain.md and docs/HINF.md are its templates.
  nlohmann::json data;
  data["command"] = "quadtrack l2gain " + o.scenario + " --out " + o.out_dir + (o.docs_dir.empty() ? "" : " --docs " + o.docs_dir);
  data["seed"] = o.seed;
  data["gamma"] = r.gamma;
  data["worst"] = {{"a", worst("a")}, {"a_prime", worst("a'")}, {"b", worst("b")}};
  data["hinf_norm_a"] = r.hinf_norm_a;
  data["hinf_norm_frequency_radps"] = r.hinf_norm_frequency_radps;
  // The eq. 28 weights' ω_u, for the DC closed form √(2ω_u² − ω_u⁴/γ²) the page prints beside the norm.
  data["omega_u"] = s.inner.general ? nlohmann::json(nullptr) : nlohmann::json(s.inner.weights.omega_u);
  data["measurements"] = nlohmann::json::array();
  for (const L2Measurement& m : r.measurements)
    data["measurements"].push_back({{"setting", m.setting}, {"family", m.family}, {"signal", m.signal},
                                    {"frequency_radps", m.frequency_radps}, {"gain", m.gain}, {"gamma", m.gamma}});
  // How the (a) system's H∞ norm moves with γ (the gains K do not; T, hence d = T1 δ_a and u, do).
  data["gamma_sweep"] = nlohmann::json::array();
  if (!s.inner.general) {
    for (double f : {1.05, 1.5, 2.0, 3.0, 5.0, 10.0}) {
      InnerParams ip = s.inner;
      ip.weights.gamma = f * s.inner.weights.omega_u;
      data["gamma_sweep"].push_back({{"factor", f}, {"gamma", ip.weights.gamma}, {"norm", hinf_norm_at_hover(s.vehicle, ip)}});
    }
  }
  std::printf("worst measured gain / γ: (a) %.3f, (a') %.3f, (b) %.3f; H∞ norm of (a) %.4f at ω = %.4g rad/s (γ = %.4g)\n",
              worst("a") / r.gamma, worst("a'") / r.gamma, worst("b") / r.gamma, r.hinf_norm_a,
              r.hinf_norm_frequency_radps, r.gamma);
  std::fflush(stdout);

  write_file_atomic(out.staging() / "l2gain.csv", csv.str());
  write_file_atomic(out.staging() / "sigma_max.csv", sig.str());
  bool figure = false;
  if (!o.no_figures) {
    figure = run_python_tool(o.tools_dir + "/plot_l2gain.py", {out.staging().string()});
    if (!figure) std::cerr << "warning: the L2-gain figure was not drawn (needs python3-matplotlib)\n";
  }
  data["figure"] = figure ? "figures/l2gain.png" : "";
  const fs::path json_file = out.staging() / "l2gain.json";
  write_file_atomic(json_file, data.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  std::string why;
  const bool page = render_page(o.tools_dir, "l2gain.md.j2", json_file.string(), (out.staging() / "l2gain.md").string(), &why);
  if (!page) std::cerr << "warning: l2gain.md not written: " << why << " The numbers are in l2gain.json.\n";
  out.commit();
  if (docs.enabled()) {
    if (figure) docs.copy_in(fs::path(o.out_dir) / "l2gain.png", "figures/l2gain.png");
    const fs::path page_file = docs.page("HINF.md");
    if (!render_page(o.tools_dir, "HINF.md.j2", (fs::path(o.out_dir) / "l2gain.json").string(), page_file.string(), &why))
      std::cerr << "warning: " << page_file.string() << " not written: " << why << "\n";
  }
  std::cout << "wrote " << o.out_dir << "/{l2gain.csv,l2gain.md,sigma_max.csv" << (figure ? ",l2gain.png" : "") << "}"
            << (o.docs_dir.empty() ? "" : " and " + o.docs_dir + "/HINF.md") << "\n";
  return 0;
}

}  // namespace quadtrack
