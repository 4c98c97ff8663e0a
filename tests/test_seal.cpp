// Ownership decided by content (src/io/seal.hpp, src/io/outputs.hpp): a file is quadtrack's only when its
// bytes are what quadtrack wrote, and a whole result inside another that the parent does not list is kept.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <thread>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "io/outputs.hpp"
#include "io/seal.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace quadtrack::cli_test;
using quadtrack::kProvenance;
using quadtrack::kSealPlaceholder;

fs::path scratch(const std::string& name) { return scratch_dir("quadtrack_seal_", name); }

std::string be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

/// A minimal PNG-shaped byte string: the signature, a tEXt chunk holding `text` (CRC zero), an IEND.
std::string png_with_text(const std::string& text) {
  std::string b("\x89PNG\r\n\x1a\n", 8);
  b += be32(static_cast<std::uint32_t>(text.size())) + "tEXt" + text + be32(0);
  b += be32(0) + "IEND" + be32(0xAE426082u);
  return b;
}

// GIVEN a text with the placeholder in its mark WHEN sealed THEN it is sealed, and any one byte changed
// anywhere (before, in or after the mark) breaks the seal; a text that only quotes the mark never is.
TEST(Seal, ASealHoldsExactlyTheBytesQuadtrackWrote) {
  const std::string page = std::string("<!-- ") + kProvenance + " page " + kSealPlaceholder + " -->\n# Results\nISE 1.25\n";
  const std::optional<std::string> s = quadtrack::seal_bytes(page);
  ASSERT_TRUE(s);
  EXPECT_TRUE(quadtrack::sealed_bytes(*s));
  EXPECT_EQ(s->size(), page.size()) << "sealing fills in the digits and changes nothing else";
  EXPECT_EQ(s->find(kSealPlaceholder), std::string::npos);
  for (std::size_t i = 0; i < s->size(); ++i) {
    std::string edited = *s;
    edited[i] = static_cast<char>(edited[i] ^ 0x01);
    EXPECT_FALSE(quadtrack::sealed_bytes(edited)) << "byte " << i << " changed, still sealed";
  }
  EXPECT_FALSE(quadtrack::sealed_bytes(*s + "my note\n")) << "an appended line";
  EXPECT_FALSE(quadtrack::sealed_bytes(page)) << "an unsealed placeholder";
  EXPECT_FALSE(quadtrack::sealed_bytes(std::string("notes: this was ") + kProvenance + " design, I think\n"));
  EXPECT_FALSE(quadtrack::seal_bytes("no mark at all\n"));
}

// GIVEN a PNG whose tEXt chunk holds the placeholder WHEN sealed THEN the chunk's CRC-32 is the one PNG
// readers check (so the figure stays a valid PNG), and the seal still holds over the new CRC.
TEST(Seal, APngsSealKeepsItsChunkCrcValid) {
  const std::string text = std::string("Software") + '\0' + "quadtrack (" + kProvenance + " " + kSealPlaceholder + ")";
  const std::optional<std::string> s = quadtrack::seal_bytes(png_with_text(text));
  ASSERT_TRUE(s);
  EXPECT_TRUE(quadtrack::sealed_bytes(*s));
  // CRC-32 (ISO 3309, as PNG) of "tEXt" + data, recomputed here bit by bit, independently of the table.
  const std::string covered = s->substr(8 + 4, 4 + text.size());
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char ch : covered) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  EXPECT_EQ(s->substr(8 + 8 + text.size(), 4), be32(c ^ 0xFFFFFFFFu));
  std::string edited = *s;
  edited[edited.size() - 5] ^= 0x01;  // a byte of the image's own chunks
  EXPECT_FALSE(quadtrack::sealed_bytes(edited));
}

// A file above 16 MiB (a long video) is checked in blocks, in constant memory: the streamed check agrees
// with the in-memory one, finds a token split across two blocks, and an edited byte breaks the seal.
TEST(Seal, ALargeFileIsCheckedInBlocksAsItIsWhole) {
  const fs::path root = scratch("large");
  for (const std::size_t at : {std::size_t{20} << 20, (std::size_t{1} << 20) - 10}) {  // at the end; across a block
    std::string bytes(std::size_t{20} << 20, 'v');
    const std::string mark = std::string(kProvenance) + " animate " + kSealPlaceholder;
    bytes.replace(std::min(at, bytes.size() - mark.size()), mark.size(), mark);
    write(root / "flight.mp4", bytes);
    ASSERT_TRUE(quadtrack::seal_file(root / "flight.mp4"));
    const std::string sealed_text = read(root / "flight.mp4");
    EXPECT_TRUE(quadtrack::sealed_bytes(sealed_text));
    EXPECT_TRUE(quadtrack::sealed(root / "flight.mp4")) << "streamed and whole agree, token at " << at;
    std::string edited = sealed_text;
    edited[7] ^= 0x01;
    write(root / "flight.mp4", edited);
    EXPECT_FALSE(quadtrack::sealed(root / "flight.mp4"));
    EXPECT_NE(quadtrack::unsealed_reason(root / "flight.mp4").find("edited since"), std::string::npos);
  }
  fs::remove_all(root);
}

// The issue's case: a user's notes.txt inside a result that quotes the mark made the result quadtrack's,
// and a re-run deleted it. Now only a seal that matches counts.
TEST(Seal, AUsersFileQuotingTheMarkKeepsTheResultTheirs) {
  const fs::path root = scratch("quote");
  const fs::path out = root / "out";
  const std::string hover = kScenarios + "hover_steps.yaml";
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", out.string()}).code, 0);
  const std::string notes = std::string("My notes on this run. The page says: ") + kProvenance + " view.\n";
  write(out / "notes.txt", notes);
  const Result r = q({"run", hover, "--no-log", "--out", out.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("notes.txt"), std::string::npos) << r.output;
  EXPECT_EQ(read(out / "notes.txt"), notes);
  // The same file with a seal token copied from one of ours is still the user's: the seal is of other bytes.
  write(out / "notes.txt", notes + "qt-seal:0123456789abcdef\n");
  EXPECT_EQ(q({"run", hover, "--no-log", "--out", out.string()}).code, 2);
  fs::remove_all(root);
}

// design --write over a hand-written scenario whose comment mentions the command's mark is refused;
// over the file it wrote, replaced; once that file is edited, refused again.
TEST(Seal, DesignWriteReplacesOnlyItsOwnUneditedFile) {
  const fs::path root = scratch("design");
  const std::string helix = kScenarios + "paper_helix.yaml";
  const std::string mine = std::string("# ") + kProvenance + " design once, then tuned by hand\nname: mine\n";
  write(root / "mine.yaml", mine);
  Result r = q({"design", helix, "--write", (root / "mine.yaml").string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("carries no seal"), std::string::npos) << r.output;
  EXPECT_EQ(read(root / "mine.yaml"), mine);
  const fs::path designed = root / "designed.yaml";
  ASSERT_EQ(q({"design", helix, "--write", designed.string()}).code, 0);
  EXPECT_TRUE(quadtrack::sealed(designed));
  ASSERT_EQ(q({"design", helix, "--write", designed.string()}).code, 0) << "its own unedited file is replaced";
  write(designed, read(designed) + "# my change\n");
  r = q({"design", helix, "--write", designed.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("edited since"), std::string::npos) << r.output;
  fs::remove_all(root);
}

// A whole result a user copied inside another (cp -r old_run run/baseline) is not the parent's: the
// re-run keeps it, byte for byte; the new parent does not list it, so the next re-run keeps it again.
TEST(Seal, AResultCopiedInsideAnotherIsKeptWhenTheParentIsReplaced) {
  const fs::path root = scratch("nested");
  const std::string hover = kScenarios + "hover_steps.yaml";
  const fs::path run = root / "run", old = root / "old_run";
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", old.string()}).code, 0);
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", run.string()}).code, 0);
  fs::copy(old, run / "baseline", fs::copy_options::recursive);
  const std::string metrics = read(run / "baseline" / "metrics.json");
  for (int i = 0; i < 2; ++i) {
    const Result r = q({"run", hover, "--no-log", "--set", "duration_s=2", "--out", run.string()});
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(read(run / "baseline" / "metrics.json"), metrics) << "re-run " << i;
    const nlohmann::json m = nlohmann::json::parse(read(run / "quadtrack.json"));
    EXPECT_FALSE(m["dirs"].dump().find("baseline") != std::string::npos) << m.dump();
    EXPECT_TRUE(quadtrack::tampering(run / "baseline").empty());
  }
  EXPECT_EQ(leftovers(root), 0);
  // The same under a folder without a manifest that holds only results (results/a, results/b).
  const fs::path results = root / "results";
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", (results / "a").string()}).code, 0);
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", results.string()}).code, 0);
  EXPECT_TRUE(fs::exists(results / "a" / "metrics.json")) << "replacing the folder kept the result inside it";
  fs::remove_all(root);
}

// A name the new result also writes: the kept result goes beside it as kept-NAME, and the command says so.
TEST(Seal, AKeptResultWhoseNameTheNewResultTakesIsKeptBesideIt) {
  const fs::path root = scratch("collide");
  const std::string hover = kScenarios + "hover_steps.yaml";
  const fs::path cmp = root / "cmp";
  std::vector<std::string> compare = {"compare", hover, "--no-tune", "--no-vertices", "--controllers",
                                      "underactuated_hinf,cascade_pid", "--set", "duration_s=1", "--out", cmp.string()};
  compare.push_back("--no-figures");
  ASSERT_EQ(q(compare).code, 0);
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", (root / "mine").string()}).code, 0);
  fs::copy(root / "mine", cmp / "figures", fs::copy_options::recursive);  // where compare's figures go
  compare.pop_back();  // now with its figures
  const Result r = q(compare);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(read(cmp / "kept-figures" / "metrics.json"), read(root / "mine" / "metrics.json"));
  EXPECT_NE(r.output.find("kept-figures"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(cmp / "figures")) << "the new result's own figures";
  fs::remove_all(root);
}


// An empty mount point as --out flew the whole run, then failed the swap ("Device or resource busy") and
// lost it: refused before any work now, with the way out (a folder inside it).
TEST(Paths, AMountPointAsOutIsRefusedBeforeTheRun) {
  const fs::path root = scratch("mount");
  const fs::path mnt = root / "mnt";
  fs::create_directories(mnt);
  if (::mount("none", mnt.c_str(), "tmpfs", 0, "size=4m") != 0) {
    fs::remove_all(root);
    GTEST_SKIP() << "cannot mount a tmpfs here (not root, or no CAP_SYS_ADMIN)";
  }
  const Result r = q({"run", kScenarios + "hover_steps.yaml", "--no-log", "--out", mnt.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("is a mount point"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find((mnt / "run").string()), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("wall time"), std::string::npos) << "refused before flying: " << r.output;
  EXPECT_EQ(q({"run", kScenarios + "hover_steps.yaml", "--no-log", "--out", (mnt / "run").string()}).code, 0);
  ::umount(mnt.c_str());
  fs::remove_all(root);
}

// Names that are not UTF-8 (a Latin-1 'é'): a run, a sweep shard, its merge and a view of it all work; the
// JSON records show the byte as U+FFFD. Before, run said "cannot write in", merge crashed, view crashed.
TEST(Paths, NamesThatAreNotUtf8AreWrittenMergedAndViewed) {
  const fs::path root = scratch("latin1");
  const fs::path run = root / "caf\xe9", shard = root / "sh\xe9rd", merged = root / "m\xe9rged";
  Result r = q({"run", kScenarios + "hover_steps.yaml", "--no-log", "--set", "duration_s=1", "--out", run.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(quadtrack::tampering(run).empty());
  r = q({"sweep", kScenarios + "circle_uncertainty.yaml", "--samples", "2", "--set", "duration_s=1", "--shard", "1/1",
         "--no-figures", "--out", shard.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  r = q({"merge", shard.string(), "--out", merged.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json m = nlohmann::json::parse(read(merged / "quadtrack.json"));
  EXPECT_NE(m.dump().find("sh\xef\xbf\xbdrd"), std::string::npos) << "the name, its byte replaced: " << m.dump();
  r = q({"view", run.string(), "--out", (root / "v\xe9.html").string()});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("rror"), std::string::npos) << r.output;
  fs::remove_all(root);
}


// A command killed after moving a kept result into its staging and before the swap leaves it in a staging
// leftover. The next command beside it keeps that result (kept-NAME beside the leftover), removing the rest.
TEST(Seal, AKeptResultInAKilledCommandsStagingIsKeptByTheNextCommand) {
  const fs::path root = scratch("killed_keep");
  const std::string hover = kScenarios + "hover_steps.yaml";
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", (root / "mine").string()}).code, 0);
  // A run killed mid-flight leaves its staging (with its marker naming a process that is gone).
  pid_t pid = 0;
  const std::string bin = QUADTRACK_BIN, scen = hover, out = (root / "run").string();
  const char* argv[] = {bin.c_str(), "run", scen.c_str(), "--no-log", "--set", "duration_s=100000", "--out", out.c_str(), nullptr};
  ASSERT_EQ(::posix_spawn(&pid, bin.c_str(), nullptr, nullptr, const_cast<char* const*>(argv), environ), 0);
  fs::path leftover;
  for (int i = 0; i < 200 && leftover.empty(); ++i) {  // up to 10 s for the staging to appear
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (const auto& e : fs::directory_iterator(root))
      if (e.path().filename().string().rfind(".run.partial-", 0) == 0) leftover = e.path();
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_FALSE(leftover.empty());
  // As at the moment of its swap: its manifest written, the user's result moved in beside its files.
  write(leftover / "quadtrack.json", R"({"quadtrack": {"version": "test"}, "command": "run", "files": {}, "dirs": []})");
  fs::copy(root / "mine", leftover / "baseline", fs::copy_options::recursive);
  const Result r = q({"run", hover, "--no-log", "--set", "duration_s=1", "--out", (root / "next").string()});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(fs::exists(leftover)) << "the leftover is removed";
  EXPECT_EQ(read(root / "kept-baseline" / "metrics.json"), read(root / "mine" / "metrics.json")) << r.output;
  EXPECT_NE(r.output.find("kept-baseline"), std::string::npos) << r.output;
  fs::remove_all(root);
}


// A sealed page or figure copied into a result under a name of the user's (keep.md, a figure from
// another result) is the user's copy: only the names quadtrack gives its pages (view.html, report.html,
// flight.*) are quadtrack's unlisted. Before, such a copy was deleted with the result.
TEST(Seal, ASealedFileCopiedInUnderAnotherNameIsTheUsers) {
  const fs::path root = scratch("copied");
  const std::string hover = kScenarios + "hover_steps.yaml";
  const fs::path out = root / "out", plain = root / "plain";
  ASSERT_EQ(q({"run", hover, "--no-log", "--out", out.string()}).code, 0);
  const std::string page = *quadtrack::seal_bytes(std::string("<!-- ") + kProvenance + " view " + kSealPlaceholder + " -->\n");
  write(out / "keep.html", page);
  Result r = q({"run", hover, "--no-log", "--out", out.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("keep.html"), std::string::npos) << r.output;
  EXPECT_EQ(read(out / "keep.html"), page);
  fs::create_directories(plain);
  write(plain / "kept.html", page);  // a folder of the user's with only a sealed copy in it
  r = q({"run", hover, "--no-log", "--out", plain.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(read(plain / "kept.html"), page);
  write(plain / "kept.html", "");
  fs::remove(plain / "kept.html");
  write(plain / "view.html", page);  // the name view gives its page: quadtrack's, replaced
  EXPECT_EQ(q({"run", hover, "--no-log", "--out", plain.string()}).code, 0);
  fs::remove_all(root);
}

// The input's path is a comment in the designed file: one line, and a seal token in it (a folder named
// qt-seal:...) is not taken for the file's own.
TEST(Seal, DesignWriteSealsItsFileWhateverTheInputsPath) {
  const fs::path root = scratch("design_path");
  for (const std::string dir : {"qt-seal:0123456789abcdef", "qt-seal:0000000000000000", "line\nbreak"}) {
    fs::create_directories(root / dir);
    fs::copy_file(kScenarios + "hover_steps.yaml", root / dir / "s.yaml", fs::copy_options::overwrite_existing);
    const Result r = q({"design", (root / dir / "s.yaml").string(), "--write", (root / "d.yaml").string()});
    ASSERT_EQ(r.code, 0) << dir << "\n" << r.output;
    EXPECT_TRUE(quadtrack::sealed(root / "d.yaml")) << dir;
    const std::string head = read(root / "d.yaml").substr(0, read(root / "d.yaml").find('\n'));
    EXPECT_NE(head.find("s.yaml"), std::string::npos) << head;
  }
  fs::remove_all(root);
}

// `files publish` adopts only a folder mkdtemp made (mode 0700): one a person made with that name is theirs.
TEST(Seal, PublishTakesOnlyAPrivateStagingFolder) {
  const fs::path root = scratch("publish");
  const fs::path look = root / ".t.partial-script-zz";
  fs::create_directories(look);
  fs::permissions(look, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                            fs::perms::others_exec);
  write(look / "a.txt", "mine");
  Result r = q({"files", "--", "publish", look.string(), (root / "t").string(), "x"});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_FALSE(fs::exists(root / "t"));
  fs::permissions(look, fs::perms::owner_all);
  r = q({"files", "--", "publish", look.string(), (root / "t").string(), "line\nbreak"});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("one line"), std::string::npos) << r.output;
  r = q({"files", "--", "publish", look.string(), (root / "t").string(), "test"});
  EXPECT_EQ(r.code, 0) << r.output;
  fs::remove_all(root);
}

}  // namespace
