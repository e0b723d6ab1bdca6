#pragma once
// stairpilot-fw on the drone: the HAL "ardrone2" backend's loops.
//
//   main thread (SCHED_FIFO when allowed)       capture threads (one per camera)   vision thread
//   read navboard, at most 20 ms   <-- ttyO1    grab (select, 100 ms) -> ready q -> VisionHook::on_frame
//   FlightStack::on_navboard_bytes(now)                        <- returned q <-   (frames back)
//   write the motor packet         --> ttyO0                                      measurements q
//   every 250 ms: battery (I2C)                                                       |
//   every 50 ms: motor fault line (GPIO 176)                                          |
//   apply vision measurements  <------------------- lock-free SPSC queue -------------+
//
// The navboard read's timeout is FlightStack::kWatchdogPeriodUs, so a silent navboard still runs
// the flight manager every 20 ms and its sensor-stall failsafe fires (firmware/app/flight_stack.hpp).
// Cameras: each capture thread restarts its camera after an error or a long silence, and the
// vision thread tells the hook when a camera's frames stop (CameraHealth), so the vision code can
// stop claiming measurements it has no images for.
//
// Everything here is allocated at start-up; the loops do not touch the heap.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>

#include "firmware/app/flight_recorder.hpp"
#include "firmware/app/flight_stack.hpp"
#include "firmware/app/onboard_vision.hpp"
#include "firmware/common/spsc_queue.hpp"
#include "firmware/hal/ardrone2/delay.hpp"
#include "firmware/hal/ardrone2/motor_link.hpp"
#include "firmware/hal/ardrone2/navboard_link.hpp"
#include "firmware/hal/hal.hpp"

namespace sp::app {

enum class CameraId : std::uint8_t { kFront = 0, kBottom = 1 };
const char* to_string(CameraId id);

// Vision results on their way to the 200 Hz loop (single producer: the vision thread).
using MeasurementQueue = SpscQueue<AuxMeasurement, 32>;

struct CameraHealth {
  bool present = false;   // a camera was configured
  bool healthy = false;   // a frame arrived within the camera's stale time
  std::uint32_t frames = 0;
  std::uint32_t dropped = 0;   // frames the vision thread was too busy to take
  std::uint32_t restarts = 0;
  std::uint32_t errors = 0;
  TimeUs last_frame_us = -1;
  TimeUs age_us = -1;          // now - last_frame_us, -1 before the first frame
};

// The vision pipeline's door; its methods run on the vision thread.
class VisionHook {
 public:
  virtual ~VisionHook() = default;
  // One frame, valid until the call returns. Measurements go into `out`; the loop applies them
  // at their capture time.
  virtual void on_frame(CameraId which, const hal::CameraFrame& frame, MeasurementQueue& out) = 0;
  // A camera's frames stopped (healthy = false) or came back.
  virtual void on_camera_health(CameraId which, const CameraHealth& health) {
    (void)which;
    (void)health;
  }
};

// OnboardVision on the vision thread: frames in, its measurements into the loop's queue.
class OnboardVisionHook final : public VisionHook {
 public:
  OnboardVisionHook(OnboardVision& vision, hal::Clock& clock) : vision_(vision), clock_(clock) {}
  void on_frame(CameraId which, const hal::CameraFrame& frame, MeasurementQueue& out) override;
  std::uint32_t queue_full() const { return queue_full_; }

 private:
  OnboardVision& vision_;
  hal::Clock& clock_;
  std::uint32_t queue_full_ = 0;
};

// The link's door (MAVLink, frame stream): polled from the main loop between navboard packets.
class LinkHook {
 public:
  virtual ~LinkHook() = default;
  virtual void poll(FlightStack& stack, TimeUs now) = 0;
};

class CameraThreads {
 public:
  struct Config {
    TimeUs grab_timeout_us = 100000;
    TimeUs stale_us[2] = {200000, 100000};  // front ~30 fps, bottom ~60 fps: several frames missing
    TimeUs restart_after_us = 2000000;      // no frame for this long: stop and start the camera
    TimeUs retry_after_us = 500000;         // wait before starting a camera that failed to start
  };

  CameraThreads(hal::Clock& clock, VisionHook* hook, const Config& cfg);
  CameraThreads(hal::Clock& clock, VisionHook* hook) : CameraThreads(clock, hook, Config{}) {}
  ~CameraThreads() { stop(); }
  CameraThreads(const CameraThreads&) = delete;
  CameraThreads& operator=(const CameraThreads&) = delete;

  // Starts a capture thread for each non-null camera (which starts the camera itself and
  // retries when that fails) and, with a hook, the vision thread.
  void start(hal::Camera* front, hal::Camera* bottom);
  void stop();
  CameraHealth health(CameraId which, TimeUs now) const;
  MeasurementQueue& measurements() { return measurements_; }

 private:
  struct Channel {
    hal::Camera* camera = nullptr;
    SpscQueue<hal::CameraFrame, 8> ready;     // capture -> vision
    SpscQueue<hal::CameraFrame, 8> returned;  // vision -> capture
    std::atomic<std::int64_t> last_frame_us{-1};
    std::atomic<std::uint32_t> frames{0}, dropped{0}, restarts{0}, errors{0};
    std::thread thread;
  };
  void capture_loop(int which);
  void vision_loop();
  void sleep_us(TimeUs us);

  hal::Clock& clock_;
  VisionHook* hook_;
  Config cfg_;
  Channel ch_[2];
  MeasurementQueue measurements_;
  std::thread vision_;
  std::atomic<bool> stop_vision_{false};
  std::atomic<bool> stop_capture_{false};
  bool running_ = false;
};

struct HardwareDevices {
  hal::Clock* clock = nullptr;                     // required
  hal::ardrone2::Delay* delay = nullptr;           // required
  hal::ardrone2::NavboardLink* navboard = nullptr; // required
  hal::ardrone2::MotorLink* motors = nullptr;      // null: bench mode, nothing is sent to the motors
  hal::BatteryMonitor* battery = nullptr;
};

struct HardwareLoopConfig {
  TimeUs navboard_timeout_us = FlightStack::kWatchdogPeriodUs;  // <= the watchdog period
  TimeUs battery_period_us = 250000;   // 4 Hz: the flight manager low-passes it over 2 s anyway
  TimeUs fault_period_us = 50000;      // 20 Hz; Paparazzi looks every 0.5 s
  // On the ground, a navboard silent this long is reset and started again (a board that
  // stopped streaming, e.g. after a brown-out).
  TimeUs navboard_restart_after_us = 1000000;
  TimeUs navboard_restart_interval_us = 2000000;
};

struct LoopStats {
  std::uint64_t iterations = 0;
  std::uint64_t navboard_bytes = 0;
  std::uint64_t read_timeouts = 0;   // reads that returned nothing within the timeout
  std::uint64_t read_errors = 0;
  std::uint64_t watchdog_runs = 0;   // flight-manager steps without a navboard packet
  std::uint64_t motor_commands = 0;
  std::uint64_t motor_write_errors = 0;
  std::uint64_t led_commands = 0;
  std::uint64_t battery_reads = 0;
  std::uint64_t battery_invalid = 0;
  std::uint64_t fault_reads = 0;
  std::uint64_t fault_read_errors = 0;
  std::uint64_t fault_events = 0;    // rising edges of the motor fault line
  std::uint64_t fault_latch_resets = 0;
  std::uint64_t measurements_applied = 0;
  std::uint64_t measurements_rejected = 0;  // the flight stack's queue was full
  std::uint64_t navboard_restarts = 0;
  TimeUs max_read_to_motor_us = 0;   // navboard bytes in hand -> motor packet written
  TimeUs sum_read_to_motor_us = 0;
  // Histogram of the same in kLatencyBinUs bins; the last bin holds everything above.
  static constexpr int kLatencyBins = 64;
  static constexpr TimeUs kLatencyBinUs = 20;
  std::uint32_t read_to_motor_hist[kLatencyBins] = {};
  // Upper edge of the bin holding the q-quantile (0..1) of read-to-motor; -1 without data.
  TimeUs read_to_motor_quantile_us(double q) const;
};

class HardwareLoop {
 public:
  HardwareLoop(FlightStack& stack, const HardwareDevices& dev, const HardwareLoopConfig& cfg = {});

  // Navboard start-up (its barometer calibration goes into the flight stack), motor start-up,
  // LEDs, then the flight stack starts. False with `message` when the drone must not fly: the
  // navboard did not start, or a motor did not answer. A missing barometer calibration is only
  // a warning (message set, true returned).
  bool init(char* message, std::size_t cap);

  // One iteration: blocks on the navboard for at most navboard_timeout_us.
  void step();

  void set_measurements(MeasurementQueue* q) { measurements_ = q; }
  void set_link(LinkHook* link) { link_ = link; }
  // After every tick the EKF's state goes to onboard vision (its navigation history).
  void set_vision(OnboardVision* vision) { vision_ = vision; }
  // Records every iteration (navboard bytes, motor packet, debug record) and every housekeeping
  // pass that applied something (battery, cut-out line, vision measurements) into the flight log
  // (tick_semantics=hardware-loop-1, docs/flight-log.md). Null: no log.
  void set_recorder(FlightRecorder* rec) { recorder_ = rec; }

  // A stop request (SIGINT/SIGTERM). On the ground the loop finishes at once; in flight the
  // first request lands and the loop finishes once the drone is down; a second one cuts.
  void request_stop();
  bool finished() const { return finished_; }
  // Motors to zero, navboard stopped.
  void shutdown();

  const LoopStats& stats() const { return stats_; }
  const hal::ardrone2::NavboardInitResult& navboard_init() const { return nav_init_; }
  const hal::ardrone2::MotorInitResult& motor_init() const { return motor_init_; }
  bool motor_fault() const { return fault_active_; }

 private:
  void housekeeping(TimeUs now);
  void update_leds();
  void restart_navboard(TimeUs now);

  FlightStack& stack_;
  HardwareDevices dev_;
  HardwareLoopConfig cfg_;
  MeasurementQueue* measurements_ = nullptr;
  LinkHook* link_ = nullptr;
  OnboardVision* vision_ = nullptr;
  FlightRecorder* recorder_ = nullptr;
  float last_battery_volts_ = 0.0f;
  bool last_battery_valid_ = false;
  hal::ardrone2::NavboardInitResult nav_init_;
  hal::ardrone2::MotorInitResult motor_init_;
  LoopStats stats_;
  TimeUs next_battery_us_ = 0;
  TimeUs next_fault_us_ = 0;
  TimeUs next_navboard_restart_us_ = 0;
  bool fault_active_ = false;
  int stop_requests_ = 0;
  bool landing_to_stop_ = false;
  bool finished_ = false;
  int led_mode_ = -1;
  std::uint8_t buf_[512];
};

// Command-line options of `stairpilot-fw --hal ardrone2`.
struct Ardrone2Options {
  const char* navboard_tty = "/dev/ttyO1";
  const char* motor_tty = "/dev/ttyO0";
  const char* gpio = "/dev/gpio";     // nullptr: no GPIO (no navboard reset, no motors)
  const char* i2c = "/dev/i2c-1";     // nullptr: no battery reading
  const char* front = "/dev/video1";  // nullptr: no front camera
  const char* bottom = "/dev/video2"; // nullptr: no bottom camera
  bool motors = true;                 // false: bench mode (sensors only, motors never started)
  bool realtime = true;               // mlockall + SCHED_FIFO for the main loop, when allowed
  bool camera_check = false;          // only run the cameras and print their statistics
  double run_for_s = 0.0;             // > 0: stop after this long (bench tests)
  // The MAVLink endpoint on UDP (firmware/app/link_bridge.hpp), as `--link-only` has it.
  bool link = true;
  std::uint16_t udp_port = 14555;
  const char* peer_host = nullptr;    // also send telemetry there from the start
  std::uint16_t peer_port = 14550;
  const char* signing_key_file = nullptr;  // 64 hex digits (docs/link.md); without it nothing signed is accepted
  // `stairpilot calibrate imu`'s file (docs/calibration.md); null: the firmware's defaults.
  const char* navboard_calibration = nullptr;
  // Yaw from the magnetometer: refused (exit 2) unless that calibration has a trusted "mag"
  // section, because a heading from hard-iron-distorted fields turns the drone off its course.
  bool use_mag = false;
  // The flight log's folder (docs/flight-log.md). Null: FlightRecorder::kDroneLogDir when its
  // /data/video partition exists (so a test on a host never creates /data), else no log.
  const char* log_dir = nullptr;
  bool log = true;                    // false: --no-log
  // Onboard vision on the camera frames (onboard_vision.hpp): flow velocity and/or SLAM pose
  // into the EKF, on the vision thread. Off by default until flown on hardware (docs/flying.md).
  OnboardVisionSources vision;
};

// Parses `stairpilot-fw --hal ardrone2 [options]` (argv[0] is "ardrone2") and runs. Exit code 0,
// 1 (a device failed) or 2 (bad arguments, bad key file). The devices and the loop live in
// static storage: run once per process.
int run_ardrone2_cli(int argc, char** argv);
// The vision pipeline plugs in here (null: the cameras run, their frames go nowhere). The link
// is the MAVLink endpoint of the options unless `link` replaces it.
int run_ardrone2(const Ardrone2Options& opt, VisionHook* vision = nullptr, LinkHook* link = nullptr);

}  // namespace sp::app
