#pragma once
// MATLAB .mat output (libmatio): `quadtrack run --mat` writes DIR/trajectory.mat, `sweep --mat` DIR/runs.mat.
//
//   trajectory.mat   struct `trajectory` (one n×1 double column per trajectory.csv column, same names),
//                    struct `metrics` (metrics.json: numbers → double, booleans → logical, strings → char,
//                    objects → structs, arrays of numbers → n×1 double, null → []), char `scenario` (the
//                    resolved YAML).
//   runs.mat         struct `runs` (one column per runs.csv column: numbers as n×1 double, text columns as
//                    n×1 cell arrays of char), struct `summary` (summary.json), char `sweep` (sweep.yaml).
//
// Version 5 (the default, every MATLAB, Octave and scipy.io reads it) or 7.3 (HDF5 inside: files over
// 2 GB, h5py). The file is written to a temporary name beside its target and renamed when complete.
// Without libmatio at build time every writer throws OutputError saying so.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/simulator.hpp"

namespace quadtrack {

enum class MatVersion { v5, v73 };

/// "5" or "7.3" → the version; anything else throws std::invalid_argument naming the value.
MatVersion parse_mat_version(const std::string& text);

/// True when this build has libmatio (the writers work).
bool mat_supported();

/// A named column of a table.
struct MatColumn {
  std::string name;
  std::vector<double> numbers;     ///< used when `text` is empty
  std::vector<std::string> text;   ///< a text column (cell array of char)
};

/// Writes `file` with: a struct `table_name` of the columns, a struct `json_name` of the JSON object, and
/// a char array `text_name` holding `text`. Atomic (temporary file, then rename). Throws OutputError.
void write_mat_file(const std::filesystem::path& file, MatVersion version, const std::string& table_name,
                    const std::vector<MatColumn>& columns, const std::string& json_name, const nlohmann::json& object,
                    const std::string& text_name, const std::string& text);

/// Collects the rows trajectory.csv holds (every `every`-th step and the last) as columns, for
/// trajectory.mat. Memory grows with the logged rows only (45 doubles each).
class MatLogSink final : public LogRateSink {
 public:
  /// `expected_rows` (the log's length, e.g. duration × log rate + 2) is reserved up front, so that the
  /// simulation thread does not reallocate while the run goes.
  MatLogSink(long every, std::size_t expected_rows);
  /// The columns, named as trajectory.csv's header.
  std::vector<MatColumn> columns() const;

 private:
  void keep(const Sample& row) override;
  std::vector<std::vector<double>> data_;  ///< per column
};

/// Several sinks as one (run_scenario takes one log sink).
class FanOutSink final : public StepSink {
 public:
  explicit FanOutSink(std::vector<StepSink*> sinks) : sinks_(std::move(sinks)) {}
  void on_step(long step, const Sample& row) override {
    for (StepSink* s : sinks_) s->on_step(step, row);
  }
  void on_finish(long last_step, const Sample& last) override {
    for (StepSink* s : sinks_) s->on_finish(last_step, last);
  }

 private:
  std::vector<StepSink*> sinks_;
};

/// The columns of a CSV text with a header row: the columns named in `text_columns` are text (cell
/// arrays), every other is numeric with empty fields as NaN, whatever the data (a column of only empty
/// cells is still numbers). A field of a numeric column that is not a number throws, naming it.
std::vector<MatColumn> csv_columns(const std::string& csv, const std::vector<std::string>& text_columns);

}  // namespace quadtrack
