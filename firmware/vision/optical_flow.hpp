#pragma once
// Metric body velocity from the bottom camera (320x240): KLT flow of ground features, de-rotated
// by the attitude at both capture times and scaled by the camera's height above the ground.
//
// Geometry, per tracked feature: its rays at the two frames, r0 and r1, are turned into the world
// with the attitude at each capture time (R_world_cam = R_world_body R_body_cam, the gyro-driven
// attitude, so rotation between frames is removed exactly, not by a small-angle flow
// correction), and intersected with the horizontal ground plane z = g: G = c + r (g - c_z) / r_z.
// The ground point is the same, so the camera moved by
//   c1 - c0 = (G - c1) - (G - c0)   from the two rays, and the body by that minus the lever arm's
//   change (R_wb1 - R_wb0) p_body_cam.
// g is the EKF's ground height of the newer sample, used for both frames, and c_z the EKF's
// camera height: over stairs the sonar moves g by one step when the drone passes an edge, and the
// flow sees one consistent plane across the pair instead of a jump.
//
// Treads at other heights than the one under the drone give features whose apparent velocity is
// off by (their depth / the sonar's depth); the estimate therefore uses the features whose ground
// point lies near the camera's nadir (within centre_radius x height), the area the sonar sees,
// when there are enough of them, and a robust median-then-mean of those. Output: heading-frame
// horizontal velocity (x forward, y left), a 1-sigma noise and the time it stands for, which is
// what PositionEkf::observe_body_velocity takes.
//
// Storage is in the object (~0.9 MB: two 320x240 pyramids and a FAST detector): create once at
// start-up, never on a thread stack. No heap, no exceptions.
#include <cstdint>

#include "firmware/common/math.hpp"
#include "firmware/common/time.hpp"
#include "firmware/vision/camera_model.hpp"
#include "firmware/vision/fast.hpp"
#include "firmware/vision/klt.hpp"
#include "firmware/vision/nav_history.hpp"
#include "firmware/vision/pyramid.hpp"

namespace sp::vision {

struct FlowConfig {
  CameraIntrinsics camera = bottom_camera_default();
  Mat3f R_body_cam = R_body_bottom();
  Vec3f p_body_cam = p_body_bottom();
  int max_features = 64;    // tracks kept (cost is ~5 k ARM instructions per track)
  int redetect_below = 40;  // detect new corners when fewer tracks survive a frame
  // FAST on the 320x240 image: a low threshold because floors are weakly textured; 32 px cells
  // (10 x 8 grid) with two corners each spread the tracks over the image; margin = KLT reach.
  int fast_threshold = 12;
  // Over a floor with little texture (large plain tiles, painted concrete) that threshold finds
  // too few corners; each detection that ends below redetect_below tracks lowers the threshold
  // by 2 down to this floor, and each that finds plenty raises it back by 1.
  int min_fast_threshold = 4;
  int cell_size = 32;
  int per_cell = 2;
  int margin = 12;
  int klt_levels = 3;        // 3 levels follow ~30 px of unpredicted motion
  float min_height_m = 0.12f;  // camera height outside [min, max]: no measurement
  float max_height_m = 6.0f;   // the sonar's range
  float max_dt_s = 0.1f;       // frames further apart restart the tracks (no measurement)
  // Ground points within this fraction of the height from the nadir are "central" (the surface
  // the sonar sees); 0.35 at 1 m is a 0.7 m wide disc, about 2.5 treads of 0.28 m.
  float centre_radius = 0.35f;
  int min_centre = 8;          // fewer central tracks: all tracks are used
  int min_inliers = 6;         // fewer consistent tracks: no measurement
  float inlier_gate_m_s = 0.08f;  // residual gate floor; the gate is max(floor, 3 robust sigmas)
  float sigma_floor_m_s = 0.03f;  // never claim better than this (KLT bias, timing)
  // Rays flatter than this below the horizon (z component in the world) do not meet the ground
  // usefully.
  float min_ray_down = 0.2f;
};

enum class FlowStatus : std::uint8_t {
  kOk,
  kFirstFrame,   // nothing to compare with yet (or after a gap / bad input)
  kNoNav,        // attitude/height not available for one of the frames
  kBadHeight,    // camera height outside [min_height_m, max_height_m]
  kTooFewTracks, // fewer than min_inliers consistent tracks
  kBadImage,     // not the configured size, or invalid
};
const char* to_string(FlowStatus s);

struct FlowVelocity {
  FlowStatus status = FlowStatus::kFirstFrame;
  bool valid() const { return status == FlowStatus::kOk; }
  TimeUs t_us = 0;                   // the instant the velocity stands for (between the frames)
  Vec2f v_heading = Vec2f::Zero();   // [m/s] x forward, y left, levelled body axes
  float sigma_m_s = 0.0f;            // 1 sigma per axis
  float height_m = 0.0f;             // camera height above the ground used
  int tracked = 0;                   // KLT successes this frame
  int used = 0;                      // tracks the estimate was taken from (central or all)
  int inliers = 0;
  bool centre_only = false;          // true when only central tracks were used
};

class OpticalFlow {
 public:
  static constexpr int kMaxTracks = 128;
  static constexpr int kWidth = 320;
  static constexpr int kHeight = 240;

  explicit OpticalFlow(const FlowConfig& cfg = FlowConfig{});
  OpticalFlow(const OpticalFlow&) = delete;
  OpticalFlow& operator=(const OpticalFlow&) = delete;

  // One bottom frame. `t_image` is the instant the image stands for (mid-exposure); `nav` the
  // motion state at that instant (NavHistory::at). The UYVY form converts straight into the
  // pyramid; the gray form copies.
  FlowVelocity process_uyvy(const std::uint8_t* uyvy, int stride_bytes, int width, int height, TimeUs t_image,
                            const NavSample& nav);
  FlowVelocity process_gray(ImageView gray, TimeUs t_image, const NavSample& nav);
  // Forgets the previous frame (e.g. after a camera restart).
  void reset() { have_prev_ = false; n_tracks_ = 0; threshold_ = cfg_.fast_threshold; }

  const FlowConfig& config() const { return cfg_; }
  int track_count() const { return n_tracks_; }
  int fast_threshold() const { return threshold_; }
  const Vec2f* tracks() const { return pts_; }

 private:
  FlowVelocity run(TimeUs t_image, const NavSample& nav);
  void detect(const PyramidLevels& pyr);

  FlowConfig cfg_;
  PyramidBuffer<kWidth, kHeight> pyr_a_, pyr_b_;
  PyramidLevels* cur_ = &pyr_a_;
  PyramidLevels* prev_ = &pyr_b_;
  FastDetector fast_;
  Vec2f pts_[kMaxTracks];
  Vec2f next_[kMaxTracks];
  KltStatus status_[kMaxTracks];
  Vec2f vel_[kMaxTracks];
  bool centre_[kMaxTracks];
  float scratch_[kMaxTracks];
  int n_tracks_ = 0;
  int threshold_ = 12;  // FAST threshold in use (adapted, see FlowConfig::min_fast_threshold)
  bool have_prev_ = false;
  TimeUs t_prev_ = 0;
  NavSample nav_prev_;
};

}  // namespace sp::vision
