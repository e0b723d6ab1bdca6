#pragma once
// The onboard flight stack without any I/O: navboard bytes in, motor bytes out, one control tick
// per complete navboard packet (ARCHITECTURE.md, "Timing"):
//
//   parse -> attitude estimate -> EKF predict (+ due measurements) -> flight manager
//         -> position PIDs -> attitude PIDs -> mixer -> motor packet
//
// The HAL backends (drone, simulator, replay) own the devices and call this. Everything here is
// allocated once, in the object; a tick never touches the heap.
#include <cstddef>
#include <cstdint>

#include "firmware/app/debug_record.hpp"
#include "firmware/common/params.hpp"
#include "firmware/common/ring_buffer.hpp"
#include "firmware/control/attitude_controller.hpp"
#include "firmware/control/flight_manager.hpp"
#include "firmware/control/position_controller.hpp"
#include "firmware/estimation/attitude_estimator.hpp"
#include "firmware/estimation/position_ekf.hpp"
#include "firmware/sensors/motorboard.hpp"
#include "firmware/sensors/navboard.hpp"

namespace sp::app {

struct FlightStackConfig {
  // Measurement noise the EKF assumes for the onboard sources (1 sigma).
  float attitude_sigma_rad = 0.02f;   // attitude MEKF roll/pitch into the EKF
  float yaw_rate_sigma_rad_s = 0.02f;
  float sonar_sigma_m = 0.02f;
  float baro_sigma_m = 0.5f;
  float mag_sigma_rad = 0.1f;
  // The position loop runs every `position_divider` navboard packets (200 Hz / 2 = 100 Hz, the
  // top of ARCHITECTURE's 100-200 Hz).
  int position_divider = 2;
  bool use_baro = true;
  bool use_mag = false;  // off until a calibration says the magnetometer is trustworthy
  // Low-pass time constant of the kinematic acceleration removed from the accelerometer before
  // the attitude filter sees it [s] (flight_stack.cpp, step 1).
  float accel_comp_tau_s = 0.2f;
  bool flat_trim = true;  // landed calibration levels the IMU (Parrot's FTRIM); needs level ground
  // In flight, once a velocity or pose measurement (flow, SLAM, the simulator's stand-in) has
  // been applied, this long without any counts as an unhealthy estimator: its horizontal
  // position and velocity are then dead reckoning, so the flight manager's estimator failsafe
  // levels the drone and lands it (FS_NAV_LOST_S). A flight that never had such a source (manual
  // `external` control) is not affected.
  float nav_source_timeout_s = 1.0f;
};

// One delayed measurement from a camera thread (optical flow, SLAM) or, in the simulator before
// vision exists, from the degraded-truth source. Applied at its capture time by the EKF.
struct AuxMeasurement {
  enum Kind : std::uint8_t { kVelocity, kPose } kind = kVelocity;
  TimeUs t_capture_us = 0;
  Vec3f value = Vec3f::Zero();  // velocity: (v_fwd, v_left, -) heading frame; pose: p_world
  float yaw = 0.0f;
  float sigma = 0.1f;           // velocity [m/s] or position xy [m]
  float sigma_z = 0.08f;
  float sigma_yaw = 0.05f;
};

class FlightStack {
 public:
  static constexpr std::size_t kMaxMotorBytesPerTick = 8;
  // With no navboard packet for this long, a call with no complete packet runs the flight
  // manager alone (watchdog), so navboard silence is noticed (HAL loops wake at least this often).
  static constexpr TimeUs kWatchdogPeriodUs = 20000;

  FlightStack();
  explicit FlightStack(const FlightStackConfig& cfg);

  // Called once when the loop starts: resets the estimators and begins the landed calibration.
  void start(TimeUs now);

  // Feeds bytes read from the navboard at time `now`. Every complete packet runs one tick; the
  // motor packet of the last tick is written to motor_out (5 bytes). Returns the number of motor
  // bytes written (0 when no packet completed).
  std::size_t on_navboard_bytes(const std::uint8_t* data, std::size_t len, TimeUs now, std::uint8_t* motor_out,
                                std::size_t cap);

  void on_battery(const sensors::BatterySample& b);
  void on_motor_cutout(bool active) { inputs_.motor_cutout = active; }
  // Delayed measurements; queued and applied at the next tick. Returns false when the queue is full.
  bool on_aux_measurement(const AuxMeasurement& m);
  // A valid (authenticated) message arrived from the ground station.
  void on_link_alive(TimeUs now) {
    inputs_.link_ever_seen = true;
    inputs_.last_link_rx_us = now;
  }

  // A line of the operator console: the autopilot command language (command_queue.hpp), plus
  // two words of the simulator's console:
  //   origin X Y Z YAW_DEG      the drone is told where it stands: the EKF restarts there, so
  //                             its world frame is the scenario's (the real drone's world frame
  //                             is its take-off pose)
  //   external R P Y G          a normalised attitude command from off board (flight_manager.hpp)
  //   param NAME VALUE          sets a tunable (the same table MAVLink's parameter protocol uses)
  //   heartbeat                 the ground station is alive (stands in for its MAVLink HEARTBEAT)
  control::CommandResult console(const char* line, TimeUs now);

  control::FlightManager& flight() { return flight_; }
  // True while in flight when the velocity/pose sources went silent (nav_source_timeout_s).
  bool nav_source_lost() const { return nav_source_lost_; }
  // Whether a velocity (flow) / position (SLAM) measurement arrived within the last 0.5 s.
  bool has_velocity_source(TimeUs now) const { return last_aux_velocity_us_ >= 0 && now - last_aux_velocity_us_ < 500000; }
  bool has_position_source(TimeUs now) const { return last_aux_pose_us_ >= 0 && now - last_aux_pose_us_ < 500000; }
  const control::FlightInputs& flight_inputs() const { return inputs_; }
  const estimation::PositionEkf& ekf() const { return ekf_; }
  const estimation::AttitudeEstimator& attitude() const { return attitude_; }
  const sensors::NavboardDecoder& navboard_decoder() const { return decoder_; }
  // The latest valid navboard packet as received (the SDK server's raw_measures).
  const sensors::NavboardRaw& last_navboard_raw() const { return last_raw_; }
  sensors::NavboardCalibration& navboard_calibration() { return calibration_; }
  // Yaw from the magnetometer (FlightStackConfig::use_mag). Only samples of a trusted calibration
  // carry mag_valid, so this alone never lets an uncalibrated magnetometer steer the heading.
  void set_use_mag(bool on) { cfg_.use_mag = on; }
  ParamRegistry& params() { return params_; }
  const control::AttitudeCommand& last_command() const { return cmd_; }
  const control::MotorOutput& last_motors() const { return motors_; }
  const float* debug_record() const { return debug_; }
  std::uint64_t ticks() const { return ticks_; }

 private:
  void tick(const sensors::NavboardRaw& raw, TimeUs now);
  void watchdog(TimeUs now);
  void fill_debug(TimeUs now);

  FlightStackConfig cfg_;
  ParamRegistry params_;
  sensors::NavboardDecoder decoder_;
  sensors::NavboardCalibration calibration_;
  sensors::BaroState baro_;
  estimation::AttitudeEstimator attitude_;
  estimation::PositionEkf ekf_;
  control::FlightManager flight_;
  control::PositionController position_;
  control::AttitudeController attitude_ctrl_;
  control::FlightInputs inputs_;
  control::AttitudeCommand cmd_;
  control::MotorOutput motors_;
  sensors::NavboardRaw last_raw_;
  RingBuffer<AuxMeasurement, 16> aux_;
  TimeUs last_tick_us_ = -1;
  TimeUs last_aux_velocity_us_ = -1;
  TimeUs last_aux_pose_us_ = -1;
  bool nav_source_in_flight_ = false;  // a velocity/pose source was alive during this flight
  bool nav_source_lost_ = false;
  Vec3f prev_v_ = Vec3f::Zero();
  Vec3f accel_world_ = Vec3f::Zero();
  bool have_prev_v_ = false;
  std::uint64_t ticks_ = 0;
  bool started_ = false;
  bool was_flying_ = false;
  float debug_[kDbgCount] = {};
};

}  // namespace sp::app
