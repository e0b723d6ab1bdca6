#pragma once
// Onboard vision inside stairpilot-fw: camera frames go to firmware/vision's VisionPipeline
// (optical flow on the bottom camera, SLAM on the front one) and what it measures comes back to
// the flight stack as AuxMeasurements, stamped with their capture time:
//
//   flow  -> AuxMeasurement::kVelocity (heading frame, x forward, y left)  -> EKF velocity update
//   SLAM  -> scale estimator -> AuxMeasurement::kPose (world frame)        -> EKF visual update
//
// The simulator's degraded-truth source puts the same two kinds on the same queue, so the
// flight stack cannot tell them apart; `stairpilot sim --onboard-vision` replaces the stand-in
// kinds that the firmware now measures itself.
//
// Threads: in kSynchronous mode (lockstep simulator, tests) everything runs on the caller's
// thread and poll() releases a measurement once its modelled latency has passed, so the result
// is deterministic. In kThreaded mode (the drone) on_frame() and poll() run on the vision thread
// and on_ekf_state() on the flight loop (VisionPipeline's SPSC queues carry the samples).
//
// The pipeline holds the SLAM map and the flow pyramids (VisionPipeline::memory_bytes(), several
// MB): create this object once at start-up (make_unique), never in a loop or on a stack.
#include <cstdint>

#include "firmware/app/flight_stack.hpp"
#include "firmware/hal/hal.hpp"
#include "firmware/vision/vision_pipeline.hpp"

namespace sp::app {

// Which vision sources the firmware runs.
struct OnboardVisionSources {
  bool flow = false;  // bottom camera -> velocity
  bool slam = false;  // front camera -> pose (with the scale from flow and height)
  bool any() const { return flow || slam; }
};

// "off", "flow", "slam" or "flow,slam" (either order). False for anything else.
bool parse_vision_sources(const char* text, OnboardVisionSources* out);
// The inverse, for messages: "off", "flow", "slam", "flow,slam".
const char* to_string(const OnboardVisionSources& s);

// One vision measurement in the flight stack's terms. Flow velocity keeps its sigma; a pose
// keeps its per-axis noise.
AuxMeasurement to_aux_measurement(const vision::VisionMeasurement& m);

struct OnboardVisionStats {
  std::uint32_t velocities = 0;  // kVelocity handed to the flight stack
  std::uint32_t poses = 0;       // kPose handed to the flight stack
  std::uint32_t refused = 0;     // the flight stack's queue was full
};

class OnboardVision {
 public:
  OnboardVision(const OnboardVisionSources& sources, vision::VisionPipeline::Mode mode,
                const vision::PipelineConfig& base = vision::PipelineConfig{});
  OnboardVision(const OnboardVision&) = delete;
  OnboardVision& operator=(const OnboardVision&) = delete;

  // Flight loop, after every tick: the EKF's state is the navigation sample the cameras use.
  void on_ekf_state(const estimation::EkfState& s) { pipeline_.on_ekf_state(s); }
  // Or a navigation sample directly (tests, tools without an EKF).
  void on_nav_sample(const vision::NavSample& s) { pipeline_.on_nav_sample(s); }
  // A camera frame (UYVY). Frames of a disabled source are ignored.
  void on_front_frame(const hal::CameraFrame& f);
  void on_bottom_frame(const hal::CameraFrame& f);
  // The measurements ready at `now`, converted; returns how many were written (at most cap).
  int poll(TimeUs now, AuxMeasurement* out, int cap);
  // poll() straight into the flight stack; counts what its full queue refused.
  int apply(TimeUs now, FlightStack& stack);

  const OnboardVisionSources& sources() const { return sources_; }
  const OnboardVisionStats& stats() const { return stats_; }
  vision::VisionPipeline& pipeline() { return pipeline_; }
  const vision::VisionPipeline& pipeline() const { return pipeline_; }

 private:
  static vision::PipelineConfig configure(const OnboardVisionSources& s, vision::PipelineConfig c);
  OnboardVisionSources sources_;
  vision::VisionPipeline pipeline_;
  OnboardVisionStats stats_;
};

}  // namespace sp::app
