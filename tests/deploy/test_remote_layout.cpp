// The drone-side paths and the generated shell scripts: quoting survives spaces and quotes,
// the scripts are valid sh (BusyBox ash's own -n check), the placeholders expand.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "host/deploy/deploy.hpp"
#include "host/deploy/local_tools.hpp"
#include "host/deploy/remote_layout.hpp"
#include "tests/deploy/fake_drone.hpp"

namespace {

using namespace sp::deploy;

std::string sh_print(const std::string& quoted_word) {
  std::string out, err;
  int rc = 0;
  EXPECT_TRUE(run_local({"busybox", "sh", "-c", "printf %s " + quoted_word}, out, rc, err)) << err;
  return out;
}

TEST(RemoteLayout, DroneRootAndTestRootGiveTheSameRelativePaths) {
  const RemoteLayout drone("/");
  EXPECT_EQ(drone.dir, "/data/video/stairpilot");
  EXPECT_EQ(drone.bin, "/data/video/stairpilot/stairpilot-fw");
  EXPECT_EQ(drone.key, "/data/stairpilot/mavlink.key");
  EXPECT_EQ(drone.boot_script, "/bin/check_update.sh");
  EXPECT_EQ(drone.backup, "/data/stairpilot/backup/check_update.sh");
  EXPECT_EQ(drone.ftp_incoming, "/stairpilot/.incoming");
  const RemoteLayout test("/tmp/x/root/");
  EXPECT_EQ(test.dir, "/tmp/x/root/data/video/stairpilot");
  EXPECT_EQ(test.respawner, "/tmp/x/root/bin/program.elf.respawner.sh");
  EXPECT_EQ(test.ftp_dir, "/stairpilot");  // FTP paths do not depend on the root
}

TEST(RemoteLayout, ShellQuotingRoundTrips) {
  if (!sp::test::FakeDrone::missing_tools().empty()) GTEST_SKIP() << "needs BusyBox: " << sp::test::FakeDrone::missing_tools();
  for (const std::string s : {"plain", "with space", "it's", "'", "a'b'c", "$HOME `id` \"q\" \\ *", ""}) {
    EXPECT_EQ(sh_print(shell_quote(s)), s) << s;
  }
}

TEST(RemoteLayout, FirmwareArgumentsExpandToQuotedPaths) {
  const RemoteLayout l("/r o");
  EXPECT_EQ(expand_fw_args(kLinkOnlyFwArgs, l, 14555),
            "--link-only --udp-port 14555 --signing-key '/r o/data/stairpilot/mavlink.key'");
  EXPECT_EQ(expand_fw_args("--log {logs} --c {config} {unknown}", l, 1),
            "--log '/r o/data/video/stairpilot/logs' --c '/r o/data/video/stairpilot/stairpilot.conf' {unknown}");
  EXPECT_EQ(expand_fw_args("--navboard-calibration {calibration}", l, 1),
            "--navboard-calibration '/r o/data/video/stairpilot/navboard-calibration.json'");
}

TEST(RemoteLayout, GeneratedScriptsAreValidShell) {
  if (!sp::test::FakeDrone::missing_tools().empty()) GTEST_SKIP() << "needs BusyBox: " << sp::test::FakeDrone::missing_tools();
  const RemoteLayout l("/tmp/it's here");
  const std::string dir = ::testing::TempDir();
  const std::string scripts[] = {start_script(l, "qemu-arm -cpu cortex-a8", expand_fw_args(kFlightFwArgs, l, 14555)),
                                 start_script(l, "", "--help"), boot_hook_script(l, 5),
                                 "#!/bin/sh\necho stock\n" + boot_hook_line(l) + "\n"};
  int i = 0;
  for (const auto& s : scripts) {
    const std::string path = dir + "/script" + std::to_string(i++) + ".sh";
    ASSERT_TRUE(sp::test::write_text(path, s));
    std::string out, err;
    int rc = 0;
    ASSERT_TRUE(run_local({"busybox", "sh", "-n", path}, out, rc, err)) << err;
    EXPECT_EQ(rc, 0) << out << "\n" << s;
  }
  EXPECT_NE(boot_hook_line(l).find(kHookMarker), std::string::npos);
  EXPECT_EQ(boot_hook_line(l).find('\n'), std::string::npos);
}

TEST(RemoteLayout, HookLineDoesNothingWhenOurFilesAreGone) {
  // The boot script must survive a user deleting /data/video/stairpilot by hand.
  if (!sp::test::FakeDrone::missing_tools().empty()) GTEST_SKIP() << "needs BusyBox: " << sp::test::FakeDrone::missing_tools();
  const RemoteLayout l(::testing::TempDir() + "/no-such-root");
  std::string out, err;
  int rc = 0;
  ASSERT_TRUE(run_local({"busybox", "sh", "-c", boot_hook_line(l) + "\nwait; echo done"}, out, rc, err)) << err;
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(out, "done\n");
}

// Starts `path` as a child; it is not reaped here, so once it ends it stays a zombie.
pid_t spawn_unreaped(const std::string& path) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl(path.c_str(), path.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

bool is_zombie(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t paren = stat.rfind(')');
  return paren != std::string::npos && paren + 2 < stat.size() && stat[paren + 2] == 'Z';
}

TEST(RemoteLayout, LivePidsLeaveOutZombies) {
  if (!sp::test::FakeDrone::missing_tools().empty()) GTEST_SKIP() << "needs BusyBox: " << sp::test::FakeDrone::missing_tools();
  // Names of our own, so that nothing else on the machine matches.
  const std::string dir = ::testing::TempDir();
  const std::string dead = dir + "/spzomb" + std::to_string(getpid() % 10000);
  const std::string live = dir + "/splive" + std::to_string(getpid() % 10000);
  ASSERT_TRUE(sp::test::write_text(dead, "#!/bin/sh\nexit 0\n", 0755));
  ASSERT_TRUE(sp::test::write_text(live, "#!/bin/sh\nsleep 30\n", 0755));
  const pid_t zombie = spawn_unreaped(dead);
  const pid_t alive = spawn_unreaped(live);
  for (int i = 0; i < 200 && !is_zombie(zombie); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(is_zombie(zombie)) << "the child that exits did not become a zombie";
  const std::string names = dead.substr(dir.size() + 1) + " " + live.substr(dir.size() + 1);

  std::string out, err;
  int rc = 0;
  // What the fix is for: pidof itself lists the zombie.
  ASSERT_TRUE(run_local({"busybox", "sh", "-c", "pidof " + names}, out, rc, err)) << err;
  EXPECT_NE((" " + out).find(" " + std::to_string(zombie)), std::string::npos) << "pidof printed '" << out << "'";
  ASSERT_TRUE(run_local({"busybox", "sh", "-c", live_pids_command(names)}, out, rc, err)) << err;
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(out, std::to_string(alive) + "\n") << "zombie " << zombie << ", live " << alive;

  // With only the zombie left, nothing is live: exit status 1 and no output.
  ::kill(alive, SIGKILL);
  waitpid(alive, nullptr, 0);
  ASSERT_TRUE(run_local({"busybox", "sh", "-c", live_pids_command(names)}, out, rc, err)) << err;
  EXPECT_EQ(rc, 1);
  EXPECT_EQ(out, "");
  waitpid(zombie, nullptr, 0);
}

}  // namespace
