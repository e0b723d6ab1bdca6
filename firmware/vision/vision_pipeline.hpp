#pragma once
// The onboard vision as the flight stack sees it: camera frames in, EKF measurements out.
//
//   flight loop (200 Hz)       on_ekf_state(EkfState)   -> navigation history of each camera
//   bottom camera (60 Hz)      on_bottom_frame(frame)   -> OpticalFlow -> body velocity
//   front camera (30 Hz)       on_front_frame(frame)    -> Slam -> pose in the map
//                                                          -> monocular scale (ScaleEstimator,
//                                                             pairs against the integrated flow
//                                                             and the EKF height)
//                                                          -> body pose in the world (camera ->
//                                                             body: the 0.2 m lever arm)
//   flight loop                poll(now, out[])         -> measurements with capture times:
//                                                          apply_to_ekf(ekf, m) calls
//                                                          observe_body_velocity /
//                                                          observe_visual_pose at capture time
//   link                       keyframe_desc(&desc)     -> the newest keyframe for the host's
//                                                          frame stream (image, pose, features)
//
// Modes:
//   kSynchronous: everything runs on the caller's thread, in call order (the lockstep simulator,
//     the host tools, tests). A measurement is held back until poll(now) with
//     now >= capture + the modelled latency (front_latency_s / bottom_latency_s), so the EKF
//     sees it as late as the drone would. Deterministic.
//   kThreaded: on_front_frame / on_bottom_frame are called from one camera thread each, the SLAM
//     maps on its own worker; navigation samples and measurements cross threads through
//     lock-free SPSC queues; poll() returns what has been computed.
//
// Time: a frame's t_capture_us is the start of its exposure (HAL); the image stands for
// t_capture + image_delay_s (mid-exposure), which is the time used for the navigation sample
// and stamped on the measurements.
//
// All storage is inside the object (memory_bytes()): create it once at start-up (make_unique or
// static storage). No heap after construction, no exceptions.
#include <atomic>
#include <cstdint>

#include "firmware/common/math.hpp"
#include "firmware/common/ring_buffer.hpp"
#include "firmware/common/spsc_queue.hpp"
#include "firmware/common/time.hpp"
#include "firmware/estimation/position_ekf.hpp"
#include "firmware/estimation/scale_estimator.hpp"
#include "firmware/hal/hal.hpp"
#include "firmware/link/frame_stream.hpp"
#include "firmware/vision/nav_history.hpp"
#include "firmware/vision/optical_flow.hpp"
#include "firmware/vision/slam/slam.hpp"

namespace sp::vision {

struct PipelineConfig {
  FlowConfig flow;
  slam::SlamConfig slam;
  bool enable_flow = true;
  bool enable_slam = true;
  // Capture (start of exposure) -> the instant the image stands for: half the 8 ms exposure the
  // simulator assumes (host/sim/render: rolling shutter off). A rolling-shutter camera reading
  // out in 30 ms would add 15 ms.
  float image_delay_s = 0.004f;
  // kSynchronous: capture -> measurement available (readout + processing on the drone).
  float front_latency_s = 0.050f;
  float bottom_latency_s = 0.025f;
  // Visual pose noise for the EKF (1 sigma) with good tracking; weak tracking multiplies by
  // weak_noise_factor. Smaller than tum_ardrone's 0.2 m / 0.08 m / 3 deg (REFERENCE.md), whose
  // PTAM ran on 640x360 JPEGs off board; ours sees raw frames.
  float pose_sigma_xy = 0.04f;   // [m]
  float pose_sigma_z = 0.04f;    // [m]
  float pose_sigma_yaw = 0.02f;  // [rad]
  float weak_noise_factor = 3.0f;
  // Scale: pairs of visual vs metric displacement (thesis eq. 4.8) and the ML estimator
  // (eq. 4.7). The scale is applied once it has this many inlier pairs and this accuracy.
  estimation::ScalePairConfig pairs;
  estimation::ScaleConfig scale;
  int scale_min_pairs = 4;
  float scale_min_accuracy = 0.3f;
  bool use_scale_estimator = true;
};

struct VisionMeasurement {
  enum Kind : std::uint8_t { kBodyVelocity, kVisualPose } kind = kBodyVelocity;
  TimeUs t_capture_us = 0;   // the instant it describes: give this to the EKF
  TimeUs t_release_us = 0;   // earliest time to apply (kSynchronous; = computed time otherwise)
  // kBodyVelocity
  Vec2f v_heading = Vec2f::Zero();  // [m/s] x forward, y left
  float sigma_m_s = 0.0f;
  // kVisualPose: body position in the world [m] and yaw [rad], with noise
  Vec3f p_world = Vec3f::Zero();
  float yaw = 0.0f;
  estimation::VisualNoise noise;
  float quality = 0.0f;     // 0..1
};

// Applies one measurement to the EKF at its capture time.
estimation::ObserveResult apply_to_ekf(estimation::PositionEkf& ekf, const VisionMeasurement& m);

struct PipelineStats {
  std::uint32_t front_frames = 0, bottom_frames = 0;
  std::uint32_t front_no_nav = 0, bottom_no_nav = 0;  // frames without a navigation sample
  std::uint32_t flow_valid = 0;
  std::uint32_t flow_status[6] = {};  // bottom frames per FlowStatus (why flow gave nothing)
  std::uint32_t poses = 0;
  std::uint32_t dropped_front = 0;     // front measurement queue full (threaded)
  std::uint32_t dropped_bottom = 0;    // bottom measurement queue full (threaded)
  std::uint32_t dropped_waiting = 0;   // more than 64 measurements not yet polled
  std::uint32_t keyframes = 0;
  std::uint32_t keyframes_dropped = 0;     // the host's slot was still unread
  std::uint32_t scale_updates = 0;
  std::uint32_t map_resets = 0;
};

class VisionPipeline {
 public:
  enum class Mode : std::uint8_t { kSynchronous, kThreaded };

  explicit VisionPipeline(const PipelineConfig& cfg = PipelineConfig{}, Mode mode = Mode::kSynchronous);
  VisionPipeline(const VisionPipeline&) = delete;
  VisionPipeline& operator=(const VisionPipeline&) = delete;

  // Flight loop: the EKF after each tick (attitude, position, velocity, height above ground).
  void on_ekf_state(const estimation::EkfState& s);
  // Or the navigation sample directly (tools that have no EKF).
  void on_nav_sample(const NavSample& s);

  // Camera threads. Frames of the wrong size are counted and ignored.
  void on_front_frame(const hal::CameraFrame& f);
  void on_bottom_frame(const hal::CameraFrame& f);
  // Gray versions (host tools and tests; front: the SLAM camera's size, bottom: 320x240).
  // `nav` overrides the history when not null.
  slam::SlamFrameResult on_front_gray(ImageView gray, TimeUs t_capture_us, const NavSample* nav = nullptr);
  FlowVelocity on_bottom_gray(ImageView gray, TimeUs t_capture_us, const NavSample* nav = nullptr);

  // Flight loop: measurements ready at `now`, in capture-time order; returns how many were
  // written (at most cap). Runs the scale estimation (it needs both streams).
  int poll(TimeUs now, VisionMeasurement* out, int cap);

  // The newest keyframe for the host, as a frame-stream description pointing into this object's
  // buffer (valid until release_keyframe()). False when none is waiting.
  bool keyframe_desc(link::FrameDesc* d);
  void release_keyframe();

  // Flight-loop side: a map-frame point in the world frame [m] with the current scale.
  Vec3f map_to_world(const Vec3f& p_map) const { return wfm_.apply(p_map); }
  // Scale of the map: SLAM units per metre, and its ML standard deviation (< 0: not estimated).
  float scale() const { return scale_; }
  float scale_sigma() const { return scale_sigma_; }
  // Exact in kSynchronous; in kThreaded each counter is written by one thread and read here
  // without synchronisation (telemetry only).
  const PipelineStats& stats() const { return stats_; }
  const slam::Slam& slam() const { return slam_; }
  slam::Slam& slam() { return slam_; }
  const OpticalFlow& flow() const { return flow_; }
  const slam::SlamFrameResult& last_front() const { return last_front_; }
  const FlowVelocity& last_flow() const { return last_flow_; }
  static std::size_t memory_bytes();

 private:
  struct Pending {
    VisionMeasurement m;
    std::uint32_t map_epoch = 0;
    Vec3f p_map = Vec3f::Zero();  // kVisualPose: body position in the map (scale applied in poll)
    float yaw = 0.0f;             // pose: yaw in the map; velocity: EKF yaw at capture
    float sigma_map = 0.0f;       // pose: SLAM position sigma in map units
    bool good = false;            // pose: kTracking (not weak)
    bool apply = true;            // false: only tells the scale pairing that tracking broke
    float z_metric = 0.0f;        // EKF height of the body at capture (for the scale pairs)
  };
  void drain_nav(SpscQueue<NavSample, 512>& q, NavHistory& h);
  bool nav_for_frame(SpscQueue<NavSample, 512>& q, NavHistory& h, TimeUs t_img, const NavSample* nav_in, NavSample* out);
  void emit(SpscQueue<Pending, 64>& q, const Pending& p, std::uint32_t* dropped);
  void handle_front(const slam::SlamFrameResult& r, TimeUs t_capture, const NavSample* nav);
  void handle_flow(const FlowVelocity& v, TimeUs t_capture, const NavSample* nav);
  void keep_keyframe(const slam::SlamFrameResult& r, TimeUs t_capture, std::uint32_t frame_id);
  std::uint32_t front_seq_ = 0;
  void fusion(Pending& p);

  PipelineConfig cfg_;
  Mode mode_;
  // Per-camera navigation (each camera thread owns one history, fed by its own queue).
  SpscQueue<NavSample, 512> nav_front_q_, nav_bottom_q_;
  NavHistory nav_front_, nav_bottom_;
  OpticalFlow flow_;
  slam::Slam slam_;
  SpscQueue<Pending, 64> out_front_q_, out_bottom_q_;
  // Flight-loop side: measurements waiting for their release time, scale state.
  RingBuffer<Pending, 64> waiting_;
  estimation::ScalePairBuilder pair_builder_;
  estimation::ScaleEstimator scale_est_;
  float scale_ = 1.0f;
  float scale_sigma_ = -1.0f;
  std::uint32_t map_epoch_ = 0;
  Vec2f metric_xy_ = Vec2f::Zero();     // integrated flow velocity in the world frame
  TimeUs metric_t_ = 0;
  bool have_metric_ = false;
  // Keyframe for the host.
  struct KeyframeSlot {
    std::atomic<bool> full{false};
    link::FrameDesc desc;
    std::uint8_t image[640 * 360];
    link::FeatureRecord features[slam::KeyframeOut::kMaxFeatures];
  };
  KeyframeSlot kf_slot_;
  // The map -> world similarity, published by the flight-loop side for the camera threads
  // (keyframe poses in metres): a sequence lock, odd while being written.
  struct WorldFromMap {
    float s = 1.0f;  // map units per metre
    float sigma = -1.0f;  // its standard deviation, < 0 not estimated
    Vec3f origin_world = Vec3f::Zero(), origin_map = Vec3f::Zero();
    Vec3f apply(const Vec3f& p_map) const { return origin_world + (p_map - origin_map) / s; }
  };
  void publish_world_from_map();
  WorldFromMap read_world_from_map() const;
  std::atomic<std::uint32_t> wfm_seq_{0};
  std::atomic<float> wfm_shared_[8];
  WorldFromMap wfm_;  // flight-loop side copy
  std::atomic<float> units_for_slam_{1.0f};
  slam::SlamFrameResult last_front_;
  FlowVelocity last_flow_;
  PipelineStats stats_;
};

}  // namespace sp::vision
