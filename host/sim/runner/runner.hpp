#pragma once
// The closed-loop run: simulator + firmware in lockstep, scripted mission, report.
//
//   Scenario  ->  Simulator (physics, navboard bytes, Wi-Fi)  <-- lockstep -->  firmware
//                       ^                                                          |
//                       +---------------- motor bytes ------------------------------+
//
// Until onboard vision exists (issue 6) the firmware's velocity and position observations are
// the simulator's truth degraded by noise and latency ("stand-in vision", docs/simulator.md);
// they travel on the simulation-only aux channel and are applied by the EKF at capture time.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/sim/runner/firmware_driver.hpp"
#include "host/sim/scenario.hpp"

namespace sp::sim {

// The stand-in for the vision measurements, until the real ones run on rendered images.
struct StandInVision {
  bool enabled = true;
  // Per kind: off when the firmware measures it itself (FirmwareSpec::vision).
  bool velocity = true;
  bool pose = true;
  double velocity_rate_hz = 60.0;      // bottom-camera flow rate
  double velocity_latency_ms = 30.0;   // capture to EKF
  double velocity_sigma = 0.05;        // [m/s] per axis, heading frame
  double pose_rate_hz = 15.0;          // SLAM pose rate
  double pose_latency_ms = 75.0;       // REFERENCE.md: tum's video delay default
  double pose_sigma_xy = 0.02;         // [m]
  double pose_sigma_z = 0.02;          // [m]
  double pose_sigma_yaw = 0.0175;      // [rad], 1 degree
};

// Where the position controller runs (the delay experiment, issue 4):
//   kOnboard  the firmware's own position loop (stairpilot's architecture)
//   kHost     the same PositionController on the host: the firmware's estimates go up the
//             simulated Wi-Fi at host_rate_hz, normalised attitude commands come down it and the
//             firmware flies them in its `external` mode (the thesis's architecture). The host
//             extrapolates each estimate by its age with constant velocity, as a stand-in for
//             tum_ardrone's prediction to now + delayControl.
enum class ControlPlacement { kOnboard, kHost };

// A timed setpoint for experiments: from time t [s] on, hold `p_world` (yaw 0).
struct ScheduledTarget {
  double t = 0.0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
};

struct RunOptions {
  Scenario scenario;
  std::uint64_t seed = 0;
  bool seed_given = false;
  double duration_s = 0.0;       // <= 0: the scenario's
  bool realtime = false;
  std::string record_dir;        // empty: no recording
  bool cameras = false;          // render the front and bottom cameras (recorded with record_dir)
  FirmwareSpec firmware;
  StandInVision vision;
  ControlPlacement placement = ControlPlacement::kOnboard;
  double host_rate_hz = 30.0;    // kHost: estimate/command rate (tum_ardrone published its pose at 30 Hz)
  bool host_predict = true;      // kHost: extrapolate estimates by their age (false: use them as they come)
  // When not empty, the scenario's mission is replaced by: take off, then these setpoints at
  // their times (onboard: goto commands; host: the host controller's target), then land at the
  // end of the run.
  std::vector<ScheduledTarget> schedule;
  bool override_wifi = false;    // use `wifi` instead of the scenario's channel
  WifiChannel wifi;
  std::vector<std::string> params;  // "NAME=VALUE", set through the console before the mission
  // A simulated ground station sends a heartbeat down the simulated Wi-Fi at 5 Hz, so that
  // link outages in the scenario reach the firmware's link-loss failsafe.
  bool ground_station = true;
  // --mavlink udp:HOST:PORT: the drone side's MAVLink goes there through the simulated Wi-Fi, and
  // whoever talks to the simulator's UDP port (mavlink_bind_port, 0: any) is answered.
  std::string mavlink_url;
  // --frame-stream udp:HOST:PORT: the drone's perception frame stream (needs cameras).
  std::string frame_stream_url;
  // The optional Parrot SDK-compatible server (unauthenticated, off by default): AT commands on
  // sdk_at_port, navdata on sdk_navdata_port (the stock drone's 5556 and 5554).
  bool sdk_server = false;
  std::uint16_t sdk_at_port = 5556;
  std::uint16_t sdk_navdata_port = 5554;
  std::uint16_t mavlink_bind_port = 0;
  std::function<void(double t, double duration)> progress;  // called about once per simulated second
};

struct RunResult {
  bool ok = false;               // the run completed (the flight may still have crashed)
  std::string error;
  nlohmann::json report;
};

RunResult run_simulation(const RunOptions& options);

}  // namespace sp::sim
