#pragma once
#include <optional>
#include <string>
#include <vector>

namespace quadtrack {

/// Where the shipped scenarios/ and tools/ are: $QUADTRACK_DATA_DIR, else <dir of the binary>/../share/
/// quadtrack (the installed layout, which the build tree mirrors with links). Empty if neither exists.
std::string data_dir();
/// data_dir()/sub, or "" when there is no data directory.
std::string data_path(const std::string& sub);
/// A whole number written in plain decimal digits, no sign, no leading zero, at most 12 digits (CLI11
/// alone reads "010" as octal 8 and "0x2" as hex); nullopt otherwise. Every integer on the command line
/// goes through it.
std::optional<long> parse_whole_number(const std::string& text);

/// The registered control laws' names, comma-separated (compare's default): an entry that implements
/// another's law in other arithmetic (underactuated_hinf_f32) is left out.
std::string all_controller_names();

struct ReproduceOptions {
  std::string out_dir = "results";
  std::string docs_dir;  ///< empty: do not write docs
  std::string scenario_dir = data_path("scenarios");
  std::string tools_dir = data_path("tools");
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

struct DesignOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::vector<double> envelope = {0.5, 0.3, 0.3, 3.141592653589793};  ///< [z m, phi rad, theta rad, psi rad]
  double authority_fraction = 1.0, lag_fraction = 1.0, rate_fraction = 0.2;
  std::string write;  ///< empty: do not write a scenario
  bool json = false;
};

int cmd_design(const DesignOptions& options);

struct L2Options {
  std::string scenario;
  std::vector<std::string> sets;
  std::string out_dir = "results/l2gain";
  std::string docs_dir;
  std::string tools_dir = data_path("tools");
  unsigned seed = 1;
  bool no_figures = false;
};

int cmd_l2gain(const L2Options& options);

struct CompareOptions {
  std::vector<std::string> scenarios;
  std::vector<std::string> sets;
  std::string controllers = all_controller_names();  ///< default: every registered control law
  std::string out_dir = "results/compare";
  std::string docs_dir;
  std::string tools_dir = data_path("tools");
  std::string tune_on = data_path("scenarios/paper_circle.yaml");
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
  std::string tools_dir = data_path("tools");
  bool no_figures = false;
  bool mat = false;                ///< also write runs.mat
  std::string mat_version = "5";   ///< 5 or 7.3
};

int cmd_sweep(const SweepOptions& options);

struct Scenario;
/// The scenario a sweep flies: loaded with its overrides, then --samples (> 0), --sampling (non-empty)
/// and --seed (>= 0) applied to its uncertainty section (std::invalid_argument if it has none).
Scenario load_sweep_scenario(const std::string& file, const std::vector<std::string>& sets, int samples,
                             const std::string& sampling, long seed);

/// `quadtrack campaign slurm`: a sharded sweep as a Slurm job array and a merge job (docs/cluster.md).
struct CampaignOptions {
  std::string scenario;
  std::vector<std::string> sets;
  int samples = 0;
  std::string sampling;
  long seed = -1;
  int shards = 0;
  std::string out_dir;
  std::string partition;  ///< empty: the cluster's default
  std::string time;       ///< empty: the partition's default
  int cpus_per_task = 1;
  std::string preamble;  ///< a file of lines (module load, exports) every job runs first; copied into DIR
  std::string account, qos, mem, constraint, gres;  ///< passed to sbatch as they are (checked for their form)
  bool no_preamble = false;     ///< submit without the campaign's preamble (files already written are kept)
  bool forget_unknown = false;  ///< drop the recorded submissions whose job id sbatch did not print
  bool submit = false;
};

int cmd_campaign_slurm(const CampaignOptions& options);

/// `quadtrack view` and `quadtrack animate`: run tools/view.py or tools/animate.py with these arguments;
/// the tool's exit code (0, 2 for bad input, else 1).
int cmd_python_page(const std::string& tool, const std::vector<std::string>& args);

/// `quadtrack files ACTION PATH...` (apps/quadtrack/files.cpp): the ownership rule for the tools.
struct FilesOptions {
  std::string as;                  ///< the tool or option a refusal names
  std::vector<std::string> words;  ///< ACTION, then its paths
};
int cmd_files(const FilesOptions& o);

/// `quadtrack merge`: shards made by another build than this one are refused unless `allow_other_build`;
/// the merged manifest lists every build that made a shard (sweep.builds).
int cmd_merge(const std::vector<std::string>& dirs, const std::string& out_dir, bool mat = false,
              const std::string& mat_version = "5", bool figures = false, bool allow_other_build = false);

int cmd_reproduce(const ReproduceOptions& options);

struct SensitivityOptions {
  std::string proposed, baseline;
  std::string helix = data_path("scenarios/paper_helix.yaml");
  std::string helix_off = data_path("scenarios/paper_helix_no_integral.yaml");
  std::vector<std::string> sets;
  std::string out_dir = "results/sensitivity";
  std::string docs_dir;
  std::string tools_dir = data_path("tools");
  bool no_figures = false;
  int threads = 2;
};

int cmd_sensitivity(const SensitivityOptions& options);

}  // namespace quadtrack

namespace quadtrack {

/// `quadtrack export SCENARIO --out DIR`: qt_params.bin, qt_params.h and export.json.
int cmd_export(const std::string& file, const std::vector<std::string>& sets, const std::string& out);
/// `quadtrack export SCENARIO --print-horizons`: "N2 NU" of a supported pair, or the refusal.
int cmd_export_horizons(const std::string& file, const std::vector<std::string>& sets);

struct PilCommandOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::string out;
  std::string firmware;    ///< the mps2-an386 PIL image
  std::string core_image;  ///< the STM32F405 core image (sizes, symbols)
  std::string qemu = "qemu-system-arm";
  double timeout_s = 20.0;
  std::string hook = "core";              ///< core, crazyflie or px4
  std::string cf_output = "force_torque"; ///< the Crazyflie hook's output: force_torque or force
  std::string px4_rates = "1000,250,250"; ///< PX4: gyro, attitude, local position [Hz]
  int px4_jitter_us = 0;                  ///< PX4: the gyro timestamps' jitter bound [us]
};

/// `quadtrack pil`: the scenario flown with the core on QEMU; DIR/pil.json beside a run's files.
int cmd_pil(const PilCommandOptions& options);

}  // namespace quadtrack
