#pragma once
// Child processes without a shell. Every external tool quadtrack starts (the figure scripts, the Python
// probe) goes through run_process: the program and its arguments are an argv array handed to
// posix_spawnp, so no byte of a path, a scenario name or an option is ever parsed by /bin/sh. A path
// with a space, an apostrophe or `$(...)` in it is just a path.
#include <string>
#include <vector>

namespace quadtrack {

struct ProcessOptions {
  bool quiet = false;            ///< send the child's stdout and stderr to /dev/null
  std::string* output = nullptr;  ///< if set, capture the child's stdout and stderr here instead
  /// If set (with `output`), the child's stderr is captured here and `output` holds its stdout alone.
  std::string* error = nullptr;
  /// > 0: the child runs in a process group of its own and is bounded: after this many seconds, or as
  /// soon as the process is asked to stop (sim/interrupt.hpp), the whole group gets SIGTERM, then SIGKILL
  /// a moment later. A timeout returns kTimedOut; a stop request throws Interrupted once the group is gone.
  double timeout_s = 0;
};

/// run_process's result for a child stopped by ProcessOptions::timeout_s (no exit code means that).
inline constexpr int kTimedOut = -1;

/// Runs argv[0] (looked up on PATH when it has no '/') with argv, waits for it and returns its exit
/// code; 127 when it could not be started, 128 + N when it was killed by signal N, kTimedOut (see
/// ProcessOptions::timeout_s). Never throws for a failing child; throws std::invalid_argument for an
/// empty argv and Interrupted when the process was asked to stop.
int run_process(const std::vector<std::string>& argv, const ProcessOptions& options = {});

/// The first interpreter that imports matplotlib: $QUADTRACK_PYTHON, Debian's /usr/bin/python3, then
/// python3 on PATH (which may be a pyenv interpreter without numpy, hence last). Empty, with `why`
/// set, when none does. The probe runs once per process; later calls return the cached answer.
std::string find_python(std::string* why = nullptr);

/// Runs `python script args...` (the figure tools); false, with a warning printed by the caller, if
/// no Python was found or the script failed.
bool run_python_tool(const std::string& script, const std::vector<std::string>& args);

/// The first interpreter (same order as find_python) that imports Jinja2; empty, with `why` set, if none.
std::string find_python_for_pages(std::string* why = nullptr);

/// Renders a generated page: `tools_dir/render_page.py tools_dir/templates/TEMPLATE DATA OUT` (see that
/// script). True when OUT was written; false, with `why` set (the script's own message is on stderr),
/// when no Python with Jinja2 was found or the template failed. Every Markdown page quadtrack
/// generates comes from this one pipeline.
bool render_page(const std::string& tools_dir, const std::string& template_name, const std::string& data_file,
                 const std::string& out_file, std::string* why = nullptr);

}  // namespace quadtrack
