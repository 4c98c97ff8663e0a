#pragma once
// Run outputs: trajectory.csv (decimated log), metrics.json, scenario.yaml, written into a directory
// atomically: everything goes to a hidden sibling first and is renamed into place when complete, so
// an interrupted run never leaves a half-written directory that looks finished, and the previous
// result stays intact until the new one is whole.
#include <filesystem>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "io/build.hpp"

namespace quadtrack {

/// The CSV header, in column order.
const std::string& trajectory_csv_header();

/// Writes every `every`-th row of the record (and always the last one).
void write_trajectory_csv(std::ostream& os, const SimResult& sim, long every);

nlohmann::json metrics_json(const RunOutput& run);

/// A directory written in full or not at all.
class AtomicDirectory {
 public:
  explicit AtomicDirectory(std::filesystem::path target);
  ~AtomicDirectory();  ///< removes the staging directory unless committed
  AtomicDirectory(const AtomicDirectory&) = delete;
  AtomicDirectory& operator=(const AtomicDirectory&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  /// Replaces `target` by the staging directory (the old one is removed only after the rename).
  void commit();

 private:
  std::filesystem::path target_, staging_;
  bool committed_ = false;
};

/// Writes a file in full (temp file + rename). Throws std::runtime_error on I/O failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

/// The whole content of a file; throws std::runtime_error if it cannot be read.
std::string read_file(const std::filesystem::path& path);

/// Copies a file in full (read, then write_file_atomic).
void copy_file_atomic(const std::filesystem::path& from, const std::filesystem::path& to);

/// A generated page: the template file with `marker` replaced by `body`, written atomically to `to`.
void write_from_template(const std::filesystem::path& template_file, const std::string& marker,
                         const std::string& body, const std::filesystem::path& to);

/// trajectory.csv (unless `with_log` is false), metrics.json and scenario.yaml of one run into `dir`
/// (atomically).
void write_run_directory(const std::filesystem::path& dir, const RunOutput& run, bool with_log = true);

/// Writes the same files into an existing directory (used inside a larger atomic directory).
void write_run_files(const std::filesystem::path& dir, const RunOutput& run, bool with_log = true);

}  // namespace quadtrack
