#pragma once
// The firmware's side of one lockstep tick (firmware/hal/sim/lockstep.hpp), without any I/O:
// datagrams and navboard bytes in; motor bytes, the DONE record and datagrams out. stairpilot-fw
// --hal sim wraps it with the ttys and the socket (run_lockstep.cpp); the simulator's in-process
// driver calls it directly, so both run the very same code.
//
// Datagrams on the kMavlink channel carry the sender as an 8-byte little-endian PeerId before the
// MAVLink bytes (the simulator's UDP bridge needs to know whom to answer).
#include <cstddef>
#include <cstdint>
#include <memory>

#include "firmware/app/camera_pipeline.hpp"
#include "firmware/app/flight_stack.hpp"
#include "firmware/app/onboard_vision.hpp"
#include "firmware/hal/sim/camera_shm.hpp"
#include "firmware/app/link_bridge.hpp"
#include "firmware/app/sdk_server.hpp"
#include "firmware/hal/sim/lockstep.hpp"

namespace sp::app {

struct LockstepOutput {
  std::uint8_t motor[FlightStack::kMaxMotorBytesPerTick];
  std::size_t motor_len = 0;
  hal::lockstep::Done done;
  hal::lockstep::Datagram datagrams[hal::lockstep::kMaxDatagramsPerMessage];
  std::size_t n_datagrams = 0;
};

class LockstepFirmware {
 public:
  LockstepFirmware();
  // The 32-byte signing key as 64 hex digits; false if malformed. Without a key the link
  // refuses every state-changing command (docs/link.md).
  bool set_signing_key_hex(const char* hex, std::size_t len);

  void step(const hal::lockstep::Tick& tick, const hal::lockstep::Datagram* in, std::size_t n_in,
            const std::uint8_t* navboard, std::size_t n_navboard, LockstepOutput& out);

  // The simulator's camera memory (camera_shm.hpp); without it camera slots in a TICK are ignored.
  void attach_cameras(const hal::lockstep::CameraShm* shm) { cameras_ = shm; }
  // Runs onboard vision on the camera frames (deterministic, kSynchronous): flow velocity and/or
  // SLAM pose into the EKF. Allocates the pipeline once; call before the first step. Without
  // cameras attached it sees no frames and measures nothing.
  void enable_vision(const OnboardVisionSources& sources);
  const OnboardVision* vision() const { return vision_.get(); }

  FlightStack& stack() { return stack_; }
  LinkBridge& link() { return link_; }
  CameraPipeline& cameras() { return pipeline_; }
  const CameraPipeline& cameras() const { return pipeline_; }

 private:
  void handle(const hal::lockstep::Datagram& d, TimeUs now, LockstepOutput& out);
  void queue(LockstepOutput& out, hal::lockstep::Channel ch, const std::uint8_t* data, std::size_t len,
             const std::uint8_t* prefix = nullptr, std::size_t prefix_len = 0);

  FlightStack stack_;
  LinkBridge link_;
  CameraPipeline pipeline_;
  SdkServer sdk_;
  bool sdk_enabled_ = false;  // the SDK server is off unless the console turns it on
  const hal::lockstep::CameraShm* cameras_ = nullptr;
  std::unique_ptr<OnboardVision> vision_;
  std::uint32_t front_seq_ = 0, bottom_seq_ = 0;
  std::uint8_t stream_buf_[hal::lockstep::kMaxDatagram];
  bool started_ = false;
};

}  // namespace sp::app
