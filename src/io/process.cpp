#include "io/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "sim/interrupt.hpp"

extern char** environ;

namespace quadtrack {

namespace {

double now_s() {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Ends a bounded child's whole group (a shell script's own children too): SIGTERM, then SIGKILL if it
/// is still there after a grace that keeps the caller's stop within a second of the request.
void end_group(pid_t pid, int* status) {
  ::kill(-pid, SIGTERM);
  const double give_up = now_s() + 0.3;  // a Slurm client that traps SIGTERM gets no longer than this
  while (now_s() < give_up) {
    const pid_t r = ::waitpid(pid, status, WNOHANG);
    if (r == pid || (r < 0 && errno != EINTR)) {
      ::kill(-pid, SIGKILL);  // the leader is gone; a grandchild holding the pipe goes with it
      return;
    }
    ::usleep(10000);
  }
  ::kill(-pid, SIGKILL);
  while (::waitpid(pid, status, 0) < 0 && errno == EINTR) {
  }
}

}  // namespace

int run_process(const std::vector<std::string>& argv, const ProcessOptions& options) {
  if (argv.empty()) throw std::invalid_argument("run_process: empty argv");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const bool bounded = options.timeout_s > 0;
  const bool split = options.output && options.error;

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  int pipe_fd[2] = {-1, -1}, err_fd[2] = {-1, -1};
  if (options.output) {
    if (::pipe2(pipe_fd, O_CLOEXEC) != 0 || (split && ::pipe2(err_fd, O_CLOEXEC) != 0)) {
      for (int fd : {pipe_fd[0], pipe_fd[1], err_fd[0], err_fd[1]})
        if (fd >= 0) ::close(fd);
      posix_spawn_file_actions_destroy(&actions);
      return 127;
    }
    posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, split ? err_fd[1] : pipe_fd[1], STDERR_FILENO);
  } else if (options.quiet) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  // The CLI ignores SIGPIPE (a closed stdout is its write error to report); a child gets the default back.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  short flags = POSIX_SPAWN_SETSIGDEF;
  if (bounded) {
    flags |= POSIX_SPAWN_SETPGROUP;  // its own group: ending it ends what it started, and nothing of ours
    posix_spawnattr_setpgroup(&attr, 0);
  }
  posix_spawnattr_setflags(&attr, flags);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  for (int fd : {pipe_fd[1], err_fd[1]})
    if (fd >= 0) ::close(fd);
  if (rc != 0) {
    for (int fd : {pipe_fd[0], err_fd[0]})
      if (fd >= 0) ::close(fd);
    return 127;
  }

  const double deadline = bounded ? now_s() + options.timeout_s : 0;
  bool timed_out = false, stopped = false;
  int status = 0;
  bool reaped = false;
  // Reads both pipes as the child writes them (a full pipe would block it); a bounded child is watched
  // every 50 ms for its deadline and for a stop request.
  std::vector<pollfd> fds;
  if (pipe_fd[0] >= 0) fds.push_back({pipe_fd[0], POLLIN, 0});
  if (err_fd[0] >= 0) fds.push_back({err_fd[0], POLLIN, 0});
  auto should_end = [&] {
    if (!bounded) return false;
    if (interrupt_signal().load(std::memory_order_relaxed) != 0) stopped = true;
    else if (now_s() >= deadline) timed_out = true;
    return stopped || timed_out;
  };
  std::size_t open_fds = fds.size();
  while (open_fds > 0) {
    if (should_end()) break;
    const int n = ::poll(fds.data(), fds.size(), bounded ? 50 : -1);
    if (n < 0 && errno != EINTR) break;
    for (pollfd& p : fds) {
      if (p.fd < 0 || !(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t got = ::read(p.fd, buf, sizeof buf);
      if (got > 0) {
        (p.fd == err_fd[0] ? options.error : options.output)->append(buf, static_cast<std::size_t>(got));
      } else if (got == 0 || errno != EINTR) {
        ::close(p.fd);
        p.fd = -1;  // poll ignores a negative descriptor
        --open_fds;
      }
    }
  }
  while (!reaped && !stopped && !timed_out) {
    if (!bounded) {
      if (::waitpid(pid, &status, 0) == pid) reaped = true;
      else if (errno != EINTR) return 127;
      continue;
    }
    if (should_end()) break;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) reaped = true;
    else if (r < 0 && errno != EINTR) return 127;
    else ::usleep(10000);
  }
  for (pollfd& p : fds)
    if (p.fd >= 0) ::close(p.fd);
  if (stopped || timed_out) end_group(pid, &status);
  throw_if_interrupted();  // a Ctrl-C reached the child too: the command stops here, not with a half result
  if (timed_out) return kTimedOut;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 127;
}

namespace {
std::string first_python_importing(const char* module) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("QUADTRACK_PYTHON"); env && *env) candidates.emplace_back(env);
  candidates.emplace_back("/usr/bin/python3");
  candidates.emplace_back("python3");
  for (const std::string& py : candidates)
    if (run_process({py, "-c", std::string("import ") + module}, {.quiet = true}) == 0) return py;
  return "";
}
}  // namespace

std::string find_python(std::string* why) {
  static std::once_flag once;
  static std::string found;
  std::call_once(once, [] { found = first_python_importing("matplotlib"); });
  if (found.empty() && why)
    *why = "no Python interpreter with matplotlib was found (tried $QUADTRACK_PYTHON, /usr/bin/python3, python3); "
           "install it with `apt-get install python3-matplotlib`.";
  return found;
}

bool run_python_tool(const std::string& script, const std::vector<std::string>& args) {
  const std::string py = find_python();
  if (py.empty()) return false;
  std::vector<std::string> argv{py, script};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv) == 0;
}

}  // namespace quadtrack

namespace quadtrack {

std::string find_python_for_pages(std::string* why) {
  static std::once_flag once;
  static std::string found;
  std::call_once(once, [] { found = first_python_importing("jinja2"); });
  if (found.empty() && why)
    *why = "no Python interpreter with Jinja2 was found (tried $QUADTRACK_PYTHON, /usr/bin/python3, python3); "
           "install it with `apt-get install python3-jinja2`.";
  return found;
}

bool render_page(const std::string& tools_dir, const std::string& template_name, const std::string& data_file,
                 const std::string& out_file, std::string* why) {
  const std::string py = find_python_for_pages(why);
  if (py.empty()) return false;
  const int rc = run_process({py, tools_dir + "/render_page.py", tools_dir + "/templates/" + template_name, data_file, out_file});
  if (rc != 0 && why) *why = "tools/render_page.py failed on " + template_name + " (exit " + std::to_string(rc) + ", see above).";
  return rc == 0;
}

}  // namespace quadtrack
