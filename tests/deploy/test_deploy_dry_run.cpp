// --dry-run prints every step and drone command and touches nothing: it succeeds against closed
// ports (it never connects), and against the fake drone it leaves every file and process alone.
#include <string>

#include <gtest/gtest.h>

#include "tests/deploy/deploy_test_support.hpp"
#include "tests/deploy/fake_drone.hpp"

namespace {

using namespace sp::test;

TEST(DeployDryRun, PrintsTheStepsAndCommandsWithoutConnecting) {
  const std::string skip = firmware_skip_reason();
  if (!skip.empty()) GTEST_SKIP() << skip;
  std::string hex;
  const std::string key = make_key_file("dry", hex);
  const CommandRun r = run_deploy({"--drone", "127.0.0.1", "--telnet-port", "1", "--ftp-port", "1", "--key", key,
                                   "--firmware", drone_firmware(), "--dry-run", "--autostart"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* expected :
       {"[1/10] prepare the firmware, config and key (dry run)", "telnet 127.0.0.1:1", "$ df '/data/video'",
        "ftp STOR /stairpilot/.incoming/stairpilot-fw (", "ftp STOR /stairpilot/.incoming/mavlink.key",
        "$ md5sum '/data/video/stairpilot/.incoming/stairpilot-fw'",
        "$ killall -9 program.elf.respawner.sh program.elf", "$ sh '/data/video/stairpilot/start.sh'",
        "send a signed HEARTBEAT to 127.0.0.1:14555", "cp -p '/bin/check_update.sh' '/data/stairpilot/backup/check_update.sh'",
        "[10/10] install the boot hook", "dry run complete"}) {
    EXPECT_NE(r.err.find(expected), std::string::npos) << "missing '" << expected << "' in\n" << r.err;
  }
  EXPECT_EQ(r.err.find(hex), std::string::npos) << "the key itself must never be printed";
  EXPECT_NE(r.out.find("\"dry_run\":true"), std::string::npos) << r.out;
}

TEST(DeployDryRun, ANavboardCalibrationIsUploadedAndGivenToTheFirmware) {
  const std::string skip = firmware_skip_reason();
  if (!skip.empty()) GTEST_SKIP() << skip;
  std::string hex;
  const std::string key = make_key_file("dry-cal", hex);
  const std::string cal = ::testing::TempDir() + "/navboard-calibration.json";
  write_text(cal, "{\"format\": \"stairpilot-navboard-calibration\", \"version\": 1,\n \"gyro\": {\"bias_lsb\": [31.5, -32, 2.5]}}\n");
  const CommandRun r = run_deploy({"--drone", "127.0.0.1", "--telnet-port", "1", "--ftp-port", "1", "--key", key,
                                   "--firmware", drone_firmware(), "--dry-run", "--navboard-calibration", cal});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* expected :
       {"ftp STOR /stairpilot/.incoming/navboard-calibration.json (",
        "firmware command: stairpilot-fw --hal ardrone2 --udp-port 14555 --signing-key '/data/stairpilot/mavlink.key' "
        "--navboard-calibration '/data/video/stairpilot/navboard-calibration.json'"}) {
    EXPECT_NE(r.err.find(expected), std::string::npos) << "missing '" << expected << "' in\n" << r.err;
  }
}

TEST(DeployDryRun, WithoutFirmwareItShowsTheBuildCommands) {
  std::string hex;
  const std::string key = make_key_file("dry-build", hex);
  const std::string build = ::testing::TempDir() + "/no-such-drone-build";
  const CommandRun r = run_deploy({"--drone", "127.0.0.1", "--telnet-port", "1", "--key", key, "--build-dir", build,
                                   "--dry-run"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("cmake -S "), std::string::npos) << r.err;  // configure: the folder has no CMakeCache.txt
  EXPECT_NE(r.err.find("cmake --build " + build + " --target stairpilot-fw"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not built yet"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ftp STOR /stairpilot/.incoming/stairpilot-fw (size unknown)"), std::string::npos) << r.err;
}

TEST(DeployDryRun, RestorePrintsItsCommands) {
  const CommandRun r = run_deploy({"--drone", "127.0.0.1", "--telnet-port", "1", "--restore", "--dry-run"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* expected : {"[3/5] restore the boot script (dry run)", "rm -rf '/data/video/stairpilot'",
                               "rm -rf '/data/stairpilot'", "program.elf.respawner.sh"})
    EXPECT_NE(r.err.find(expected), std::string::npos) << "missing '" << expected << "' in\n" << r.err;
}

TEST(DeployDryRun, TouchesNothingOnAFakeDrone) {
  const std::string missing = FakeDrone::missing_tools();
  if (!missing.empty()) GTEST_SKIP() << "fake drone needs: " << missing;
  const std::string skip = firmware_skip_reason();
  if (!skip.empty()) GTEST_SKIP() << skip;
  FakeDrone drone;
  std::string err;
  ASSERT_TRUE(drone.start(err)) << err;
  const auto before = drone.tree();
  const auto parrot = drone.pids_named("program.elf");
  std::string hex;
  const std::string key = make_key_file("dry-fake", hex);
  auto args = fake_drone_args(drone, free_udp_port());
  args.insert(args.end(), {"--key", key, "--firmware", drone_firmware(), "--dry-run", "--autostart"});
  CommandRun r = run_deploy(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto restore = fake_drone_args(drone, 1);
  restore.insert(restore.end(), {"--restore", "--dry-run"});
  r = run_deploy(restore);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(drone.tree() == before);
  EXPECT_EQ(drone.pids_named("program.elf"), parrot);
}

}  // namespace
