// Every way a deployment can fail ends with a clear error, exit code 1 (2 for bad input), and a
// drone that is not half-configured: nothing partial left behind, Parrot's program running.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <map>
#include <string>

#include <gtest/gtest.h>

#include "tests/deploy/deploy_test_support.hpp"
#include "tests/deploy/fake_drone.hpp"

namespace {

using namespace sp::test;

class DeployFailure : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string missing = FakeDrone::missing_tools();
    if (!missing.empty()) GTEST_SKIP() << "fake drone needs: " << missing;
    const std::string skip = firmware_skip_reason();
    if (!skip.empty()) GTEST_SKIP() << skip;
    std::string err;
    ASSERT_TRUE(drone_.start(err)) << err;
    stock_ = drone_.tree();
    key_ = make_key_file("deploy-failure", key_hex_);
    port_ = free_udp_port();
    args_ = fake_drone_args(drone_, port_);
    args_.insert(args_.end(), {"--key", key_, "--firmware", drone_firmware(), "--link-only"});
  }
  // The drone is as it was, with Parrot's program running.
  void expect_stock_and_running() {
    const auto now = drone_.tree();
    EXPECT_TRUE(now == stock_) << "files changed on the drone";
    for (const auto& [k, v] : now)
      if (!stock_.count(k)) ADD_FAILURE() << "left behind: " << k;
    EXPECT_FALSE(drone_.pids_named("program.elf").empty()) << "program.elf is not running";
    EXPECT_FALSE(drone_.pids_named("program.elf.respawner.sh").empty()) << "the respawner is not running";
    EXPECT_TRUE(drone_.qemu_running(drone_.root() + "/data/video/stairpilot/stairpilot-fw").empty());
  }
  FakeDrone drone_;
  std::map<std::string, std::string> stock_;
  std::string key_, key_hex_;
  std::uint16_t port_ = 0;
  std::vector<std::string> args_;
};

TEST_F(DeployFailure, FullDiskIsRefusedBeforeUploading) {
  drone_.set_df_available_kib(500);  // the stripped firmware alone is larger
  const CommandRun r = run_deploy(args_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("disk is full"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("500 KiB available"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("[4/9] upload"), std::string::npos) << "it uploaded anyway:\n" << r.err;
  expect_stock_and_running();
}

TEST_F(DeployFailure, ChecksumMismatchRemovesThePartialUpload) {
  drone_.set_corrupt_uploads(true);
  const CommandRun r = run_deploy(args_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("checksum mismatch for stairpilot-fw"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rolled back"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("stop Parrot"), std::string::npos) << "it went on after the mismatch:\n" << r.err;
  expect_stock_and_running();
}

TEST_F(DeployFailure, FirmwareThatExitsAtOnceIsRolledBackToParrotsProgram) {
  auto args = args_;
  args.insert(args.end(), {"--fw-args", "--no-such-option"});
  CommandRun r = run_deploy(args);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("stairpilot-fw exited right after starting"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown or incomplete argument '--no-such-option'"), std::string::npos)
      << "the firmware's own message should be quoted from its log:\n" << r.err;
  EXPECT_NE(r.err.find("Parrot's program restarted"), std::string::npos) << r.err;
  // The verified files stay (a consistent state, as after a power cycle); --restore removes them.
  r = run_deploy([&] {
    auto a = fake_drone_args(drone_, port_);
    a.push_back("--restore");
    return a;
  }());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  expect_stock_and_running();
}

TEST_F(DeployFailure, NoHeartbeatIsATimeoutAndIsRolledBack) {
  // The firmware listens on another port than the one the deploy tool talks to.
  auto args = args_;
  const std::uint16_t other = free_udp_port();
  args.insert(args.end(), {"--fw-args", "--link-only --udp-port " + std::to_string(other == port_ ? other + 1 : other) +
                                            " --signing-key {key}",
                           "--heartbeat-timeout", "4"});
  CommandRun r = run_deploy(args);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no signed heartbeat within 4 s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rolled back: stairpilot-fw stopped"), std::string::npos) << r.err;
  EXPECT_FALSE(drone_.pids_named("program.elf").empty());
  EXPECT_TRUE(drone_.qemu_running(drone_.root() + "/data/video/stairpilot/stairpilot-fw").empty());
  auto restore = fake_drone_args(drone_, port_);
  restore.push_back("--restore");
  r = run_deploy(restore);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  expect_stock_and_running();
}

TEST_F(DeployFailure, ChangedBootScriptIsNotOverwrittenByAStaleBackup) {
  // Autostart once, then the boot script changes under us (a firmware update would rewrite it,
  // dropping our line): the backup is stale, so the next --autostart must refuse to go on.
  auto args = args_;
  args.push_back("--autostart");
  CommandRun r = run_deploy(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string backup = drone_.root() + "/data/stairpilot/backup/check_update.sh";
  const std::string boot = drone_.root() + "/bin/check_update.sh";
  const std::string stock = read_text(backup);
  ASSERT_TRUE(write_text(boot, stock + "\n# updated by a firmware update\n", 0755));  // hook line gone, script changed
  r = run_deploy(args);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("is not the current"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(boot), stock + "\n# updated by a firmware update\n") << "the boot script was changed";
}

TEST(DeployUnreachable, ClosedPortsGiveAClearErrorAndExitCode1) {
  const std::string skip = firmware_skip_reason();
  if (!skip.empty()) GTEST_SKIP() << skip;
  std::string hex;
  const std::string key = make_key_file("unreachable", hex);
  const CommandRun r = run_deploy({"--drone", "127.0.0.1", "--telnet-port", "1", "--ftp-port", "1", "--key", key,
                                   "--firmware", drone_firmware(), "--remote-root", "/nonexistent"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("telnet shell is unreachable"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("127.0.0.1:1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("refused"), std::string::npos) << r.err;
}

TEST(DeployUnreachable, SilentTelnetServerIsATimeout) {
  const std::string skip = firmware_skip_reason();
  if (!skip.empty()) GTEST_SKIP() << skip;
  // Accepts the connection (the kernel does, from the backlog) and never says anything.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof sa;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len), 0);
  std::string hex;
  const std::string key = make_key_file("silent", hex);
  const CommandRun r = run_deploy({"--drone", "127.0.0.1", "--telnet-port", std::to_string(ntohs(sa.sin_port)),
                                   "--connect-timeout", "1", "--key", key, "--firmware", drone_firmware(),
                                   "--remote-root", "/nonexistent"});
  ::close(fd);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no shell prompt"), std::string::npos) << r.err;
}

TEST(DeployBadInput, MissingOrWrongFilesAreExitCode2) {
  std::string hex;
  const std::string key = make_key_file("bad-input", hex);
  CommandRun r = run_deploy({"--drone", "127.0.0.1", "--firmware", "/bin/sh"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--key FILE is required"), std::string::npos) << r.err;
  r = run_deploy({"--drone", "127.0.0.1", "--firmware", "/bin/sh", "--key", "/no/such.key"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/no/such.key"), std::string::npos) << r.err;
  const std::string bad_key = ::testing::TempDir() + "/bad.key";
  write_text(bad_key, "not a key\n");
  r = run_deploy({"--drone", "127.0.0.1", "--firmware", "/bin/sh", "--key", bad_key});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("64 hexadecimal digits"), std::string::npos) << r.err;
  r = run_deploy({"--drone", "127.0.0.1", "--firmware", "/bin/sh", "--key", key});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("x86-64"), std::string::npos) << r.err;
  r = run_deploy({"--drone", "127.0.0.1", "--firmware", "/no/such/fw", "--key", key});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot read firmware '/no/such/fw'"), std::string::npos) << r.err;
  // A calibration file the firmware would refuse is refused here, before any connection (these
  // need the drone build's firmware, which is checked first).
  if (firmware_skip_reason().empty()) {
    const std::string bad_cal = ::testing::TempDir() + "/bad-calibration.json";
    write_text(bad_cal, "{\"format\": \"stairpilot-navboard-calibration\", \"version\": 1,\n \"gyro\": {\"bais_lsb\": [1, 2, 3]}}\n");
    r = run_deploy({"--drone", "127.0.0.1", "--firmware", drone_firmware(), "--key", key, "--navboard-calibration", bad_cal});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("line 2"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("bais_lsb"), std::string::npos) << r.err;
    r = run_deploy({"--drone", "127.0.0.1", "--firmware", drone_firmware(), "--key", key, "--navboard-calibration",
                    "/no/such-calibration.json"});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("/no/such-calibration.json"), std::string::npos) << r.err;
    r = run_deploy({"--drone", "127.0.0.1", "--firmware", drone_firmware(), "--key", key, "--fw-args",
                    "--hal ardrone2 --navboard-calibration {calibration}"});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("no --navboard-calibration was given"), std::string::npos) << r.err;
  }
  r = run_deploy({"--drone", "127.0.0.1", "--restore", "--autostart"});
  EXPECT_EQ(r.exit_code, 2);
  r = run_deploy({"--drone", "127.0.0.1", "--restore", "--remote-root", "relative/path"});
  EXPECT_EQ(r.exit_code, 2);
  r = run_deploy({"--firmware", "x"});
  EXPECT_EQ(r.exit_code, 2);  // --drone is required
  r = run_deploy({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--autostart"), std::string::npos);
}

}  // namespace
