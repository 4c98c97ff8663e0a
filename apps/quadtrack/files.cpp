// `quadtrack files`: the ownership rule (src/io/outputs.hpp, src/io/seal.hpp) for the Python tools and the
// shell scripts, so that the rule has one implementation. tools/safeio.py calls these; a person rarely needs to.
//   files check PATH...                 exit 2 naming the first PATH quadtrack may not write (neither absent
//                                        nor a sealed file of its own)
//   files check-dir TARGET               exit 2 unless TARGET may be replaced by a result directory
//   files commit TEMP TARGET             seals TEMP (its mark's placeholder), checks TARGET, renames TEMP onto it
//   files publish STAGING TARGET CMD     lists the staging folder in a manifest and swaps it in as TARGET
//   files sealed PATH...                 exit 0 if every PATH is a sealed file whose seal matches, else 1
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "commands.hpp"
#include "io/outputs.hpp"
#include "io/seal.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

int cmd_files(const FilesOptions& options) {
  struct {
    std::string action;
    std::vector<std::string> paths;
  } o;
  if (!options.words.empty()) {
    o.action = options.words.front();
    o.paths.assign(options.words.begin() + 1, options.words.end());
  }
  if (o.paths.empty()) throw std::invalid_argument("files " + o.action + ": give the paths it takes");
  for (const std::string& p : o.paths)
    if (p.empty()) throw std::invalid_argument("files " + o.action + ": an empty path names nothing");
  const std::string as = options.as.empty() ? "quadtrack" : options.as;
  if (o.action == "check") {
    for (const std::string& p : o.paths)
      if (const std::string why = refusal_to_replace_file(p, as); !why.empty()) throw OutputError(why);
    return 0;
  }
  if (o.action == "sealed") {
    for (const std::string& p : o.paths)
      if (!sealed(p)) {
        std::cout << p << ": not sealed: " << unsealed_reason(p) << "\n";
        return 1;
      }
    return 0;
  }
  if (o.action == "check-dir") {
    if (o.paths.size() != 1) throw std::invalid_argument("files check-dir: give one TARGET");
    if (const std::string why = refusal_to_replace(o.paths[0]); !why.empty()) throw OutputError(why);
    return 0;
  }
  if (o.action == "commit") {
    if (o.paths.size() != 2) throw std::invalid_argument("files commit: give TEMP and TARGET");
    const fs::path temp = o.paths[0], target = o.paths[1];
    if (const std::string why = refusal_to_replace_file(target, as); !why.empty()) throw OutputError(why);
    struct stat st {};
    std::error_code ec;
    // TEMP lies in a private folder beside TARGET: the rename stays on one file system and never crosses a link.
    if (::lstat(temp.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid() ||
        !fs::equivalent(fs::absolute(temp).parent_path().parent_path(), fs::absolute(target).parent_path(), ec))
      throw std::invalid_argument("files commit: " + temp.string() + " is not a file of this user's in a private folder beside " +
                                  target.string());
    if (!seal_file(temp))
      throw std::invalid_argument("files commit: " + temp.string() + " carries no seal placeholder (" + kSealPlaceholder +
                                  ") in its mark, so the file could never be replaced by quadtrack again");
    if (const std::string why = refusal_to_replace_file(target, as); !why.empty())
      throw OutputError(why + " (it changed while the file was made)");
    fs::rename(temp, target);
    return 0;
  }
  if (o.action == "publish") {
    if (o.paths.size() != 3) throw std::invalid_argument("files publish: give STAGING, TARGET and COMMAND");
    AtomicDirectory d = AtomicDirectory::adopt(o.paths[0], o.paths[1], o.paths[2]);
    d.commit();
    return 0;
  }
  throw std::invalid_argument("files: unknown action " + o.action + " (check, check-dir, commit, publish, sealed)");
}

}  // namespace quadtrack
