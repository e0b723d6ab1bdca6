#include "firmware/app/run_ardrone2.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <arpa/inet.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>

#include "firmware/app/board_ardrone2.hpp"
#include "firmware/app/link_bridge.hpp"
#include "firmware/app/sim_channels.hpp"
#include "firmware/hal/linux/device_ops.hpp"
#include "firmware/hal/posix/posix_hal.hpp"
#include "firmware/sensors/calibration_file.hpp"

namespace sp::app {

const char* to_string(CameraId id) { return id == CameraId::kFront ? "front" : "bottom"; }

// --- OnboardVisionHook ---------------------------------------------------------------------

void OnboardVisionHook::on_frame(CameraId which, const hal::CameraFrame& frame, MeasurementQueue& out) {
  if (which == CameraId::kFront) vision_.on_front_frame(frame);
  else vision_.on_bottom_frame(frame);
  AuxMeasurement a[8];
  const int n = vision_.poll(clock_.now_us(), a, 8);
  for (int i = 0; i < n; ++i)
    if (!out.push(a[i])) ++queue_full_;
}

// --- CameraThreads -----------------------------------------------------------------------

CameraThreads::CameraThreads(hal::Clock& clock, VisionHook* hook, const Config& cfg)
    : clock_(clock), hook_(hook), cfg_(cfg) {}

void CameraThreads::sleep_us(TimeUs us) { std::this_thread::sleep_for(std::chrono::microseconds(us)); }

void CameraThreads::start(hal::Camera* front, hal::Camera* bottom) {
  stop();
  stop_vision_ = false;
  stop_capture_ = false;
  ch_[0].camera = front;
  ch_[1].camera = bottom;
  for (int w = 0; w < 2; ++w) {
    if (ch_[w].camera != nullptr) ch_[w].thread = std::thread([this, w] { capture_loop(w); });
  }
  if (hook_ != nullptr) vision_ = std::thread([this] { vision_loop(); });
  running_ = true;
}

void CameraThreads::stop() {
  if (!running_) return;
  // The vision thread first: once it is gone nobody reads the mapped buffers, and each capture
  // thread may take the frames still waiting for it back before it stops its camera.
  stop_vision_ = true;
  if (vision_.joinable()) vision_.join();
  stop_capture_ = true;
  for (auto& c : ch_)
    if (c.thread.joinable()) c.thread.join();
  running_ = false;
}

void CameraThreads::capture_loop(int which) {
  Channel& c = ch_[which];
  hal::Camera& cam = *c.camera;
  bool started = false;
  bool reported = false;
  int outstanding = 0;  // frames with the vision thread
  TimeUs next_try = 0;
  TimeUs last_frame = 0;
  hal::CameraFrame f;
  while (!stop_capture_.load(std::memory_order_relaxed)) {
    while (c.returned.pop(f)) {
      cam.release(f);
      --outstanding;
    }
    TimeUs now = clock_.now_us();
    if (!started) {
      if (now < next_try) {
        sleep_us(next_try - now < 50000 ? next_try - now : 50000);
        continue;
      }
      if (cam.start()) {
        started = true;
        last_frame = now;
        if (reported) std::fprintf(stderr, "stairpilot-fw: %s camera started\n", to_string(static_cast<CameraId>(which)));
      } else {
        c.errors.fetch_add(1, std::memory_order_relaxed);
        next_try = now + cfg_.retry_after_us;
        if (!reported) {
          const auto* v = dynamic_cast<hal::V4l2Camera*>(&cam);
          std::fprintf(stderr, "stairpilot-fw: %s camera did not start%s%s (retrying)\n",
                       to_string(static_cast<CameraId>(which)), v ? ": " : "", v ? v->error() : "");
          reported = true;
        }
      }
      continue;
    }
    const int r = cam.grab(f, cfg_.grab_timeout_us);
    now = clock_.now_us();
    if (r == 1) {
      last_frame = now;
      c.frames.fetch_add(1, std::memory_order_relaxed);
      c.last_frame_us.store(now, std::memory_order_relaxed);
      if (hook_ != nullptr && c.ready.push(f)) {
        ++outstanding;
      } else {
        if (hook_ != nullptr) c.dropped.fetch_add(1, std::memory_order_relaxed);
        cam.release(f);
      }
      continue;
    }
    const bool failed = r < 0;
    if (failed) c.errors.fetch_add(1, std::memory_order_relaxed);
    if (failed || now - last_frame > cfg_.restart_after_us) {
      // Restart, but only once the vision thread has given every frame back: stop() unmaps them.
      while (outstanding > 0 && !stop_vision_.load(std::memory_order_relaxed)) {
        while (c.returned.pop(f)) {
          cam.release(f);
          --outstanding;
        }
        if (outstanding > 0) sleep_us(1000);
      }
      if (outstanding > 0) break;  // shutting down: the exit path below collects them
      cam.stop();
      started = false;
      reported = false;
      c.restarts.fetch_add(1, std::memory_order_relaxed);
      next_try = failed ? now + cfg_.retry_after_us : now;
    }
  }
  // The vision thread has been joined (stop() does that first), so this thread may also drain
  // the frames it never took.
  while (c.returned.pop(f)) cam.release(f);
  while (c.ready.pop(f)) cam.release(f);
  cam.stop();
}

void CameraThreads::vision_loop() {
  bool reported_healthy[2] = {false, false};
  TimeUs next_health = 0;
  while (!stop_vision_.load(std::memory_order_relaxed)) {
    bool any = false;
    for (int w = 0; w < 2; ++w) {
      Channel& c = ch_[w];
      if (c.camera == nullptr) continue;
      hal::CameraFrame f;
      if (!c.ready.pop(f)) continue;
      any = true;
      hook_->on_frame(static_cast<CameraId>(w), f, measurements_);
      // `returned` holds as many frames as `ready`, so this only waits if the capture thread is
      // restarting its camera.
      while (!c.returned.push(f) && !stop_vision_.load(std::memory_order_relaxed)) sleep_us(1000);
    }
    const TimeUs now = clock_.now_us();
    if (now >= next_health) {
      next_health = now + 50000;
      for (int w = 0; w < 2; ++w) {
        const CameraHealth h = health(static_cast<CameraId>(w), now);
        if (h.present && h.healthy != reported_healthy[w]) {
          reported_healthy[w] = h.healthy;
          hook_->on_camera_health(static_cast<CameraId>(w), h);
        }
      }
    }
    if (!any) sleep_us(1000);
  }
}

CameraHealth CameraThreads::health(CameraId which, TimeUs now) const {
  const Channel& c = ch_[static_cast<int>(which)];
  CameraHealth h;
  h.present = c.camera != nullptr;
  h.frames = c.frames.load(std::memory_order_relaxed);
  h.dropped = c.dropped.load(std::memory_order_relaxed);
  h.restarts = c.restarts.load(std::memory_order_relaxed);
  h.errors = c.errors.load(std::memory_order_relaxed);
  h.last_frame_us = c.last_frame_us.load(std::memory_order_relaxed);
  h.age_us = h.last_frame_us < 0 ? -1 : now - h.last_frame_us;
  h.healthy = h.present && h.last_frame_us >= 0 && h.age_us <= cfg_.stale_us[static_cast<int>(which)];
  return h;
}

// --- HardwareLoop -------------------------------------------------------------------------

TimeUs LoopStats::read_to_motor_quantile_us(double q) const {
  std::uint64_t total = 0;
  for (std::uint32_t c : read_to_motor_hist) total += c;
  if (total == 0) return -1;
  const double want = q * static_cast<double>(total);
  std::uint64_t seen = 0;
  for (int i = 0; i < kLatencyBins; ++i) {
    seen += read_to_motor_hist[i];
    if (static_cast<double>(seen) >= want) return (i + 1) * kLatencyBinUs;
  }
  return kLatencyBins * kLatencyBinUs;
}

HardwareLoop::HardwareLoop(FlightStack& stack, const HardwareDevices& dev, const HardwareLoopConfig& cfg)
    : stack_(stack), dev_(dev), cfg_(cfg) {
  if (cfg_.navboard_timeout_us > FlightStack::kWatchdogPeriodUs) cfg_.navboard_timeout_us = FlightStack::kWatchdogPeriodUs;
  if (cfg_.navboard_timeout_us < 1000) cfg_.navboard_timeout_us = 1000;
}

bool HardwareLoop::init(char* message, std::size_t cap) {
  message[0] = '\0';
  if (dev_.clock == nullptr || dev_.delay == nullptr || dev_.navboard == nullptr) {
    std::snprintf(message, cap, "the hardware loop needs a clock, a delay and the navboard");
    return false;
  }
  // Motors first: the navboard streams from its start command on, and its first packets should
  // not wait in the tty while the motor controllers answer.
  if (dev_.motors != nullptr) {
    motor_init_ = dev_.motors->init();
    if (!motor_init_.ok) {
      std::snprintf(message, cap, "%s", motor_init_.message);
      return false;
    }
  }
  sensors::Bmp180Calibration baro;
  nav_init_ = dev_.navboard->init(baro);
  if (!nav_init_.started) {
    std::snprintf(message, cap, "%s", nav_init_.message);
    return false;
  }
  sensors::NavboardCalibration& cal = stack_.navboard_calibration();
  cal.baro = baro;
  cal.baro_valid = nav_init_.baro_valid;
  if (!nav_init_.baro_valid) std::snprintf(message, cap, "warning: barometer disabled: %s", nav_init_.message);
  const TimeUs now = dev_.clock->now_us();
  stack_.start(now);
  next_battery_us_ = now;
  next_fault_us_ = now;
  next_navboard_restart_us_ = now;
  update_leds();
  return true;
}

void HardwareLoop::step() {
  ++stats_.iterations;
  const int n = dev_.navboard->read(buf_, sizeof buf_, cfg_.navboard_timeout_us);
  std::size_t len = 0;
  if (n > 0) {
    len = static_cast<std::size_t>(n);
    stats_.navboard_bytes += len;
  } else if (n == 0) {
    ++stats_.read_timeouts;
  } else {
    // A failing tty returns at once; wait as long as a timeout would, so the flight manager
    // still runs at the watchdog rate and the loop does not spin.
    ++stats_.read_errors;
    dev_.delay->sleep_us(cfg_.navboard_timeout_us);
  }
  const TimeUs t = dev_.clock->now_us();
  const std::uint64_t ticks_before = stack_.ticks();
  std::uint8_t motor[FlightStack::kMaxMotorBytesPerTick];
  const std::size_t m = stack_.on_navboard_bytes(buf_, len, t, motor, sizeof motor);
  if (m > 0 && stack_.ticks() == ticks_before) ++stats_.watchdog_runs;
  if (vision_ != nullptr && stack_.ticks() != ticks_before) vision_->on_ekf_state(stack_.ekf().state());
  if (m > 0 && dev_.motors != nullptr) {
    if (dev_.motors->write_speed_command(motor) < 0) {
      ++stats_.motor_write_errors;
    } else {
      ++stats_.motor_commands;
      const TimeUs dt = dev_.clock->now_us() - t;
      stats_.sum_read_to_motor_us += dt;
      if (dt > stats_.max_read_to_motor_us) stats_.max_read_to_motor_us = dt;
      const TimeUs bin = dt / LoopStats::kLatencyBinUs;
      ++stats_.read_to_motor_hist[bin < LoopStats::kLatencyBins - 1 ? bin : LoopStats::kLatencyBins - 1];
    }
  }
  if (recorder_ != nullptr) {
    flightlog::TickInPayload in;
    in.navboard_bytes = static_cast<std::uint32_t>(len);
    in.battery_volts = last_battery_volts_;
    in.flags = (last_battery_valid_ ? flightlog::kTickBatteryValid : 0u) |
               (fault_active_ ? flightlog::kTickMotorCutout : 0u);
    recorder_->tick_in(t, in, buf_, len);
    const TimeUs dt = dev_.clock->now_us() - t;
    recorder_->tick_out(t, motor, m, static_cast<std::uint32_t>(dt), 0, 0, stack_.debug_record());
  }
  housekeeping(dev_.clock->now_us());
}

void HardwareLoop::housekeeping(TimeUs now) {
  // What this pass applied, for the log's housekeeping tick (replay applies it in this order).
  // The queue holds at most 32, so this pass applies at most that many.
  AuxMeasurement applied[32];
  std::uint16_t n_applied = 0;
  bool applied_other = false;
  if (measurements_ != nullptr) {
    AuxMeasurement a;
    while (measurements_->pop(a)) {
      if (n_applied < sizeof applied / sizeof applied[0]) applied[n_applied++] = a;
      if (stack_.on_aux_measurement(a)) {
        ++stats_.measurements_applied;
      } else {
        ++stats_.measurements_rejected;
      }
    }
  }
  if (dev_.battery != nullptr && now >= next_battery_us_) {
    next_battery_us_ = now + cfg_.battery_period_us;
    sensors::BatterySample b;
    dev_.battery->read(b);
    ++stats_.battery_reads;
    if (!b.valid) ++stats_.battery_invalid;
    stack_.on_battery(b);
    last_battery_volts_ = b.volts;
    last_battery_valid_ = b.valid;
    applied_other = true;
  }
  if (dev_.motors != nullptr && now >= next_fault_us_) {
    next_fault_us_ = now + cfg_.fault_period_us;
    ++stats_.fault_reads;
    const int f = dev_.motors->fault();
    if (f < 0) {
      // Unknown is not a fault: the motors keep running, the error is counted.
      ++stats_.fault_read_errors;
    } else {
      const bool active = f == 1;
      if (active && !fault_active_) ++stats_.fault_events;
      fault_active_ = active;
      stack_.on_motor_cutout(active);
      applied_other = true;
      // On the ground a latched fault (from a past stall, or from power-up) is cleared, so it
      // does not keep refusing the arm; in the air it stands and the flight manager cuts.
      if (active && stack_.flight().mode() == control::FlightMode::kDisarmed && dev_.motors->reset_fault_latch())
        ++stats_.fault_latch_resets;
    }
    dev_.motors->drain_input();
  }
  if (recorder_ != nullptr && (n_applied > 0 || applied_other)) {
      flightlog::TickInPayload in;
    in.battery_volts = last_battery_volts_;
    in.flags = flightlog::kTickHousekeeping | (last_battery_valid_ ? flightlog::kTickBatteryValid : 0u) |
               (fault_active_ ? flightlog::kTickMotorCutout : 0u);
    in.n_datagrams = n_applied;
    recorder_->tick_in(now, in, nullptr, 0);
    for (std::uint16_t i = 0; i < n_applied; ++i) {
      std::uint8_t b[simchan::kAuxSize];
      recorder_->datagram(false, now, hal::lockstep::Channel::kAux, b, simchan::encode_aux(applied[i], b));
    }
  }
  if (link_ != nullptr) link_->poll(stack_, now);
  if (landing_to_stop_ && !stack_.flight().in_flight()) finished_ = true;
  if (stack_.flight().mode() == control::FlightMode::kDisarmed &&
      now - stack_.flight_inputs().last_navboard_us > cfg_.navboard_restart_after_us && now >= next_navboard_restart_us_)
    restart_navboard(now);
  update_leds();
}

void HardwareLoop::restart_navboard(TimeUs now) {
  ++stats_.navboard_restarts;
  next_navboard_restart_us_ = now + cfg_.navboard_restart_interval_us;
  sensors::Bmp180Calibration baro;
  nav_init_ = dev_.navboard->init(baro);
  sensors::NavboardCalibration& cal = stack_.navboard_calibration();
  cal.baro = baro;
  cal.baro_valid = nav_init_.baro_valid;
}

void HardwareLoop::update_leds() {
  if (dev_.motors == nullptr) return;
  using control::FlightMode;
  const FlightMode mode = stack_.flight().mode();
  // 0: disarmed (all green), 1: armed or flying (front green, rear red: which way is forward),
  // 2: emergency or a failsafe (all red). LED i belongs to motor i + 1 (not checked on a drone).
  int key = 0;
  if (mode == FlightMode::kEmergency || stack_.flight().active_failsafes() != 0) {
    key = 2;
  } else if (mode != FlightMode::kDisarmed) {
    key = 1;
  }
  if (key == led_mode_) return;
  led_mode_ = key;
  using sensors::LedColor;
  LedColor leds[4];
  for (int i = 0; i < 4; ++i) {
    const bool front = i == 0 || i == 1;
    leds[i] = key == 0 ? LedColor::kGreen : (key == 2 ? LedColor::kRed : (front ? LedColor::kGreen : LedColor::kRed));
  }
  if (dev_.motors->set_leds(leds) == 0) ++stats_.led_commands;
}

void HardwareLoop::request_stop() {
  ++stop_requests_;
  if (stop_requests_ == 1 && stack_.flight().in_flight() && stack_.flight().land().accepted) {
    landing_to_stop_ = true;
    return;
  }
  finished_ = true;
}

void HardwareLoop::shutdown() {
  if (dev_.motors != nullptr) {
    const std::uint16_t zero[4] = {0, 0, 0, 0};
    dev_.motors->write_pwm(zero);
    dev_.motors->write_pwm(zero);
  }
  if (dev_.navboard != nullptr) dev_.navboard->stop();
}

// --- the program ----------------------------------------------------------------------------

namespace {

volatile sig_atomic_t g_signals = 0;

void on_signal(int) { g_signals = g_signals + 1; }

void install_signal_handlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void make_realtime() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    std::fprintf(stderr, "stairpilot-fw: warning: mlockall: %s (page faults may delay the loop)\n", std::strerror(errno));
  sched_param p{};
  p.sched_priority = 40;
  // pthread_setschedparam, not sched_setscheduler: musl implements only the former.
  const int r = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (r != 0) std::fprintf(stderr, "stairpilot-fw: warning: SCHED_FIFO: %s (running at normal priority)\n", std::strerror(r));
}

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: stairpilot-fw --hal ardrone2 [options]\n"
               "\n"
               "Runs on the AR.Drone 2.0 with Parrot's program stopped: navboard, motors, battery\n"
               "and cameras through the kernel's devices.\n"
               "\n"
               "  --navboard TTY   navboard serial port (default /dev/ttyO1)\n"
               "  --motors TTY     motor serial port (default /dev/ttyO0)\n"
               "  --gpio DEV       Parrot GPIO device, or 'none' (default /dev/gpio)\n"
               "  --i2c DEV        I2C bus of the battery monitor, or 'none' (default /dev/i2c-1)\n"
               "  --front DEV      front camera, or 'none' (default /dev/video1)\n"
               "  --bottom DEV     bottom camera, or 'none' (default /dev/video2)\n"
               "  --no-motors      bench mode: the motors are neither started nor commanded\n"
               "  --no-realtime    do not lock memory or ask for SCHED_FIFO\n"
               "  --camera-check   only run the cameras and print their statistics\n"
               "  --udp-port N     MAVLink port to listen on (default 14555)\n"
               "  --peer HOST[:P]  also send telemetry there from the start (default port 14550)\n"
               "  --signing-key FILE  the 32-byte MAVLink signing key as 64 hex digits (docs/link.md)\n"
               "  --navboard-calibration FILE  IMU, magnetometer and sonar constants written by\n"
               "                   `stairpilot calibrate imu` (docs/calibration.md); default: built-in\n"
               "  --use-mag        yaw from the magnetometer; needs that file's trusted \"mag\" section\n"
               "  --no-link        no MAVLink endpoint (bench tests)\n"
               "  --vision LIST    onboard vision: off (default), flow, slam or flow,slam (bottom-camera\n"
               "                   velocity / front-camera SLAM pose into the EKF; docs/slam.md)\n"
               "  --run-for S      stop after S seconds\n"
               "  --log DIR        record the flight log in DIR (docs/flight-log.md; default\n"
               "                   /data/video/stairpilot/logs when /data/video exists)\n"
               "  --no-log         no flight log\n"
               "  --help           this text\n"
               "\n"
               "SIGINT/SIGTERM: on the ground the program stops; in flight the first signal lands\n"
               "and the program stops once the drone is down, a second one cuts the motors.\n");
}

const char* device_arg(const char* v) { return std::strcmp(v, "none") == 0 ? nullptr : v; }

// Counts frames and their mean luma, to see from a shell that the cameras deliver images.
class CheckHook final : public VisionHook {
 public:
  void on_frame(CameraId which, const hal::CameraFrame& f, MeasurementQueue&) override {
    std::uint64_t sum = 0;
    std::uint32_t n = 0;
    for (int y = 0; y < f.height; y += 8) {
      const std::uint8_t* row = f.uyvy + static_cast<std::ptrdiff_t>(y) * f.stride_bytes;
      for (int x = 0; x < f.width; x += 8) {
        sum += row[2 * x + 1];
        ++n;
      }
    }
    luma_[static_cast<int>(which)].store(n ? static_cast<std::uint32_t>(sum / n) : 0, std::memory_order_relaxed);
  }
  void on_camera_health(CameraId which, const CameraHealth& h) override {
    std::fprintf(stderr, "stairpilot-fw: %s camera %s\n", to_string(which), h.healthy ? "delivers frames" : "stalled");
  }
  std::uint32_t luma(CameraId which) const { return luma_[static_cast<int>(which)].load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint32_t> luma_[2] = {};
};

int camera_check(Ardrone2Board& board, const Ardrone2Options& opt) {
  static CheckHook hook;
  static CameraThreads pipeline(board.clock(), &hook);
  pipeline.start(board.front_camera(), board.bottom_camera());
  const TimeUs t0 = board.clock().now_us();
  const TimeUs end = t0 + from_seconds(opt.run_for_s > 0 ? opt.run_for_s : 5.0);
  std::uint32_t last[2] = {0, 0};
  while (g_signals == 0 && board.clock().now_us() < end) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const TimeUs now = board.clock().now_us();
    for (int w = 0; w < 2; ++w) {
      const CameraId id = static_cast<CameraId>(w);
      const CameraHealth h = pipeline.health(id, now);
      if (!h.present) continue;
      std::printf("%s: %u frames (+%u), %u restarts, %u errors, mean luma %u, %s\n", to_string(id), h.frames,
                  h.frames - last[w], h.restarts, h.errors, hook.luma(id), h.healthy ? "ok" : "STALLED");
      last[w] = h.frames;
    }
    std::fflush(stdout);
  }
  pipeline.stop();
  for (const hal::V4l2Camera* c : {board.front_v4l2(), board.bottom_v4l2()}) {
    if (c == nullptr) continue;
    const hal::CameraStats& s = c->stats();
    std::printf("%s camera: buffer layout %s, skipped %u, corrupt %u, timeouts %u, EINTR %u, driver drops %u%s%s\n",
                c->config().name, hal::v4l2::to_string(c->buffer_abi()), s.skipped.load(), s.corrupt.load(),
                s.timeouts.load(), s.interrupted.load(), s.sequence_gaps.load(), c->error()[0] ? ", last error: " : "",
                c->error());
  }
  return 0;
}

// The MAVLink endpoint over UDP, polled from the main loop between navboard packets: the
// same LinkBridge the simulator backend and `--link-only` use.
class UdpLink final : public LinkHook {
 public:
  explicit UdpLink(FlightStack& stack) : bridge_(stack) {}

  // 0, or the exit code: 2 for a bad key file or address, 1 when the port cannot be bound.
  int open(const Ardrone2Options& opt, TimeUs now, char* msg, std::size_t cap) {
    if (opt.signing_key_file != nullptr) {
      link::SigningKey key;
      if (!read_key(opt.signing_key_file, key, msg, cap)) return 2;
      bridge_.set_signing_key(key);
    }
    if (opt.peer_host != nullptr) {
      in_addr a{};
      if (inet_pton(AF_INET, opt.peer_host, &a) != 1) {
        std::snprintf(msg, cap, "'%s' is not an IPv4 address", opt.peer_host);
        return 2;
      }
      fixed_peer_ = (static_cast<std::uint64_t>(ntohl(a.s_addr)) << 16) | opt.peer_port;
      bridge_.endpoint().set_default_peer(fixed_peer_);
    }
    const int r = udp_.open(opt.udp_port);
    if (r < 0) {
      std::snprintf(msg, cap, "cannot bind UDP port %u: %s", opt.udp_port, std::strerror(-r));
      return 1;
    }
    // No battery-backed clock on the drone: the wall clock is the signing time's best start
    // (docs/link.md, "Replay after reboot").
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    const std::int64_t unix_us = static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
    bridge_.set_signing_time(link::signing_timestamp_from_unix_us(unix_us), now);
    return 0;
  }

  void poll(FlightStack&, TimeUs now) override {
    for (int i = 0; i < 8; ++i) {
      std::uint64_t peer = 0;
      const int n = udp_.recv_from(rx_, sizeof rx_, 0, peer);
      if (n <= 0) break;
      bridge_.on_datagram(rx_, static_cast<std::size_t>(n), peer, now);
    }
    bridge_.update(now);
    while (bridge_.poll(now, out_)) {
      const std::uint64_t to = out_.peer != link::kNoPeer ? out_.peer : fixed_peer_;
      if (to != 0) udp_.send_to(to, out_.data, out_.len);
    }
  }

 private:
  static bool read_key(const char* path, link::SigningKey& key, char* msg, std::size_t cap) {
    std::FILE* f = std::fopen(path, "r");
    if (f == nullptr) {
      std::snprintf(msg, cap, "cannot open the signing key '%s': %s", path, std::strerror(errno));
      return false;
    }
    char text[160];
    const std::size_t n = std::fread(text, 1, sizeof text - 1, f);
    std::fclose(f);
    text[n] = '\0';
    std::size_t b = 0, e = n;
    while (b < e && (text[b] == ' ' || text[b] == '\n' || text[b] == '\r' || text[b] == '\t')) ++b;
    while (e > b && (text[e - 1] == ' ' || text[e - 1] == '\n' || text[e - 1] == '\r' || text[e - 1] == '\t')) --e;
    if (!link::parse_signing_key_hex(text + b, e - b, key)) {
      std::snprintf(msg, cap, "the signing key '%s' is not 64 hex digits", path);
      return false;
    }
    return true;
  }

  LinkBridge bridge_;
  hal::UdpPort udp_;
  std::uint64_t fixed_peer_ = 0;
  std::uint8_t rx_[2048];
  link::OutDatagram out_;
};

void print_stats(const HardwareLoop& loop) {
  const LoopStats& s = loop.stats();
  std::fprintf(stderr,
               "stairpilot-fw: %" PRIu64 " navboard bytes, %" PRIu64 " read timeouts, %" PRIu64 " read errors, %" PRIu64
               " watchdog runs, %" PRIu64 " motor commands (%" PRIu64 " failed), read-to-motor median <= %lld us max %lld us, %" PRIu64
               " battery reads (%" PRIu64 " invalid), %" PRIu64 " motor faults, %" PRIu64 " navboard restarts\n",
               s.navboard_bytes, s.read_timeouts, s.read_errors, s.watchdog_runs, s.motor_commands, s.motor_write_errors,
               static_cast<long long>(s.read_to_motor_quantile_us(0.5)), static_cast<long long>(s.max_read_to_motor_us),
               s.battery_reads, s.battery_invalid, s.fault_events,
               s.navboard_restarts);
}

}  // namespace

int run_ardrone2(const Ardrone2Options& opt, VisionHook* vision, LinkHook* link) {
  // Static storage: the flight stack and the device objects are large, and the drone's stack small.
  static FlightStack stack;
  static Ardrone2Board board(hal::system_device_ops());
  install_signal_handlers();
  char msg[512];
  // The calibration before any device: a bad file stops here, with the drone untouched. The
  // barometer's constants are not in it; the navboard gives them at start-up (loop.init).
  if (opt.navboard_calibration != nullptr) {
    const sensors::CalibrationFileResult r = sensors::load_navboard_calibration(opt.navboard_calibration, stack.navboard_calibration());
    if (!r.ok) {
      std::fprintf(stderr, "stairpilot-fw: %s\n", r.message);
      return 2;
    }
    const sensors::NavboardCalibration& c = stack.navboard_calibration();
    std::fprintf(stderr, "stairpilot-fw: navboard calibration from %s:%s%s%s%s%s%s\n", opt.navboard_calibration,
                 (r.sections & sensors::kCalGyro) ? " gyro" : "", (r.sections & sensors::kCalAccel) ? " accel" : "",
                 (r.sections & sensors::kCalMag) ? (c.mag_trusted ? " mag (trusted)" : " mag (not trusted)") : "",
                 (r.sections & sensors::kCalSonar) ? " sonar" : "",
                 (r.sections & sensors::kCalImuTemperature) ? " imu_temperature" : "",
                 r.sections == 0 ? " no sections (defaults kept)" : "");
  }
  if (opt.use_mag) {
    if (opt.navboard_calibration == nullptr || !stack.navboard_calibration().mag_trusted) {
      std::fprintf(stderr, "stairpilot-fw: --use-mag needs a --navboard-calibration file with a trusted \"mag\" section "
                           "(`stairpilot calibrate imu` writes one from a rotation recording, docs/calibration.md)%s%s\n",
                   opt.navboard_calibration != nullptr ? "; not so in " : "",
                   opt.navboard_calibration != nullptr ? opt.navboard_calibration : "");
      return 2;
    }
    std::fprintf(stderr, "stairpilot-fw: yaw from the magnetometer (--use-mag)\n");
  }
  stack.set_use_mag(opt.use_mag);
  if (!board.open(opt, msg, sizeof msg)) {
    std::fprintf(stderr, "stairpilot-fw: %s", msg);
    return 1;
  }
  if (msg[0] != '\0') std::fprintf(stderr, "stairpilot-fw: %s", msg);
  if (opt.camera_check) return camera_check(board, opt);

  // The link first: a bad key file stops here, before anything on the drone moved.
  static UdpLink udp_link(stack);
  if (link == nullptr && opt.link) {
    const int r = udp_link.open(opt, board.clock().now_us(), msg, sizeof msg);
    if (r != 0) {
      std::fprintf(stderr, "stairpilot-fw: %s\n", msg);
      return r;
    }
    link = &udp_link;
    std::fprintf(stderr, "stairpilot-fw: MAVLink on UDP %u\n", opt.udp_port);
  }
  static HardwareLoop loop(stack, board.devices());
  if (!loop.init(msg, sizeof msg)) {
    std::fprintf(stderr, "stairpilot-fw: %s\n", msg);
    return 1;
  }
  // A flight without a log is still a flight: a log that cannot be opened is only a warning.
  static FlightRecorder recorder;
  const char* log_dir = opt.log_dir;
  struct stat data_st {};
  if (log_dir == nullptr && opt.log && ::stat("/data/video", &data_st) == 0 && S_ISDIR(data_st.st_mode))
    log_dir = FlightRecorder::kDroneLogDir;
  if (opt.log && log_dir != nullptr) {
    char err[256];
    if (recorder.open(log_dir, "stairpilot-fw --hal ardrone2", "hardware-loop-1", err, sizeof err)) {
      loop.set_recorder(&recorder);
      std::fprintf(stderr, "stairpilot-fw: flight log %s\n", recorder.path());
    } else {
      std::fprintf(stderr, "stairpilot-fw: warning: no flight log: %s\n", err);
    }
  }
  if (msg[0] != '\0') std::fprintf(stderr, "stairpilot-fw: %s\n", msg);
  // Onboard vision, unless the caller brought its own hook: allocated once, here.
  static std::unique_ptr<OnboardVision> onboard;
  static std::unique_ptr<OnboardVisionHook> onboard_hook;
  if (vision == nullptr && opt.vision.any()) {
    onboard = std::make_unique<OnboardVision>(opt.vision, vision::VisionPipeline::Mode::kThreaded);
    onboard_hook = std::make_unique<OnboardVisionHook>(*onboard, board.clock());
    vision = onboard_hook.get();
    loop.set_vision(onboard.get());
    std::fprintf(stderr, "stairpilot-fw: onboard vision: %s (%.1f MB)\n", to_string(opt.vision),
                 vision::VisionPipeline::memory_bytes() / 1048576.0);
  }
  static CameraThreads pipeline(board.clock(), vision);
  pipeline.start(board.front_camera(), board.bottom_camera());
  loop.set_measurements(&pipeline.measurements());
  loop.set_link(link);
  // After the camera threads exist, so that they keep the normal policy.
  if (opt.realtime) make_realtime();

  const TimeUs end = opt.run_for_s > 0 ? board.clock().now_us() + from_seconds(opt.run_for_s) : -1;
  int handled = 0;
  bool timed_out = false;
  while (!loop.finished()) {
    loop.step();
    const int s = g_signals;
    while (handled < s) {
      ++handled;
      loop.request_stop();
    }
    if (end >= 0 && !timed_out && board.clock().now_us() >= end) {
      timed_out = true;
      loop.request_stop();
    }
  }
  loop.shutdown();
  pipeline.stop();
  loop.set_recorder(nullptr);
  if (recorder.is_open()) {
    recorder.close();
    const flightlog::WriterStats st = recorder.stats();
    std::fprintf(stderr, "stairpilot-fw: flight log %s: %" PRIu64 " bytes, %" PRIu64 " records dropped, %u fsyncs (max %u us)%s%s\n",
                 recorder.path(), st.file_bytes, st.dropped_records, st.fsyncs, st.max_fsync_us,
                 recorder.error()[0] ? ", " : "", recorder.error());
  }
  print_stats(loop);
  return 0;
}

int run_ardrone2_cli(int argc, char** argv) {
  Ardrone2Options opt;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const bool has_value = i + 1 < argc;
    if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) {
      print_usage(stdout);
      return 0;
    } else if (std::strcmp(a, "--navboard") == 0 && has_value) {
      opt.navboard_tty = argv[++i];
    } else if (std::strcmp(a, "--motors") == 0 && has_value) {
      opt.motor_tty = argv[++i];
    } else if (std::strcmp(a, "--gpio") == 0 && has_value) {
      opt.gpio = device_arg(argv[++i]);
    } else if (std::strcmp(a, "--i2c") == 0 && has_value) {
      opt.i2c = device_arg(argv[++i]);
    } else if (std::strcmp(a, "--front") == 0 && has_value) {
      opt.front = device_arg(argv[++i]);
    } else if (std::strcmp(a, "--bottom") == 0 && has_value) {
      opt.bottom = device_arg(argv[++i]);
    } else if (std::strcmp(a, "--no-motors") == 0) {
      opt.motors = false;
    } else if (std::strcmp(a, "--no-realtime") == 0) {
      opt.realtime = false;
    } else if (std::strcmp(a, "--camera-check") == 0) {
      opt.camera_check = true;
    } else if (std::strcmp(a, "--udp-port") == 0 && has_value) {
      const long port = std::strtol(argv[++i], nullptr, 10);
      if (port <= 0 || port > 65535) {
        std::fprintf(stderr, "stairpilot-fw: --udp-port needs a port number, not '%s'\n", argv[i]);
        return 2;
      }
      opt.udp_port = static_cast<std::uint16_t>(port);
    } else if (std::strcmp(a, "--peer") == 0 && has_value) {
      static char host[64];
      const char* v = argv[++i];
      const char* colon = std::strchr(v, ':');
      const std::size_t len = colon ? static_cast<std::size_t>(colon - v) : std::strlen(v);
      if (len == 0 || len >= sizeof host) {
        std::fprintf(stderr, "stairpilot-fw: --peer needs HOST[:PORT], not '%s'\n", v);
        return 2;
      }
      std::memcpy(host, v, len);
      host[len] = '\0';
      opt.peer_host = host;
      if (colon) {
        const long port = std::strtol(colon + 1, nullptr, 10);
        if (port <= 0 || port > 65535) {
          std::fprintf(stderr, "stairpilot-fw: --peer port '%s' is not a port number\n", colon + 1);
          return 2;
        }
        opt.peer_port = static_cast<std::uint16_t>(port);
      }
    } else if (std::strcmp(a, "--signing-key") == 0 && has_value) {
      opt.signing_key_file = argv[++i];
    } else if (std::strcmp(a, "--navboard-calibration") == 0 && has_value) {
      opt.navboard_calibration = argv[++i];
    } else if (std::strcmp(a, "--use-mag") == 0) {
      opt.use_mag = true;
    } else if (std::strcmp(a, "--log") == 0 && has_value) {
      opt.log_dir = argv[++i];
    } else if (std::strcmp(a, "--no-log") == 0) {
      opt.log = false;
    } else if (std::strcmp(a, "--no-link") == 0) {
      opt.link = false;
    } else if (std::strcmp(a, "--vision") == 0 && has_value) {
      if (!parse_vision_sources(argv[++i], &opt.vision)) {
        std::fprintf(stderr, "stairpilot-fw: --vision '%s': expected off, flow, slam or flow,slam\n", argv[i]);
        return 2;
      }
    } else if (std::strcmp(a, "--run-for") == 0 && has_value) {
      char* end = nullptr;
      opt.run_for_s = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0' || !(opt.run_for_s > 0)) {
        std::fprintf(stderr, "stairpilot-fw: --run-for needs a positive number of seconds, not '%s'\n", argv[i]);
        return 2;
      }
    } else {
      std::fprintf(stderr, "stairpilot-fw: --hal ardrone2: unknown or incomplete argument '%s' (try --help)\n", a);
      return 2;
    }
  }
  return run_ardrone2(opt);
}

}  // namespace sp::app
