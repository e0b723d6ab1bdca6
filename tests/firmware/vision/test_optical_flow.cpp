// Bottom-camera flow velocity against the exact motion of a synthetic camera over a textured
// floor and over stairs (flow_scenes.hpp, synthetic_world.hpp), and every rejected input.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/vision/optical_flow.hpp"
#include "flow_scenes.hpp"
#include "moving_floor.hpp"
#include "test_images.hpp"

namespace sp::vision {
namespace {

using testing::FlowMotion;
using testing::FlowScene;
using testing::SyntheticWorld;

struct FlowRun {
  double rmse = 0.0;
  int valid = 0;
  int frames = 0;
  double max_err = 0.0;
  double mean_sigma = 0.0;
};

const std::vector<double>& bottom_rays() {
  static const std::vector<double> rays = testing::make_rays(FlowConfig{}.camera);
  return rays;
}

// A scene's frames: pre-rendered by the host fixture generator when this tree has them (see
// flow_scenes.hpp), else rendered here. Each scene is loaded or rendered once per process.
const std::vector<std::uint8_t>& frames_of(const FlowScene& s) {
  static std::map<std::string, std::vector<std::uint8_t>> cache;
  auto it = cache.find(s.name);
  if (it != cache.end()) return it->second;
  std::vector<std::uint8_t>& frames = cache[s.name];
  std::string why;
  if (testing::read_flow_frames(testing::flow_frames_path(test::fixture_dir(), s), s, frames, &why)) {
    std::printf("flow frames of '%s': pre-rendered (%s)\n", s.name, test::fixture_dir().c_str());
    return frames;
  }
  std::printf("flow frames of '%s': rendered here (%s)\n", s.name, why.c_str());
  const FlowConfig cfg;
  const std::size_t px = static_cast<std::size_t>(cfg.camera.width) * cfg.camera.height;
  frames.assign(px * static_cast<std::size_t>(s.frames), 0);
  const SyntheticWorld world = testing::flow_world(s.world);
  for (int k = 0; k < s.frames; ++k) testing::render_flow_frame(s, world, bottom_rays(), k, frames.data() + px * k);
  return frames;
}

FlowRun run_flow(const FlowScene& scene, double height_noise = 0.0) {
  const FlowConfig cfg;
  auto flow = std::make_unique<OpticalFlow>(cfg);
  const CameraIntrinsics cam = cfg.camera;
  const std::size_t px = static_cast<std::size_t>(cam.width) * cam.height;
  const std::vector<std::uint8_t>& frames = frames_of(scene);
  const SyntheticWorld world = testing::flow_world(scene.world);
  const FlowMotion& m = scene.motion;
  FlowRun r;
  double se = 0.0;
  for (int k = 0; k < scene.frames; ++k) {
    const double t = k / testing::kFlowFrameRateHz;
    double p[3], yaw, pitch, roll;
    m.at(t, p, &yaw, &pitch, &roll);
    NavSample nav;
    nav.t_us = from_seconds(t);
    nav.q_world_body = quat_from_euler<float>(static_cast<float>(roll), static_cast<float>(pitch), static_cast<float>(yaw));
    nav.p_world = Vec3f(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]));
    nav.v_world = Vec3f(static_cast<float>(m.vx), static_cast<float>(m.vy), 0.0f);
    nav.ground_z = static_cast<float>(world.ground_height(p[0], p[1]));
    // A biased height (as an imperfect sonar would give) changes the scale of the result.
    nav.p_world.z() += static_cast<float>(height_noise);
    nav.height_agl = nav.p_world.z() - nav.ground_z;
    nav.valid = true;
    const FlowVelocity v =
        flow->process_gray(ImageView{frames.data() + px * k, cam.width, cam.height, cam.width}, nav.t_us, nav);
    ++r.frames;
    if (!v.valid()) continue;
    // Truth: the world velocity in the heading frame of the measurement's time.
    const double tm = to_seconds(v.t_us);
    double pm[3], ym, pt, rl;
    m.at(tm, pm, &ym, &pt, &rl);
    double s, c;
    testing::det_sincos(ym, &s, &c);
    const double hx = c * m.vx + s * m.vy, hy = -s * m.vx + c * m.vy;
    const double e = std::hypot(v.v_heading.x() - hx, v.v_heading.y() - hy);
    se += e * e;
    r.max_err = std::max(r.max_err, e);
    r.mean_sigma += v.sigma_m_s;
    ++r.valid;
  }
  r.rmse = r.valid > 0 ? std::sqrt(se / r.valid) : 1e9;
  r.mean_sigma = r.valid > 0 ? r.mean_sigma / r.valid : 0.0;
  return r;
}

TEST(FlowFrames, PrerenderedFramesAreTheBytesThisBuildRenders) {
  // The pre-rendered frames replace this build's own rendering only if they are the same bytes:
  // the first, a middle and the last frame of every scene are rendered here and compared.
  const FlowConfig cfg;
  const std::size_t px = static_cast<std::size_t>(cfg.camera.width) * cfg.camera.height;
  int compared = 0;
  for (const FlowScene& s : testing::flow_scenes()) {
    std::vector<std::uint8_t> file;
    std::string why;
    if (!testing::read_flow_frames(testing::flow_frames_path(test::fixture_dir(), s), s, file, &why)) continue;
    const SyntheticWorld world = testing::flow_world(s.world);
    std::vector<std::uint8_t> here(px);
    for (int k : {0, s.frames / 2, s.frames - 1}) {
      testing::render_flow_frame(s, world, bottom_rays(), k, here.data());
      std::size_t differ = 0;
      for (std::size_t i = 0; i < px; ++i) differ += here[i] != file[px * k + i];
      EXPECT_EQ(differ, 0u) << "scene '" << s.name << "' frame " << k << ": " << differ << " of " << px
                            << " pixels differ from the pre-rendered file";
      ++compared;
    }
  }
  if (compared == 0) GTEST_SKIP() << "no pre-rendered flow frames in " << test::fixture_dir() << " (this tree renders them itself)";
}

TEST(OpticalFlow, HoverReportsNoMotion) {
  const FlowRun r = run_flow(testing::flow_scene("hover"));
  EXPECT_GE(r.valid, 85);
  EXPECT_LT(r.rmse, 0.03) << "max " << r.max_err;
}

TEST(OpticalFlow, OneMetrePerSecondOverFloorWithYawAndTilt) {
  const FlowRun r = run_flow(testing::flow_scene("floor_yaw_tilt"));
  EXPECT_GE(r.valid, 115);
  EXPECT_LT(r.rmse, 0.05) << "max " << r.max_err;
  // The claimed noise is of the order of the real error (not 10x optimistic).
  EXPECT_GT(r.mean_sigma * 3.0, r.rmse);
}

TEST(OpticalFlow, OneMetrePerSecondOverStairs) {
  const FlowRun r = run_flow(testing::flow_scene("stairs"));
  EXPECT_GE(r.valid, 170);
  EXPECT_LT(r.rmse, 0.1) << "max " << r.max_err;
}

TEST(OpticalFlow, HeightErrorScalesTheVelocity) {
  // A 10 % height bias gives a ~10 % velocity error: the scale does come from the height.
  const FlowRun ok = run_flow(testing::flow_scene("floor_1ms"), 0.0);
  const FlowRun biased = run_flow(testing::flow_scene("floor_1ms"), 0.1);
  EXPECT_LT(ok.rmse, 0.04);
  EXPECT_GT(biased.rmse, 0.06);
  EXPECT_LT(biased.rmse, 0.14);
}

class FlowInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    flow_ = std::make_unique<OpticalFlow>();
    img_.assign(320 * 240, 100);
    for (int i = 0; i < 320 * 240; ++i) img_[i] = static_cast<std::uint8_t>((i * 37 + (i / 320) * 11) & 0xFF);
    nav_.valid = true;
    nav_.p_world = Vec3f(0, 0, 1);
    nav_.height_agl = 1.0f;
  }
  ImageView view() const { return ImageView{img_.data(), 320, 240, 320}; }
  std::unique_ptr<OpticalFlow> flow_;
  std::vector<std::uint8_t> img_;
  NavSample nav_;
};

TEST_F(FlowInputs, WrongImageSizeIsRejected) {
  const FlowVelocity v = flow_->process_gray(ImageView{img_.data(), 160, 120, 320}, 0, nav_);
  EXPECT_EQ(v.status, FlowStatus::kBadImage);
  const FlowVelocity u = flow_->process_uyvy(img_.data(), 640, 320, 120, 0, nav_);
  EXPECT_EQ(u.status, FlowStatus::kBadImage);
}

TEST_F(FlowInputs, FirstFrameAndGapsGiveNoMeasurement) {
  EXPECT_EQ(flow_->process_gray(view(), 0, nav_).status, FlowStatus::kFirstFrame);
  // 0.5 s later: beyond max_dt_s, the tracks restart.
  EXPECT_EQ(flow_->process_gray(view(), 500000, nav_).status, FlowStatus::kFirstFrame);
  // Time going backwards is a gap too.
  EXPECT_EQ(flow_->process_gray(view(), 400000, nav_).status, FlowStatus::kFirstFrame);
}

TEST_F(FlowInputs, MissingNavigationGivesNoMeasurement) {
  NavSample none;
  EXPECT_EQ(flow_->process_gray(view(), 0, none).status, FlowStatus::kFirstFrame);
  EXPECT_EQ(flow_->process_gray(view(), 16667, none).status, FlowStatus::kNoNav);
}

TEST_F(FlowInputs, HeightOutsideTheSonarRangeGivesNoMeasurement) {
  nav_.p_world.z() = 0.05f;  // on the ground
  EXPECT_EQ(flow_->process_gray(view(), 0, nav_).status, FlowStatus::kFirstFrame);
  EXPECT_EQ(flow_->process_gray(view(), 16667, nav_).status, FlowStatus::kBadHeight);
  nav_.p_world.z() = 9.0f;
  EXPECT_EQ(flow_->process_gray(view(), 33333, nav_).status, FlowStatus::kBadHeight);
}

TEST_F(FlowInputs, FeaturelessFloorGivesTooFewTracks) {
  std::fill(img_.begin(), img_.end(), 128);
  EXPECT_EQ(flow_->process_gray(view(), 0, nav_).status, FlowStatus::kFirstFrame);
  EXPECT_EQ(flow_->process_gray(view(), 16667, nav_).status, FlowStatus::kTooFewTracks);
}

// A weakly textured floor (the block pattern at 6 % of its contrast, +-5 grey levels): FAST at
// the default threshold finds too few corners, so the threshold comes down until the tracks are
// enough, and the velocity is then right. With the adaptation off the same floor gives nothing.
struct LowContrastRun {
  int valid = 0;
  int too_few = 0;
  double max_err = 0.0;
  int final_threshold = 0;
};

LowContrastRun fly_low_contrast_floor(const FlowConfig& cfg) {
  testing::MovingFloor floor(0.06f);
  auto flow = std::make_unique<OpticalFlow>(cfg);
  NavSample nav;
  nav.valid = true;
  nav.p_world = Vec3f(0, 0, 1);
  nav.height_agl = 1.0f;
  const float h_cam = 1.0f - kBottomCamDownM;
  const float v_fwd = 2.0f * 60.0f * h_cam / cfg.camera.fy;  // 2 px per frame at 60 Hz
  LowContrastRun r;
  for (int k = 0; k < 30; ++k) {
    const TimeUs t = 1000000 + static_cast<TimeUs>(k * 1e6 / 60.0);
    const hal::CameraFrame f = floor.frame(150, 300 - 2 * k, t, static_cast<std::uint32_t>(k));
    nav.t_us = t;
    const FlowVelocity v = flow->process_uyvy(f.uyvy, f.stride_bytes, f.width, f.height, t, nav);
    if (v.status == FlowStatus::kTooFewTracks) ++r.too_few;
    if (!v.valid()) continue;
    ++r.valid;
    r.max_err = std::max(r.max_err, static_cast<double>((v.v_heading - Vec2f(v_fwd, 0)).norm()));
  }
  r.final_threshold = flow->fast_threshold();
  return r;
}

TEST(OpticalFlow, WeaklyTexturedFloorLowersTheCornerThresholdAndStillMeasures) {
  FlowConfig fixed;
  fixed.min_fast_threshold = fixed.fast_threshold;
  const LowContrastRun off = fly_low_contrast_floor(fixed);
  EXPECT_GE(off.too_few, 25) << "at threshold " << fixed.fast_threshold << " this floor has too few corners";
  EXPECT_EQ(off.final_threshold, fixed.fast_threshold);

  const LowContrastRun on = fly_low_contrast_floor(FlowConfig{});
  std::printf("weak floor: threshold %d -> %d, %d of 29 valid, max error %.3f m/s\n", FlowConfig{}.fast_threshold,
              on.final_threshold, on.valid, on.max_err);
  EXPECT_LT(on.final_threshold, FlowConfig{}.fast_threshold);
  EXPECT_GE(on.final_threshold, FlowConfig{}.min_fast_threshold);
  EXPECT_GE(on.valid, 24) << "after a few frames of lowering the threshold every frame measures";
  EXPECT_LT(on.max_err, 0.03) << "m/s against 0.36 m/s forward";
}

}  // namespace
}  // namespace sp::vision
