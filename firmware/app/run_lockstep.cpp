#include "firmware/app/run_lockstep.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "firmware/app/flight_recorder.hpp"
#include "firmware/app/lockstep_firmware.hpp"
#include "firmware/hal/posix/posix_hal.hpp"
#include "firmware/hal/sim/lockstep.hpp"

namespace sp::app {
namespace {

namespace ls = hal::lockstep;

// Everything the loop needs, allocated once (static storage: the stack stays small on the drone).
struct LockstepState {
  LockstepFirmware fw;
  LockstepOutput out;
  hal::lockstep::CameraShm cameras;
  hal::TtyPort navboard;
  hal::TtyPort motors;
  std::uint8_t msg[ls::kMaxMessage];
  std::uint8_t reply[ls::kMaxMessage];
  std::uint8_t nav[8192];
  ls::Datagram incoming[ls::kMaxDatagramsPerMessage];
  std::size_t n_in = 0;
};

LockstepState g_state;
FlightRecorder g_recorder;

// The recorder's END record and final fsync on every way out of the loop.
int finish(int rc) {
  if (g_recorder.is_open()) {
    g_recorder.close();
    const flightlog::WriterStats st = g_recorder.stats();
    if (st.dropped_records > 0 || g_recorder.error()[0] != '\0')
      std::fprintf(stderr, "stairpilot-fw: flight log %s: %llu records dropped%s%s\n", g_recorder.path(),
                   static_cast<unsigned long long>(st.dropped_records), g_recorder.error()[0] ? ", " : "",
                   g_recorder.error());
  }
  return rc;
}

void collect(void* ctx, const ls::Datagram& d) {
  auto& s = *static_cast<LockstepState*>(ctx);
  if (s.n_in < ls::kMaxDatagramsPerMessage) s.incoming[s.n_in++] = d;
}

int loop(const LockstepOptions& opt, LockstepState& s);

}  // namespace

int run_lockstep(const LockstepOptions& opt) {
  LockstepState& s = g_state;
  if (opt.signing_key_hex != nullptr && !s.fw.set_signing_key_hex(opt.signing_key_hex, std::strlen(opt.signing_key_hex))) {
    std::fprintf(stderr, "stairpilot-fw: the signing key is not 64 hex digits\n");
    return 2;
  }
  if (opt.camera_shm != nullptr) {
    const int rc = s.cameras.open(opt.camera_shm);
    if (rc < 0) {
      std::fprintf(stderr, "stairpilot-fw: cannot map camera memory '%s': %s\n", opt.camera_shm, std::strerror(-rc));
      return 1;
    }
    s.fw.attach_cameras(&s.cameras);
  }
  if (opt.vision != nullptr) {
    OnboardVisionSources v;
    if (!parse_vision_sources(opt.vision, &v)) {
      std::fprintf(stderr, "stairpilot-fw: --vision '%s': expected off, flow, slam or flow,slam\n", opt.vision);
      return 2;
    }
    if (v.any() && opt.camera_shm == nullptr)
      std::fprintf(stderr, "stairpilot-fw: warning: --vision %s without --sim-shm sees no frames\n", to_string(v));
    s.fw.enable_vision(v);
  }
  if (opt.log_dir != nullptr) {
    char err[256];
    if (!g_recorder.open(opt.log_dir, "stairpilot-fw --hal sim", "lockstep-1", err, sizeof err)) {
      std::fprintf(stderr, "stairpilot-fw: --log %s: %s\n", opt.log_dir, err);
      return 1;
    }
    std::fprintf(stderr, "stairpilot-fw: flight log %s\n", g_recorder.path());
  }
  const int rc = loop(opt, s);
  return finish(rc);
}

namespace {
int loop(const LockstepOptions& opt, LockstepState& s) {
  int r = s.navboard.open(opt.navboard_tty, 460800);
  if (r < 0) {
    std::fprintf(stderr, "stairpilot-fw: cannot open navboard tty '%s': %s\n", opt.navboard_tty, std::strerror(-r));
    return 1;
  }
  r = s.motors.open(opt.motor_tty, 115200);
  if (r < 0) {
    std::fprintf(stderr, "stairpilot-fw: cannot open motor tty '%s': %s\n", opt.motor_tty, std::strerror(-r));
    return 1;
  }
  for (;;) {
    const int len = ls::read_message(opt.control_fd, s.msg, sizeof s.msg);
    if (len == 0) return 0;  // simulator closed the socket
    if (len < 0) {
      std::fprintf(stderr, "stairpilot-fw: lockstep socket: %s\n", std::strerror(-len));
      return 1;
    }
    ls::Tick tick;
    s.n_in = 0;
    if (!ls::decode_tick(s.msg, static_cast<std::size_t>(len), tick, &collect, &s)) {
      std::fprintf(stderr, "stairpilot-fw: malformed lockstep message (%d bytes)\n", len);
      return 1;
    }
    if (tick.bye) return 0;
    if (tick.navboard_bytes > sizeof s.nav) {
      std::fprintf(stderr, "stairpilot-fw: %u navboard bytes in one tick is more than the buffer\n", tick.navboard_bytes);
      return 1;
    }
    if (tick.navboard_bytes > 0) {
      r = s.navboard.read_exact(s.nav, tick.navboard_bytes, 5 * kUsPerS);
      if (r < 0) {
        std::fprintf(stderr, "stairpilot-fw: navboard tty: %s\n", std::strerror(-r));
        return 1;
      }
    }
    s.fw.step(tick, s.incoming, s.n_in, s.nav, tick.navboard_bytes, s.out);
    g_recorder.record_lockstep(tick, s.incoming, s.n_in, s.nav, tick.navboard_bytes, s.out);
    if (s.out.motor_len > 0 && s.motors.write(s.out.motor, s.out.motor_len) < 0) {
      std::fprintf(stderr, "stairpilot-fw: motor tty write failed\n");
      return 1;
    }
    const std::size_t n = ls::encode_done(s.out.done, s.out.datagrams, s.out.n_datagrams, s.reply, sizeof s.reply);
    if (n == 0 || ls::write_all(opt.control_fd, s.reply, n) < 0) {
      std::fprintf(stderr, "stairpilot-fw: cannot answer the simulator\n");
      return 1;
    }
  }
}
}  // namespace

}  // namespace sp::app
