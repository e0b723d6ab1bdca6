// The whole deployment against the fake drone (real BusyBox telnetd and ash, a real FTP server,
// the ARM stairpilot-fw under qemu-arm):
//   1. a full deploy;
//   2. the binary arrived intact and Parrot's (dummy) program stopped and stayed stopped;
//   3. the ARM binary runs under qemu-arm and answers signed MAVLink heartbeats on the loopback;
//   4. --autostart (twice: idempotent), a simulated boot that starts the firmware through the
//      hook, then --restore: the fake drone's whole tree is back byte for byte and program.elf
//      runs again.
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "host/deploy/md5.hpp"
#include "tests/deploy/deploy_test_support.hpp"
#include "tests/deploy/fake_drone.hpp"

namespace {

using namespace sp::test;

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

std::string tree_diff(const std::map<std::string, std::string>& a, const std::map<std::string, std::string>& b) {
  std::string d;
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    if (it == b.end()) d += "  missing now: " + k + " (" + v + ")\n";
    else if (it->second != v) d += "  changed: " + k + ": " + v + " -> " + it->second + "\n";
  }
  for (const auto& [k, v] : b)
    if (!a.count(k)) d += "  new: " + k + " (" + v + ")\n";
  return d;
}

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

bool wait_for(const std::function<bool()>& cond, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (cond()) return true;
    sleep_s(0.1);
  }
  return cond();
}

TEST(DeployFakeDrone, DeployRunsTheFirmwareThenAutostartAndRestoreGiveTheStockTreeBack) {
  const std::string missing = FakeDrone::missing_tools();
  if (!missing.empty()) GTEST_SKIP() << "fake drone needs: " << missing;
  const std::string skip = firmware_skip_reason();
  if (!skip.empty()) GTEST_SKIP() << skip;

  FakeDrone drone;
  std::string err;
  ASSERT_TRUE(drone.start(err)) << err;
  const auto stock_tree = drone.tree();
  const std::string stock_boot_script = read_text(drone.root() + "/bin/check_update.sh");
  std::string key_hex;
  const std::string key = make_key_file("deploy-full", key_hex);
  const std::uint16_t port = free_udp_port();
  const std::string fw = drone_firmware();
  auto args = fake_drone_args(drone, port);
  args.insert(args.end(), {"--key", key, "--firmware", fw, "--link-only", "--boot-delay", "1"});

  // 1. Full deploy.
  const auto t0 = std::chrono::steady_clock::now();
  CommandRun r = run_deploy(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // For the report, not a check: how long a deployment takes here, and its result line.
  std::printf("deploy took %.1f s on the fake drone: %s",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), r.out.c_str());
  EXPECT_NE(r.out.find("\"deployed\":true"), std::string::npos) << r.out;
  for (const char* step : {"[1/9] prepare", "[4/9] upload", "[5/9] verify", "[7/9] stop Parrot", "[9/9] wait for"})
    EXPECT_NE(r.err.find(step), std::string::npos) << "no progress line '" << step << "' in\n" << r.err;

  // 2. The binary arrived intact: the same bytes as our own strip of the input.
  const std::string dir = drone.root() + "/data/video/stairpilot";
  const std::string expected = stripped_bytes(fw);
  ASSERT_FALSE(expected.empty());
  EXPECT_LT(expected.size(), read_text(fw).size());
  const std::string on_drone = read_text(dir + "/stairpilot-fw");
  EXPECT_EQ(on_drone.size(), expected.size());
  EXPECT_TRUE(on_drone == expected) << "the firmware on the drone differs from the stripped input";
  EXPECT_EQ(read_text(drone.root() + "/data/stairpilot/mavlink.key"), key_hex + "\n");
  const auto tree = drone.tree();
  EXPECT_EQ(tree.at("/data/video/stairpilot/stairpilot-fw").substr(0, 9), "file 755 ");
  EXPECT_EQ(tree.at("/data/stairpilot/mavlink.key").substr(0, 9), "file 600 ");
  EXPECT_EQ(tree.count("/data/video/stairpilot/.incoming"), 0u) << "the staging folder is left over";
  // ... and Parrot's program is stopped, and stays stopped (the respawner went first).
  EXPECT_TRUE(drone.pids_named("program.elf").empty());
  EXPECT_TRUE(drone.pids_named("program.elf.respawner.sh").empty());
  sleep_s(2.5);
  EXPECT_TRUE(drone.pids_named("program.elf").empty()) << "program.elf was respawned";

  // 3. The ARM binary runs under qemu-arm and answers signed heartbeats (the deploy tool's
  // session has ended, so this also shows that it outlives the telnet session).
  EXPECT_EQ(drone.qemu_running(dir + "/stairpilot-fw").size(), 1u);
  std::string why;
  EXPECT_TRUE(signed_heartbeat_exchange(key, port, 10.0, why)) << why;

  // 4. --autostart: the hook goes in once, after a byte-exact backup; a second run changes
  // nothing.
  auto auto_args = args;
  auto_args.push_back("--autostart");
  r = run_deploy(auto_args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("[10/10] install the boot hook"), std::string::npos) << r.err;
  const std::string hooked = read_text(drone.root() + "/bin/check_update.sh");
  EXPECT_EQ(hooked.substr(0, stock_boot_script.size()), stock_boot_script);
  EXPECT_EQ(count_of(hooked, "stairpilot-autostart"), 1);
  EXPECT_EQ(read_text(drone.root() + "/data/stairpilot/backup/check_update.sh"), stock_boot_script);
  EXPECT_EQ(drone.tree().at("/bin/check_update.sh").substr(0, 9), "file 755 ");
  r = run_deploy(auto_args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("already in"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(drone.root() + "/bin/check_update.sh"), hooked);
  EXPECT_EQ(read_text(drone.root() + "/data/stairpilot/backup/check_update.sh"), stock_boot_script);

  // A boot: every process ends, the boot script runs, starts Parrot's respawner, and our hook
  // takes over after its delay.
  ASSERT_TRUE(drone.boot(err)) << err;
  EXPECT_TRUE(wait_for([&] { return drone.qemu_running(dir + "/stairpilot-fw").size() == 1; }, 15.0))
      << "the boot hook did not start stairpilot-fw";
  EXPECT_TRUE(wait_for([&] { return drone.pids_named("program.elf").empty(); }, 5.0));
  EXPECT_TRUE(signed_heartbeat_exchange(key, port, 10.0, why)) << why;

  // --restore: back to stock, byte for byte, with program.elf running.
  auto restore_args = fake_drone_args(drone, port);
  restore_args.push_back("--restore");
  r = run_deploy(restore_args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"boot_script\":\"restored from backup\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"program_elf_running\":true"), std::string::npos) << r.out;
  const auto after = drone.tree();
  EXPECT_TRUE(after == stock_tree) << "the fake drone's tree differs from the stock one:\n" << tree_diff(stock_tree, after);
  EXPECT_FALSE(drone.pids_named("program.elf").empty()) << r.err << drone.describe_processes();
  EXPECT_FALSE(drone.pids_named("program.elf.respawner.sh").empty()) << drone.describe_processes();
  EXPECT_TRUE(drone.qemu_running(dir + "/stairpilot-fw").empty()) << drone.describe_processes();

  // Restoring a stock drone is harmless.
  r = run_deploy(restore_args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(drone.tree() == stock_tree) << tree_diff(stock_tree, drone.tree());
}

}  // namespace
