#pragma once
#include <string>

namespace quadtrack {

struct ReproduceOptions {
  std::string out_dir = "results";
  std::string docs_dir;  ///< empty: do not write docs
  std::string scenario_dir = QUADTRACK_SOURCE_DIR "/scenarios";
  std::string tools_dir = QUADTRACK_SOURCE_DIR "/tools";
  bool no_figures = false;
};

int cmd_reproduce(const ReproduceOptions& options);

}  // namespace quadtrack
