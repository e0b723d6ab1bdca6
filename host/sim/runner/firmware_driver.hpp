#pragma once
// How the simulator runs the firmware. Three ways, one interface:
//   in-process  FlightStack linked into the simulator (fastest; the same code, no ttys)
//   x86         stairpilot-fw as a child process, navboard and motor bytes over pseudo-terminals
//               exactly as over /dev/ttyO1 and /dev/ttyO0 (the default)
//   arm         the ARM build of stairpilot-fw under qemu-arm -cpu cortex-a8, same ttys
// All three take a lockstep tick and return the motor bytes and the firmware's record, so a run
// is deterministic whichever is used, and the in-process and x86 runs give identical reports.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "firmware/hal/sim/lockstep.hpp"

namespace sp::sim {

struct TickIn {
  hal::lockstep::Tick tick;
  const std::uint8_t* navboard = nullptr;  // tick.navboard_bytes of them
  std::vector<hal::lockstep::Datagram> datagrams;
};

struct TickOut {
  std::vector<std::uint8_t> motor;
  hal::lockstep::Done done;
  std::vector<hal::lockstep::Datagram> datagrams;
};

class FirmwareDriver {
 public:
  virtual ~FirmwareDriver() = default;
  // Runs one lockstep tick. Returns false, with error(), if the firmware failed or died.
  virtual bool step(const TickIn& in, TickOut& out) = 0;
  virtual void finish() = 0;
  virtual const std::string& error() const = 0;
  virtual const char* kind() const = 0;
  // What onboard vision measured, when the driver can see inside the firmware (in-process):
  // false otherwise.
  struct VisionCounts {
    std::uint32_t bottom_frames = 0, front_frames = 0, flow_valid = 0, velocities = 0, poses = 0, refused = 0;
    std::uint32_t keyframes_sent = 0;
    std::uint32_t front_no_nav = 0, bottom_no_nav = 0, map_resets = 0, scale_updates = 0;
    std::uint32_t flow_status[6] = {};  // vision::FlowStatus order
    const char* slam_state = "";  // of the last front frame
    int slam_tracks = 0, slam_inliers = 0;
    float scale = 0.0f, scale_sigma = -1.0f;
  };
  virtual bool vision_counts(VisionCounts* out) const {
    (void)out;
    return false;
  }
};

enum class FirmwareKind { kInProcess, kX86, kArm };

struct FirmwareSpec {
  FirmwareKind kind = FirmwareKind::kX86;
  std::string binary;  // stairpilot-fw for kX86/kArm; found next to `stairpilot` when empty
  std::string qemu = "qemu-arm";
  std::string signing_key_file;  // passed to stairpilot-fw --signing-key
  std::string signing_key_hex;   // the same key for the in-process firmware
  std::string camera_shm;        // the runner's camera memory file (firmware/hal/sim/camera_shm.hpp)
  std::string vision;            // stairpilot-fw --vision: off, flow, slam, flow,slam (empty: off)
};

// Creates the driver; on failure returns null and sets `error`.
std::unique_ptr<FirmwareDriver> make_firmware_driver(const FirmwareSpec& spec, std::string& error);

// Where the firmware binaries are expected relative to the running `stairpilot` executable
// (the host build tree, or an install), for kX86 and kArm.
std::string default_firmware_binary(FirmwareKind kind);

}  // namespace sp::sim
