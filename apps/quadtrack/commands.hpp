#pragma once
#include <string>
#include <vector>

namespace quadtrack {

struct ReproduceOptions {
  std::string out_dir = "results";
  std::string docs_dir;  ///< empty: do not write docs
  std::string scenario_dir = QUADTRACK_SOURCE_DIR "/scenarios";
  std::string tools_dir = QUADTRACK_SOURCE_DIR "/tools";
  bool no_figures = false;
  int threads = 2;
};

struct TuneOptions {
  std::string proposed, baseline;
  std::vector<std::string> sets;
  double tolerance = 0.02;
  double r_min = 1e-4, r_max = 1e3;
  int threads = 2;
  bool json = false;
};

int cmd_tune_baseline(const TuneOptions& options);

int cmd_gains(const std::string& file, const std::vector<std::string>& sets, bool json);

struct L2Options {
  std::string scenario;
  std::vector<std::string> sets;
  std::string out_dir = "results/l2gain";
  std::string docs_dir;
  std::string tools_dir = QUADTRACK_SOURCE_DIR "/tools";
  unsigned seed = 1;
  bool no_figures = false;
};

int cmd_l2gain(const L2Options& options);

struct CompareOptions {
  std::vector<std::string> scenarios;
  std::vector<std::string> sets;
  std::string controllers = "underactuated_hinf,fully_actuated_hinf_mpcxyz,cascade_pid,geometric_se3";
  std::string out_dir = "results/compare";
  std::string docs_dir;
  std::string scenario_dir = QUADTRACK_SOURCE_DIR "/scenarios";
  std::string tools_dir = QUADTRACK_SOURCE_DIR "/tools";
  std::string tune_on = QUADTRACK_SOURCE_DIR "/scenarios/paper_circle.yaml";
  bool no_tune = false;
  bool no_vertices = false;
  bool no_figures = false;
  int threads = 2;
};

int cmd_compare(const CompareOptions& options);

struct SweepOptions {
  std::string scenario;
  std::vector<std::string> sets;
  int samples = 0;          ///< 0: the scenario's
  std::string sampling;     ///< empty: the scenario's
  long seed = -1;           ///< < 0: the scenario's
  int threads = 2;
  std::string shard = "1/1";
  std::string out_dir = "results/sweep";
  std::string tools_dir = QUADTRACK_SOURCE_DIR "/tools";
  bool no_figures = false;
};

int cmd_sweep(const SweepOptions& options);
int cmd_merge(const std::vector<std::string>& dirs, const std::string& out_dir);

int cmd_reproduce(const ReproduceOptions& options);

}  // namespace quadtrack
