#include "io/pil.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <qt_core/cascade.hpp>

#include "control/cascade_f32.hpp"
#include "sim/interrupt.hpp"

extern char** environ;

namespace quadtrack {

namespace {

constexpr std::uint32_t kRequest = 0x52505451u;  // "QTPR"
constexpr std::uint32_t kReply = 0x41505451u;    // "QTPA"

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A PilError's message without its leading "pil: ", for fail(), which adds it with QEMU's last words.
std::string without_prefix(const PilError& e) {
  const std::string m = e.what();
  return m.rfind("pil: ", 0) == 0 ? m.substr(5) : m;
}

/// A word the image sent, and its reading as a signed word when that is what a negative count looks like.
std::string word_text(std::uint32_t v) {
  std::string t = std::to_string(v);
  if (v >= 0x80000000u) t += " (" + std::to_string(static_cast<std::int32_t>(v)) + " as a signed word)";
  return t;
}

/// A small file's text, read without following a symbolic link, only when it is a regular file of this
/// user's; nullopt otherwise (absent, another owner's, too big, unreadable).
std::optional<std::string> read_own_small_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return std::nullopt;
  struct stat st {};
  std::string text;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == ::geteuid() && st.st_size <= 4096) {
    char buf[4097];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n >= 0 && n <= 4096) text.assign(buf, static_cast<std::size_t>(n));
    else st.st_mode = 0;
  } else {
    st.st_mode = 0;
  }
  ::close(fd);
  if (!S_ISREG(st.st_mode)) return std::nullopt;
  return text;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

/// Field 22 of /proc/PID/stat (the start time, in clock ticks since boot), and whether the process is
/// a zombie (dead, not yet waited for). The command name (field 2) may hold spaces and parentheses: the
/// fields are counted from its last ')'.
enum class Liveness { running, gone, unknown };
Liveness process_liveness(long pid, const std::string& start) {
  const std::string path = "/proc/" + std::to_string(pid) + "/stat";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno == ENOENT || errno == ESRCH ? Liveness::gone : Liveness::unknown;
  char buf[1024];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return n == 0 || errno == ESRCH ? Liveness::gone : Liveness::unknown;  // exited while read
  const std::string stat(buf, static_cast<std::size_t>(n));
  const std::size_t paren = stat.rfind(')');
  if (paren == std::string::npos) return Liveness::unknown;
  std::istringstream fields(stat.substr(paren + 1));
  std::vector<std::string> f;
  for (std::string w; fields >> w;) f.push_back(w);
  if (f.size() < 20) return Liveness::unknown;
  if (f[0] == "Z" || f[0] == "X") return Liveness::gone;  // f[0] is field 3, the state
  return f[19] == start ? Liveness::running : Liveness::gone;  // another start time: the pid was reused
}

std::string own_start_time() {
  const auto text = read_own_small_file("/proc/self/stat");
  // /proc/self/stat is root's when this process is not dumpable; fall back to reading it by pid.
  std::string stat = text ? *text : std::string();
  if (stat.empty()) {
    std::ifstream in("/proc/" + std::to_string(::getpid()) + "/stat");
    std::getline(in, stat);
  }
  const std::size_t paren = stat.rfind(')');
  if (paren == std::string::npos) return "";
  std::istringstream fields(stat.substr(paren + 1));
  std::vector<std::string> f;
  for (std::string w; fields >> w;) f.push_back(w);
  return f.size() >= 20 ? f[19] : "";
}

std::string boot_id() {
  std::ifstream in("/proc/sys/kernel/random/boot_id");
  std::string id;
  std::getline(in, id);
  return trimmed(id);
}

std::string pid_namespace() {
  char buf[128];
  const ssize_t n = ::readlink("/proc/self/ns/pid", buf, sizeof buf - 1);
  return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
}

std::string host_name() {
  char buf[256] = {};
  return ::gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : std::string();
}

constexpr const char* kOwnerHeader = "quadtrack-pil-owner 1";

/// The owner record's fields (host, boot, pidns, pid, start), or nullopt when it is not one.
std::optional<std::map<std::string, std::string>> parse_owner_record(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line != kOwnerHeader) return std::nullopt;
  std::map<std::string, std::string> kv;
  while (std::getline(in, line)) {
    const std::size_t sp = line.find(' ');
    if (sp == std::string::npos) return std::nullopt;
    kv[line.substr(0, sp)] = line.substr(sp + 1);
  }
  for (const char* key : {"host", "boot", "pidns", "pid", "start"})
    if (!kv.count(key) || kv[key].empty()) return std::nullopt;
  return kv;
}

/// mkdtemp's name for a session: the prefix and six letters or digits.
bool is_session_name(const std::string& name) {
  static const std::string prefix = "quadtrack-pil-";
  if (name.size() != prefix.size() + 6 || name.compare(0, prefix.size(), prefix) != 0) return false;
  return std::all_of(name.begin() + static_cast<std::ptrdiff_t>(prefix.size()), name.end(),
                     [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); });
}

/// Whether the session directory `dir` (already known to be this user's directory) belongs to a process
/// that is gone for certain.
bool session_is_stale(const std::filesystem::path& dir) {
  const auto text = read_own_small_file((dir / "owner").string());
  if (!text) return false;  // no record (a session between mkdtemp and its record, or not ours): kept
  const auto rec = parse_owner_record(*text);
  if (!rec) return false;
  const std::string host = host_name(), boot = boot_id();
  if (host.empty() || rec->at("host") != host) return false;  // another machine sharing this TMPDIR
  if (boot.empty()) return false;
  if (rec->at("boot") != boot) return true;  // this machine, an earlier boot: every process of it is gone
  if (rec->at("pidns") != pid_namespace()) return false;  // its pid means another process table
  const std::string& pid_text = rec->at("pid");
  if (pid_text.size() > 10 || !std::all_of(pid_text.begin(), pid_text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  const long pid = std::stol(pid_text);
  if (pid <= 0) return false;
  return process_liveness(pid, rec->at("start")) == Liveness::gone;
}

std::string tail_of(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  // QEMU's first line says what went wrong, its last ones where: keep both ends of a long log.
  if (s.size() > 900) s = s.substr(0, 400) + " ... " + s.substr(s.size() - 400);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

std::string pil_owner_record() {
  return std::string(kOwnerHeader) + "\nhost " + host_name() + "\nboot " + boot_id() + "\npidns " + pid_namespace() +
         "\npid " + std::to_string(::getpid()) + "\nstart " + own_start_time() + "\n";
}

std::vector<std::filesystem::path> reap_stale_pil_dirs(const std::filesystem::path& tmpdir) {
  std::vector<std::filesystem::path> reaped;
  DIR* d = ::opendir(tmpdir.c_str());
  if (!d) return reaped;
  std::vector<std::string> names;
  while (const dirent* e = ::readdir(d))
    if (is_session_name(e->d_name)) names.emplace_back(e->d_name);
  ::closedir(d);
  for (const std::string& name : names) {
    const std::filesystem::path dir = tmpdir / name;
    struct stat st {};
    if (::lstat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid()) continue;
    if (!session_is_stale(dir)) continue;
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);  // another session reaping it at the same time is no failure
    if (!ec) reaped.push_back(dir);
  }
  return reaped;
}

int PilReport::on_init(const std::vector<std::uint8_t>& r) {
  if (r.size() != 12) throw PilError("pil: init: a reply of " + std::to_string(r.size()) + " bytes, expected 12");
  std::uint32_t w[3];
  std::memcpy(w, r.data(), 12);
  calibration_instructions = w[1];
  calibration_ticks = w[2];
  return static_cast<std::int32_t>(w[0]);
}

int PilReport::on_update(const std::vector<std::uint8_t>& r, qt_command& out, std::uint32_t& ticks) {
  if (r.size() != 8 + sizeof out)
    throw PilError("pil: update: a reply of " + std::to_string(r.size()) + " bytes, expected " + std::to_string(8 + sizeof out));
  std::int32_t code;
  std::memcpy(&code, r.data(), 4);
  std::memcpy(&out, r.data() + 4, sizeof out);
  std::memcpy(&ticks, r.data() + 4 + sizeof out, 4);
  ++updates;
  if (updates == 1 || ticks > max_update_ticks) max_update_ticks = ticks, max_update_at = updates;
  bool finite = std::isfinite(out.thrust_n);
  for (float v : out.torque_body_nm) finite = finite && std::isfinite(v);
  for (float v : out.generalized) finite = finite && std::isfinite(v);
  for (float v : out.euler_ref_rad) finite = finite && std::isfinite(v);
  for (float v : out.euler_ref_unfiltered_rad) finite = finite && std::isfinite(v);
  if (!finite && nonfinite_command_at == 0) nonfinite_command_at = updates;
  constexpr std::uint32_t known = (static_cast<std::uint32_t>(QT_CMD_OUTER_LATE) << 1) - 1;  // every qt_command_flags bit
  if ((out.flags & ~known) != 0 && unknown_flags_at == 0) unknown_flags_at = updates, unknown_flags = out.flags;
  return code;
}

int PilReport::on_hook_call(const std::vector<std::uint8_t>& r, void* stack_out, std::size_t stack_bytes,
                            std::size_t floats_from, qt_command& out, std::uint32_t& ticks) {
  const std::size_t expected = 4 + stack_bytes + sizeof out + 4;
  if (r.size() != expected)
    throw PilError("pil: hook call: a reply of " + std::to_string(r.size()) + " bytes, expected " + std::to_string(expected));
  std::vector<std::uint8_t> as_update(8 + sizeof out);
  std::memcpy(as_update.data(), r.data(), 4);
  std::memcpy(as_update.data() + 4, r.data() + 4 + stack_bytes, sizeof out + 4);
  const int code = on_update(as_update, out, ticks);
  std::memcpy(stack_out, r.data() + 4, stack_bytes);
  // The stack's outputs are floats from `floats_from` on (the Crazyflie's control_t starts with its mode): each
  // must be finite.
  for (std::size_t off = floats_from; off + sizeof(float) <= stack_bytes; off += sizeof(float)) {
    float v;
    std::memcpy(&v, r.data() + 4 + off, sizeof v);
    if (!std::isfinite(v) && nonfinite_command_at == 0) nonfinite_command_at = updates;
  }
  return code;
}

void PilReport::on_finish(const std::vector<std::uint8_t>& r) {
  if (r.size() != 8) throw PilError("pil: finish: a reply of " + std::to_string(r.size()) + " bytes, expected 8");
  std::memcpy(&stack_used_bytes, r.data(), 4);
  std::memcpy(&stack_size_bytes, r.data() + 4, 4);
  finished = true;
}

double PilReport::instructions_per_tick() const {
  return calibration_ticks > 0 ? static_cast<double>(calibration_instructions) / calibration_ticks : 0.0;
}

std::string pil_report_problem(const PilReport& r, const PilImageFacts& facts) {
  const std::string corrupt = ": the report is corrupt";
  const std::string systick = ", beyond what the 24-bit SysTick counts (" + std::to_string(kSysTickMaxTicks) + ")";
  if (r.calibration_ticks == 0) return "the image reported calibration_ticks 0: its SysTick did not count";
  if (r.calibration_ticks > kSysTickMaxTicks)
    return "the image reported calibration_ticks " + word_text(r.calibration_ticks) + systick + corrupt;
  // The calibration loop is 400,000 instructions and a few reads around it, measured to one tick in
  // about 10,000: 1 % holds that and nothing else.
  const double per_tick = r.instructions_per_tick();
  if (!(std::abs(per_tick - kInstructionsPerTick) <= 0.01 * kInstructionsPerTick)) {
    std::ostringstream os;
    os << "the image reported calibration_instructions " << r.calibration_instructions << " over calibration_ticks "
       << r.calibration_ticks << ", " << per_tick << " instructions a SysTick tick, not within 1 % of the "
       << kInstructionsPerTick << " of mps2-an386 under -icount shift=0" << corrupt;
    return os.str();
  }
  if (r.updates > 0 && r.max_update_ticks > kSysTickMaxTicks)
    return "the image reported update_ticks " + word_text(r.max_update_ticks) + " at update " + std::to_string(r.max_update_at) +
           systick + corrupt;
  if (r.nonfinite_command_at > 0)
    return "the image reported a non-finite command at update " + std::to_string(r.nonfinite_command_at) +
           ", which the core never returns (it holds its last good command)" + corrupt;
  if (r.unknown_flags_at > 0) {
    char flags[16];
    std::snprintf(flags, sizeof flags, "0x%08x", r.unknown_flags);
    return "the image reported command flags " + std::string(flags) + " at update " + std::to_string(r.unknown_flags_at) +
           ", bits qt_core.h does not define" + corrupt;
  }
  if (r.finished) {
    const std::uint32_t linked = facts.linked_stack_bytes;
    if (r.stack_size_bytes != linked)
      return "the image reported stack_size_bytes " + word_text(r.stack_size_bytes) + ", but it was linked with a " +
             std::to_string(linked) + "-byte stack" + corrupt;
    if (r.stack_used_bytes > linked)
      return "the image reported stack_used_bytes " + word_text(r.stack_used_bytes) + ", more than its " + std::to_string(linked) +
             "-byte stack" + corrupt;
    // The paint is read a word at a time, and main's own frame is on the stack when it is read.
    if (r.stack_used_bytes == 0 || r.stack_used_bytes % 4 != 0)
      return "the image reported stack_used_bytes " + std::to_string(r.stack_used_bytes) +
             ", not a whole number of 4-byte words above zero" + corrupt;
  }
  if (facts.flash_bytes <= 0 || facts.flash_bytes > kPartFlashBytes)
    return "the core image's flash_bytes " + std::to_string(facts.flash_bytes) + " is outside (0, " +
           std::to_string(kPartFlashBytes) + "], the STM32F405's flash: the sizes are corrupt";
  if (facts.ram_bytes < 0 || facts.ram_bytes > kPartSramBytes)
    return "the core image's ram_bytes " + std::to_string(facts.ram_bytes) + " is outside [0, " +
           std::to_string(kPartSramBytes) + "], the STM32F405's SRAM: the sizes are corrupt";
  return "";
}

PilSession::PilSession(const PilOptions& options) : options_(options) {
  if (!std::filesystem::is_regular_file(options_.image))
    throw PilError("pil: firmware image " + options_.image.string() + " not found (build it: scripts/pil.sh does)");
  const char* tmp = std::getenv("TMPDIR");
  // Absolute: QEMU runs in the private directory, where a relative TMPDIR or program path means another place.
  const std::filesystem::path tmpdir = std::filesystem::absolute(std::string(tmp && *tmp ? tmp : "/tmp"));
  reap_stale_pil_dirs(tmpdir);  // what sessions killed with SIGKILL left
  std::string pattern = (tmpdir / "quadtrack-pil-XXXXXX").string();
  if (!::mkdtemp(pattern.data()))
    throw PilError("pil: cannot create a private directory " + pattern + ": " + std::string(std::strerror(errno)));
  dir_ = pattern;  // mode 0700: its names are ours alone
  if (options_.qemu.find('/') != std::string::npos) options_.qemu = std::filesystem::absolute(options_.qemu).string();
  try {
    start();
  } catch (...) {
    close();  // an interrupt or a failure while QEMU starts: QEMU killed, the directory removed
    throw;
  }
}

void PilSession::start() {
  {
    // Written whole, then renamed: a record is complete or absent, and an absent one keeps the directory.
    const std::string record = pil_owner_record();
    const std::filesystem::path part = dir_ / "owner.part";
    const int fd = ::open(part.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) fail(std::string("cannot write the session's owner record: ") + std::strerror(errno));
    const ssize_t w = ::write(fd, record.data(), record.size());
    ::close(fd);
    if (w != static_cast<ssize_t>(record.size()) || ::rename(part.c_str(), (dir_ / "owner").c_str()) != 0)
      fail(std::string("cannot write the session's owner record: ") + std::strerror(errno));
  }
  for (const char* name : {"qt_pil_in", "qt_pil_out"})
    if (::mkfifo((dir_ / name).c_str(), 0600) != 0) fail(std::string("mkfifo ") + name + ": " + std::strerror(errno));

  const std::string image = std::filesystem::absolute(options_.image).string();
  const std::string log = (dir_ / "qemu.log").string();
  std::vector<std::string> argv{options_.qemu, "-machine", "mps2-an386", "-display", "none", "-monitor", "none",
                                "-serial", "none", "-icount", "shift=0", "-semihosting-config", "enable=on,target=native",
                                "-kernel", image};
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, dir_.c_str());  // the image opens its pipes by relative name
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) fail("cannot start " + options_.qemu + ": " + std::strerror(rc) + " (apt-get install qemu-system-arm)");
  pid_ = pid;

  // The image opens qt_pil_in first: until it does, opening the writing end fails with ENXIO.
  const auto t0 = std::chrono::steady_clock::now();
  while ((to_image_ = ::open((dir_ / "qt_pil_in").c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC)) < 0) {
    if (errno != ENXIO) fail(std::string("open qt_pil_in: ") + std::strerror(errno));
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      fail("QEMU exited before the image opened its channel");
    }
    throw_if_interrupted();
    if (seconds_since(t0) > options_.timeout_s) fail("the image did not open its channel within the timeout");
    ::usleep(2000);
  }
  ::fcntl(to_image_, F_SETFL, ::fcntl(to_image_, F_GETFL) & ~O_NONBLOCK);
  from_image_ = ::open((dir_ / "qt_pil_out").c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (from_image_ < 0) fail(std::string("open qt_pil_out: ") + std::strerror(errno));
}

PilSession::~PilSession() { close(); }

void PilSession::close() {
  if (to_image_ >= 0) ::close(to_image_), to_image_ = -1;
  if (from_image_ >= 0) ::close(from_image_), from_image_ = -1;
  if (pid_ > 0) {
    // A finished image has exited by itself; anything else is stopped.
    int status = 0;
    for (int i = 0; i < 100 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i) ::usleep(2000);
    if (::waitpid(pid_, &status, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
    }
    pid_ = -1;
  }
  if (!dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    dir_.clear();
  }
}

void PilSession::fail(const std::string& what) {
  std::string last = dir_.empty() ? std::string() : tail_of(dir_ / "qemu.log");
  close();
  throw PilError("pil: " + what + (last.empty() ? std::string() : "; QEMU said: " + last));
}

void PilSession::read_exact(void* to, std::size_t n) {
  auto* p = static_cast<std::uint8_t*>(to);
  const auto t0 = std::chrono::steady_clock::now();
  while (n > 0) {
    throw_if_interrupted();
    const double left = options_.timeout_s - seconds_since(t0);
    if (left <= 0) fail("no reply from the image within " + std::to_string(options_.timeout_s) + " s");
    pollfd pfd{from_image_, POLLIN, 0};
    const int r = ::poll(&pfd, 1, static_cast<int>(std::min(left, 0.2) * 1000) + 1);
    if (r < 0 && errno != EINTR) fail(std::string("poll: ") + std::strerror(errno));
    if (r <= 0) {
      int status = 0;
      if (pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        fail(WIFEXITED(status) ? "the image exited with code " + std::to_string(WEXITSTATUS(status)) + " mid-exchange"
                               : "QEMU was killed mid-exchange");
      }
      continue;
    }
    const ssize_t got = ::read(from_image_, p, n);
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (got < 0) fail(std::string("read: ") + std::strerror(errno));
    if (got == 0) {
      if (pfd.revents & POLLHUP) fail("the image closed its channel mid-exchange");
      continue;
    }
    p += got;
    n -= static_cast<std::size_t>(got);
  }
}

std::vector<std::uint8_t> PilSession::exchange(std::uint32_t type, const void* payload, std::uint32_t bytes) {
  if (to_image_ < 0) throw PilError("pil: the session is closed");
  std::vector<std::uint8_t> msg(16 + bytes);
  const std::uint32_t head[4] = {kRequest, type, ++sequence_, bytes};
  std::memcpy(msg.data(), head, 16);
  if (bytes) std::memcpy(msg.data() + 16, payload, bytes);
  for (std::size_t off = 0; off < msg.size();) {
    const ssize_t w = ::write(to_image_, msg.data() + off, msg.size() - off);
    if (w < 0 && errno == EINTR) {
      throw_if_interrupted();
      continue;
    }
    if (w < 0 && errno == EPIPE) {
      // The image's end is gone: QEMU died (or the image exited) between two exchanges; say which.
      int status = 0;
      pid_t ended = 0;
      for (int i = 0; i < 100 && pid_ > 0 && (ended = ::waitpid(pid_, &status, WNOHANG)) == 0; ++i) ::usleep(2000);
      if (ended != pid_) fail("the image closed its channel mid-exchange");
      pid_ = -1;
      fail(WIFEXITED(status) ? "the image exited with code " + std::to_string(WEXITSTATUS(status)) + " mid-exchange"
                             : std::string("QEMU was killed mid-exchange"));
    }
    if (w <= 0) fail(std::string("write: ") + std::strerror(errno));
    off += static_cast<std::size_t>(w);
  }
  std::uint32_t reply[4];
  read_exact(reply, 16);
  if (reply[0] != kReply || reply[1] != type || reply[2] != sequence_ || reply[3] > 4096)
    fail("a reply out of step with the request (type " + std::to_string(reply[1]) + ", sequence " + std::to_string(reply[2]) +
         ", expected " + std::to_string(type) + ", " + std::to_string(sequence_) + ")");
  std::vector<std::uint8_t> out(reply[3]);
  read_exact(out.data(), out.size());
  return out;
}

int PilSession::init(const std::vector<std::uint8_t>& blob) {
  const std::vector<std::uint8_t> r = exchange(1, blob.data(), static_cast<std::uint32_t>(blob.size()));
  try {
    return report_.on_init(r);
  } catch (const PilError& e) {
    fail(without_prefix(e));
  }
}

int PilSession::reset(const qt_estimate& e) {
  const std::vector<std::uint8_t> r = exchange(2, &e, sizeof e);
  if (r.size() != 4) fail("reset: a reply of " + std::to_string(r.size()) + " bytes");
  std::int32_t code;
  std::memcpy(&code, r.data(), 4);
  return code;
}

int PilSession::update(const qt_estimate& e, const std::vector<float>& s, std::int64_t t_us, std::uint32_t allocation,
                       qt_command& out, std::uint32_t& ticks) {
  const std::size_t sb = s.size() * sizeof(float);
  std::vector<std::uint8_t> msg(sizeof e + sb + 12);
  std::memcpy(msg.data(), &e, sizeof e);
  std::memcpy(msg.data() + sizeof e, s.data(), sb);
  std::memcpy(msg.data() + sizeof e + sb, &t_us, 8);
  std::memcpy(msg.data() + sizeof e + sb + 8, &allocation, 4);
  const std::vector<std::uint8_t> r = exchange(3, msg.data(), static_cast<std::uint32_t>(msg.size()));
  try {
    return report_.on_update(r, out, ticks);
  } catch (const PilError& e) {
    fail(without_prefix(e));
  }
}

int PilSession::hook_init(std::uint32_t hook, std::uint32_t output, const std::vector<std::uint8_t>& blob) {
  std::vector<std::uint8_t> msg(8 + blob.size());
  std::memcpy(msg.data(), &hook, 4);
  std::memcpy(msg.data() + 4, &output, 4);
  std::memcpy(msg.data() + 8, blob.data(), blob.size());
  const std::vector<std::uint8_t> r = exchange(5, msg.data(), static_cast<std::uint32_t>(msg.size()));
  try {
    return report_.on_init(r);
  } catch (const PilError& e) {
    fail(without_prefix(e));
  }
}

PilSession::HookReply PilSession::crazyflie_tick(const stacks::CrazyflieInputs& in, std::uint32_t tick, qt_cf_control_t& control) {
  std::uint8_t msg[sizeof in.setpoint + sizeof in.sensors + sizeof in.state + 4];
  std::uint8_t* p = msg;
  std::memcpy(p, &in.setpoint, sizeof in.setpoint), p += sizeof in.setpoint;
  std::memcpy(p, &in.sensors, sizeof in.sensors), p += sizeof in.sensors;
  std::memcpy(p, &in.state, sizeof in.state), p += sizeof in.state;
  std::memcpy(p, &tick, 4);
  const std::vector<std::uint8_t> r = exchange(6, msg, sizeof msg);
  HookReply h;
  try {
    h.result = report_.on_hook_call(r, &control, sizeof control, offsetof(qt_cf_control_t, thrust_n), h.command, h.ticks);
  } catch (const PilError& e) {
    fail(without_prefix(e));
  }
  return h;
}

PilSession::HookReply PilSession::px4_sample(const stacks::Px4Inputs& in, std::uint32_t status, qt_px4_thrust_setpoint& thrust,
                                             qt_px4_torque_setpoint& torque) {
  std::uint8_t msg[sizeof in.position + sizeof in.attitude + sizeof in.rate + sizeof in.setpoint + 4];
  std::uint8_t* p = msg;
  std::memcpy(p, &in.position, sizeof in.position), p += sizeof in.position;
  std::memcpy(p, &in.attitude, sizeof in.attitude), p += sizeof in.attitude;
  std::memcpy(p, &in.rate, sizeof in.rate), p += sizeof in.rate;
  std::memcpy(p, &in.setpoint, sizeof in.setpoint), p += sizeof in.setpoint;
  std::memcpy(p, &status, 4);
  const std::vector<std::uint8_t> r = exchange(7, msg, sizeof msg);
  HookReply h;
  std::uint8_t out[sizeof thrust + sizeof torque];
  try {
    h.result = report_.on_hook_call(r, out, sizeof out, 0, h.command, h.ticks);
  } catch (const PilError& e) {
    fail(without_prefix(e));
  }
  std::memcpy(&thrust, out, sizeof thrust);
  std::memcpy(&torque, out + sizeof thrust, sizeof torque);
  return h;
}

std::array<std::uint32_t, 2> PilSession::finish() {
  const std::vector<std::uint8_t> r = exchange(4, nullptr, 0);
  try {
    report_.on_finish(r);
  } catch (const PilError& e) {
    fail(without_prefix(e));
  }
  close();
  return {report_.stack_used_bytes, report_.stack_size_bytes};
}

void InstructionCounts::add(std::uint32_t ticks) {
  ++n_;
  max_ = std::max(max_, ticks);
  if (ticks < histogram_.size()) ++histogram_[ticks];
  else ++overflow_;
}

nlohmann::json InstructionCounts::summary(double per_tick) const {
  if (n_ == 0) return nullptr;
  auto quantile = [&](double q) {
    // The smallest tick value with at least q·n counts at or below it (nearest rank).
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n_)));
    std::uint64_t seen = 0;
    for (std::size_t v = 0; v < histogram_.size(); ++v) {
      seen += histogram_[v];
      if (seen >= rank) return static_cast<double>(v);
    }
    return static_cast<double>(max_);
  };
  return {{"p50", std::lround(quantile(0.50) * per_tick)}, {"p99", std::lround(quantile(0.99) * per_tick)},
          {"max", std::lround(max_ * per_tick)}, {"updates", n_}, {"resolution", std::lround(per_tick)}};
}

PilController::PilController(PilSession& session, double inner_period_s, double outer_dt_s, double hover_thrust_n,
                             bool rotors, double feedforward_lead_s, int n2, int nu)
    : session_(session), inner_period_s_(inner_period_s), outer_dt_s_(outer_dt_s), hover_thrust_n_(hover_thrust_n),
      outer_period_us_(std::llround(outer_dt_s * 1e6)), rotors_(rotors), lead_s_(feedforward_lead_s), n2_(n2), nu_(nu),
      packed_(CoreSetpoint::packed_floats(n2, nu)) {
  hold_.reset(hover_thrust_n_);
}

void PilController::reset(const VehicleState& s, double) {
  const int code = session_.reset(core_estimate(s));
  if (code != QT_CORE_OK) throw PilError(std::string("pil: qt_core_reset on the target: ") + qt_core_error_string(code));
  last_period_ = INT64_MIN;
  allocation_ = 0;
  hold_.reset(hover_thrust_n_);
}

PreviewRequest PilController::preview_wanted(double t) const {
  if (!std::isfinite(t) || std::abs(t) > 9e12) return {};
  const std::int64_t us = UnderactuatedHinfF32::microseconds(t);
  return qt_core::period_index(us, outer_period_us_) != last_period_ ? PreviewRequest{n2_, outer_dt_s_} : PreviewRequest{};
}

void PilController::allocation_result(const AllocationFeedback& fb) {
  if (rotors_) allocation_ = allocation_flags(fb);  // the image applies it before its next update
}

ControlOutput PilController::update(const VehicleState& s, const Setpoint& r, const SetpointPreview* preview, double t) {
  if (!is_finite(s) || !is_finite(r) || !std::isfinite(t) || std::abs(t) > 9e12) return hold_.rejected();
  const std::int64_t t_us = UnderactuatedHinfF32::microseconds(t);
  const bool due = preview_wanted(t).count > 0;
  qt_command c{};
  std::uint32_t ticks = 0;
  core_setpoint(r, preview, outer_dt_s_, due, lead_s_, n2_, nu_).pack(n2_, nu_, packed_.data());
  const int code = session_.update(core_estimate(s), packed_, t_us, allocation_, c, ticks);
  allocation_ = 0;
  if (code != QT_CORE_OK) throw PilError(std::string("pil: qt_core_update on the target: ") + qt_core_error_string(code));
  every_.add(ticks);
  if (c.flags & QT_CMD_OUTER_LATE) ++outer_late_;
  if (c.flags & QT_CMD_OUTER_UPDATED) {
    last_period_ = qt_core::period_index(t_us, outer_period_us_);
    mpc_.add(ticks);
  } else {
    inner_.add(ticks);
  }
  if (c.flags & QT_CMD_INPUT_REJECTED) return hold_.rejected();
  return hold_.pass(control_output(c, r));
}

const char* to_string(PilHook h) {
  switch (h) {
    case PilHook::core: return "core";
    case PilHook::crazyflie: return "crazyflie";
    case PilHook::px4: return "px4";
  }
  return "unknown";
}

HookPilController::HookPilController(PilSession& session, const std::vector<std::uint8_t>& blob, const PilStackOptions& options,
                                     double hover_thrust_n)
    : session_(session), blob_(blob), options_(options), authority_(stacks::rotor_authority(options.rotors)),
      hover_thrust_n_(hover_thrust_n) {}

double HookPilController::period_s() const {
  // The Crazyflie's stabilizer ticks at 1 kHz whatever the controller's rate; PX4's module runs per gyro sample.
  return options_.hook == PilHook::crazyflie ? QT_CF_TICK_US * 1e-6 : 1.0 / options_.px4_gyro_hz;
}

void HookPilController::reset(const VehicleState&, double) {
  // The stack's controller init (controllerOutOfTreeInit, the module's start): the hook resets the core from
  // the first estimate it is given.
  const bool cf = options_.hook == PilHook::crazyflie;
  const int code = session_.hook_init(cf ? 1u : 2u, static_cast<std::uint32_t>(options_.crazyflie_output), blob_);
  if (code != QT_CORE_OK)
    throw PilError(std::string("pil: ") + (cf ? "qt_cf_init" : "qt_px4_init") + " on the target: " + qt_core_error_string(code));
  tick_ = 0;
  sample_ = 0;
  status_ = 0;
  jitter_state_ = 0x9E3779B97F4A7C15ull;
  cf_control_ = {};
  thrust_ = {};
  torque_ = {};
  last_ = ControlOutput{};
  last_.command.thrust_n = hover_thrust_n_;
  last_.generalized[0] = hover_thrust_n_;
}

void HookPilController::allocation_result(const AllocationFeedback& fb) {
  // PX4's control_allocator_status, with the next sample; the Crazyflie's power distribution reports nothing
  // (in Force mode the hook's own mixer feeds the core).
  if (options_.hook == PilHook::px4) status_ = 8u | allocation_flags(fb);
}

ControlOutput HookPilController::update(const VehicleState& s, const Setpoint& r, const SetpointPreview*, double t) {
  PilSession::HookReply h;
  BodyCommand command;
  bool ran = false;
  if (options_.hook == PilHook::crazyflie) {
    h = session_.crazyflie_tick(stacks::crazyflie_inputs(s, r), ++tick_, cf_control_);
    if (h.result < 0) throw PilError("pil: qt_cf_update on the target: " + std::string(qt_core_error_string(-h.result)));
    ran = h.result == QT_CF_UPDATED;
    command = options_.crazyflie_output == QT_CF_FORCE ? stacks::crazyflie_forces(cf_control_, options_.rotors)
                                                       : stacks::crazyflie_force_torque(cf_control_, options_.rotors);
  } else {
    // The gyro's timestamp: its nominal time from a boot 1 s earlier, off by a seeded uniform jitter.
    jitter_state_ = jitter_state_ * 6364136223846793005ull + 1442695040888963407ull;
    const int span = 2 * options_.px4_jitter_us + 1;
    const long jitter = static_cast<long>((jitter_state_ >> 33) % static_cast<std::uint64_t>(span)) - options_.px4_jitter_us;
    const std::uint64_t stamp = static_cast<std::uint64_t>(1000000 + std::llround(t * 1e6) + jitter);
    const stacks::Px4Inputs now = stacks::px4_inputs(s, r, stamp);
    const auto every = [&](double hz) { return static_cast<std::uint64_t>(std::llround(options_.px4_gyro_hz / hz)); };
    if (sample_ % every(options_.px4_attitude_hz) == 0) px4_last_.attitude = now.attitude;
    if (sample_ % every(options_.px4_position_hz) == 0) px4_last_.position = now.position;
    px4_last_.rate = now.rate;
    px4_last_.setpoint = now.setpoint;
    ++sample_;
    h = session_.px4_sample(px4_last_, status_, thrust_, torque_);
    status_ = 0;
    if (h.result < 0) throw PilError("pil: qt_px4_update on the target: " + std::string(qt_core_error_string(-h.result)));
    ran = h.result == QT_PX4_PUBLISHED;
    command = stacks::px4_wrench(thrust_, torque_, authority_);
  }
  every_.add(h.ticks);
  if (ran) {
    ((h.command.flags & QT_CMD_OUTER_UPDATED) ? mpc_ : inner_).add(h.ticks);
    if (h.command.flags & QT_CMD_OUTER_LATE) ++outer_late_;
    last_ = control_output(h.command, r);  // the core's references and flags, for the log
    last_.input_rejected = (h.command.flags & QT_CMD_INPUT_REJECTED) != 0;
  } else {
    last_.outer_updated = false;
    last_.input_rejected = false;
  }
  last_.position_ref = r.position_m;
  last_.command = command;  // the plant flies what the stack's output says
  return last_;
}

}  // namespace quadtrack
