// Closed-loop flights on the firmware's own vision (issue 6, section 4): the simulator renders
// the cameras, the firmware runs optical flow on the bottom one and SLAM on the front one, and
// the EKF gets its velocity (and pose) from them instead of from degraded truth. The cameras are
// ray-traced on the host: 2-3 s of wall time per simulated second.
#include "tests/integration/flight_helpers.hpp"

namespace sp::sim {
using namespace testing;

namespace {

RunOptions with_vision(const std::string& scenario, const std::string& vision) {
  RunOptions opt = options_for(scenario);
  opt.cameras = true;
  opt.firmware.vision = vision;
  return opt;
}

void print_run(const char* what, const nlohmann::json& r) {
  std::printf("%s: estimator %s\n  path_rmse_m %.3f path_max_error_m %.3f final %s failsafes %s\n  vision %s\n", what,
              r["estimator"].dump().c_str(), r["path_rmse_m"].get<double>(), r["path_max_error_m"].get<double>(),
              r["final_position"].dump().c_str(), r["failsafes"].dump().c_str(), r["vision"].dump().c_str());
}

}  // namespace

// vo-floor-line: a textured hall, two 7 m lines at up to 1.3 m/s, two 180 deg turns at 90 deg/s.
// On the scenario's seed: with seeds 1-3 the SLAM's map scale grows after its take-off
// initialisation and the EKF, gating its poses, lands the drone at 12.9 s (docs/slam.md).
// Flow gives the velocity, SLAM the position and yaw (through the scale estimator); nothing
// comes from the simulator's truth. (Flow alone, without a pose, drifts by metres in yaw and
// position over this flight: docs/slam.md.)
TEST(OnboardVisionFlight, HallLinesOnTheFirmwaresOwnFlowAndSlamWithNoStandIn) {
  const auto r = fly(with_vision("vo-floor-line.yaml", "flow,slam"));
  print_run("hall on flow+slam", r);
  const auto& v = r["vision"];
  ASSERT_EQ(v["onboard"], "flow,slam");
  EXPECT_FALSE(v["stand_in_velocity"].get<bool>()) << "the firmware measures velocity itself";
  EXPECT_FALSE(v["stand_in_pose"].get<bool>()) << "the firmware measures its pose itself";
  ASSERT_TRUE(v.contains("counts")) << "the in-process firmware reports what its vision measured";
  const auto& c = v["counts"];
  // 45 s of a 60 Hz bottom camera (2,700 frames; ~150 on the ground below the sonar's range).
  EXPECT_GT(c["velocities"].get<int>(), 2000) << c.dump();
  // 1,351 front frames. The turns towards plain walls lose track; the map is kept, a new
  // cluster is placed in it by the prior and the way back relocalises (docs/slam.md): one map
  // epoch for the whole flight, and a pose on most frames (526 when each loss cleared the map).
  EXPECT_GT(c["poses"].get<int>(), 900) << c.dump();
  EXPECT_EQ(c["map_resets"].get<int>(), 1) << "the fusion saw more than one map: " << c.dump();
  EXPECT_EQ(c["refused"].get<int>(), 0) << c.dump();
  EXPECT_GT(c["keyframes_sent"].get<int>(), 0) << "keyframes go to the host's frame stream";
  EXPECT_FALSE(r["crashed"].get<bool>()) << summary(r);
  EXPECT_EQ(r["mission_left"].get<int>(), 0) << summary(r);
  EXPECT_LE(r["estimator"]["velocity_xy_rmse_m_s"].get<double>(), 0.10) << summary(r);
  EXPECT_LE(r["estimator"]["position_rmse_m"].get<double>(), 0.4) << summary(r);
  EXPECT_LT(r["path_max_error_m"].get<double>(), 0.8) << summary(r);
}

// square.yaml over a wood floor in a room of plain walls: SLAM would find nothing to track, so
// this is flow for the velocity and the stand-in for the pose.
TEST(OnboardVisionFlight, SquareOnTheFirmwaresFlowVelocity) {
  RunOptions opt = with_vision("square.yaml", "flow");
  opt.duration_s = 34.0;  // the mission ends landed at ~31 s
  const auto r = fly(opt);
  print_run("square on flow", r);
  const auto& v = r["vision"];
  EXPECT_FALSE(v["stand_in_velocity"].get<bool>());
  EXPECT_TRUE(v["stand_in_pose"].get<bool>());
  EXPECT_GT(v["counts"]["velocities"].get<int>(), 1500) << v.dump();
  EXPECT_EQ(v["counts"]["poses"].get<int>(), 0) << "SLAM is off";
  EXPECT_FALSE(r["crashed"].get<bool>()) << summary(r);
  EXPECT_EQ(r["mission_left"].get<int>(), 0);
  EXPECT_EQ(r["final_mode"], "disarmed") << "the mission ends landed and disarmed";
  EXPECT_LT(r["path_max_error_m"].get<double>(), 0.5) << summary(r);
  EXPECT_LE(r["estimator"]["velocity_xy_rmse_m_s"].get<double>(), 0.10) << summary(r);
}

// The bottom camera dies in a hover whose only horizontal source is the onboard flow: the
// flight stack notices the silence (FS_NAV_LOST_S, 1 s), the estimator failsafe levels the
// drone and lands it. Without this the EKF would dead-reckon on and the position loop would
// fly the drift.
TEST(OnboardVisionFlight, LosingTheOnlyVelocitySourceInFlightLevelsAndLands) {
  RunOptions opt = with_vision("square.yaml", "flow");
  opt.vision.pose = false;  // the flow is the only horizontal source
  opt.duration_s = 30.0;
  Event dead;
  dead.t = 12.0;  // in the air, on the square's first leg
  dead.kind = "sensor_failure";
  dead.target = "bottom_camera";
  opt.scenario.events.push_back(dead);
  const auto r = fly(opt);
  print_run("flow lost in flight", r);
  EXPECT_FALSE(r["vision"]["stand_in_velocity"].get<bool>());
  EXPECT_FALSE(r["vision"]["stand_in_pose"].get<bool>());
  EXPECT_TRUE(has_failsafe(r, "estimator_hold")) << summary(r);
  EXPECT_TRUE(has_failsafe(r, "estimator_land")) << summary(r);
  for (const auto& f : r["failsafes"]) {
    EXPECT_GE(f[0].get<double>(), 12.0) << "no failsafe before the camera died: " << f.dump();
    // Hold once the last flow is FS_NAV_LOST_S old, land FS_EST_LAND_S (5 s) after that.
    if (f[1] == "estimator_hold") {
      EXPECT_LE(f[0].get<double>(), 13.5) << f.dump();
    }
    if (f[1] == "estimator_land") {
      EXPECT_LE(f[0].get<double>(), 18.5) << f.dump();
    }
  }
  EXPECT_FALSE(r["crashed"].get<bool>()) << summary(r);
  EXPECT_TRUE(r["landed"].get<bool>()) << summary(r);
}

TEST(OnboardVisionFlight, OnboardVisionWithoutCamerasIsRefusedByName) {
  RunOptions opt = options_for("hover.yaml");
  opt.firmware.vision = "flow";
  const RunResult res = run_simulation(opt);
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.error.find("needs the cameras"), std::string::npos) << res.error;
  opt.cameras = true;
  opt.firmware.vision = "optical";
  const RunResult bad = run_simulation(opt);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("'optical'"), std::string::npos) << bad.error;
}

}  // namespace sp::sim
