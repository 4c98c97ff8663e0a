// `quadtrack sensitivity`: how much the reproduction's verdicts depend on the settings the paper leaves open.
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "experiments/sensitivity.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

int cmd_sensitivity(const SensitivityOptions& o) {
  const SensitivityFiles files{o.proposed, o.baseline, o.helix, o.helix_off};
  for (const std::string* f : {&files.helix, &files.helix_off})
    if (f->empty())
      throw std::invalid_argument("cannot find the shipped helix scenarios (looked in $QUADTRACK_DATA_DIR and "
                                  "<bin>/../share/quadtrack); pass --helix FILE and --helix-off FILE");
  const ScenarioSource load = [](const std::string& file, const std::vector<std::string>& sets) {
    return load_scenario(file, sets);
  };
  // Every file and every override is checked before the first run (and before the output is touched).
  for (const std::string& f : {files.proposed, files.baseline, files.helix, files.helix_off}) load(f, o.sets);
  AtomicDirectory out(o.out_dir, "sensitivity", {files.proposed, files.baseline, files.helix, files.helix_off});
  const DocsDir docs(o.docs_dir, {"SENSITIVITY.md", "figures/sensitivity_tornado.png"}, o.out_dir);
  // Two configurations that resolve to the same scenarios fly the same runs: counted once.
  const ScenarioIdentity identity = [](const Scenario& s) { return fnv1a64_hex(scenario_to_yaml(s)); };
  const nlohmann::json data = sensitivity_study(files, load, o.sets, o.threads, identity);
  const fs::path json_file = out.staging() / "sensitivity.json";
  write_file_atomic(json_file, data.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  std::string figure;
  if (!o.no_figures) {
    fs::create_directories(out.staging() / "figures");
    if (run_python_tool(o.tools_dir + "/plot_sensitivity.py",
                        {json_file.string(), (out.staging() / "figures" / "sensitivity_tornado.png").string()}))
      figure = "figures/sensitivity_tornado.png";
    else
      std::cerr << "warning: the tornado figure was not drawn (needs python3-matplotlib)\n";
  }
  std::string why;
  const bool page =
      render_page(o.tools_dir, "SENSITIVITY.md.j2", json_file.string(), (out.staging() / "SENSITIVITY.md").string(), &why);
  if (!page) std::cerr << "warning: SENSITIVITY.md not written: " << why << " The numbers are in sensitivity.json.\n";
  out.commit();
  if (docs.enabled()) {
    if (!figure.empty()) docs.copy_in(fs::path(o.out_dir) / figure, "figures/sensitivity_tornado.png");
    if (page) docs.copy_in(fs::path(o.out_dir) / "SENSITIVITY.md", "SENSITIVITY.md");
  }
  std::cout << "  " << data["configurations"].get<int>() << " configurations of the open settings, "
            << data["hypotheses"].size() << " φ/θ hypotheses\n"
            << "wrote " << o.out_dir << "/{sensitivity.json,SENSITIVITY.md,figures/}"
            << (o.docs_dir.empty() ? "" : " and " + o.docs_dir + "/SENSITIVITY.md") << "\n";
  return 0;
}

}  // namespace quadtrack
