// `stairpilot vo --record-calls` and vo_replay (firmware/vision/pipeline_calls.hpp) on a short
// simulated flight: the replay on this build gives vo's trajectory byte for byte, and the drone
// build's replay under qemu-arm tracks the same frames with poses within 2 cm and 0.5 deg
// (issue 6: "the ARM build must give the same result under QEMU").
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "firmware/vision/pipeline_calls.hpp"
#include "host/sim/runner/runner.hpp"
#include "tests/support/test_support.hpp"

int vo_command(int argc, char** argv);

namespace sp::vision {
namespace {

class TempFolder {
 public:
  TempFolder() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "sp-vo-test-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempFolder() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

int run_vo(std::vector<std::string> args) {
  args.insert(args.begin(), "vo");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::testing::internal::CaptureStdout();
  const int rc = vo_command(static_cast<int>(args.size()), argv.data());
  ::testing::internal::GetCapturedStdout();
  return rc;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::vector<double>> read_tum(const std::string& path) {
  std::vector<std::vector<double>> rows;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::vector<double> r(8);
    for (double& v : r) in >> v;
    if (in) rows.push_back(r);
  }
  return rows;
}

// 7 s of vo-floor-line: take-off, hold, then 0.8 m to the left (the SLAM initialises on it) and
// a little forward; both cameras recorded. The vo run and its call log.
struct Recorded {
  TempFolder dir;
  std::string seq, traj, calls;
  std::string error;
};

std::unique_ptr<Recorded> record_flight() {
  auto r = std::make_unique<Recorded>();
  r->seq = r->dir.path() + "/seq";
  r->traj = r->dir.path() + "/vo.txt";
  r->calls = r->dir.path() + "/calls.bin";
  sim::RunOptions opt;
  if (!sim::load_scenario(test::source_file("scenarios/vo-floor-line.yaml"), opt.scenario, r->error)) return r;
  opt.firmware.kind = sim::FirmwareKind::kInProcess;
  opt.cameras = true;
  opt.record_dir = r->seq;
  opt.duration_s = 7.0;
  opt.schedule = {{0.0, Eigen::Vector3d(0, 0, 1.0)}, {4.0, Eigen::Vector3d(0.3, 0.8, 1.0)}};
  const sim::RunResult res = sim::run_simulation(opt);
  if (!res.ok) {
    r->error = "simulation: " + res.error;
    return r;
  }
  if (run_vo({"--sequence", r->seq, "--out", r->traj, "--record-calls", r->calls, "--report", r->dir.path() + "/vo.json"}) != 0)
    r->error = "stairpilot vo failed";
  return r;
}

TEST(VoCalls, TheReplayOnThisBuildGivesVosTrajectoryByteForByte) {
  const auto rec = record_flight();
  ASSERT_TRUE(rec->error.empty()) << rec->error;
  PipelineReplay rp;
  std::string error;
  ASSERT_TRUE(replay_pipeline_calls(rec->calls, rp, error)) << error;
  std::string replayed;
  char line[160];
  int tracked = 0;
  for (const ReplayedFront& f : rp.front) {
    if (!f.r.pose_valid) continue;
    format_tum_line(f.t, f.r, line, sizeof line);
    replayed += line;
    ++tracked;
  }
  std::printf("replay: %d nav samples, %d frames (%zu front), %d polls, %d tracked\n", rp.navs, rp.frames, rp.front.size(),
              rp.polls, tracked);
  EXPECT_GE(tracked, 30) << "the comparison must cover a tracked stretch";
  EXPECT_GE(rp.front.size(), 210u) << "7 s of 30 Hz front frames";
  EXPECT_EQ(replayed, read_text(rec->traj));
}

TEST(VoCalls, ABrokenCallLogIsRefusedByName) {
  TempFolder dir;
  const std::string junk = dir.path() + "/junk.bin";
  std::ofstream(junk) << "not a call log";
  PipelineReplay rp;
  std::string error;
  EXPECT_FALSE(replay_pipeline_calls(junk, rp, error));
  EXPECT_NE(error.find("not a pipeline call log"), std::string::npos) << error;
  EXPECT_FALSE(replay_pipeline_calls(dir.path() + "/missing.bin", rp, error));
  EXPECT_NE(error.find("missing.bin"), std::string::npos) << error;
  // A real log cut short.
  PipelineCallWriter w;
  const std::string cut = dir.path() + "/cut.bin";
  ASSERT_TRUE(w.open(cut, PipelineConfig{}, 0.0, error)) << error;
  std::vector<std::uint8_t> img(640 * 360, 100);
  w.gray(true, ImageView{img.data(), 640, 360, 640}, 1000, 0);
  ASSERT_TRUE(w.close());
  std::filesystem::resize_file(cut, std::filesystem::file_size(cut) - 5000);
  EXPECT_FALSE(replay_pipeline_calls(cut, rp, error));
  EXPECT_NE(error.find("truncated frame"), std::string::npos) << error;
}

// "ArmBuild" in the name: scripts/test runs this only once the drone build is complete.
TEST(VoCalls, TheArmBuildUnderQemuGivesTheSameTrajectory) {
  const std::string arm = std::string(SP_TEST_SOURCE_DIR) + "/build/drone/tests/firmware/vision/vo_replay";
  if (::access(arm.c_str(), X_OK) != 0) GTEST_SKIP() << "no drone build of vo_replay at " << arm << " (cmake --preset drone)";
  if (std::system("qemu-arm -version > /dev/null 2>&1") != 0) GTEST_SKIP() << "qemu-arm not installed";
  const auto rec = record_flight();
  ASSERT_TRUE(rec->error.empty()) << rec->error;
  const std::string arm_traj = rec->dir.path() + "/arm.txt";
  const std::string cmd = "qemu-arm -cpu cortex-a8 " + arm + " " + rec->calls + " --out " + arm_traj;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto x86 = read_tum(rec->traj);
  const auto a = read_tum(arm_traj);
  ASSERT_GE(x86.size(), 30u);
  ASSERT_EQ(a.size(), x86.size()) << "the same frames tracked";
  double max_dt = 0, max_dp = 0, max_deg = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    max_dt = std::max(max_dt, std::abs(a[i][0] - x86[i][0]));
    max_dp = std::max(max_dp, std::hypot(a[i][1] - x86[i][1], a[i][2] - x86[i][2], a[i][3] - x86[i][3]));
    const Eigen::Quaterniond qa(a[i][7], a[i][4], a[i][5], a[i][6]), qx(x86[i][7], x86[i][4], x86[i][5], x86[i][6]);
    max_deg = std::max(max_deg, qa.angularDistance(qx) * 180.0 / M_PI);
  }
  const bool identical = read_text(arm_traj) == read_text(rec->traj);
  std::printf("arm vs x86: %zu poses, identical text %s, max |dt| %.6f s, max |dp| %.6f m, max rotation %.5f deg\n",
              a.size(), identical ? "yes" : "no", max_dt, max_dp, max_deg);
  // Not bit-identical. ARMv7 NEON has no divide, so Eigen's vectorised float division is a
  // reciprocal estimate refined by Newton steps (Eigen/src/Core/arch/NEON/PacketMath.h), and
  // musl's libm is not glibc's; likely for those reasons the last bits differ, and tracking and
  // bundle adjustment carry that along (measured 2026-12-25: 10.5 mm and 0.08 deg at most over
  // this 1.27 m flight). The same frames must be tracked at the same times, and the poses agree
  // to 2 cm and 0.5 deg.
  EXPECT_EQ(max_dt, 0.0);
  EXPECT_LE(max_dp, 0.02);
  EXPECT_LE(max_deg, 0.5);
}

}  // namespace
}  // namespace sp::vision
