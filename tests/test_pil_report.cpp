// What `quadtrack pil` takes from the image, checked against what the emulated Cortex-M4 and the linked
// image can produce (pil_report_problem, over replies decoded by PilReport), and the reaping of the
// private session folders that a SIGKILL leaves (reap_stale_pil_dirs). No QEMU needed: the replies are
// forged bytes, the folders are made here; tests/firmware/pil_flight.sh flies the real image.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "cli_support.hpp"
#include "io/pil.hpp"

namespace fs = std::filesystem;
using quadtrack::PilError;
using quadtrack::PilImageFacts;
using quadtrack::PilReport;
using quadtrack::pil_report_problem;

namespace {

std::vector<std::uint8_t> words(std::initializer_list<std::uint32_t> w) {
  std::vector<std::uint8_t> b(4 * w.size());
  std::memcpy(b.data(), w.begin(), b.size());
  return b;
}

std::vector<std::uint8_t> update_reply(std::uint32_t ticks, const std::function<void(qt_command&)>& edit = {}) {
  qt_command c{};
  c.thrust_n = 9.81f;
  c.flags = QT_CMD_OUTER_UPDATED;
  if (edit) edit(c);
  std::vector<std::uint8_t> b(8 + sizeof c, 0);
  std::memcpy(b.data() + 4, &c, sizeof c);
  std::memcpy(b.data() + 4 + sizeof c, &ticks, 4);
  return b;
}

/// A report as the image sends it in a real 3 s helix flight (calibration 400,000 instructions in 10,000
/// ticks, the stack of pil.json), with `change` applied to the replies before they are decoded.
struct Forged {
  std::vector<std::uint8_t> init = words({0, 400000, 10000});
  std::vector<std::vector<std::uint8_t>> updates{update_reply(384), update_reply(57)};
  std::vector<std::uint8_t> finish = words({2948, 4096});
  PilImageFacts facts{4096, 32580, 6568};

  std::string problem() const {
    PilReport r;
    r.on_init(init);
    qt_command c;
    std::uint32_t ticks = 0;
    for (const auto& u : updates) r.on_update(u, c, ticks);
    r.on_finish(finish);
    return pil_report_problem(r, facts);
  }
};

}  // namespace

TEST(PilReport, TheValuesOfARealFlightAreAccepted) {
  EXPECT_EQ(Forged{}.problem(), "");
  PilReport r;
  r.on_init(Forged{}.init);
  EXPECT_DOUBLE_EQ(r.instructions_per_tick(), 40.0);
}

TEST(PilReport, EveryImpossibleValueIsRefusedWithItsFieldValueAndBound) {
  struct Case {
    const char* what;
    std::function<void(Forged&)> forge;
    const char* message;  // empty: accepted (the edge's possible side)
  };
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<Case> cases{
      {"stack used beyond the stack", [](Forged& f) { f.finish = words({8192, 4096}); },
       "the image reported stack_used_bytes 8192, more than its 4096-byte stack: the report is corrupt"},
      {"stack used one word beyond", [](Forged& f) { f.finish = words({4100, 4096}); }, "stack_used_bytes 4100, more than"},
      {"stack used all of it", [](Forged& f) { f.finish = words({4096, 4096}); }, ""},
      {"a stack size the image was not linked with", [](Forged& f) { f.finish = words({2948, 8192}); },
       "the image reported stack_size_bytes 8192, but it was linked with a 4096-byte stack: the report is corrupt"},
      {"no stack used", [](Forged& f) { f.finish = words({0, 4096}); }, "stack_used_bytes 0, not a whole number of 4-byte words"},
      {"a stack use between words", [](Forged& f) { f.finish = words({2950, 4096}); }, "stack_used_bytes 2950, not a whole number"},
      {"update ticks beyond 24 bits", [](Forged& f) { f.updates.push_back(update_reply(0x01000000u)); },
       "the image reported update_ticks 16777216 at update 3, beyond what the 24-bit SysTick counts (16777215): the report is corrupt"},
      {"update ticks at 24 bits", [](Forged& f) { f.updates.push_back(update_reply(0x00FFFFFFu)); }, ""},
      {"a negative tick count", [](Forged& f) { f.updates.push_back(update_reply(static_cast<std::uint32_t>(-5))); },
       "update_ticks 4294967291 (-5 as a signed word) at update 3, beyond what the 24-bit SysTick counts"},
      {"calibration ticks beyond 24 bits", [](Forged& f) { f.init = words({0, 400000, 0x01000000u}); },
       "the image reported calibration_ticks 16777216, beyond what the 24-bit SysTick counts (16777215)"},
      {"a SysTick that did not count", [](Forged& f) { f.init = words({0, 400000, 0}); }, "calibration_ticks 0"},
      // 1 % of 40 is 0.4: 400,000 / 9,902 = 40.396 is inside, 400,000 / 9,900 = 40.404 outside.
      {"a calibration just inside 1 %", [](Forged& f) { f.init = words({0, 400000, 9902}); }, ""},
      {"a calibration just outside 1 %", [](Forged& f) { f.init = words({0, 400000, 9900}); },
       "calibration_instructions 400000 over calibration_ticks 9900, 40.404 instructions a SysTick tick, not within 1 % of the 40"},
      {"instructions beyond one tick's worth", [](Forged& f) { f.init = words({0, 400000, 5000}); }, "80 instructions a SysTick tick"},
      {"a NaN thrust", [&](Forged& f) { f.updates.push_back(update_reply(60, [&](qt_command& c) { c.thrust_n = nan; })); },
       "the image reported a non-finite command at update 3, which the core never returns"},
      {"an infinite reference", [&](Forged& f) {
         f.updates.insert(f.updates.begin(), update_reply(60, [&](qt_command& c) { c.euler_ref_unfiltered_rad[1] = -inf; }));
       }, "non-finite command at update 1"},
      {"flags the core does not define", [](Forged& f) { f.updates.push_back(update_reply(60, [](qt_command& c) { c.flags |= 1u << 8; })); },
       "the image reported command flags 0x00000101 at update 3, bits qt_core.h does not define"},
      {"every flag the core defines", [](Forged& f) { f.updates.push_back(update_reply(60, [](qt_command& c) { c.flags = 0xff; })); }, ""},
      {"flash beyond the part's", [](Forged& f) { f.facts.flash_bytes = 1024 * 1024 + 1; },
       "the core image's flash_bytes 1048577 is outside (0, 1048576], the STM32F405's flash"},
      {"flash all of the part's", [](Forged& f) { f.facts.flash_bytes = 1024 * 1024; }, ""},
      {"no flash", [](Forged& f) { f.facts.flash_bytes = 0; }, "flash_bytes 0 is outside"},
      {"negative RAM", [](Forged& f) { f.facts.ram_bytes = -1; }, "the core image's ram_bytes -1 is outside [0, 131072]"},
      {"RAM beyond the SRAM", [](Forged& f) { f.facts.ram_bytes = 131073; }, "ram_bytes 131073 is outside"},
  };
  for (const Case& c : cases) {
    Forged f;
    c.forge(f);
    const std::string got = f.problem();
    if (std::string(c.message).empty()) EXPECT_EQ(got, "") << c.what;
    else EXPECT_NE(got.find(c.message), std::string::npos) << c.what << ": got '" << got << "'";
  }
}

TEST(PilReport, RepliesOfTheWrongSizeAreRefused) {
  PilReport r;
  qt_command c;
  std::uint32_t ticks = 0;
  EXPECT_THROW(r.on_init(words({0, 400000})), PilError);
  EXPECT_THROW(r.on_update(words({0, 1, 2}), c, ticks), PilError);
  EXPECT_THROW(r.on_finish(words({2948})), PilError);
}

TEST(PilReport, AReportBeforeFinishChecksWhatItHas) {
  // cmd_pil checks the calibration before the flight, when no stack size is known yet.
  PilReport r;
  r.on_init(words({0, 400000, 10000}));
  EXPECT_EQ(pil_report_problem(r, {0, 32580, 6568}), "");
  r.on_init(words({0, 400000, 20000}));
  EXPECT_NE(pil_report_problem(r, {0, 32580, 6568}).find("20 instructions a SysTick tick"), std::string::npos);
}

namespace {

/// The owner record with `key`'s value replaced.
std::string with(const std::string& record, const std::string& key, const std::string& value) {
  std::istringstream in(record);
  std::string out;
  for (std::string line; std::getline(in, line);)
    out += (line.rfind(key + " ", 0) == 0 ? key + " " + value : line) + "\n";
  return out;
}

fs::path session(const fs::path& tmp, const std::string& name, const std::optional<std::string>& record) {
  const fs::path d = tmp / name;
  fs::create_directories(d);
  ::chmod(d.c_str(), 0700);
  quadtrack::cli_test::write(d / "qemu.log", "the emulator's log\n");
  if (record) quadtrack::cli_test::write(d / "owner", *record);
  return d;
}

}  // namespace

TEST(PilSessions, OnlyFoldersOfDeadSessionsAreReaped) {
  const fs::path tmp = quadtrack::cli_test::scratch_dir("quadtrack_pilreap_", "tmp");
  const std::string mine = quadtrack::pil_owner_record();
  ASSERT_NE(mine.find("\nstart "), std::string::npos);
  ASSERT_EQ(mine.find("\nstart \n"), std::string::npos) << "no start time read from /proc: " << mine;

  // A dead pid: a child that has exited and been waited for (its pid is free until the kernel reuses it,
  // which it does only after cycling through pid_max).
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const std::string dead_record = with(mine, "pid", std::to_string(dead));
  // A zombie: exited, not yet waited for; /proc still lists it, with its own start time.
  const pid_t zombie = ::fork();
  if (zombie == 0) ::_exit(0);
  std::string zombie_start;
  for (int i = 0; i < 500 && zombie_start.empty(); ++i) {
    const std::string stat = quadtrack::cli_test::read("/proc/" + std::to_string(zombie) + "/stat");
    std::istringstream f(stat.substr(stat.rfind(')') + 1));
    std::vector<std::string> w{std::istream_iterator<std::string>(f), {}};
    if (w.size() >= 20 && w[0] == "Z") zombie_start = w[19];
    else ::usleep(2000);  // until the child has exited (at most 1 s)
  }
  ASSERT_FALSE(zombie_start.empty());

  const std::set<std::string> stale{"quadtrack-pil-dead01", "quadtrack-pil-reuse1", "quadtrack-pil-Boot01", "quadtrack-pil-zomb01"};
  session(tmp, "quadtrack-pil-dead01", dead_record);
  session(tmp, "quadtrack-pil-reuse1", with(mine, "start", "1"));  // this pid, another start: reused
  session(tmp, "quadtrack-pil-Boot01", with(dead_record, "boot", "00000000-0000-0000-0000-000000000000"));
  session(tmp, "quadtrack-pil-zomb01", with(with(mine, "pid", std::to_string(zombie)), "start", zombie_start));
  session(tmp, "quadtrack-pil-live01", mine);  // this test's own session
  session(tmp, "quadtrack-pil-host01", with(dead_record, "host", "another-node"));
  session(tmp, "quadtrack-pil-pidns1", with(dead_record, "pidns", "pid:[1]"));
  session(tmp, "quadtrack-pil-norec1", std::nullopt);  // between mkdtemp and its record, or not ours
  session(tmp, "quadtrack-pil-badre1", std::string("pid ") + std::to_string(dead) + "\n");
  session(tmp, "quadtrack-pil-dead012", dead_record);  // seven characters: not mkdtemp's name
  session(tmp, "quadtrack-pil-de_d01", dead_record);
  session(tmp, "Quadtrack-pil-dead01", dead_record);
  session(tmp, "my-notes", dead_record);
  const fs::path target = session(tmp, "elsewhere", dead_record);
  fs::create_directory_symlink(target, tmp / "quadtrack-pil-link01");
  quadtrack::cli_test::write(tmp / "quadtrack-pil-file01", dead_record);
  if (::geteuid() == 0) {
    const fs::path other = session(tmp, "quadtrack-pil-other1", dead_record);
    ASSERT_EQ(::chown(other.c_str(), 65534, 65534), 0);  // nobody's: never ours to remove
  }
  std::set<std::string> before;
  for (const auto& e : fs::directory_iterator(tmp)) before.insert(e.path().filename().string());

  std::set<std::string> reaped;
  for (const fs::path& p : quadtrack::reap_stale_pil_dirs(tmp)) reaped.insert(p.filename().string());
  ::waitpid(zombie, nullptr, 0);
  EXPECT_EQ(reaped, stale);
  for (const std::string& name : before) EXPECT_EQ(fs::exists(fs::symlink_status(tmp / name)), !stale.count(name)) << name;
  EXPECT_TRUE(fs::exists(target / "owner"));  // the link's target untouched
  EXPECT_TRUE(fs::exists(tmp / "quadtrack-pil-live01" / "qemu.log"));
  fs::remove_all(tmp);
}
