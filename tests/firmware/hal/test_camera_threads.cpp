// CameraThreads: capture threads, the vision thread and the lock-free queues between them and
// the main loop. Real threads on the real clock; the checks wait for events (with a generous
// upper bound so a loaded machine cannot fail them) and never judge how long something took.
#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/app/run_ardrone2.hpp"
#include "firmware/hal/posix/posix_hal.hpp"
#include "firmware/vision/camera_model.hpp"
#include "tests/firmware/vision/moving_floor.hpp"

namespace sp::app {
namespace {

// A camera with N buffers; frames every 2 ms; it checks that the pipeline gives every buffer
// back exactly once and never stops it while a frame is out.
class FakeCamera final : public hal::Camera {
 public:
  static constexpr int kBuffers = 4;
  static constexpr int kW = 16, kH = 8;

  bool start() override {
    std::lock_guard<std::mutex> l(m_);
    ++starts;
    if (fail_starts > 0) {
      --fail_starts;
      return false;
    }
    running_ = true;
    return true;
  }
  int grab(hal::CameraFrame& out, TimeUs timeout_us) override {
    std::this_thread::sleep_for(std::chrono::microseconds(2000));
    std::lock_guard<std::mutex> l(m_);
    if (!running_) return -19;
    if (fail_grabs > 0) {
      --fail_grabs;
      return -5;
    }
    if (stalled) {
      std::this_thread::sleep_for(std::chrono::microseconds(timeout_us < 5000 ? timeout_us : 5000));
      return 0;
    }
    for (int i = 0; i < kBuffers; ++i) {
      if (out_[i]) continue;
      out_[i] = true;
      ++outstanding_;
      std::memset(mem_[i], static_cast<int>(seq_ & 0xFF), sizeof mem_[i]);
      out.t_capture_us = hal::monotonic_us();
      out.seq = seq_++;
      out.width = kW;
      out.height = kH;
      out.stride_bytes = 2 * kW;
      out.uyvy = mem_[i];
      out.buffer_index = i;
      return 1;
    }
    return 0;  // every buffer is out: the driver has nowhere to put a frame
  }
  void release(const hal::CameraFrame& f) override {
    std::lock_guard<std::mutex> l(m_);
    if (f.buffer_index < 0 || f.buffer_index >= kBuffers || !out_[f.buffer_index]) {
      ++bad_releases;
      return;
    }
    out_[f.buffer_index] = false;
    --outstanding_;
  }
  void stop() override {
    std::lock_guard<std::mutex> l(m_);
    if (outstanding_ > 0) ++stopped_with_frames_out;
    for (bool& o : out_) o = false;
    outstanding_ = 0;
    running_ = false;
  }
  int outstanding() {
    std::lock_guard<std::mutex> l(m_);
    return outstanding_;
  }

  std::atomic<int> fail_starts{0};
  std::atomic<int> fail_grabs{0};
  std::atomic<bool> stalled{false};
  std::atomic<int> starts{0};
  std::atomic<int> bad_releases{0};
  std::atomic<int> stopped_with_frames_out{0};

 private:
  std::mutex m_;
  bool running_ = false;
  bool out_[kBuffers] = {};
  int outstanding_ = 0;
  std::uint32_t seq_ = 0;
  std::uint8_t mem_[kBuffers][2 * kW * kH] = {};
};

class CountingHook final : public VisionHook {
 public:
  void on_frame(CameraId which, const hal::CameraFrame& f, MeasurementQueue& out) override {
    // The buffer holds what the camera wrote for this frame while the hook has it.
    if (f.uyvy[0] != static_cast<std::uint8_t>(f.seq & 0xFF) || f.uyvy[2 * FakeCamera::kW * FakeCamera::kH - 1] != f.uyvy[0])
      ++torn;
    ++frames[static_cast<int>(which)];
    if (slow_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(slow_us.load()));
    AuxMeasurement m;
    m.t_capture_us = f.t_capture_us;
    if (!out.push(m)) ++queue_full;
  }
  void on_camera_health(CameraId which, const CameraHealth& h) override {
    if (h.healthy) {
      ++healthy_events[static_cast<int>(which)];
    } else {
      ++stale_events[static_cast<int>(which)];
    }
  }
  std::atomic<int> frames[2] = {};
  std::atomic<int> healthy_events[2] = {};
  std::atomic<int> stale_events[2] = {};
  std::atomic<int> torn{0};
  std::atomic<int> queue_full{0};
  std::atomic<int> slow_us{0};
};

template <class F>
bool wait_for(F&& done) {
  for (int i = 0; i < 2000; ++i) {  // 10 s at most
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

TEST(CameraThreads, FramesFromBothCamerasReachTheHookAndItsMeasurementsTheLoop) {
  hal::MonotonicClock clock;
  FakeCamera front, bottom;
  CountingHook hook;
  CameraThreads p(clock, &hook);
  p.start(&front, &bottom);
  int popped = 0;
  ASSERT_TRUE(wait_for([&] {
    AuxMeasurement m;
    while (p.measurements().pop(m)) ++popped;
    return hook.frames[0] >= 20 && hook.frames[1] >= 20 && popped >= 20;
  }));
  EXPECT_TRUE(wait_for([&] { return hook.healthy_events[0] == 1 && hook.healthy_events[1] == 1; }));
  EXPECT_TRUE(p.health(CameraId::kFront, clock.now_us()).healthy);
  p.stop();
  EXPECT_EQ(hook.torn.load(), 0);
  EXPECT_EQ(front.bad_releases.load() + bottom.bad_releases.load(), 0);
  EXPECT_EQ(front.stopped_with_frames_out.load() + bottom.stopped_with_frames_out.load(), 0);
  EXPECT_EQ(front.outstanding(), 0);
}

TEST(CameraThreads, AStalledCameraIsReportedStaleThenHealthyAgain) {
  hal::MonotonicClock clock;
  FakeCamera front, bottom;
  CountingHook hook;
  CameraThreads::Config cfg;
  cfg.restart_after_us = 60 * kUsPerS;  // this test is about reporting, not restarting
  CameraThreads p(clock, &hook, cfg);
  p.start(&front, &bottom);
  ASSERT_TRUE(wait_for([&] { return hook.healthy_events[1] == 1; }));
  bottom.stalled = true;
  ASSERT_TRUE(wait_for([&] { return hook.stale_events[1] == 1; }));
  const CameraHealth h = p.health(CameraId::kBottom, clock.now_us());
  EXPECT_FALSE(h.healthy);
  EXPECT_GT(h.age_us, cfg.stale_us[1]);
  EXPECT_TRUE(p.health(CameraId::kFront, clock.now_us()).healthy) << "the other camera is unaffected";
  EXPECT_EQ(hook.stale_events[0].load(), 0);
  bottom.stalled = false;
  EXPECT_TRUE(wait_for([&] { return hook.healthy_events[1] == 2; }));
  p.stop();
}

TEST(CameraThreads, ACameraThatFailsToStartIsRetried) {
  hal::MonotonicClock clock;
  FakeCamera front;
  front.fail_starts = 2;
  CountingHook hook;
  CameraThreads::Config cfg;
  cfg.retry_after_us = 10000;
  CameraThreads p(clock, &hook, cfg);
  p.start(&front, nullptr);
  ASSERT_TRUE(wait_for([&] { return hook.frames[0] >= 5; }));
  EXPECT_EQ(front.starts.load(), 3);
  EXPECT_EQ(p.health(CameraId::kFront, clock.now_us()).errors, 2u);
  EXPECT_FALSE(p.health(CameraId::kBottom, clock.now_us()).present);
  p.stop();
}

TEST(CameraThreads, AGrabErrorRestartsTheCameraOnlyOnceItsFramesAreBack) {
  hal::MonotonicClock clock;
  FakeCamera front;
  CountingHook hook;
  hook.slow_us = 20000;  // the vision thread holds each frame for 20 ms
  CameraThreads::Config cfg;
  cfg.retry_after_us = 10000;
  CameraThreads p(clock, &hook, cfg);
  p.start(&front, nullptr);
  ASSERT_TRUE(wait_for([&] { return hook.frames[0] >= 3; }));
  front.fail_grabs = 3;
  ASSERT_TRUE(wait_for([&] { return p.health(CameraId::kFront, clock.now_us()).restarts >= 3; }));
  const int before = hook.frames[0];
  ASSERT_TRUE(wait_for([&] { return hook.frames[0] >= before + 3; })) << "frames flow again after the restarts";
  p.stop();
  EXPECT_EQ(front.stopped_with_frames_out.load(), 0) << "a buffer was unmapped while the vision thread read it";
  EXPECT_EQ(front.bad_releases.load(), 0);
  EXPECT_EQ(hook.torn.load(), 0);
}

TEST(CameraThreads, WithoutAHookFramesAreCountedAndGivenBack) {
  hal::MonotonicClock clock;
  FakeCamera bottom;
  CameraThreads p(clock, nullptr);
  p.start(nullptr, &bottom);
  ASSERT_TRUE(wait_for([&] { return p.health(CameraId::kBottom, clock.now_us()).frames >= 10; }));
  EXPECT_EQ(bottom.outstanding(), 0);
  EXPECT_EQ(p.health(CameraId::kBottom, clock.now_us()).dropped, 0u);
  p.stop();
}

// The drone's path for onboard vision: a bottom camera over a floor moving 3 px per frame, the
// capture thread, the vision thread running OnboardVision in its threaded mode through
// OnboardVisionHook, and this thread as the flight loop giving navigation samples and taking
// the velocities from the queue. The camera hands out frame k only once the flight loop has
// given the samples around its capture time, as the real loop at 200 Hz always has.
class FloorCamera final : public hal::Camera {
 public:
  bool start() override { return true; }
  int grab(hal::CameraFrame& out, TimeUs timeout_us) override {
    (void)timeout_us;
    if (out_ || seq_ >= allowed.load()) {
      std::this_thread::sleep_for(std::chrono::microseconds(1000));
      return 0;
    }
    out_ = true;
    out = floor_.frame(100, 400 - 3 * static_cast<int>(seq_), capture_time(seq_), seq_);
    out.buffer_index = 0;
    ++seq_;
    return 1;
  }
  void release(const hal::CameraFrame& f) override {
    (void)f;
    out_ = false;
  }
  void stop() override {}
  static TimeUs capture_time(std::uint32_t k) { return 1000000 + static_cast<TimeUs>(k) * 16667; }
  std::atomic<std::uint32_t> allowed{0};

 private:
  vision::testing::MovingFloor floor_;
  std::atomic<bool> out_{false};
  std::uint32_t seq_ = 0;
};

TEST(OnboardVisionHook, ThreadedFlowVelocitiesReachTheLoopsQueue) {
  hal::MonotonicClock clock;
  auto vision = std::make_unique<OnboardVision>(OnboardVisionSources{true, false}, vision::VisionPipeline::Mode::kThreaded);
  OnboardVisionHook hook(*vision, clock);
  FloorCamera bottom;
  CameraThreads p(clock, &hook);
  p.start(nullptr, &bottom);
  const float h_cam = 1.0f - vision::kBottomCamDownM;
  const float v_fwd = 3.0f * 60.0f * h_cam / vision::bottom_camera_default().fy;  // 16.667 ms per frame
  std::vector<AuxMeasurement> got;
  TimeUs t_nav = 0;
  constexpr std::uint32_t kFrames = 30;
  for (std::uint32_t k = 0; k < kFrames; ++k) {
    while (t_nav <= FloorCamera::capture_time(k) + 20000) {
      vision::NavSample n;
      n.t_us = t_nav;
      n.p_world = Vec3f(0, 0, 1.0f);
      n.height_agl = 1.0f;
      n.valid = true;
      vision->on_nav_sample(n);
      t_nav += 5000;
    }
    bottom.allowed = k + 1;
    ASSERT_TRUE(wait_for([&] { return vision->pipeline().stats().bottom_frames >= k + 1; })) << "frame " << k;
    AuxMeasurement m;
    while (p.measurements().pop(m)) got.push_back(m);
  }
  ASSERT_TRUE(wait_for([&] {
    AuxMeasurement m;
    while (p.measurements().pop(m)) got.push_back(m);
    return got.size() >= kFrames - 2;
  })) << got.size() << " velocities";
  p.stop();
  EXPECT_EQ(hook.queue_full(), 0u);
  for (const AuxMeasurement& a : got) {
    ASSERT_EQ(a.kind, AuxMeasurement::kVelocity);
    EXPECT_NEAR(a.value.x(), v_fwd, 0.03f * v_fwd + 0.01f);
    EXPECT_NEAR(a.value.y(), 0.0f, 0.03f * v_fwd + 0.01f);
  }
}

}  // namespace
}  // namespace sp::app
