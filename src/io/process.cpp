#include "io/process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "sim/interrupt.hpp"

extern char** environ;

namespace quadtrack {

int run_process(const std::vector<std::string>& argv, const ProcessOptions& options) {
  if (argv.empty()) throw std::invalid_argument("run_process: empty argv");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  int pipe_fd[2] = {-1, -1};
  if (options.output) {
    if (::pipe2(pipe_fd, O_CLOEXEC) != 0) {
      posix_spawn_file_actions_destroy(&actions);
      return 127;
    }
    posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDERR_FILENO);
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
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (options.output) {
    ::close(pipe_fd[1]);
    if (rc == 0) {
      char buf[4096];
      for (;;) {
        const ssize_t n = ::read(pipe_fd[0], buf, sizeof buf);
        if (n > 0) options.output->append(buf, static_cast<std::size_t>(n));
        else if (n == 0 || errno != EINTR) break;
      }
    }
    ::close(pipe_fd[0]);
  }
  if (rc != 0) return 127;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 127;
  }
  throw_if_interrupted();  // a Ctrl-C reached the child too: the command stops here, not with a half result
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
