#pragma once
// What the firmware does with camera frames, backend-independent (the simulator's shared memory,
// V4L2 on the drone): the front camera's live stream to the host for perception, rate-limited to
// what the frame stream's bandwidth cap carries, with the EKF's camera pose at capture; the hook
// onboard vision (flow, SLAM; onboard_vision.hpp), when attached, takes the frames, its
// measurements go to the flight stack and its keyframes into the same stream. No heap after
// construction.
#include <cstddef>
#include <cstdint>

#include "firmware/app/flight_stack.hpp"
#include "firmware/app/onboard_vision.hpp"
#include "firmware/hal/hal.hpp"
#include "firmware/link/frame_stream.hpp"

namespace sp::app {

struct CameraPipelineConfig {
  // Live frames submitted to the stream per second. A 640x360 grey frame is 225 KiB: at the
  // 3.86 Mbit/s default cap that is ~2 frames/s; submitting more only replaces queued frames.
  float live_rate_hz = 2.0f;
  // Front-camera intrinsics of the live image (pixels; the thesis calibration of the 640x360
  // stream, PLATFORM.md). Distortion is the host's business (it has the full calibration).
  float fx = 559.987f, fy = 560.596f, cx = 325.026f, cy = 207.533f;
  // Front camera ahead of the body centre on body x [m] (REFERENCE.md).
  float front_forward_m = 0.20f;
};

class CameraPipeline {
 public:
  explicit CameraPipeline(FlightStack& stack, const CameraPipelineConfig& cfg = {},
                          const link::FrameStreamConfig& stream_cfg = {});

  // Onboard vision (owned by the caller, created once at start-up); null: none.
  void attach_vision(OnboardVision* vision) { vision_ = vision; }
  OnboardVision* vision() { return vision_; }

  // Call order per flight-loop pass (kSynchronous vision): on_flight_tick after the flight
  // stack's tick, so that the navigation history covers the frames; the frames; then update.
  void on_flight_tick(TimeUs now);
  void on_front_frame(const hal::CameraFrame& frame, TimeUs now);
  void on_bottom_frame(const hal::CameraFrame& frame, TimeUs now);
  // Vision measurements due at `now` to the flight stack, the newest keyframe to the stream.
  void update(TimeUs now);
  // Next frame-stream datagram (0: none now).
  std::size_t poll_stream(TimeUs now, std::uint8_t* out, std::size_t cap) { return stream_.poll(now, out, cap); }

  link::FrameStreamSender& stream() { return stream_; }
  std::uint32_t front_frames() const { return front_frames_; }
  std::uint32_t bottom_frames() const { return bottom_frames_; }
  std::uint32_t keyframes_sent() const { return keyframes_sent_; }

 private:
  FlightStack& stack_;
  CameraPipelineConfig cfg_;
  OnboardVision* vision_ = nullptr;
  std::uint32_t keyframes_sent_ = 0;
  link::FrameStreamSender stream_;
  static constexpr int kMaxW = 640, kMaxH = 360;
  std::uint8_t gray_[kMaxW * kMaxH];
  TimeUs next_live_us_ = 0;
  std::uint32_t front_frames_ = 0, bottom_frames_ = 0;
};

}  // namespace sp::app
