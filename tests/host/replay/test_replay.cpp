// Replay (issue 11, section 4): a short lockstep flight of the real flight stack (navboard
// packets from the sensor encoder, a takeoff command, a falling battery) is recorded by the
// firmware's recorder, then replayed: bit-exact through the same build (in-process and the x86
// stairpilot-fw over pseudo-terminals), a tampered output is found at its tick, and the ARM build
// under qemu-arm agrees within the stated tolerance when the drone preset has been built.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/debug_record.hpp"
#include "firmware/app/flight_recorder.hpp"
#include "firmware/app/lockstep_firmware.hpp"
#include "firmware/log/reader.hpp"
#include "firmware/log/ticks.hpp"
#include "firmware/sensors/navboard.hpp"
#include "host/replay/replay.hpp"
#include "tests/firmware/log/log_test_util.hpp"

namespace sp::replay {
int replay_command(int argc, char** argv);

namespace {
namespace fl = sp::flightlog;
namespace ls = hal::lockstep;

constexpr int kTicks = 800;  // 4 s at 200 Hz

ls::Datagram console(const char* line) {
  ls::Datagram d;
  d.channel = ls::Channel::kConsole;
  d.len = static_cast<std::uint16_t>(std::strlen(line));
  std::memcpy(d.data, line, d.len);
  return d;
}

// Records a run; returns the log's path.
std::string record(const std::string& dir) {
  auto fw = std::make_unique<app::LockstepFirmware>();
  auto out = std::make_unique<app::LockstepOutput>();
  app::FlightRecorder rec;
  fl::WriterConfig cfg;
  cfg.fsync = false;
  char err[256] = {};
  EXPECT_TRUE(rec.open(dir.c_str(), "test_replay", "lockstep-1", err, sizeof err, cfg)) << err;
  sensors::PhysicalReading phys;
  phys.specific_force_m_s2 = Vec3f(0, 0, 9.80665f);
  phys.sonar_range_m = 0.3f;
  for (int k = 0; k < kTicks; ++k) {
    ls::Tick tick;
    tick.t_us = 1000000 + 5000 * static_cast<TimeUs>(k);
    tick.battery_volts = 12.4f - 0.0004f * static_cast<float>(k);
    tick.battery_valid = true;
    phys.sonar_fresh = (k % 8) == 0;
    phys.gyro_rad_s = Vec3f(0.002f * static_cast<float>(k % 5), -0.001f * static_cast<float>(k % 3), 0.0f);
    const sensors::NavboardRaw raw =
        sensors::from_physical(phys, fw->stack().navboard_calibration(), static_cast<std::uint16_t>(k));
    std::uint8_t nav[sensors::kNavboardPacketSize];
    sensors::encode_navboard(raw, nav);
    tick.navboard_bytes = sizeof nav;
    std::vector<ls::Datagram> in;
    if (k == 200) in.push_back(console("takeoff"));
    fw->step(tick, in.data(), in.size(), nav, sizeof nav, *out);
    rec.record_lockstep(tick, in.data(), in.size(), nav, sizeof nav, *out);
  }
  rec.close();
  return rec.path();
}

fl::LoggedRun load(const std::string& path) {
  std::vector<std::uint8_t> data;
  char e[256];
  EXPECT_TRUE(fl::read_whole_file(path.c_str(), data, e, sizeof e)) << e;
  fl::LoggedRun run;
  std::string err;
  EXPECT_TRUE(fl::parse_ticks(data.data(), data.size(), run, err)) << err;
  return run;
}

ReplayResult replay_with(const fl::LoggedRun& run, sim::FirmwareKind kind, const std::string& binary, double tol) {
  ReplayOptions opt;
  opt.firmware.kind = kind;
  opt.firmware.binary = binary;
  opt.tolerance = tol;
  ReplayResult res;
  std::string err;
  EXPECT_TRUE(replay(run, opt, res, err)) << err;
  return res;
}

TEST(Replay, TheSameBuildReproducesTheRecordedOutputsBitForBit) {
  fl::test::TempDir dir;
  const fl::LoggedRun run = load(record(dir.path()));
  ASSERT_EQ(run.ticks.size(), static_cast<std::size_t>(kTicks));
  for (const sim::FirmwareKind kind : {sim::FirmwareKind::kInProcess, sim::FirmwareKind::kX86}) {
    const ReplayResult r = replay_with(run, kind, SP_FW_BINARY, 0.0);
    EXPECT_EQ(r.ticks, static_cast<std::uint64_t>(kTicks));
    EXPECT_EQ(r.compared, static_cast<std::uint64_t>(kTicks));
    EXPECT_TRUE(r.identical()) << (r.mismatches.empty() ? "" : r.mismatches.front());
  }
}

TEST(Replay, ATamperedOutputIsFoundAtItsTick) {
  fl::test::TempDir dir;
  fl::LoggedRun run = load(record(dir.path()));
  ASSERT_EQ(run.ticks.size(), static_cast<std::size_t>(kTicks));
  // One altitude estimate, one motor byte and one datagram less, at three different ticks.
  run.ticks[500].out.values[app::kDbgPz] += 1e-3f;
  run.ticks[600].out.motor[0] ^= 1;
  // The console's reply to the takeoff command is a datagram out at tick 200.
  fl::LoggedTick& victim = run.ticks[200];
  ASSERT_FALSE(victim.datagrams_out.empty());
  victim.datagrams_out.pop_back();
  const ReplayResult r = replay_with(run, sim::FirmwareKind::kInProcess, "", 0.0);
  EXPECT_FALSE(r.identical());
  EXPECT_EQ(r.value_mismatches, 1u);
  EXPECT_EQ(r.fields[app::kDbgPz].ticks_over, 1u);
  EXPECT_EQ(r.fields[app::kDbgPz].name, "pz");
  EXPECT_EQ(r.motor_mismatches, 1u);
  EXPECT_EQ(r.datagram_mismatches, 1u);
  EXPECT_EQ(r.first_mismatch_t_us, std::min<TimeUs>(victim.t_us, 1000000 + 5000 * 500));
}

// "ArmBuild" in the name: scripts/test runs this only once the drone build is complete.
TEST(Replay, TheArmBuildUnderQemuAgreesWithinTolerance) {
  const std::string arm = std::string(SP_TEST_SOURCE_DIR) + "/build/drone/firmware/app/stairpilot-fw";
  if (::access(arm.c_str(), X_OK) != 0) GTEST_SKIP() << "no drone build at " << arm << " (cmake --preset drone)";
  if (std::system("qemu-arm -version > /dev/null 2>&1") != 0) GTEST_SKIP() << "qemu-arm not installed";
  fl::test::TempDir dir;
  const fl::LoggedRun run = load(record(dir.path()));
  const ReplayResult r = replay_with(run, sim::FirmwareKind::kArm, arm, 1e-4);
  EXPECT_EQ(r.ticks, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(r.motor_mismatches, 0u);
  EXPECT_EQ(r.value_mismatches, 0u) << (r.mismatches.empty() ? "" : r.mismatches.front());
  std::printf("arm vs x86: %s\n", result_json(r).c_str());
}

TEST(ReplayCommand, RefusesWhatItCannotReplayByName) {
  fl::test::TempDir dir;
  const std::string junk = dir.path() + "/junk.splog";
  {
    FILE* f = std::fopen(junk.c_str(), "w");
    std::fputs("not a log", f);
    std::fclose(f);
  }
  auto run = [](std::vector<std::string> a) {
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    return replay_command(static_cast<int>(argv.size()), argv.data());
  };
  EXPECT_EQ(run({"replay", junk}), 2);
  EXPECT_EQ(run({"replay", dir.path() + "/missing.splog"}), 2);
  EXPECT_EQ(run({"replay", junk, "--firmware", "sparc"}), 2);
  // A drone-loop log: not a lockstep log.
  app::FlightRecorder rec;
  fl::WriterConfig cfg;
  cfg.fsync = false;
  char err[256];
  ASSERT_TRUE(rec.open(dir.path().c_str(), "test", "hardware-loop-1", err, sizeof err, cfg)) << err;
  rec.close();
  EXPECT_EQ(run({"replay", rec.path(), "--firmware", "in-process"}), 2);
  EXPECT_EQ(run({"replay", "--help"}), 0);
  // A real log replays and compares clean through the command too.
  fl::test::TempDir dir2;
  const std::string log = record(dir2.path());
  EXPECT_EQ(run({"replay", log, "--firmware", "in-process", "--compare"}), 0);
  EXPECT_EQ(run({"replay", log, "--binary", SP_FW_BINARY, "--compare", "--json"}), 0);
}

}  // namespace
}  // namespace sp::replay
