#pragma once
// Monocular feature SLAM for the front camera (docs/slam.md).
//
//   frame -> pyramid -> KLT of every track (guesses from the motion prior) -> pose (motion-only
//   BA against the tracks' map points, gyro/EKF prior) -> quality -> keyframe? -> job to the
//   mapper: insert keyframe, triangulate candidates, local BA, cull.
//
// Tracking state machine:
//   kNotStarted -> kInitialising (reference frame + tracks, waits for parallax) -> kTracking
//   kTracking <-> kWeak (few inliers, pose held by the prior) -> kLost (relocalisation by BRIEF
//   matching against the map, guided by the prior pose, then global) -> kTracking.
//   With navigation, after `reinit_in_map_after_lost_s` a new cluster is initialised inside the
//   kept map at the pose the prior carried, while relocalisation goes on (kInitialising; the map
//   epoch does not change). Without navigation, after `reinit_after_lost_s` the map is cleared
//   and initialisation starts again.
//
// Map frame: with a NavSample at initialisation it is the EKF's world frame (gravity up, the
// EKF's yaw and position at the first keyframe) in metres as far as the EKF's displacement
// between the two initial frames is right; the fusion (vision_pipeline.hpp) refines the scale.
// Without navigation (datasets) the first camera is placed level at the origin and the first
// baseline is one unit.
//
// Threads: process_frame() is the tracker (camera thread). Mapping jobs run either inline at the
// end of process_frame (Mode::kSynchronous: deterministic, the lockstep simulator and the host
// tools) or on a worker thread (Mode::kThreaded: the drone). Results of a job are picked up at
// the next frame. All storage is inside the object (see memory_bytes()): create it once at
// start-up with make_unique or in static storage. No heap per frame, no exceptions.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

#include "firmware/common/math.hpp"
#include "firmware/common/time.hpp"
#include "firmware/vision/brief.hpp"
#include "firmware/vision/camera_model.hpp"
#include "firmware/vision/fast.hpp"
#include "firmware/vision/klt.hpp"
#include "firmware/vision/nav_history.hpp"
#include "firmware/vision/pyramid.hpp"
#include "firmware/vision/slam/geometry.hpp"
#include "firmware/vision/slam/local_ba.hpp"
#include "firmware/vision/slam/map.hpp"
#include "firmware/vision/slam/pose_optimizer.hpp"
#include "firmware/vision/slam/se3.hpp"

namespace sp::vision::slam {

struct SlamConfig {
  CameraIntrinsics camera = front_camera_thesis();
  Mat3f R_body_cam = R_body_front();  // mount (front camera, level, 0.2 m ahead)
  Vec3f p_body_cam = p_body_front();

  // --- Tracking ---
  int max_tracks = 300;          // KLT tracks per frame (map points + candidates); ~5-7 k ARM instructions each
  int klt_levels = 4;            // pyramid levels for the KLT (4: ~60 px of unpredicted motion)
  float sigma_px = 1.0f;         // feature position noise (pose and BA weights)
  float huber_px = 2.0f;
  float outlier_px = 3.0f;       // reprojection error beyond which a track is dropped
  int good_inliers = 40;         // >= this many inliers: kTracking
  int weak_inliers = 10;         // >= this (or >= weak_inliers_prior with a motion prior): kWeak
  int weak_inliers_prior = 6;
  // Motion prior from the navigation samples (1 sigma over one frame interval).
  float prior_rot_sigma_rad = 0.005f;    // gyro-integrated relative rotation (~0.3 deg)
  float prior_pos_sigma_m = 0.05f;       // EKF relative displacement
  float prior_weak_pos_sigma_m = 0.02f;  // used when the tracking is weak (the EKF dominates)

  // --- New features (at keyframes) ---
  int fast_threshold = 20;       // initial FAST threshold; adapted to keep fast_target corners
  int fast_target = 600;         // corners wanted after NMS per frame (before bucketing)
  int cell_size = 40;            // bucketing cell [px] (16 x 9 cells at 640 x 360)
  int per_cell = 3;
  int margin = 16;               // detection margin = BRIEF radius + 1

  // --- Keyframes ---
  float kf_tracked_ratio = 0.65f;      // fewer map-point inliers than this x those at the last keyframe
  int kf_min_inliers = 120;            // ... or fewer than this many
  float kf_max_rotation_rad = 0.2f;    // ... or rotated more than this since the last keyframe (11.5 deg)
  float kf_translation_ratio = 0.08f;  // ... or moved more than this x the last keyframe's median depth
  float kf_max_interval_s = 1.5f;      // ... or this long (only if it moved at all)
  int kf_min_frames = 2;               // frames between keyframes at least

  // --- Mapping ---
  float min_parallax_rad = 0.0175f;    // triangulate a candidate at >= 1 deg of parallax
  float max_point_depth_ratio = 30.0f; // points beyond this x the median depth are dropped
  BaParams ba;                         // local BA (window, iterations); focal set from the camera
  int max_keyframes = kMaxKeyframes;   // culling keeps the map at most this big

  // --- Initialisation ---
  int init_min_tracks = 80;            // fewer tracks alive from the reference: new reference
  float init_parallax_rad = 0.03f;     // median (rotation-compensated) parallax needed (1.7 deg)
  int init_min_points = 50;            // triangulated points with parallax needed
  float init_max_age_s = 3.0f;         // reference older than this: new reference
  float init_min_baseline_m = 0.03f;   // EKF baseline below this: no metric scale from it

  // --- Relocalisation ---
  float reloc_radius_px = 48.0f;       // guided search radius around the prior's projection
  int reloc_max_hamming = 64;          // of 256 bits
  float reloc_ratio = 0.85f;           // best < ratio x second best
  int reloc_min_inliers = 25;
  int reloc_min_inliers_nav = 15;      // with navigation: its rotation fixes 3 of the 6 DoF
  int reloc_ransac_iterations = 100;
  float reinit_after_lost_s = 3.0f;    // no navigation, no relocalisation for this long: new map
  // With navigation the map is kept: after this long lost a new cluster of keyframes and points
  // is initialised inside it, placed at the pose the motion prior carried through the loss, in
  // the map's units. Relocalisation against the old map goes on while it waits for parallax, and
  // after, so that coming back to a mapped place joins the two.
  bool reinit_in_map = true;
  float reinit_in_map_after_lost_s = 0.3f;
  // An in-map initialisation has the rotation from the gyro (a 2-DoF translation RANSAC) and a
  // map around it, so it takes fewer tracks and points than a first one. (The same thresholds
  // for the first initialisation made worse maps: the hall flight's EKF went from 0.22 m to
  // 1.07 m position RMSE.)
  int reinit_min_tracks = 40;
  int reinit_min_points = 30;
  int reinit_reloc_every_frames = 3;   // relocalisation attempts while re-initialising
  int reloc_every_frames = 1;          // relocalisation attempts every this many lost frames
};

enum class TrackingState : std::uint8_t { kNotStarted, kInitialising, kTracking, kWeak, kLost };
const char* to_string(TrackingState s);

struct SlamFrameResult {
  TimeUs t_us = 0;                 // the instant the image stands for
  TrackingState state = TrackingState::kNotStarted;
  bool pose_valid = false;         // kTracking or kWeak
  SE3f T_map_cam;                  // camera pose in the map frame
  Eigen::Matrix<float, 6, 6> covariance = Eigen::Matrix<float, 6, 6>::Identity();  // [dp_map, dtheta_map]
  int tracks = 0;                  // tracks alive after KLT
  int map_tracks = 0;              // of which with a map point
  int inliers = 0;                 // pose inliers
  float rms_px = 0.0f;
  float quality = 0.0f;            // 0 (lost) .. 1 (good): inliers / good_inliers, capped
  bool keyframe = false;           // a keyframe was made from this frame
  std::uint32_t keyframe_id = kNoId;
  bool initialised_now = false;    // the map was created at this frame
  bool relocalised_now = false;
  std::uint32_t map_epoch = 0;     // changes when the map is cleared (re-initialisation)
};

// A keyframe for the host (link frame stream): level-0 image of the frame, pose, features.
struct KeyframeFeature {
  std::uint32_t id = 0;      // map point id, or 0x80000000 | track id for features without depth
  float u = 0.0f, v = 0.0f;  // pixel in the (distorted) image
  float depth = NAN;         // camera z [map units]; NaN when unknown
  float depth_sigma = NAN;
  float score = 0.0f;        // FAST score
};
struct KeyframeOut {
  bool valid = false;
  std::uint32_t id = kNoId;
  TimeUs t_us = 0;
  ImageView image;           // valid until the next process_frame()
  SE3f T_map_cam;
  Eigen::Matrix<float, 6, 6> covariance = Eigen::Matrix<float, 6, 6>::Identity();
  int n_features = 0;
  static constexpr int kMaxFeatures = 400;
  KeyframeFeature features[kMaxFeatures];
};

struct SlamStats {
  std::uint32_t frames = 0;
  std::uint32_t keyframes = 0;
  std::uint32_t initialisations = 0;
  std::uint32_t init_attempts = 0;
  std::uint32_t reference_resets = 0;
  std::uint32_t lost_frames = 0;
  std::uint32_t weak_frames = 0;
  std::uint32_t relocalisations = 0;
  std::uint32_t map_resets = 0;
  std::uint32_t reinits_in_map = 0;     // new clusters started in the kept map (with navigation)
  std::uint32_t jobs_skipped_busy = 0;  // keyframes not made because the mapper was busy
  BaStats last_ba;
};

class Slam {
 public:
  enum class Mode : std::uint8_t { kSynchronous, kThreaded };
  static constexpr int kMaxTracks = 400;

  explicit Slam(const SlamConfig& cfg = SlamConfig{}, Mode mode = Mode::kSynchronous);
  ~Slam();
  Slam(const Slam&) = delete;
  Slam& operator=(const Slam&) = delete;

  // One front frame. `t_image`: the instant it stands for; `nav`: the motion state then (null
  // for datasets without one). UYVY: 640x360, or 1280x720 (box-downscaled to 640x360 first).
  SlamFrameResult process_uyvy(const std::uint8_t* uyvy, int stride_bytes, int width, int height, TimeUs t_image,
                               const NavSample* nav);
  SlamFrameResult process_gray(ImageView gray, TimeUs t_image, const NavSample* nav);

  // The metric scale the caller believes (map units per metre), for the motion prior's
  // translation from the EKF. 1 after a metric initialisation.
  void set_map_units_per_metre(float s) {
    if (s > 0.0f && std::isfinite(s)) units_per_metre_ = s;
  }
  float map_units_per_metre() const { return units_per_metre_; }
  // Clears the map and starts initialisation again.
  void reset();

  // The keyframe made at the last frame (valid == false otherwise).
  const KeyframeOut& last_keyframe() const { return kf_out_; }
  const SlamStats& stats() const { return stats_; }
  const SlamConfig& config() const { return cfg_; }
  TrackingState state() const { return state_; }
  // Thread-safe copy of the map's size.
  void map_size(int* keyframes, int* points);
  // Blocks until the mapping worker is idle (threaded mode; immediate otherwise).
  void wait_for_mapping();
  // Bytes of this object (the whole SLAM: map, pyramids, detector, BA workspace, jobs).
  static std::size_t memory_bytes();
  // For tests: the map (read it only when the mapper is idle).
  const Map& map() const { return map_; }

 private:
  struct Track {
    std::uint32_t uid = 0;
    Vec2f px = Vec2f::Zero();     // current pixel
    Vec2f xn = Vec2f::Zero();     // current normalised undistorted
    Vec2f guess = Vec2f::Zero();
    bool has_point = false;       // p_w known (a map point, or pending creation)
    Vec3f p_w = Vec3f::Zero();    // cached map point position
    std::int32_t slot = -1;       // map slot; -1 while pending
    std::uint32_t pid = kNoId;
    // Candidate (no point yet): where it was first seen.
    std::uint32_t anchor_kf = kNoId;
    Vec2f anchor_xn = Vec2f::Zero();
    SE3f anchor_T_cw;
    float anchor_depth = 1.0f;
    Descriptor desc;
    std::uint8_t score = 0;
    bool inlier = false;
    bool submitted = false;       // sent to the mapper for triangulation, waiting for the result
  };
  struct JobObs {
    std::int32_t slot;
    std::uint32_t pid;
    Vec2f xn;
  };
  struct JobCandidate {
    std::uint32_t uid;
    std::uint32_t anchor_kf;
    Vec2f anchor_xn;
    Vec2f xn;
    Descriptor desc;
  };
  struct JobInitPoint {
    std::uint32_t uid;
    Vec3f p_w;
    Vec2f xn0, xn1;
    Descriptor desc;
  };
  struct Job {
    enum Kind : std::uint8_t { kNone, kInsert, kInit, kReset } kind = kNone;
    bool keep_map = false;   // kInit: add the two keyframes and points to the map, do not clear it
    std::uint32_t epoch = 0;
    std::uint32_t kf_id = kNoId;
    TimeUs t_us = 0;
    SE3f T_cw;
    int n_obs = 0;
    JobObs obs[kMaxObsPerKeyframe];
    int n_cand = 0;
    JobCandidate cand[kMaxTracks];
    // kInit: the reference keyframe (kf0) and the points.
    std::uint32_t kf0_id = kNoId;
    TimeUs t0_us = 0;
    SE3f T0_cw;
    int n_init = 0;
    JobInitPoint init[kMaxTracks];
  };
  struct JobResult {
    bool ready = false;
    std::uint32_t epoch = 0;
    std::uint32_t kf_id = kNoId;
    int n = 0;
    struct Created {
      std::uint32_t uid;
      std::int32_t slot;
      std::uint32_t pid;
      Vec3f p_w;
    } created[kMaxTracks];
    int n_rejected = 0;
    std::uint32_t rejected[kMaxTracks];  // candidates the mapper could not triangulate yet
    std::uint8_t rejected_drop[kMaxTracks];  // ... and never will (anchor keyframe culled)
    float median_depth = 1.0f;
    BaStats ba;
  };

  SlamFrameResult run(TimeUs t_image, const NavSample* nav);
  void start_initialisation(TimeUs t, const NavSample* nav, const ImageView& smoothed_or_null);
  bool try_initialise(TimeUs t, const NavSample* nav, SlamFrameResult& out);
  void track_frame(TimeUs t, const NavSample* nav, const SE3f& T_pred, SlamFrameResult& out);
  bool relocalise(TimeUs t, const NavSample* nav, SlamFrameResult& out);
  bool try_relocalise(TimeUs t, bool with_nav, SlamFrameResult& out);
  void make_keyframe(TimeUs t, SlamFrameResult& out);
  int detect_new(bool quota_from_tracks);
  void index_corners();
  void describe_corners(int n);
  void predict(TimeUs t, const NavSample* nav, SE3f* T_pred, Mat3f* R_c1c0, bool* have_prior);
  void klt_all(const Mat3f& R_c1c0, const SE3f& T_pred);
  void apply_results();
  void submit(Job::Kind kind);
  void mapping_step(Job& job);
  void make_room_for_keyframes(int n);
  void worker();
  void compact_tracks();
  void adapt_threshold(int nms_count);
  SE3f level_pose() const;
  SE3f camera_pose_from_nav(const NavSample& nav) const;  // T_cw in the world frame
  void fill_keyframe_out(TimeUs t);

  SlamConfig cfg_;
  Mode mode_;
  float focal_ = 560.0f;
  float units_per_metre_ = 1.0f;

  // Images.
  Pyramid pyr_a_, pyr_b_;
  PyramidLevels* cur_ = &pyr_a_;
  PyramidLevels* prev_ = &pyr_b_;
  Image half_;      // 1280x720 UYVY downscaled (level 0 is built from it)
  Image smooth_;    // gaussian5 of level 0 (BRIEF)
  bool smooth_valid_ = false;
  FastDetector fast_;
  BriefExtractor brief_;
  int fast_threshold_ = 20;
  static constexpr int kMaxCorners = 2048;
  Corner corners_[kMaxCorners];
  Descriptor corner_desc_[kMaxCorners];
  bool corner_ok_[kMaxCorners];
  bool corner_used_[kMaxCorners];
  std::int16_t cell_first_[FastDetector::kMaxCells + 1];
  int n_corners_ = 0;

  // Tracks.
  Track tracks_[kMaxTracks];
  int n_tracks_ = 0;
  std::uint32_t next_uid_ = 1;
  Vec2f klt_prev_[kMaxTracks], klt_next_[kMaxTracks];
  KltStatus klt_status_[kMaxTracks];
  PoseObservation pose_obs_[kMaxTracks];
  std::uint8_t pose_inlier_[kMaxTracks];
  int pose_track_[kMaxTracks];
  // Scratch of the initialisation, re-finding and relocalisation (tracker thread only).
  Vec2f x1_[kMaxTracks], x2_[kMaxTracks];
  std::uint8_t inl_[kMaxTracks], inl_h_[kMaxTracks], good_[kMaxTracks];
  Vec3f X_[kMaxTracks];
  float scratch_[kMaxTracks];
  std::uint8_t tracked_mark_[kMaxPoints];
  struct RelocCandidate {
    int corner;
    int slot;
    std::uint32_t pid;
    Vec3f p_w;
  };
  RelocCandidate reloc_[kMaxCorners];
  Vec2f reloc_xn_[kMaxCorners];
  int reloc_best_[kMaxCorners], reloc_d1_[kMaxCorners], reloc_d2_[kMaxCorners];

  // State.
  TrackingState state_ = TrackingState::kNotStarted;
  bool have_prev_frame_ = false;
  TimeUs t_prev_ = 0;
  NavSample nav_prev_;
  bool nav_prev_valid_ = false;
  SE3f T_cw_;            // current pose (map -> camera)
  SE3f T_cw_prev_;       // previous frame's
  bool have_velocity_ = false;
  SE3f T_delta_;         // last frame-to-frame motion (T_cw_k T_cw_{k-1}^-1), for the constant-velocity prior
  Eigen::Matrix<float, 6, 6> cov_ = Eigen::Matrix<float, 6, 6>::Identity();
  // Initialisation reference.
  TimeUs t_ref_ = 0;
  NavSample nav_ref_;
  bool nav_ref_valid_ = false;
  SE3f T_ref_world_cw_;  // the reference camera's pose in the world (from nav, or level)
  Mat3f R_ref_cur_ = Mat3f::Identity();  // accumulated rotation ref -> current (no nav: unknown)
  // Keyframe bookkeeping (tracker side).
  std::uint32_t next_kf_id_ = 0;
  std::uint32_t last_kf_id_ = kNoId;
  SE3f last_kf_T_cw_;
  TimeUs last_kf_t_ = 0;
  int last_kf_inliers_ = 0;
  int frames_since_kf_ = 0;
  float median_depth_ = 1.0f;
  TimeUs lost_since_ = 0;
  int lost_frames_ = 0;
  SE3f T_cw_lost_;       // pose when tracking was lost (the prior integrates from it)
  std::uint32_t epoch_ = 0;  // map epoch the tracks refer to
  bool in_map_init_ = false; // the initialisation under way adds to the kept map (see reinit_in_map)
  Rng rng_;

  // Outputs.
  KeyframeOut kf_out_;
  SlamStats stats_;

  // Mapping.
  Map map_;
  LocalBundleAdjuster ba_;
  Job job_;              // filled by the tracker
  Job job_work_;         // being processed
  JobResult result_;     // written by the mapper
  std::mutex job_mutex_;
  std::condition_variable job_cv_;
  bool job_pending_ = false;
  bool job_busy_ = false;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace sp::vision::slam
