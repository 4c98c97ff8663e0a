#pragma once
// Markdown for docs/RESULTS.md, computed from finished runs. Deterministic: no wall times, no dates,
// fixed number formats, so the committed file only changes when the results do.
#include <string>
#include <vector>

#include "io/build.hpp"

namespace quadtrack {

/// Mean and max |e| of one state's tracking error (index into kStateNames) over [t0, t1].
struct WindowStats {
  double mean = 0.0;
  double max_abs = 0.0;
};
WindowStats window_stats(const std::vector<Sample>& record, int state, double t0_s, double t1_s);

/// Mean of the attitude setpoint φ_d (axis 0) or θ_d (axis 1) over [t0, t1].
double mean_attitude_setpoint(const std::vector<Sample>& record, int axis, double t0_s, double t1_s);

/// ISE/IAE/RMSE/max table, one column per run.
std::string metrics_table(const std::vector<const RunOutput*>& runs, const std::vector<std::string>& labels);

/// The helix section of RESULTS.md: setup, metrics, figures and the comparison with the paper's text.
/// `with_integral` is the ω3 = 9 run, `without` the ω3 = 0 run; `figures` is the figure-name prefix
/// relative to the markdown file (empty: figures missing, say so).
std::string helix_report(const RunOutput& with_integral, const RunOutput& without, const std::string& figures,
                         const std::string& figure_note);

}  // namespace quadtrack
