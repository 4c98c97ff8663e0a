// The bad-input corpus (tests/data/bad_inputs/): one file per case, each a scenario (or a valid one with
// bad command-line options) whose header comments say what the CLI must do with it:
//   # expect: 2                         the exit code
//   # command: validate|run|sweep|compare
//   # arg: ARG                          one argument each (\n stands for a newline; @OUT@ for a scratch
//                                       directory, @SELF@ for the case file itself)
//   # message: TEXT                     a fragment the error message must contain (usually the key)
// Every case must exit with its code, say what it expects, never say "internal error", never crash, and
// never write anything to @OUT@.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "scratch.hpp"
#include "io/process.hpp"

namespace fs = std::filesystem;

namespace {

struct Case {
  fs::path file;
  int expect = -1;
  std::string command = "validate";
  std::vector<std::string> args;
  std::string message;
};

Case read_case(const fs::path& file) {
  Case c;
  c.file = file;
  std::ifstream in(file, std::ios::binary);
  for (std::string line; std::getline(in, line) && line.rfind("# ", 0) == 0;) {
    auto value = [&](const std::string& tag) { return line.substr(tag.size()); };
    if (line.rfind("# expect: ", 0) == 0) c.expect = std::stoi(value("# expect: "));
    else if (line.rfind("# command: ", 0) == 0) c.command = value("# command: ");
    else if (line.rfind("# message: ", 0) == 0) c.message = value("# message: ");
    else if (line.rfind("# arg: ", 0) == 0) {
      std::string a = value("# arg: ");
      for (std::size_t p; (p = a.find("\\n")) != std::string::npos;) a.replace(p, 2, "\n");
      c.args.push_back(a);
    }
  }
  return c;
}

TEST(BadInputs, EveryCaseOfTheCorpusIsRefusedWithItsCodeAndMessage) {
  const fs::path dir = QUADTRACK_SOURCE_DIR "/tests/data/bad_inputs";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  // The issue asks for at least 150 cases; fewer means the corpus was lost, not that all is well.
  ASSERT_GE(files.size(), 150u);
  const fs::path out = quadtrack::test_tmp() / "quadtrack_bad_inputs_out";
  int refused = 0, naming = 0, agree = 0, validated = 0;
  for (const fs::path& f : files) {
    const Case c = read_case(f);
    ASSERT_GE(c.expect, 0) << f << ": no '# expect:' line";
    ASSERT_FALSE(c.message.empty()) << f << ": no '# message:' line";
    fs::remove_all(out);
    std::vector<std::string> argv{QUADTRACK_BIN, c.command, f.string()};
    for (std::string a : c.args) {
      if (a == "@OUT@") a = out.string();
      if (a == "@SELF@") a = f.string();
      argv.push_back(a);
    }
    if (c.command == "run" && std::find(c.args.begin(), c.args.end(), "--out") == c.args.end()) {
      argv.push_back("--out");
      argv.push_back(out.string());
    }
    std::string output;
    const int code = quadtrack::run_process(argv, {.output = &output});
    EXPECT_EQ(code, c.expect) << f.filename() << "\n" << output;
    EXPECT_NE(output.find(c.message), std::string::npos) << f.filename() << ": expected '" << c.message << "' in\n" << output;
    EXPECT_EQ(output.find("internal error"), std::string::npos) << f.filename() << "\n" << output;
    EXPECT_FALSE(fs::exists(out)) << f.filename() << ": a refused input wrote " << out;
    // A message is one readable line or a few, never an echo of a huge value.
    EXPECT_LT(output.size(), 1500u) << f.filename();
    refused += code == 2;
    naming += output.find(c.message) != std::string::npos;
    // `validate` and `run` agree on every refusal: the same code and the same message, nothing written.
    if (c.command == "validate") {
      std::vector<std::string> run_argv = argv;
      run_argv[1] = "run";
      run_argv.push_back("--out");
      run_argv.push_back(out.string());
      std::string run_output;
      const int run_code = quadtrack::run_process(run_argv, {.output = &run_output});
      EXPECT_EQ(run_code, code) << f.filename() << ": run exits " << run_code << ", validate " << code << "\n" << run_output;
      EXPECT_EQ(run_output, output) << f.filename() << ": run and validate word the refusal differently";
      EXPECT_FALSE(fs::exists(out)) << f.filename() << ": run wrote " << out;
      agree += run_code == code && run_output == output;
      ++validated;
    }
  }
  std::cout << "[bad inputs] " << files.size() << " cases, " << refused << " exit 2, " << naming
            << " with the expected key or phrase in the message; run agrees with validate on " << agree << " of "
            << validated << "\n";
}

}  // namespace
