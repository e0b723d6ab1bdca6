// Onboard vision inside the firmware (firmware/app/onboard_vision.hpp): the option's parser, the
// conversion into the flight stack's measurements, and a bottom camera over a translating floor
// whose velocity comes out in the heading frame with the right sign and size. The closed-loop
// flights on these measurements are in tests/integration/test_onboard_vision_flight.cpp.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "firmware/app/camera_pipeline.hpp"
#include "firmware/app/onboard_vision.hpp"
#include "firmware/vision/camera_model.hpp"
#include "tests/firmware/app/stack_driver.hpp"
#include "tests/firmware/vision/moving_floor.hpp"

namespace sp::app {
namespace {

using vision::testing::MovingFloor;

TEST(VisionSources, ParsesTheFourSpellings) {
  OnboardVisionSources s;
  ASSERT_TRUE(parse_vision_sources("off", &s));
  EXPECT_FALSE(s.any());
  ASSERT_TRUE(parse_vision_sources("flow", &s));
  EXPECT_TRUE(s.flow);
  EXPECT_FALSE(s.slam);
  ASSERT_TRUE(parse_vision_sources("slam", &s));
  EXPECT_FALSE(s.flow);
  EXPECT_TRUE(s.slam);
  ASSERT_TRUE(parse_vision_sources("slam,flow", &s));
  EXPECT_TRUE(s.flow && s.slam);
  EXPECT_STREQ(to_string(s), "flow,slam");
}

TEST(VisionSources, RefusesAnythingElseAndLeavesTheOutputAlone) {
  for (const char* bad : {"", "Flow", "flow,", ",flow", "flow,flow", "flow,slam,x", "sonar", "flow slam", "off,flow"}) {
    OnboardVisionSources s;
    s.flow = true;  // a refusal must not change it
    EXPECT_FALSE(parse_vision_sources(bad, &s)) << "'" << bad << "'";
    EXPECT_TRUE(s.flow && !s.slam) << "'" << bad << "'";
  }
  OnboardVisionSources s;
  EXPECT_FALSE(parse_vision_sources(nullptr, &s));
}

TEST(VisionMeasurementToAux, VelocityKeepsTheHeadingFrameAndSigma) {
  vision::VisionMeasurement m;
  m.kind = vision::VisionMeasurement::kBodyVelocity;
  m.t_capture_us = 123456;
  m.v_heading = Vec2f(0.7f, -0.2f);
  m.sigma_m_s = 0.04f;
  const AuxMeasurement a = to_aux_measurement(m);
  EXPECT_EQ(a.kind, AuxMeasurement::kVelocity);
  EXPECT_EQ(a.t_capture_us, 123456);
  EXPECT_FLOAT_EQ(a.value.x(), 0.7f);
  EXPECT_FLOAT_EQ(a.value.y(), -0.2f);
  EXPECT_FLOAT_EQ(a.sigma, 0.04f);
}

TEST(VisionMeasurementToAux, PoseKeepsItsNoisePerAxis) {
  vision::VisionMeasurement m;
  m.kind = vision::VisionMeasurement::kVisualPose;
  m.t_capture_us = 99;
  m.p_world = Vec3f(1.0f, 2.0f, 0.9f);
  m.yaw = 0.3f;
  m.noise.sigma_xy = 0.05f;
  m.noise.sigma_z = 0.06f;
  m.noise.sigma_yaw = 0.07f;
  const AuxMeasurement a = to_aux_measurement(m);
  EXPECT_EQ(a.kind, AuxMeasurement::kPose);
  EXPECT_EQ(a.t_capture_us, 99);
  EXPECT_TRUE(a.value.isApprox(Vec3f(1.0f, 2.0f, 0.9f)));
  EXPECT_FLOAT_EQ(a.yaw, 0.3f);
  EXPECT_FLOAT_EQ(a.sigma, 0.05f);
  EXPECT_FLOAT_EQ(a.sigma_z, 0.06f);
  EXPECT_FLOAT_EQ(a.sigma_yaw, 0.07f);
}

vision::NavSample level_at(TimeUs t, float z) {
  vision::NavSample n;
  n.t_us = t;
  n.p_world = Vec3f(0, 0, z);
  n.height_agl = z;
  n.ground_z = 0.0f;
  n.height_sigma = 0.02f;
  n.valid = true;
  return n;
}

// The bottom image's top is towards the nose (camera_model.hpp: y_cam = -x_body), so flying
// forward moves the floor down the image: the window into the texture moves up, oy decreases.
// Flying left (+y_body) moves the floor right in the image (x_cam = -y_body): ox decreases.
TEST(OnboardVision, BottomCameraOverAMovingFloorGivesTheHeadingFrameVelocity) {
  auto v = std::make_unique<OnboardVision>(OnboardVisionSources{true, false}, vision::VisionPipeline::Mode::kSynchronous);
  MovingFloor floor;
  const float z_body = 1.0f;
  const float h_cam = z_body - vision::kBottomCamDownM;
  const float f_px = vision::bottom_camera_default().fy;
  const int fwd_px = 3, left_px = 1;  // per frame
  const double fps = 60.0;
  const float v_fwd = static_cast<float>(fwd_px * fps) * h_cam / f_px;
  const float v_left = static_cast<float>(left_px * fps) * h_cam / f_px;

  TimeUs t_nav = 0;
  std::vector<AuxMeasurement> got;
  AuxMeasurement buf[8];
  for (int k = 0; k < 40; ++k) {
    const TimeUs t = 1000000 + static_cast<TimeUs>(k * 1e6 / fps);
    // The flight loop's 200 Hz samples up to a little past the frame.
    while (t_nav <= t + 20000) {
      v->on_nav_sample(level_at(t_nav, z_body));
      t_nav += 5000;
    }
    const hal::CameraFrame f = floor.frame(200 - left_px * k, 300 - fwd_px * k, t, static_cast<std::uint32_t>(k));
    v->on_front_frame(f);  // SLAM is off: ignored
    v->on_bottom_frame(f);
    const int n = v->poll(t + 16000, buf, 8);
    for (int i = 0; i < n; ++i) got.push_back(buf[i]);
  }
  EXPECT_EQ(v->pipeline().stats().front_frames, 0u) << "SLAM is off, so front frames are not processed";
  EXPECT_EQ(v->pipeline().stats().bottom_frames, 40u);
  ASSERT_GE(got.size(), 30u) << "one velocity per frame after the first, released 25 ms after capture";
  EXPECT_EQ(v->stats().velocities, got.size());
  EXPECT_EQ(v->stats().poses, 0u);
  TimeUs last_t = 0;
  for (const AuxMeasurement& a : got) {
    ASSERT_EQ(a.kind, AuxMeasurement::kVelocity);
    EXPECT_GT(a.t_capture_us, last_t) << "capture-time order";
    last_t = a.t_capture_us;
    EXPECT_NEAR(a.value.x(), v_fwd, 0.03f * v_fwd + 0.01f) << "forward [m/s]";
    EXPECT_NEAR(a.value.y(), v_left, 0.03f * v_fwd + 0.01f) << "left [m/s]";
    EXPECT_GT(a.sigma, 0.0f);
    EXPECT_LT(a.sigma, 0.2f);
  }
}

TEST(OnboardVision, AFullFlightStackQueueIsCountedNotLost) {
  auto v = std::make_unique<OnboardVision>(OnboardVisionSources{true, false}, vision::VisionPipeline::Mode::kSynchronous);
  MovingFloor floor;
  testing::StackDriver d;
  // Fill the flight stack's queue (16) as a burst of other measurements would.
  AuxMeasurement other;
  while (d.stack.on_aux_measurement(other)) {
  }
  TimeUs t_nav = 0;
  int handed = 0;
  for (int k = 0; k < 10; ++k) {
    const TimeUs t = 1000000 + k * 16667;
    while (t_nav <= t + 20000) {
      v->on_nav_sample(level_at(t_nav, 1.0f));
      t_nav += 5000;
    }
    v->on_bottom_frame(floor.frame(100, 300 - 2 * k, t, static_cast<std::uint32_t>(k)));
    handed += v->apply(t + 30000, d.stack);
  }
  ASSERT_GT(handed, 5);
  EXPECT_EQ(v->stats().refused, static_cast<std::uint32_t>(handed)) << "every one met the full queue";
}

// The wiring the lockstep firmware uses: CameraPipeline -> OnboardVision -> FlightStack. On the
// ground with no velocity source the stack assumes standing still; once the flow's velocities
// arrive, the stack has a velocity source and stops assuming.
TEST(OnboardVision, CameraPipelineHandsTheFlowToTheFlightStack) {
  testing::StackDriver d;
  d.phys.sonar_range_m = 0.8f;
  auto v = std::make_unique<OnboardVision>(OnboardVisionSources{true, false}, vision::VisionPipeline::Mode::kSynchronous);
  auto cams = std::make_unique<CameraPipeline>(d.stack);
  cams->attach_vision(v.get());
  MovingFloor floor;
  d.run(400);
  EXPECT_FALSE(d.stack.has_velocity_source(d.now));
  int frames = 0;
  for (int i = 0; i < 400; ++i) {
    d.tick();
    cams->on_flight_tick(d.now);
    if (i % 3 == 0) {
      cams->on_bottom_frame(floor.frame(300, 400 - frames, d.now - 2000, static_cast<std::uint32_t>(frames)), d.now);
      ++frames;
    }
    cams->update(d.now);
  }
  EXPECT_EQ(cams->bottom_frames(), static_cast<std::uint32_t>(frames));
  EXPECT_GT(v->stats().velocities, static_cast<std::uint32_t>(frames / 2))
      << "flow valid frames: " << v->pipeline().stats().flow_valid << ", without navigation: "
      << v->pipeline().stats().bottom_no_nav;
  EXPECT_EQ(v->stats().refused, 0u);
  EXPECT_TRUE(d.stack.has_velocity_source(d.now)) << "the flight stack applied the flow's velocities";
}

}  // namespace
}  // namespace sp::app
