#pragma once
// Every test's temporary files live in one folder per test process, TMPDIR/quadtrack-test-PID, removed
// with everything in it when the process exits (a failed test's too): a test run leaves nothing in the
// temporary directory. ctest runs each test in a process of its own.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace quadtrack {

inline const std::filesystem::path& test_tmp() {
  struct Folder {
    std::filesystem::path path;
    pid_t owner = ::getpid();
    Folder() {
      path = std::filesystem::temp_directory_path() / ("quadtrack-test-" + std::to_string(owner));
      std::filesystem::create_directories(path);
    }
    ~Folder() {
      if (::getpid() != owner) return;  // a forked child leaves its parent's folder alone
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Folder folder;
  return folder.path;
}

}  // namespace quadtrack
