// The ardrone2 backend's serial code against the simulator's boards through pseudo-terminals.
//
// On one side the firmware's own tty code (hal::TtyPort opened like /dev/ttyO1 and /dev/ttyO0,
// NavboardLink, MotorLink, HardwareLoop); on the other side, a thread that runs the simulator
// in real time: what the firmware writes to the navboard pty goes to Simulator::write_navboard_bytes,
// what the simulated navboard emits goes back through the pty, what the firmware writes to the
// motor pty goes to Simulator::set_motor_bytes. GPIO is Parrot's /dev/gpio double
// (tests/firmware/hal/fake_devices.hpp) driven through the real ParrotGpio; the thread reads
// the select and reset lines from it, as the boards see them.
//
// The simulator has no model of the motor controllers' start-up replies, so the thread answers
// for them as PLATFORM.md describes (E0 00 to 0xE0 and one byte to the id while that controller
// alone is selected; one byte to 0xA0 while all are), and records which lines were selected
// when each byte arrived.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/app/run_ardrone2.hpp"
#include "firmware/hal/ardrone2/gpio.hpp"
#include "firmware/hal/ardrone2/motor_link.hpp"
#include "firmware/hal/ardrone2/navboard_link.hpp"
#include "firmware/hal/posix/posix_hal.hpp"
#include "host/sim/simulator.hpp"
#include "tests/firmware/hal/fake_devices.hpp"

namespace sp {
namespace {

sim::Scenario landed_scene() {
  sim::Scenario sc;
  sc.room.min = {-3, -3, 0};
  sc.room.max = {3, 3, 3};
  return sc;
}

void make_raw(int fd) {
  termios t{};
  if (tcgetattr(fd, &t) == 0) {
    cfmakeraw(&t);
    tcsetattr(fd, TCSANOW, &t);
  }
}

// Records every byte read through it (what the firmware received).
class TeePort final : public hal::SerialPort {
 public:
  explicit TeePort(hal::SerialPort& inner) : inner_(inner) {}
  int read(std::uint8_t* buf, std::size_t cap, TimeUs timeout_us) override {
    const int n = inner_.read(buf, cap, timeout_us);
    if (n > 0) bytes.insert(bytes.end(), buf, buf + n);
    return n;
  }
  int write(const std::uint8_t* buf, std::size_t len) override { return inner_.write(buf, len); }
  std::vector<std::uint8_t> bytes;

 private:
  hal::SerialPort& inner_;
};

// The simulator's boards on the far side of two ptys, stepped in real time by a thread.
class SimBoards {
 public:
  struct Options {
    bool corrupt_calibration = false;  // replace the 22-byte block with 0xFF bytes
    int dead_motor = 0;                // 1..4: that controller never answers
    bool reset_line = true;            // false: the board runs whatever GPIO 177 does (no GPIO)
  };

  SimBoards(test::FakeDeviceOps& gpio, const Options& o) : gpio_(gpio), opt_(o), sim_(landed_scene(), 11, sim_options()) {
    if (openpty(&nav_master_, &nav_slave_, nullptr, nullptr, nullptr) != 0 ||
        openpty(&mot_master_, &mot_slave_, nullptr, nullptr, nullptr) != 0)
      return;
    for (int fd : {nav_master_, nav_slave_, mot_master_, mot_slave_}) make_raw(fd);
    // The pump polls both masters; it must never block on one.
    for (int fd : {nav_master_, mot_master_}) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    nav_path_ = ttyname(nav_slave_);
    mot_path_ = ttyname(mot_slave_);
  }
  ~SimBoards() {
    stop();
    for (int fd : {nav_master_, nav_slave_, mot_master_, mot_slave_})
      if (fd >= 0) ::close(fd);
  }
  bool ok() const { return !nav_path_.empty() && !mot_path_.empty(); }
  const std::string& navboard_path() const { return nav_path_; }
  const std::string& motor_path() const { return mot_path_; }

  void start() {
    running_ = true;
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    if (!running_) return;
    running_ = false;
    thread_.join();
    // The program's last command (the stop it sends on exit) can still be on its way: the tty
    // layer hands bytes to the master side asynchronously, and a loaded machine delays that
    // beyond the thread's last read. Take what arrives within 100 ms of the last byte.
    std::uint8_t buf[256];
    pollfd p{nav_master_, POLLIN, 0};
    while (::poll(&p, 1, 100) > 0) {
      const ssize_t n = ::read(nav_master_, buf, sizeof buf);
      if (n <= 0) break;
      if (opt_.reset_line && gpio_.gpio_level(hal::ardrone2::kGpioNavboardReset) != 1) {
        bytes_lost_in_reset += static_cast<std::size_t>(n);
      } else {
        navboard_commands.insert(navboard_commands.end(), buf, buf + n);
      }
    }
  }
  // The navboard stops talking (a failed board): nothing reaches the firmware.
  void silence_navboard(bool on) { silent_ = on; }

  template <class F>
  auto with_sim(F&& f) {
    std::lock_guard<std::mutex> l(m_);
    return f(sim_);
  }

  // What crossed the ptys, filled by the thread (read after stop(), or under with_sim).
  std::vector<std::uint8_t> navboard_emitted;    // simulator -> firmware
  std::vector<std::uint8_t> navboard_commands;   // firmware -> simulator
  std::size_t bytes_lost_in_reset = 0;           // written while GPIO 177 held the board in reset
  struct MotorByte {
    std::uint8_t byte;
    int selected_mask;  // bit m: motor m + 1 selected (its line low) when the byte arrived
  };
  std::vector<MotorByte> motor_bytes;

 private:
  static sim::SimulatorOptions sim_options() {
    sim::SimulatorOptions o;
    o.navboard_autostart = false;  // silent until the firmware's start command, like the board
    return o;
  }
  int selected_mask() const {
    int mask = 0;
    for (int m = 0; m < 4; ++m)
      if (gpio_.gpio_level(sensors::kGpioMotorSelect1 + m) == 0) mask |= 1 << m;
    return mask;
  }

  void run() {
    std::uint8_t buf[4096];
    TimeUs last = hal::monotonic_us();
    int calibration_left = 0;
    bool expect_id = false;
    while (running_) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      std::lock_guard<std::mutex> l(m_);
      const TimeUs now = hal::monotonic_us();
      sim_.advance(now - last);
      last = now;
      // Firmware -> navboard. A board held in reset hears nothing.
      for (;;) {
        const ssize_t n = ::read(nav_master_, buf, sizeof buf);
        if (n <= 0) break;
        if (opt_.reset_line && gpio_.gpio_level(hal::ardrone2::kGpioNavboardReset) != 1) {
          bytes_lost_in_reset += static_cast<std::size_t>(n);
          continue;
        }
        navboard_commands.insert(navboard_commands.end(), buf, buf + n);
        for (ssize_t i = 0; i < n; ++i)
          if (buf[i] == 0x17) calibration_left += static_cast<int>(sensors::kBmp180CalibrationSize);
        sim_.write_navboard_bytes(buf, static_cast<std::size_t>(n));
      }
      // Navboard -> firmware. Silence drops whole packets, so what does arrive stays packets.
      const std::size_t n = sim_.take_navboard_bytes(buf, sizeof buf);
      std::size_t out = 0;
      for (std::size_t i = 0; i < n; ++i) {
        std::uint8_t b = buf[i];
        if (calibration_left > 0) {
          --calibration_left;
          if (opt_.corrupt_calibration) b = 0xFF;
        } else {
          if (stream_pos_ == 0) dropping_ = silent_;
          stream_pos_ = (stream_pos_ + 1) % sensors::kNavboardPacketSize;
          if (dropping_) continue;
        }
        buf[out++] = b;
      }
      if (out > 0) {
        navboard_emitted.insert(navboard_emitted.end(), buf, buf + out);
        write_all(nav_master_, buf, out);
      }
      // Firmware -> motor controllers, and their start-up replies.
      for (;;) {
        const ssize_t m = ::read(mot_master_, buf, sizeof buf);
        if (m <= 0) break;
        std::uint8_t reply[64];
        std::size_t r = 0;
        const int mask = selected_mask();
        int one = -1;
        for (int k = 0; k < 4; ++k)
          if (mask == (1 << k)) one = k + 1;
        for (ssize_t i = 0; i < m; ++i) {
          const std::uint8_t b = buf[i];
          motor_bytes.push_back({b, mask});
          if (one > 0 && one != opt_.dead_motor && r + 2 <= sizeof reply) {
            if (b == 0xE0) {
              reply[r++] = 0xE0;
              reply[r++] = 0x00;
              expect_id = true;
            } else if (expect_id && b == one) {
              reply[r++] = b;
              expect_id = false;
            }
          } else if (mask == 0xF && b == 0xA0 && opt_.dead_motor == 0 && r < sizeof reply) {
            reply[r++] = 0xA0;
          }
        }
        if (r > 0) write_all(mot_master_, reply, r);
        sim_.set_motor_bytes(buf, static_cast<std::size_t>(m));
      }
    }
  }
  static void write_all(int fd, const std::uint8_t* b, std::size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd, b, n);
      if (w <= 0) return;
      b += w;
      n -= static_cast<std::size_t>(w);
    }
  }

  test::FakeDeviceOps& gpio_;
  Options opt_;
  sim::Simulator sim_;
  std::mutex m_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<bool> silent_{false};
  std::size_t stream_pos_ = 0;  // position in the current 60-byte packet
  bool dropping_ = false;
  int nav_master_ = -1, nav_slave_ = -1, mot_master_ = -1, mot_slave_ = -1;
  std::string nav_path_, mot_path_;
};

struct Rig {
  test::FakeClock unused_clock;  // the GPIO double needs one; nothing here waits on it
  test::FakeDeviceOps gpio_dev{unused_clock};
  hal::ardrone2::ParrotGpio gpio{gpio_dev};
  hal::MonotonicClock clock;
  hal::ardrone2::SystemDelay delay;
  SimBoards boards;
  hal::TtyPort nav_tty, mot_tty;
  TeePort nav{nav_tty};

  explicit Rig(const SimBoards::Options& o = {}) : boards(gpio_dev, o) {}
  ::testing::AssertionResult open() {
    if (!boards.ok()) return ::testing::AssertionFailure() << "openpty failed";
    if (gpio.open() != 0) return ::testing::AssertionFailure() << "gpio double";
    int r = nav_tty.open(boards.navboard_path().c_str(), 460800);
    if (r < 0) return ::testing::AssertionFailure() << "navboard pty: " << std::strerror(-r);
    r = mot_tty.open(boards.motor_path().c_str(), 115200);
    if (r < 0) return ::testing::AssertionFailure() << "motor pty: " << std::strerror(-r);
    boards.start();
    return ::testing::AssertionSuccess();
  }
};

TEST(HardwarePtys, NavboardStartUpIsWhatTheSimulatedBoardExpectsAndItsStreamArrivesByteExact) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  hal::ardrone2::NavboardLink link(rig.nav, &rig.gpio, rig.delay, rig.clock);
  sensors::Bmp180Calibration baro;
  const hal::ardrone2::NavboardInitResult res = link.init(baro);
  ASSERT_TRUE(res.started) << res.message;
  ASSERT_TRUE(res.baro_valid) << res.message;
  EXPECT_EQ(res.attempts, 1);

  // Stream for a second into a flight stack that uses the calibration it was given.
  app::FlightStack stack;
  stack.navboard_calibration().baro = baro;
  stack.navboard_calibration().baro_valid = true;
  stack.start(rig.clock.now_us());
  sensors::NavboardDecoder dec;
  sensors::BaroState baro_state;
  double pressure_sum = 0.0;
  int pressure_n = 0;
  std::uint8_t buf[512], motor[8];
  auto feed = [&](TimeUs timeout) {
    const int n = link.read(buf, sizeof buf, timeout);
    if (n <= 0) return false;
    stack.on_navboard_bytes(buf, static_cast<std::size_t>(n), rig.clock.now_us(), motor, sizeof motor);
    dec.feed_all(buf, static_cast<std::size_t>(n), [&](const sensors::NavboardRaw& raw) {
      const sensors::NavboardSample s = sensors::to_sample(raw, stack.navboard_calibration(), 0, &baro_state);
      if (s.baro_fresh) {
        pressure_sum += s.pressure_pa;
        ++pressure_n;
      }
    });
    return true;
  };
  const TimeUs end = rig.clock.now_us() + kUsPerS;
  while (rig.clock.now_us() < end) feed(app::FlightStack::kWatchdogPeriodUs);
  rig.boards.stop();
  while (feed(50000)) {
  }

  // The firmware's start-up, as the board heard it: stop, calibration, start; nothing while
  // its reset line was low.
  EXPECT_EQ(rig.boards.navboard_commands, (std::vector<std::uint8_t>{0x02, 0x17, 0x01}));
  EXPECT_EQ(rig.boards.bytes_lost_in_reset, 0u);
  const auto gpio_log = rig.gpio_dev.gpio_log();
  ASSERT_GE(gpio_log.size(), 2u);
  EXPECT_EQ(gpio_log[0].pin, 177);
  EXPECT_EQ(gpio_log[0].value, hal::ardrone2::gpio_ioctl::kModeOutputLow);
  EXPECT_EQ(gpio_log[1].pin, 177);
  EXPECT_EQ(gpio_log[1].value, 1) << "reset released";

  // The calibration is the simulated chip's (not the zero block a board without one would send).
  const sensors::Bmp180Calibration sim_cal = rig.boards.with_sim([](sim::Simulator& s) { return s.navboard_calibration().baro; });
  EXPECT_EQ(baro.ac1, sim_cal.ac1);
  EXPECT_EQ(baro.ac4, sim_cal.ac4);
  EXPECT_EQ(baro.md, sim_cal.md);
  EXPECT_NE(baro.ac1, 0);

  // Byte-exact: every byte the simulated board emitted, and nothing else, reached the firmware.
  EXPECT_EQ(rig.nav.bytes.size(), rig.boards.navboard_emitted.size());
  EXPECT_TRUE(rig.nav.bytes == rig.boards.navboard_emitted) << "the streams differ";
  // The simulator's serial model makes bytes readable one by one, so the stream may end inside
  // a packet: that part waits in the decoder.
  const std::size_t stream = rig.boards.navboard_emitted.size() - sensors::kBmp180CalibrationSize;
  EXPECT_GT(dec.packets(), 150u) << "about 200 packets in a second";
  EXPECT_EQ(dec.packets(), stream / sensors::kNavboardPacketSize);
  EXPECT_EQ(dec.trailing_bytes(), stream % sensors::kNavboardPacketSize);
  EXPECT_EQ(dec.bad_checksum(), 0u);
  EXPECT_EQ(dec.seq_gaps(), 0u);
  EXPECT_EQ(stack.navboard_decoder().packets(), dec.packets());

  // The calibration is used: pressures convert to the simulator's atmosphere at the floor
  // (ISA 101325 Pa; the model's noise is 3 Pa and a count of UP is under 2 Pa at OSS 0).
  ASSERT_GT(pressure_n, 40);
  EXPECT_NEAR(pressure_sum / pressure_n, sim::NavboardModel::isa_pressure_pa(0.0), 10.0);
  EXPECT_GT(stack.ekf().health()[estimation::EkfSource::kBaro].accepted, 0u);
}

TEST(HardwarePtys, ACorruptCalibrationIsAskedForAgainAndThenTheBarometerIsOff) {
  SimBoards::Options o;
  o.corrupt_calibration = true;
  Rig rig(o);
  ASSERT_TRUE(rig.open());
  hal::ardrone2::NavboardLink link(rig.nav, &rig.gpio, rig.delay, rig.clock);
  sensors::Bmp180Calibration baro;
  const hal::ardrone2::NavboardInitResult res = link.init(baro);
  rig.boards.stop();
  EXPECT_TRUE(res.started);
  EXPECT_FALSE(res.baro_valid);
  EXPECT_EQ(res.attempts, 3);
  EXPECT_EQ(rig.boards.navboard_commands, (std::vector<std::uint8_t>{0x02, 0x17, 0x17, 0x17, 0x01}));
}

std::vector<std::uint8_t> bytes_of(const std::vector<SimBoards::MotorByte>& v, std::size_t n) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i < n && i < v.size(); ++i) out.push_back(v[i].byte);
  return out;
}

TEST(HardwarePtys, MotorStartUpMatchesTheProtocolAndSpeedsDecodeInTheSimulator) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  hal::ardrone2::MotorLink link(rig.mot_tty, rig.gpio, rig.clock);
  const hal::ardrone2::MotorInitResult res = link.init();
  ASSERT_TRUE(res.ok) << res.message;

  // Intended PWM values that exercise every bit boundary of the 5-byte packet.
  const std::uint16_t patterns[][4] = {{1, 100, 257, 511}, {511, 0, 511, 0}, {0x155, 0xAA, 0x1F0, 0x00F}, {0, 0, 0, 0}};
  int sent = 0;
  for (const auto& p : patterns) {
    ASSERT_EQ(link.write_pwm(p), 0);
    ++sent;
    // Wait until the simulator has applied it (the thread polls every 0.2 ms).
    bool applied = false;
    for (int i = 0; i < 2000 && !applied; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      applied = rig.boards.with_sim([&](sim::Simulator& s) { return s.counters().motor_commands == static_cast<std::uint64_t>(sent); });
    }
    ASSERT_TRUE(applied) << "speed command " << sent << " never reached the simulator";
    const std::array<std::uint16_t, 4> pwm = rig.boards.with_sim([](sim::Simulator& s) { return s.truth().pwm; });
    for (int m = 0; m < 4; ++m) EXPECT_EQ(pwm[m], p[m]) << "pattern " << sent << " motor " << m + 1;
  }
  const sensors::LedColor leds[4] = {sensors::LedColor::kGreen, sensors::LedColor::kGreen, sensors::LedColor::kRed,
                                     sensors::LedColor::kRed};
  ASSERT_EQ(link.set_leds(leds), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  rig.boards.stop();

  // PLATFORM.md's start-up: per motor, it alone selected, 0xE0 then its id; then all selected,
  // 0xA0 five times.
  const std::vector<std::uint8_t> expected = {0xE0, 1, 0xE0, 2, 0xE0, 3, 0xE0, 4, 0xA0, 0xA0, 0xA0, 0xA0, 0xA0};
  ASSERT_GE(rig.boards.motor_bytes.size(), expected.size());
  EXPECT_EQ(bytes_of(rig.boards.motor_bytes, expected.size()), expected);
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_EQ(rig.boards.motor_bytes[i].selected_mask, 1 << (i / 2)) << "byte " << i << " reached only motor " << i / 2 + 1;
  for (std::size_t i = 8; i < 13; ++i) EXPECT_EQ(rig.boards.motor_bytes[i].selected_mask, 0xF);
  // Speed commands went to all four (they stay selected).
  EXPECT_EQ(rig.boards.motor_bytes.back().selected_mask, 0xF);

  const auto& dec = rig.boards.with_sim([](sim::Simulator& s) -> const sensors::MotorStreamDecoder& { return s.motor_decoder(); });
  EXPECT_EQ(dec.speed_packets(), 4u);
  EXPECT_EQ(dec.led_packets(), 1u);
  EXPECT_EQ(dec.bad_packets(), 0u);
  EXPECT_EQ(dec.skipped_bytes(), expected.size()) << "the start-up bytes are no commands";
  EXPECT_EQ(rig.boards.motor_bytes.size(), expected.size() + 4 * 5 + 2);
}

TEST(HardwarePtys, ADeadMotorControllerFailsTheStartUpByName) {
  SimBoards::Options o;
  o.dead_motor = 4;
  Rig rig(o);
  ASSERT_TRUE(rig.open());
  hal::ardrone2::MotorLink link(rig.mot_tty, rig.gpio, rig.clock);
  const hal::ardrone2::MotorInitResult res = link.init();
  rig.boards.stop();
  EXPECT_FALSE(res.ok);
  EXPECT_EQ(res.failed_motor, 4);
  EXPECT_NE(std::string(res.message).find("motor 4"), std::string::npos) << res.message;
}

// A battery that reads the simulator's ADC (what the TWL4030 would report).
class SimBattery final : public hal::BatteryMonitor {
 public:
  SimBattery(SimBoards& b, hal::Clock& c) : b_(b), c_(c) {}
  bool read(sensors::BatterySample& out) override {
    out.t_us = c_.now_us();
    out.volts = b_.with_sim([](sim::Simulator& s) { return s.battery_volts(); });
    out.valid = true;
    return true;
  }

 private:
  SimBoards& b_;
  hal::Clock& c_;
};

TEST(HardwarePtys, TheMainLoopFliesItsPacketsAndItsMotorCommandsThroughThePtys) {
  Rig rig;
  ASSERT_TRUE(rig.open());
  hal::ardrone2::NavboardLink nav(rig.nav, &rig.gpio, rig.delay, rig.clock);
  hal::ardrone2::MotorLink motors(rig.mot_tty, rig.gpio, rig.clock);
  SimBattery battery(rig.boards, rig.clock);
  auto stack_owner = std::make_unique<app::FlightStack>();  // large: not on the test's stack
  app::FlightStack& stack = *stack_owner;
  app::HardwareDevices dev;
  dev.clock = &rig.clock;
  dev.delay = &rig.delay;
  dev.navboard = &nav;
  dev.motors = &motors;
  dev.battery = &battery;
  app::HardwareLoop loop(stack, dev);
  char msg[256];
  ASSERT_TRUE(loop.init(msg, sizeof msg)) << msg;
  EXPECT_TRUE(stack.navboard_calibration().baro_valid);

  auto run_for = [&](TimeUs dt) {
    const TimeUs end = rig.clock.now_us() + dt;
    while (rig.clock.now_us() < end) loop.step();
  };
  run_for(3500 * kUsPerMs);  // the landed calibration
  ASSERT_TRUE(stack.flight().arm(stack.flight_inputs()).accepted) << stack.flight().last_refusal();
  run_for(500 * kUsPerMs);
  // A failed navboard: the loop keeps the flight manager running on its read timeout.
  rig.boards.silence_navboard(true);
  run_for(300 * kUsPerMs);
  EXPECT_GT(loop.stats().watchdog_runs, 0u);
  rig.boards.silence_navboard(false);
  run_for(300 * kUsPerMs);
  const std::uint64_t written = loop.stats().motor_commands;
  rig.boards.stop();
  // The bytes still in the pty reach the loop too (its motor commands now go nowhere).
  const std::uint64_t bytes_before = loop.stats().navboard_bytes;
  for (int i = 0; i < 5; ++i) loop.step();
  ASSERT_LE(loop.stats().navboard_bytes - bytes_before, 4096u);

  const auto counters = rig.boards.with_sim([](sim::Simulator& s) { return s.counters(); });
  const std::uint64_t bad = rig.boards.with_sim([](sim::Simulator& s) { return s.motor_decoder().bad_packets(); });
  EXPECT_EQ(loop.stats().motor_write_errors, 0u);
  EXPECT_EQ(bad, 0u);
  // Every speed command the loop wrote before the simulator stopped was decoded, but for the
  // few still in the pty when the pump made its last pass.
  EXPECT_LE(counters.motor_commands, written);
  EXPECT_GE(counters.motor_commands + 20, written);
  EXPECT_GT(counters.motor_commands, 600u);
  // Every packet the board emitted was decoded and ran a tick.
  const std::size_t stream = rig.boards.navboard_emitted.size() - sensors::kBmp180CalibrationSize;
  EXPECT_EQ(loop.stats().navboard_bytes, rig.boards.navboard_emitted.size() - sensors::kBmp180CalibrationSize);
  EXPECT_EQ(stack.navboard_decoder().packets(), stream / sensors::kNavboardPacketSize);
  EXPECT_EQ(stack.navboard_decoder().trailing_bytes(), stream % sensors::kNavboardPacketSize);
  EXPECT_EQ(stack.navboard_decoder().bad_checksum(), 0u);
  EXPECT_EQ(stack.ticks(), stack.navboard_decoder().packets());
  // Armed: idle PWM, and what the simulator's motors got is what the flight stack commanded.
  const std::array<std::uint16_t, 4> pwm = rig.boards.with_sim([](sim::Simulator& s) { return s.truth().pwm; });
  for (int m = 0; m < 4; ++m) {
    const float p = stack.last_motors().pwm[m];
    EXPECT_GT(pwm[m], 0) << "motor " << m + 1;
    EXPECT_LE(std::fabs(static_cast<float>(pwm[m]) - p), 0.5f) << "motor " << m + 1;
  }
  // Host figure for the docs (not a check): navboard bytes in hand -> motor packet written.
  const app::LoopStats& st = loop.stats();
  if (st.motor_commands > 0)
    std::printf("read-to-motor over %llu commands: median <= %lld us, 99%% <= %lld us, mean %.1f us, max %lld us (host, ptys)\n",
                static_cast<unsigned long long>(st.motor_commands),
                static_cast<long long>(st.read_to_motor_quantile_us(0.5)),
                static_cast<long long>(st.read_to_motor_quantile_us(0.99)),
                static_cast<double>(st.sum_read_to_motor_us) / static_cast<double>(st.motor_commands),
                static_cast<long long>(st.max_read_to_motor_us));
  EXPECT_GT(loop.stats().battery_reads, 10u);
  EXPECT_TRUE(stack.flight_inputs().battery_valid);
}

}  // namespace
}  // namespace sp

namespace sp {
namespace {

int run_cli(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return app::run_ardrone2_cli(static_cast<int>(args.size()), argv.data());
}

// The whole program, as `stairpilot-fw --hal ardrone2` runs it, on the navboard pty in bench mode
// (no GPIO, motors, I2C, cameras or link here). ctest runs each test in its own process, which
// matters: run_ardrone2() keeps its devices in static storage and runs once per process.
SimBoards::Options without_reset_line() {
  SimBoards::Options o;
  o.reset_line = false;
  return o;
}

TEST(HardwarePtys, TheProgramRunsOnTheNavboardPtyAndStopsAfterRunFor) {
  Rig rig(without_reset_line());
  ASSERT_TRUE(rig.open());
  const int rc = run_cli({"ardrone2", "--navboard", rig.boards.navboard_path(), "--gpio", "none", "--no-motors", "--i2c",
                          "none", "--front", "none", "--bottom", "none", "--no-link", "--no-realtime", "--run-for", "1"});
  rig.boards.stop();
  EXPECT_EQ(rc, 0);
  // Without a reset line the start-up is the three commands; the exit stops the board again.
  EXPECT_EQ(rig.boards.navboard_commands, (std::vector<std::uint8_t>{0x02, 0x17, 0x01, 0x02}));
  EXPECT_GT(rig.boards.navboard_emitted.size(), 150u * sensors::kNavboardPacketSize);
}

TEST(HardwarePtys, ABadSigningKeyFileStopsTheProgramBeforeAnythingStarts) {
  Rig rig(without_reset_line());
  ASSERT_TRUE(rig.open());
  const std::string key = std::string(SP_BINARY_DIR) + "/hardware_bad_key.txt";
  std::FILE* f = std::fopen(key.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a key\n", f);
  std::fclose(f);
  const int rc = run_cli({"ardrone2", "--navboard", rig.boards.navboard_path(), "--gpio", "none", "--no-motors", "--i2c",
                          "none", "--front", "none", "--bottom", "none", "--signing-key", key, "--no-realtime"});
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  rig.boards.stop();
  EXPECT_EQ(rc, 2);
  EXPECT_TRUE(rig.boards.navboard_commands.empty()) << "the navboard was not touched";
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = std::string(SP_BINARY_DIR) + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return {};
  std::fputs(text.c_str(), f);
  std::fclose(f);
  return path;
}

TEST(HardwarePtys, ANavboardCalibrationFileIsReadBeforeTheLoopStarts) {
  Rig rig(without_reset_line());
  ASSERT_TRUE(rig.open());
  const std::string cal = write_file("hardware_navboard_calibration.json",
                                     "{\"format\": \"stairpilot-navboard-calibration\", \"version\": 1,\n"
                                     " \"gyro\": {\"bias_lsb\": [31.5, -32.0, 2.5]},\n"
                                     " \"sonar\": {\"offset_lsb\": 880, \"scale_m_per_lsb\": 0.00047}}\n");
  ASSERT_FALSE(cal.empty());
  ::testing::internal::CaptureStderr();
  const int rc = run_cli({"ardrone2", "--navboard", rig.boards.navboard_path(), "--gpio", "none", "--no-motors", "--i2c",
                          "none", "--front", "none", "--bottom", "none", "--no-link", "--no-realtime", "--no-log",
                          "--navboard-calibration", cal, "--run-for", "0.5"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  rig.boards.stop();
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("navboard calibration from " + cal + ": gyro sonar"), std::string::npos) << err;
  EXPECT_EQ(rig.boards.navboard_commands, (std::vector<std::uint8_t>{0x02, 0x17, 0x01, 0x02}));
}

TEST(HardwarePtys, ABadNavboardCalibrationFileStopsTheProgramBeforeAnythingStarts) {
  Rig rig(without_reset_line());
  ASSERT_TRUE(rig.open());
  // A misspelt field must not silently leave the default in place.
  const std::string cal = write_file("hardware_bad_calibration.json",
                                     "{\"format\": \"stairpilot-navboard-calibration\", \"version\": 1,\n"
                                     " \"gyro\": {\"bais_lsb\": [31.5, -32.0, 2.5]}}\n");
  ASSERT_FALSE(cal.empty());
  for (const std::string& path : {cal, std::string(SP_BINARY_DIR) + "/no-such-calibration.json"}) {
    SCOPED_TRACE(path);
    ::testing::internal::CaptureStderr();
    const int rc = run_cli({"ardrone2", "--navboard", rig.boards.navboard_path(), "--gpio", "none", "--no-motors", "--i2c",
                            "none", "--front", "none", "--bottom", "none", "--no-link", "--no-realtime", "--no-log",
                            "--navboard-calibration", path});
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(rc, 2) << err;
    EXPECT_NE(err.find(path), std::string::npos) << "the message names the file: " << err;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  rig.boards.stop();
  EXPECT_TRUE(rig.boards.navboard_commands.empty()) << "the navboard was not touched";
}

// --use-mag puts the magnetometer into the heading only with a calibration that trusts it: without
// one, or with an untrusted "mag" section, the program stops before it touches the navboard.
TEST(HardwarePtys, UseMagNeedsATrustedMagnetometerCalibration) {
  const std::string mag_section =
      " \"mag\": {\"offset_lsb\": [12, -40, 7], \"soft_iron_ut_per_lsb\": [[0.15, 0, 0], [0, 0.15, 0], [0, 0, 0.15]],\n"
      "         \"trusted\": ";
  const std::string untrusted = write_file("hardware_mag_untrusted.json",
                                           "{\"format\": \"stairpilot-navboard-calibration\", \"version\": 1,\n" +
                                               mag_section + "false}}\n");
  const std::string trusted = write_file("hardware_mag_trusted.json",
                                         "{\"format\": \"stairpilot-navboard-calibration\", \"version\": 1,\n" +
                                             mag_section + "true}}\n");
  ASSERT_FALSE(untrusted.empty());
  ASSERT_FALSE(trusted.empty());
  const std::vector<std::string> base = {"--gpio", "none", "--no-motors", "--i2c", "none", "--front", "none",
                                         "--bottom", "none", "--no-link", "--no-realtime", "--no-log", "--use-mag"};
  {
    Rig rig(without_reset_line());
    ASSERT_TRUE(rig.open());
    for (const std::string& cal : {std::string(), untrusted}) {
      SCOPED_TRACE(cal.empty() ? "no calibration file" : cal);
      std::vector<std::string> args = {"ardrone2", "--navboard", rig.boards.navboard_path()};
      args.insert(args.end(), base.begin(), base.end());
      if (!cal.empty()) args.insert(args.end(), {"--navboard-calibration", cal});
      ::testing::internal::CaptureStderr();
      const int rc = run_cli(args);
      const std::string err = ::testing::internal::GetCapturedStderr();
      EXPECT_EQ(rc, 2) << err;
      EXPECT_NE(err.find("--use-mag needs a --navboard-calibration file with a trusted \"mag\" section"), std::string::npos)
          << err;
      if (!cal.empty()) {
        EXPECT_NE(err.find("not so in " + cal), std::string::npos) << "the message names the file: " << err;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    rig.boards.stop();
    EXPECT_TRUE(rig.boards.navboard_commands.empty()) << "the navboard was not touched";
  }
  Rig rig(without_reset_line());
  ASSERT_TRUE(rig.open());
  std::vector<std::string> args = {"ardrone2", "--navboard", rig.boards.navboard_path()};
  args.insert(args.end(), base.begin(), base.end());
  args.insert(args.end(), {"--navboard-calibration", trusted, "--run-for", "0.5"});
  ::testing::internal::CaptureStderr();
  const int rc = run_cli(args);
  const std::string err = ::testing::internal::GetCapturedStderr();
  rig.boards.stop();
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("mag (trusted)"), std::string::npos) << err;
  EXPECT_NE(err.find("yaw from the magnetometer (--use-mag)"), std::string::npos) << err;
}

TEST(Ardrone2Cli, BadArgumentsAreRefusedWithExitCode2) {
  EXPECT_EQ(run_cli({"ardrone2", "--help"}), 0);
  EXPECT_EQ(run_cli({"ardrone2", "--bogus"}), 2);
  EXPECT_EQ(run_cli({"ardrone2", "--run-for", "soon"}), 2);
  EXPECT_EQ(run_cli({"ardrone2", "--run-for", "-1"}), 2);
  EXPECT_EQ(run_cli({"ardrone2", "--udp-port", "70000"}), 2);
  EXPECT_EQ(run_cli({"ardrone2", "--peer", ":14550"}), 2);
  EXPECT_EQ(run_cli({"ardrone2", "--navboard"}), 2) << "a missing value";
  EXPECT_EQ(run_cli({"ardrone2", "--navboard-calibration"}), 2) << "a missing value";
}

TEST(Ardrone2Cli, AMissingNavboardIsExitCode1) {
  EXPECT_EQ(run_cli({"ardrone2", "--navboard", "/dev/stairpilot-no-such-tty", "--gpio", "none", "--no-motors"}), 1);
}

}  // namespace
}  // namespace sp
