// The SLAM on synthetic flights with exact truth: automatic initialisation, tracking through
// 90 deg/s yaw, accuracy, and operation without a navigation prior.
#include <cstdio>
#include <memory>

#include <gtest/gtest.h>

#include "slam_scenario.hpp"

namespace sp::vision {
namespace {

using testing::BodyState;
using testing::Segment;

void print(const char* name, const testing::SlamRunSummary& s) {
  std::printf("%s: frames %d init %.2f s lost %d weak %d kf %d ATE %.4f m (Sim3 %.4f m) path %.2f m rot %.2f deg\n", name,
              s.frames, s.t_init, s.lost_after_init, s.weak, s.keyframes, s.ate_m, s.ate_sim3_m, s.path_m,
              s.max_rot_err_deg);
}

TEST(SlamFlight, InitialisesOnLateralMotionAndTracksThroughFastYaw) {
  const testing::SyntheticWorld world = testing::SyntheticWorld::office();
  const std::vector<Segment> segs = {
      {0.5, 0, 0, 0, 0},          // hold: no parallax, no initialisation
      {2.0, 0, 0.5, 0, 0},        // 1 m to the left
      {2.0, 0, 0, 0, 1.5708},     // 180 deg of yaw at 90 deg/s
      {2.0, 0, 0, 0, -1.5708},    // and back
      {1.5, 0.4, -0.3, 0, 0},     // forward-right
  };
  BodyState start;
  start.x = -1.0;
  start.z = 1.0;
  testing::SlamRunOptions opt;
  const auto run = testing::run_slam(world, segs, start, opt);
  const auto s = testing::summarise(run, opt.cfg);
  print("office yaw", s);
  ASSERT_GE(s.t_init, 0.0) << "never initialised";
  EXPECT_GT(s.t_init, 0.45) << "initialised before any motion";
  EXPECT_LT(s.t_init, 1.5) << "not within 1 s of the first lateral motion";
  EXPECT_EQ(s.lost_after_init, 0);
  EXPECT_LT(s.ate_m, 0.05);
  EXPECT_LT(s.max_rot_err_deg, 2.0);
}

TEST(SlamFlight, VisionOnlyWithoutNavigationUpToScale) {
  const testing::SyntheticWorld world = testing::SyntheticWorld::office();
  const std::vector<Segment> segs = {
      {2.0, 0.1, 0.5, 0, 0},
      {2.0, 0.3, -0.2, 0.05, 0.3},
  };
  BodyState start;
  start.x = -1.0;
  start.z = 1.0;
  testing::SlamRunOptions opt;
  opt.with_nav = false;
  const auto run = testing::run_slam(world, segs, start, opt);
  const auto s = testing::summarise(run, opt.cfg);
  print("office no nav", s);
  ASSERT_GE(s.t_init, 0.0);
  EXPECT_EQ(s.lost_after_init, 0);
  EXPECT_LT(s.ate_sim3_m, 0.01 * std::max(s.path_m, 1.0));
}

TEST(SlamFlight, StaticCameraNeverInitialises) {
  // Noise and a rocking drone are not parallax.
  const testing::SyntheticWorld world = testing::SyntheticWorld::office();
  const std::vector<Segment> segs = {{3.0, 0, 0, 0, 0}};
  BodyState start;
  start.z = 1.0;
  testing::SlamRunOptions opt;
  opt.tilt_amp = 0.03;
  const auto run = testing::run_slam(world, segs, start, opt);
  const auto s = testing::summarise(run, opt.cfg);
  EXPECT_LT(s.t_init, 0.0) << "initialised on a static scene";
}

// Every pose of the run in one map frame: the map epoch never changes after the first one.
bool one_map(const std::vector<testing::SlamRunFrame>& run) {
  std::uint32_t epoch = 0;
  for (const auto& f : run) {
    if (!f.res.pose_valid) continue;
    if (epoch == 0) epoch = f.res.map_epoch;
    if (f.res.map_epoch != epoch) return false;
  }
  return epoch != 0;
}

TEST(SlamFlight, ACoveredLensKeepsTheMapAndRelocalisesWhenItClears) {
  // A second of grey frames while the drone drifts 0.3 m: the prior carries the pose, and the
  // map, still in view afterwards, takes the camera back without a new map.
  const testing::SyntheticWorld world = testing::SyntheticWorld::office();
  const std::vector<Segment> segs = {
      {0.5, 0, 0, 0, 0},
      {2.0, 0, 0.5, 0, 0},      // initialise
      {1.0, 0.3, 0, 0, 0},      // covered
      {1.5, 0, -0.3, 0, 0.3},
  };
  BodyState start;
  start.x = -1.0;
  start.z = 1.0;
  testing::SlamRunOptions opt;
  opt.blank_from = 2.5;
  opt.blank_to = 3.5;
  slam::Slam slam(opt.cfg);
  const auto run = testing::run_slam(world, segs, start, opt, &slam);
  const auto s = testing::summarise(run, opt.cfg);
  print("office covered lens", s);
  ASSERT_GE(s.t_init, 0.0) << "never initialised";
  EXPECT_EQ(slam.stats().map_resets, 0u) << "the map was thrown away";
  EXPECT_GE(slam.stats().relocalisations, 1u) << "never relocalised after the lens cleared";
  EXPECT_TRUE(one_map(run)) << "poses after the loss are in another map";
  // Without a pose: the covered second and at most a third of a second after it.
  EXPECT_LE(s.lost_after_init, 40) << "frames without a pose";
  EXPECT_GE(s.lost_after_init, 25) << "a grey frame cannot give a pose";
  EXPECT_LT(s.ate_m, 0.05);
  const testing::SlamRunFrame& last = run.back();
  EXPECT_TRUE(last.res.pose_valid) << "not tracking at the end: " << slam::to_string(last.res.state);
}

TEST(SlamFlight, TurningBlindToANewViewStartsANewClusterInTheSameMap) {
  // The vo-floor-line case: a 180 deg turn through a view with nothing to track, to a part of
  // the room the map has never seen. The new points are placed by the prior in the old map's
  // frame, so the poses before and after are one trajectory.
  const testing::SyntheticWorld world = testing::SyntheticWorld::office();
  const std::vector<Segment> segs = {
      {0.5, 0, 0, 0, 0},
      {2.0, 0, 0.5, 0, 0},       // initialise
      {2.0, 0, 0, 0, 1.5708},    // 180 deg at 90 deg/s, blind
      {2.5, 0, -0.4, 0, 0},      // sideways: parallax for the new cluster
  };
  BodyState start;
  start.x = -1.0;
  start.z = 1.0;
  testing::SlamRunOptions opt;
  opt.blank_from = 2.6;
  opt.blank_to = 4.5;
  slam::Slam slam(opt.cfg);
  const auto run = testing::run_slam(world, segs, start, opt, &slam);
  const auto s = testing::summarise(run, opt.cfg);
  print("office blind turn", s);
  ASSERT_GE(s.t_init, 0.0) << "never initialised";
  EXPECT_EQ(slam.stats().map_resets, 0u) << "the map was thrown away";
  EXPECT_GE(slam.stats().reinits_in_map, 1u) << "no new cluster in the kept map";
  EXPECT_TRUE(one_map(run)) << "poses after the loss are in another map";
  // Blind 1.9 s (57 frames); the new cluster within a second of seeing again.
  EXPECT_LE(s.lost_after_init, 57 + 30) << "frames without a pose";
  EXPECT_LT(s.ate_m, 0.08) << "the new cluster is not where the old map's frame says";
  EXPECT_TRUE(run.back().res.pose_valid) << "not tracking at the end: " << slam::to_string(run.back().res.state);
}

TEST(SlamFlight, WithoutNavigationALongLossStillStartsANewMap) {
  // No prior to carry the pose: after reinit_after_lost_s the old map goes (a new map epoch).
  const testing::SyntheticWorld world = testing::SyntheticWorld::office();
  const std::vector<Segment> segs = {
      {2.0, 0.1, 0.5, 0, 0},
      {4.0, 0, 0, 0, 0.6},
      {2.5, 0.2, -0.4, 0, 0},
  };
  BodyState start;
  start.x = -1.0;
  start.z = 1.0;
  testing::SlamRunOptions opt;
  opt.with_nav = false;
  opt.blank_from = 2.2;
  opt.blank_to = 6.0;
  slam::Slam slam(opt.cfg);
  const auto run = testing::run_slam(world, segs, start, opt, &slam);
  const auto s = testing::summarise(run, opt.cfg);
  print("office no nav long loss", s);
  ASSERT_GE(s.t_init, 0.0) << "never initialised";
  EXPECT_EQ(slam.stats().reinits_in_map, 0u) << "a cluster in the old map needs a prior";
  EXPECT_GE(slam.stats().map_resets, 1u) << "the lost map was kept without a way to place new points in it";
}

}  // namespace
}  // namespace sp::vision
