// `stairpilot calibrate` end to end through its command function: simulated recordings in,
// files the firmware's and the host's readers accept out, exit codes and messages on bad input.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/log/format.hpp"
#include "firmware/log/writer.hpp"
#include "firmware/sensors/calibration_file.hpp"
#include "host/calibrate/calibrate_command.hpp"
#include "host/sim/render/sequence.hpp"

namespace sp::cli {
namespace {

namespace fs = std::filesystem;

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "calibrate");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return calibrate_command(static_cast<int>(argv.size()), argv.data());
}

std::string dir_for(const char* name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("sp-calibrate-" + std::string(name));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(CalibrateCommand, HelpAndBadUsage) {
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(run({"imu", "--help"}), 0);
  EXPECT_NE(::testing::internal::GetCapturedStdout().find("--navboard"), std::string::npos);
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run({"imu", "--navboard", "/nonexistent/nav.bin", "--out", "/tmp/x.json"}), 2);
  EXPECT_NE(::testing::internal::GetCapturedStderr().find("/nonexistent/nav.bin"), std::string::npos);
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run({"camera", "--images", "/tmp", "--board", "7x7", "--out", "/tmp/x.json"}), 2);
  EXPECT_NE(::testing::internal::GetCapturedStderr().find("--board"), std::string::npos);
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run({"frobnicate"}), 2);
  ::testing::internal::GetCapturedStderr();
}

TEST(CalibrateCommand, ImuFromASimulatedRecording) {
  const std::string d = dir_for("imu");
  const std::string nav = d + "/bench.bin", truth = d + "/truth.json", out = d + "/navboard-calibration.json";
  ::testing::internal::CaptureStdout();
  ASSERT_EQ(run({"simulate-imu", "--out", nav, "--seed", "4", "--truth", truth}), 0);
  ::testing::internal::CaptureStderr();
  const int rc = run({"imu", "--navboard", nav, "--out", out});
  const std::string guidance = ::testing::internal::GetCapturedStderr();
  const std::string text = ::testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << text << guidance;
  EXPECT_NE(guidance.find("all six faces recorded"), std::string::npos) << guidance;
  EXPECT_NE(text.find("wrote " + out), std::string::npos) << text;

  sensors::NavboardCalibration got, want;
  const auto r1 = sensors::load_navboard_calibration(out.c_str(), got);
  ASSERT_TRUE(r1.ok) << r1.message;
  EXPECT_EQ(r1.sections, sensors::kCalGyro | sensors::kCalAccel | sensors::kCalMag);
  const auto r2 = sensors::load_navboard_calibration(truth.c_str(), want);
  ASSERT_TRUE(r2.ok) << r2.message;
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(got.gyro_bias_lsb[j], want.gyro_bias_lsb[j], 0.5);
    EXPECT_NEAR(got.accel_neutral_lsb[j], want.accel_neutral_lsb[j], 1.5);
    EXPECT_NEAR(got.accel_scale_m_s2_per_lsb[j] / want.accel_scale_m_s2_per_lsb[j], 1.0, 2e-3);
    EXPECT_NEAR(got.mag_offset_lsb[j], want.mag_offset_lsb[j], 2.0);
  }
  EXPECT_TRUE(got.mag_trusted);
  // The report is in the file for the record.
  EXPECT_NE(slurp(out).find("\"report\""), std::string::npos);
}

TEST(CalibrateCommand, ImuMissingFaceFailsAndWritesNothingUnlessPartial) {
  const std::string d = dir_for("imu-missing");
  const std::string nav = d + "/bench.bin", out = d + "/cal.json";
  ::testing::internal::CaptureStdout();
  ASSERT_EQ(run({"simulate-imu", "--out", nav, "--skip-face", "upside-down"}), 0);
  const int rc = run({"imu", "--navboard", nav, "--out", out, "--quiet"});
  const std::string text = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("faces missing: upside down"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out));

  ::testing::internal::CaptureStdout();
  EXPECT_EQ(run({"imu", "--navboard", nav, "--out", out, "--quiet", "--partial"}), 1);
  ::testing::internal::GetCapturedStdout();
  sensors::NavboardCalibration got;
  const auto r = sensors::load_navboard_calibration(out.c_str(), got);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.sections, sensors::kCalGyro | sensors::kCalMag);  // no accel section
}

// A flight log holding `nav` as the firmware records it: one tick per read, each a TICK_IN and a
// NAVBOARD_BYTES record of the bytes that read returned (uneven sizes, so packets straddle
// records). With `navboard_records` false the ticks carry no bytes (as in a log made --no-log
// of the navboard, or by a tool). Returns the log's path.
std::string write_bench_log(const std::string& dir, const std::string& nav, bool navboard_records) {
  namespace fl = sp::flightlog;
  char path[512], err[256];
  EXPECT_TRUE(fl::next_log_path(dir.c_str(), path, sizeof path, err, sizeof err)) << err;
  fl::WriterConfig cfg;
  cfg.fsync = false;
  // The firmware appends at 200 Hz; this writes a 100 s session at once, so the ring holds it all.
  cfg.ring_bytes[0] = 32u << 20;
  fl::LogWriter w;
  const char header[] = "origin=test_calibrate_command\n";
  EXPECT_TRUE(w.open(path, header, sizeof header - 1, cfg, err, sizeof err)) << err;
  std::uint8_t buf[64];
  const std::size_t sizes[] = {37, 60, 83, 1, 120};
  std::size_t off = 0;
  TimeUs t = 1000000;
  for (int k = 0; off < nav.size(); ++k) {
    const std::size_t n = std::min(sizes[k % 5], nav.size() - off);
    fl::TickInPayload in;
    in.navboard_bytes = navboard_records ? static_cast<std::uint32_t>(n) : 0;
    w.append(0, fl::RecordType::kTickIn, t, buf, fl::encode(in, buf));
    if (navboard_records) w.append(0, fl::RecordType::kNavboardBytes, t, nav.data() + off, n);
    off += n;
    t += 5000;
  }
  EXPECT_EQ(w.stats().dropped_records, 0u) << "the test's log must hold every byte";
  w.close();
  return path;
}

TEST(CalibrateCommand, ImuFromAFlightLogGivesTheCalibrationOfItsRawBytes) {
  const std::string d = dir_for("imu-log");
  const std::string nav = d + "/bench.bin", raw_out = d + "/from-raw.json", log_out = d + "/from-log.json";
  ::testing::internal::CaptureStdout();
  ASSERT_EQ(run({"simulate-imu", "--out", nav, "--seed", "4"}), 0);
  const std::string bytes = slurp(nav);
  ASSERT_GT(bytes.size(), 60000u);
  const std::string log = write_bench_log(d, bytes, true);
  {  // A torn tail, as a power cut leaves it: the bytes before it still count.
    std::ofstream f(log, std::ios::binary | std::ios::app);
    f << std::string(11, '\xa5');
  }
  ASSERT_EQ(run({"imu", "--navboard", nav, "--out", raw_out, "--quiet"}), 0);
  ::testing::internal::CaptureStderr();
  const int rc = run({"imu", "--flight-log", log, "--out", log_out, "--quiet"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  const std::string text = ::testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << text << err;
  EXPECT_NE(err.find("ends early"), std::string::npos) << "the torn tail is reported: " << err;

  sensors::NavboardCalibration from_raw, from_log;
  const auto r1 = sensors::load_navboard_calibration(raw_out.c_str(), from_raw);
  const auto r2 = sensors::load_navboard_calibration(log_out.c_str(), from_log);
  ASSERT_TRUE(r1.ok) << r1.message;
  ASSERT_TRUE(r2.ok) << r2.message;
  EXPECT_EQ(r2.sections, r1.sections);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(from_log.gyro_bias_lsb[j], from_raw.gyro_bias_lsb[j]) << j;
    EXPECT_EQ(from_log.accel_neutral_lsb[j], from_raw.accel_neutral_lsb[j]) << j;
    EXPECT_EQ(from_log.accel_scale_m_s2_per_lsb[j], from_raw.accel_scale_m_s2_per_lsb[j]) << j;
    EXPECT_EQ(from_log.mag_offset_lsb[j], from_raw.mag_offset_lsb[j]) << j;
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(from_log.mag_soft_iron_ut_per_lsb(j, i), from_raw.mag_soft_iron_ut_per_lsb(j, i)) << j << "," << i;
  }
  EXPECT_TRUE(from_log.mag_trusted);
}

TEST(CalibrateCommand, ImuFlightLogBadInputsAreNamed) {
  const std::string d = dir_for("imu-log-bad");
  const std::string nav = d + "/bench.bin", out = d + "/cal.json";
  ::testing::internal::CaptureStdout();
  ASSERT_EQ(run({"simulate-imu", "--out", nav, "--seed", "5", "--tumble-s", "5"}), 0);
  ::testing::internal::GetCapturedStdout();
  const std::string no_bytes = write_bench_log(d, std::string(6000, '\0'), false);
  struct Case {
    std::vector<std::string> args;
    std::string want;
  };
  const Case cases[] = {
      {{"imu", "--flight-log", nav, "--out", out}, "'" + nav + "' is not a flight log"},
      {{"imu", "--flight-log", no_bytes, "--out", out}, "no NAVBOARD_BYTES record in '" + no_bytes + "'"},
      {{"imu", "--flight-log", d + "/missing.splog", "--out", out}, d + "/missing.splog"},
      {{"imu", "--out", out}, "either --navboard FILE or --flight-log FILE"},
      {{"imu", "--navboard", nav, "--flight-log", no_bytes, "--out", out}, "excludes"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.want);
    ::testing::internal::CaptureStderr();
    EXPECT_EQ(run(c.args), 2);
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find(c.want), std::string::npos) << err;
  }
  EXPECT_FALSE(fs::exists(out)) << "nothing written on bad input";
}

TEST(CalibrateCommand, CameraFromSimulatedViews) {
  const std::string d = dir_for("camera");
  const std::string views = d + "/views", out = d + "/intrinsics.json";
  ::testing::internal::CaptureStdout();
  ASSERT_EQ(run({"simulate-camera", "--out", views, "--views", "10", "--seed", "2"}), 0);
  ::testing::internal::GetCapturedStdout();
  ::testing::internal::CaptureStdout();
  // Something that is not a board is rejected with its reason, the rest calibrate.
  std::ofstream(views + "/notes.png") << "not an image";
  const int rc = run({"camera", "--images", views, "--board", "7x5", "--square", "0.1075", "--out", out});
  const std::string text = ::testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("REJECTED notes.png"), std::string::npos) << text;
  EXPECT_EQ(text.find("true-intrinsics.json"), std::string::npos) << "only images are read";
  EXPECT_NE(text.find("RMS reprojection error"), std::string::npos);

  sim::render::CameraModel got, want;
  Eigen::Isometry3d T1, T2;
  std::string err;
  ASSERT_TRUE(sim::render::parse_intrinsics_json(slurp(out), out, got, T1, err)) << err;
  ASSERT_TRUE(sim::render::parse_intrinsics_json(slurp(views + "/true-intrinsics.json"), "truth", want, T2, err)) << err;
  EXPECT_EQ(got.width, 640);
  EXPECT_NEAR(got.fx / want.fx, 1.0, 5e-3);
  EXPECT_NEAR(got.fy / want.fy, 1.0, 5e-3);
  EXPECT_NEAR(got.cx, want.cx, 2.0);
  EXPECT_NEAR(got.cy, want.cy, 2.0);
  EXPECT_TRUE(T1.isApprox(T2));
}

}  // namespace
}  // namespace sp::cli
