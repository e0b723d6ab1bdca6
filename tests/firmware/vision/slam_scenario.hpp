#pragma once
// Synthetic front-camera flights for the SLAM tests: a body trajectory made of segments (hold,
// translate, yaw at a rate), rendered in a SyntheticWorld, with the exact navigation samples.
#include <cstdint>
#include <vector>

#include "firmware/vision/slam/slam.hpp"
#include "synthetic_world.hpp"

namespace sp::vision::testing {

struct Segment {
  double duration = 1.0;              // [s]
  double vx = 0, vy = 0, vz = 0;      // world velocity [m/s]
  double yaw_rate = 0;                // [rad/s]
};

struct BodyState {
  double t = 0, x = 0, y = 0, z = 1, yaw = 0, pitch = 0, roll = 0;
  double vx = 0, vy = 0, vz = 0, yaw_rate = 0;
};

// The body state at time t along the segments (starting at `start`); small tilt oscillations
// like a hovering drone's are added (amplitude tilt_amp).
BodyState body_at(const std::vector<Segment>& segs, const BodyState& start, double t, double tilt_amp);
double total_duration(const std::vector<Segment>& segs);

struct SlamRunFrame {
  double t = 0;
  BodyState truth;
  slam::SlamFrameResult res;
};

struct SlamRunOptions {
  double fps = 30.0;
  double tilt_amp = 0.02;
  bool with_nav = true;
  // Frames in [blank_from, blank_to) are a uniform grey (a covered lens, a plain wall).
  double blank_from = -1.0, blank_to = -1.0;
  slam::SlamConfig cfg;
  slam::Slam::Mode mode = slam::Slam::Mode::kSynchronous;
  // Called after each frame with the SLAM (e.g. to inspect the map); may be empty.
  void (*after_frame)(slam::Slam&, const SlamRunFrame&, void*) = nullptr;
  void* user = nullptr;
};

std::vector<SlamRunFrame> run_slam(const SyntheticWorld& world, const std::vector<Segment>& segs,
                                   const BodyState& start, const SlamRunOptions& opt, slam::Slam* slam_out = nullptr);

// Summary figures of a run against the truth (camera centres).
struct SlamRunSummary {
  int frames = 0;
  int lost_after_init = 0;   // frames without a pose after the first initialisation (lost or re-initialising)
  int weak = 0;
  double t_init = -1.0;      // time of the first initialisation
  double ate_m = 0.0;        // RMS camera-centre error in the map frame (metric with nav)
  double ate_sim3_m = 0.0;   // after a Sim(3) alignment
  double path_m = 0.0;       // camera path length over the tracked frames
  double max_rot_err_deg = 0.0;
  int keyframes = 0;
};
SlamRunSummary summarise(const std::vector<SlamRunFrame>& run, const slam::SlamConfig& cfg);

// Umeyama Sim(3) alignment of b onto a (n points, 3 doubles each): a ~ s R b + t. Returns the
// RMS residual.
double align_sim3(const double* a, const double* b, int n, double* s, double R[9], double t[3], bool with_scale);

}  // namespace sp::vision::testing
