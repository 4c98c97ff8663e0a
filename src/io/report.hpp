#pragma once
// Markdown for docs/RESULTS.md, computed from finished runs. Deterministic: no wall times, no dates,
// fixed number formats, so the committed file only changes when the results do.
#include <string>
#include <vector>

#include "experiments/runner.hpp"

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

#include "experiments/tuning.hpp"

namespace quadtrack {

/// The paper's Table 2 (ISE; proposed = MPCxy + underactuated NL H∞, baseline = MPCxyz + NL H∞).
inline constexpr std::array<double, 6> kPaperTable2Proposed{14.3968, 3.2658, 10.1827, 4.3876, 1.8097, 5.9508};
inline constexpr std::array<double, 6> kPaperTable2Baseline{16.9365, 4.1275, 14.3379, 8.9109, 5.1237, 5.8488};

/// One plant case of the circle comparison, flown by both controllers.
struct ComparisonCase {
  std::string label;  ///< e.g. "nominal", "+40 %"
  const RunOutput* proposed = nullptr;
  const RunOutput* baseline = nullptr;
};

/// Ratio baseline/proposed of each state's ISE.
std::array<double, 6> ise_ratios(const ComparisonCase& c);

/// results/table2.md: the paper's two columns and ratio, then our ratios per case.
std::string table2_markdown(const std::vector<ComparisonCase>& cases);

/// Best (largest), median and worst (smallest) ratio per state over many cases.
struct RatioSpread {
  std::array<double, 6> best{}, median{}, worst{};
  std::array<std::string, 6> worst_label{};
  int cases = 0;
  int failed = 0;  ///< cases where a run did not end `ok` (left out of the spread)
};
RatioSpread ratio_spread(const std::vector<ComparisonCase>& cases);

/// The circle section of RESULTS.md.
std::string circle_report(const std::vector<ComparisonCase>& cases, const BaselineTuning& tuning,
                          double shipped_R_z, const RatioSpread& vertices, const std::string& figures,
                          const std::string& figure_note);

}  // namespace quadtrack
