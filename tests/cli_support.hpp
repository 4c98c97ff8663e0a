#pragma once
// Shared by the tests that run the built binary (test_faults.cpp, test_ownership.cpp): start it, read and
// write files, make a scratch folder, count staging leftovers.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scratch.hpp"
#include "io/process.hpp"

namespace quadtrack::cli_test {

namespace fs = std::filesystem;

inline const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

struct Result {
  int code;
  std::string output;  ///< stdout and stderr together
};

/// Runs the quadtrack binary with `args` and waits for it.
inline Result q(std::vector<std::string> args) {
  args.insert(args.begin(), QUADTRACK_BIN);
  Result r;
  r.code = run_process(args, {.output = &r.output});
  return r;
}

/// An empty folder under the temporary directory, named `prefix` + `name` (made anew each time).
inline fs::path scratch_dir(const std::string& prefix, const std::string& name) {
  const fs::path p = quadtrack::test_tmp() / (prefix + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

inline std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

/// Names in `dir` that are staging folders (".NAME.partial-...").
inline int leftovers(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().find(".partial-") != std::string::npos;
  return n;
}

}  // namespace quadtrack::cli_test
