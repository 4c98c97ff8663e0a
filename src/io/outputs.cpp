#include "io/outputs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <sstream>
#include <stdexcept>

#include "io/scenario_writer.hpp"

#ifndef QUADTRACK_VERSION
#define QUADTRACK_VERSION "unknown"
#endif
#ifndef QUADTRACK_BUILD_COMMIT
#define QUADTRACK_BUILD_COMMIT "unknown"
#endif

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestName = "quadtrack.json";
constexpr const char* kStagingMarker = ".quadtrack-staging";

std::string quoted(const fs::path& p) {
  std::string q(1, '\'');  // built in steps: GCC 12's -Wrestrict misfires on "'" + std::string
  q += p.string();
  q += '\'';
  return q;
}

std::string errno_text(int e) { return std::strerror(e); }

/// fsync of one file or directory; throws naming it.
void fsync_path(const fs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | (directory ? O_DIRECTORY : 0));
  if (fd < 0) throw std::runtime_error("cannot open " + p.string() + " to sync it: " + errno_text(errno));
  const int rc = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (rc != 0 && e != EINVAL) throw std::runtime_error("cannot sync " + p.string() + ": " + errno_text(e));
}

void fsync_tree(const fs::path& root) {
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_symlink()) continue;
    if (e.is_regular_file()) fsync_path(e.path(), false);
    else if (e.is_directory()) fsync_path(e.path(), true);
  }
  fsync_path(root, true);
}

bool pid_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

/// `.NAME.partial-PID-TAG` (or `...-TAG.old`): the PID, or -1 if the name is not a staging name.
long staging_pid(const std::string& name) {
  if (name.empty() || name[0] != '.') return -1;
  const auto at = name.rfind(".partial-");
  if (at == std::string::npos) return -1;
  long pid = -1;
  const char* first = name.data() + at + 9;
  const auto [end, ec] = std::from_chars(first, name.data() + name.size(), pid);
  if (ec != std::errc() || end == first || *end != '-') return -1;
  return pid;
}

/// Removes staging leftovers of runs that are no longer alive (killed, or lost power) beside `target`.
void remove_dead_leftovers(const fs::path& parent) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    const long pid = staging_pid(name);
    if (pid < 0 || pid_alive(pid) || e.is_symlink() || !e.is_directory()) continue;
    if (!fs::exists(e.path() / kStagingMarker) && read_manifest(e.path()).is_null()) continue;
    std::error_code rm;
    fs::remove_all(e.path(), rm);
  }
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void write_plain(const fs::path& path, const std::string& content) {
  std::ofstream f(path, std::ios::binary);
  f << content;
  f.close();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

const std::string& quadtrack_version() {
  static const std::string v = QUADTRACK_VERSION;
  return v;
}
const std::string& quadtrack_build_commit() {
  static const std::string v = QUADTRACK_BUILD_COMMIT;
  return v;
}

std::string fnv1a64_hex(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

const std::string& trajectory_csv_header() {
  static const std::string h =
      "t,x,y,z,phi,theta,psi,vx,vy,vz,phi_dot,theta_dot,psi_dot,x_ref,y_ref,z_ref,phi_ref,theta_ref,psi_ref,"
      "U1_cmd,tau_phi_cmd,tau_theta_cmd,tau_psi_cmd,U1,tau_phi,tau_theta,tau_psi,"
      "dist_fx,dist_fy,dist_fz,dist_mx,dist_my,dist_mz,rotor_1,rotor_2,rotor_3,rotor_4,saturated,tilt_clamped,"
      "tau_body_x_cmd,tau_body_y_cmd,tau_body_z_cmd,tau_body_x,tau_body_y,tau_body_z";
  return h;
}

namespace {

constexpr int kSaturatedColumn = 37;  // saturated, then tilt_clamped

/// One CSV row: t to the microsecond, the flags as 0/1, everything else with std::to_chars (shortest
/// round-trip algorithms, no locale; several times faster than printf) to 9 significant digits.
void put_row(std::ostream& os, const Sample& s) {
  const TrajectoryRow v = trajectory_row(s);
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v[0], std::chars_format::fixed, 6);
  os.write(buf, res.ptr - buf);
  for (int k = 1; k < kTrajectoryColumns; ++k) {
    buf[0] = ',';
    if (k == kSaturatedColumn || k == kSaturatedColumn + 1) {
      buf[1] = v[k] != 0 ? '1' : '0';
      os.write(buf, 2);
      continue;
    }
    const auto r = std::to_chars(buf + 1, buf + sizeof buf, v[k], std::chars_format::general, 9);
    os.write(buf, r.ptr - buf);
  }
  os << '\n';
}

}  // namespace

TrajectoryRow trajectory_row(const Sample& s) {
  TrajectoryRow v{};
  int i = 0;
  auto put = [&](const auto& vec) {
    for (Eigen::Index k = 0; k < vec.size(); ++k) v[i++] = vec[k];
  };
  v[i++] = s.t;
  put(s.state.position_m);
  put(s.state.euler_rad);
  put(s.state.velocity_mps);
  put(s.state.euler_rate_radps);
  put(s.position_ref);
  put(s.euler_ref);
  put(s.command);
  put(s.applied);
  put(s.disturbance);
  put(s.rotor_thrust_n);
  v[i++] = s.saturated ? 1.0 : 0.0;
  v[i++] = s.tilt_clamped ? 1.0 : 0.0;
  put(s.command_body_nm);
  put(s.applied_body_nm);
  return v;
}

void write_trajectory_csv(std::ostream& os, const SimResult& sim, long every) {
  os << trajectory_csv_header() << '\n';
  const std::size_t n = sim.record.size();
  const long stride = std::max(1L, sim.record_every);
  for (std::size_t i = 0; i < n; ++i) {
    const long step = static_cast<long>(i) * stride;  // the last row may be off the stride: always written
    if (step % every != 0 && i + 1 != n) continue;
    put_row(os, sim.record[i]);
  }
}

CsvLogSink::CsvLogSink(const fs::path& file, long every)
    : LogRateSink(every), path_(file), buffer_(1 << 20), ring_(kSlots) {
  file_.rdbuf()->pubsetbuf(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  file_.open(file, std::ios::binary);
  if (!file_) throw std::runtime_error("cannot write " + file.string());
  file_ << trajectory_csv_header() << '\n';
  writer_ = std::thread([this] { write_rows(); });
}

void CsvLogSink::stop_writer() {
  if (writer_.joinable()) {
    done_.store(true, std::memory_order_release);  // after the last push: the writer drains, then returns
    writer_.join();
  }
}

CsvLogSink::~CsvLogSink() { stop_writer(); }

void CsvLogSink::keep(const Sample& row) {
  const std::uint64_t n = produced_.load(std::memory_order_relaxed);
  // Full: wait for the writer to free a slot (it is far faster than the loop between logged rows, so
  // this does not happen in a run; a wake-up per row would cost a system call, so the writer polls).
  while (n - consumed_.load(std::memory_order_acquire) >= kSlots) std::this_thread::yield();
  ring_[n % kSlots] = row;
  produced_.store(n + 1, std::memory_order_release);
}

void CsvLogSink::write_rows() {
  std::uint64_t next = 0;
  for (;;) {
    const bool done = done_.load(std::memory_order_acquire);  // read before the rows: set after the last push
    const std::uint64_t available = produced_.load(std::memory_order_acquire);
    if (next == available) {
      if (done) return;
      // Polls: 200 µs is a few logged rows of a fast run, far from filling the ring.
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    for (; next < available; ++next) put_row(file_, ring_[next % kSlots]);
    consumed_.store(next, std::memory_order_release);
  }
}

void CsvLogSink::close() {
  stop_writer();
  file_.close();
  if (!file_) throw std::runtime_error("cannot write " + path_.string() + " (disk full?)");
}

nlohmann::json metrics_json(const RunOutput& run) {
  using nlohmann::json;
  auto per_state = [](const std::array<double, 6>& v) {
    json j = json::object();
    for (int i = 0; i < 6; ++i) j[kStateNames[i]] = v[i];
    return j;
  };
  json j;
  j["scenario"] = run.scenario.name;
  j["controller"] = run.scenario.controller;
  j["status"] = to_string(run.sim.status.code);
  j["status_reason"] = run.sim.status.reason;
  j["status_time_s"] = run.sim.status.time_s;
  j["duration_s"] = run.sim.duration_s();
  j["metrics_window_s"] = {run.metrics.t_start_s, run.metrics.t_end_s};
  j["ise"] = per_state(run.metrics.ise);
  j["iae"] = per_state(run.metrics.iae);
  j["rmse"] = per_state(run.metrics.rmse);
  j["max_abs_error"] = per_state(run.metrics.max_abs_error);
  json inertia = json::array();
  for (int r = 0; r < 3; ++r)
    inertia.push_back({run.plant.inertia_kgm2(r, 0), run.plant.inertia_kgm2(r, 1), run.plant.inertia_kgm2(r, 2)});
  j["plant"] = {{"mass_kg", run.plant.mass_kg}, {"inertia_kgm2", inertia}};
  const double steps = static_cast<double>(run.sim.steps);
  j["saturated_fraction"] = steps > 0 ? run.sim.saturated_steps / steps : 0.0;
  j["tilt_clamped_fraction"] = steps > 0 ? run.sim.tilt_clamped_steps / steps : 0.0;
  j["wall_time_s"] = run.wall_time_s;
  return j;
}

nlohmann::json read_manifest(const fs::path& dir) {
  std::error_code ec;
  const fs::path file = dir / kManifestName;
  if (!fs::is_regular_file(fs::symlink_status(file, ec))) return nullptr;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(file, 1 << 20));
    if (j.is_object() && j.contains("quadtrack") && j["quadtrack"].is_object() && j["quadtrack"].contains("version"))
      return j;
  } catch (const std::exception&) {
  }
  return nullptr;
}

std::string refusal_to_replace(const fs::path& target) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (ec || st.type() == fs::file_type::not_found) return "";
  const std::string advice = "; nothing was written. Choose another --out, or move it away yourself";
  if (st.type() == fs::file_type::symlink)
    return quoted(target) + " is a symbolic link, not a quadtrack result directory" + advice;
  if (st.type() != fs::file_type::directory)
    return quoted(target) + " is a file, not a quadtrack result directory" + advice;
  if (!read_manifest(target).is_null()) return "";
  std::vector<std::string> foreign;
  for (const auto& e : fs::directory_iterator(target, ec)) {
    const std::string name = e.path().filename().string();
    if (staging_pid(name) >= 0) continue;
    if (!e.is_symlink() && e.is_directory() && !read_manifest(e.path()).is_null()) continue;  // a result inside
    foreign.push_back(name);
  }
  if (ec) return "cannot read the directory " + quoted(target) + ": " + ec.message() + advice;
  if (foreign.empty()) return "";  // empty, or holding only quadtrack results: nothing of anyone else's is lost
  std::sort(foreign.begin(), foreign.end());
  std::string list;
  for (std::size_t i = 0; i < foreign.size() && i < 3; ++i) list += (i ? ", " : "") + foreign[i];
  if (foreign.size() > 3) list += ", and " + std::to_string(foreign.size() - 3) + " more";
  return quoted(target) + " exists and is not a quadtrack result directory (it has no " + kManifestName +
         " and holds " + list + "); quadtrack replaces only its own results" + advice;
}

AtomicDirectory::AtomicDirectory(fs::path target, const std::string& command) {
  if (target.empty()) throw OutputError("the output directory is an empty path; give --out DIR");
  shown_ = target;
  const fs::path& shown = shown_;
  target_ = fs::absolute(target).lexically_normal();
  if (target_.filename().empty()) target_ = target_.parent_path();  // "dir/" → "dir"
  if (target_ == target_.root_path()) throw OutputError(quoted(shown) + " is the root directory; give another --out");
  if (const std::string why = refusal_to_replace(shown_); !why.empty()) throw OutputError(why);
  const fs::path parent = target_.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec || !fs::is_directory(parent))
    throw OutputError("cannot create the output directory's parent " + quoted(parent) + ": " +
                      (ec ? ec.message() : std::string("not a directory")));
  remove_dead_leftovers(parent);
  std::random_device rd;
  char tag[16];
  std::snprintf(tag, sizeof tag, "%08x", static_cast<unsigned>(rd()));
  std::string name(1, '.');  // built in steps: GCC 12's -Wrestrict misfires on "." + std::string
  name += target_.filename().string();
  name += ".partial-" + std::to_string(::getpid()) + "-" + tag;
  staging_ = parent / name;
  if (!fs::create_directory(staging_, ec) || ec)
    throw OutputError("cannot create " + quoted(staging_) + " beside the output directory: " +
                      (ec ? ec.message() : std::string("it exists")));
  write_plain(staging_ / kStagingMarker, std::to_string(::getpid()) + "\n");
  manifest_ = {{"quadtrack", {{"version", quadtrack_version()}, {"build_commit", quadtrack_build_commit()}}},
               {"command", command},
               {"created_utc", utc_now()}};
}

AtomicDirectory::~AtomicDirectory() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void AtomicDirectory::commit() {
  fs::remove(staging_ / kStagingMarker);
  write_plain(staging_ / kManifestName, manifest_.dump(2) + "\n");
  fsync_tree(staging_);
  // The target may have changed while we worked: check again right before the swap.
  if (const std::string why = refusal_to_replace(target_); !why.empty()) throw OutputError(why + " (it changed while the command ran)");
  std::error_code ec;
  const bool exists = fs::symlink_status(target_, ec).type() != fs::file_type::not_found;
  if (exists) {
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
      committed_ = true;
      fs::remove_all(staging_, ec);  // now holds the old result
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
      // No atomic exchange on this file system: rename the old one aside, then the new one into place.
      const fs::path old = staging_.string() + ".old";
      fs::rename(target_, old);
      fs::rename(staging_, target_);
      committed_ = true;
      fs::remove_all(old, ec);
    } else {
      throw std::runtime_error("cannot replace " + quoted(target_) + ": " + errno_text(errno));
    }
  } else {
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) == 0) {
      committed_ = true;
    } else if (errno == EEXIST) {
      throw OutputError(quoted(target_) + " appeared while the command ran; nothing was replaced");
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
      fs::rename(staging_, target_);
      committed_ = true;
    } else {
      throw std::runtime_error("cannot create " + quoted(target_) + ": " + errno_text(errno));
    }
  }
  fsync_path(target_.parent_path(), true);
}

void write_file_atomic(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  try {
    write_plain(tmp, content);
    fsync_path(tmp, false);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path);
}

std::string read_file(const fs::path& path, std::size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; the regular-file check below refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw std::runtime_error(path.string() + ": cannot open: " + errno_text(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(path.string() + ": not a regular file" +
                             (S_ISDIR(st.st_mode) ? " (a directory)" : S_ISFIFO(st.st_mode) ? " (a FIFO)" : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? " (a device)" : ""));
  }
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    ::close(fd);
    char msg[64];
    std::snprintf(msg, sizeof msg, "%.4g MiB", static_cast<double>(max_bytes) / 1048576.0);
    throw std::runtime_error(path.string() + ": larger than the " + msg + " a quadtrack input may have");
  }
  std::string out(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  out.resize(got);
  return out;
}

void copy_file_atomic(const fs::path& from, const fs::path& to) { write_file_atomic(to, read_file(from)); }

nlohmann::json run_manifest(const RunOutput& run, const std::string& command) {
  return {{"quadtrack", {{"version", quadtrack_version()}, {"build_commit", quadtrack_build_commit()}}},
          {"command", command},
          {"scenario", run.scenario.name},
          {"scenario_hash", fnv1a64_hex(scenario_to_yaml(run.scenario))},
          {"created_utc", utc_now()}};
}

void write_run_files(const fs::path& dir, const RunOutput& run, bool with_log) {
  if (with_log) {
    std::ofstream f;
    std::vector<char> buffer(1 << 20);
    f.rdbuf()->pubsetbuf(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    f.open(dir / "trajectory.csv", std::ios::binary);
    write_trajectory_csv(f, run.sim, log_every(run.scenario));
    f.close();
    if (!f) throw std::runtime_error("cannot write " + (dir / "trajectory.csv").string());
  }
  write_plain(dir / "metrics.json", metrics_json(run).dump(2) + "\n");
  write_plain(dir / "scenario.yaml", scenario_to_yaml(run.scenario));
  write_plain(dir / kManifestName, run_manifest(run, "run").dump(2) + "\n");
}

}  // namespace quadtrack
