#pragma once
// Run outputs: trajectory.csv (the log, at simulation.log_rate_hz), metrics.json, scenario.yaml and the
// quadtrack.json manifest, written into a result directory that is safe by construction:
// - A result directory carries a manifest (quadtrack.json: tool version, command, scenario hash, time).
//   Only such a directory (or an empty one, or one holding only result directories) is ever replaced;
//   anything else at the path — a user's directory, a file, a symbolic link — is refused before any
//   work is done (OutputError), and nothing is touched.
// - Everything is written into a hidden sibling `.NAME.partial-PID-TAG` first, fsync'ed, and swapped
//   into place in one step (renameat2 RENAME_EXCHANGE; rename-over where the file system lacks it), so
//   the path always holds either the old complete result or the new complete one. Leftover siblings of
//   killed runs are removed by the next run into the same parent.
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <thread>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiments/runner.hpp"

namespace quadtrack {

/// An output path the user chose cannot be used (not ours to replace, not creatable): exit 2.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The tool's version and the commit it was configured from ("unknown" outside a git checkout).
const std::string& quadtrack_version();
const std::string& quadtrack_build_commit();

/// FNV-1a 64-bit hash of a text, as 16 hex digits (identifies a resolved scenario; not a security hash).
std::string fnv1a64_hex(const std::string& text);

/// The CSV header, in column order.
const std::string& trajectory_csv_header();

/// The number of trajectory.csv columns, and one row's values in column order (the flags as 0 or 1):
/// what the CSV writer formats and the Python binding hands back as arrays.
inline constexpr int kTrajectoryColumns = 45;
using TrajectoryRow = std::array<double, kTrajectoryColumns>;
TrajectoryRow trajectory_row(const Sample& s);

/// Writes the rows of a record whose step index is a multiple of `every` (the record holds every
/// `sim.record_every`-th step), and always the last one.
void write_trajectory_csv(std::ostream& os, const SimResult& sim, long every);

/// Streams trajectory.csv as the run goes: every `every`-th step and the last, to a buffered file.
/// Formatting the numbers costs more than simulating the steps between two logged rows, so a writer
/// thread does it (as flight loggers do): the simulation thread copies each logged row into a ring of
/// preallocated slots, the writer formats and writes them in order. The file is byte-identical to a
/// synchronous write; the simulation thread never allocates, makes no system call, and waits only if
/// the ring is full.
class CsvLogSink final : public LogRateSink {
 public:
  CsvLogSink(const std::filesystem::path& file, long every);
  ~CsvLogSink() override;
  CsvLogSink(const CsvLogSink&) = delete;
  CsvLogSink& operator=(const CsvLogSink&) = delete;
  /// Waits for the writer, flushes and closes; throws std::runtime_error naming the file if any write failed.
  void close();

 private:
  void keep(const Sample& row) override;  ///< into the ring
  void stop_writer();  ///< lets the writer drain the ring and joins it (idempotent)
  void write_rows();  ///< the writer thread

  static constexpr std::size_t kSlots = 1024;  ///< rows in flight (a power of two)
  std::filesystem::path path_;
  std::vector<char> buffer_;
  std::ofstream file_;
  std::vector<Sample> ring_;
  std::atomic<std::uint64_t> produced_{0}, consumed_{0};
  std::atomic<bool> done_{false};
  std::thread writer_;
};

nlohmann::json metrics_json(const RunOutput& run);

/// The manifest that marks `dir` as a quadtrack result directory, or a null json if there is none.
nlohmann::json read_manifest(const std::filesystem::path& dir);

/// A result directory written in full or not at all; see the header comment.
class AtomicDirectory {
 public:
  /// Checks `target` (OutputError if it is not ours to replace), removes dead runs' leftovers beside it
  /// and creates the staging directory. `command` goes into the manifest.
  AtomicDirectory(std::filesystem::path target, const std::string& command);
  ~AtomicDirectory();  ///< removes the staging directory unless committed
  AtomicDirectory(const AtomicDirectory&) = delete;
  AtomicDirectory& operator=(const AtomicDirectory&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  /// Fields added here are written into quadtrack.json at commit (e.g. the scenario hash, a shard).
  nlohmann::json& manifest() { return manifest_; }
  /// Writes the manifest, fsyncs the staging tree, checks `target` again and swaps it into place.
  void commit();

 private:
  std::filesystem::path shown_, target_, staging_;  ///< as given (for messages), absolute, the sibling
  nlohmann::json manifest_;
  bool committed_ = false;
};

/// Why `target` may not be replaced by a quadtrack result, or "" if it may (absent, empty, ours).
std::string refusal_to_replace(const std::filesystem::path& target);

/// Writes a file in full (temp file, fsync, rename). Throws std::runtime_error on I/O failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

/// The whole content of a regular file of at most `max_bytes`; throws std::runtime_error naming the
/// file if it is missing, not a regular file (a FIFO, a device, a directory), larger, or unreadable.
std::string read_file(const std::filesystem::path& path, std::size_t max_bytes = std::size_t{64} << 20);

/// Copies a file in full (read, then write_file_atomic).
void copy_file_atomic(const std::filesystem::path& from, const std::filesystem::path& to);


/// The manifest of one run's directory (command, scenario name and hash).
nlohmann::json run_manifest(const RunOutput& run, const std::string& command);

/// metrics.json, scenario.yaml and quadtrack.json of one run into an existing directory (inside a
/// larger atomic directory; the caller commits). trajectory.csv from the run's record unless
/// `with_log` is false (a CsvLogSink may already have streamed it).
void write_run_files(const std::filesystem::path& dir, const RunOutput& run, bool with_log = true);

}  // namespace quadtrack
