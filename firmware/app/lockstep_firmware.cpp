#include "firmware/app/lockstep_firmware.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/app/sim_channels.hpp"
#include "firmware/common/bytes.hpp"
#include "firmware/hal/posix/posix_hal.hpp"

namespace sp::app {
namespace ls = hal::lockstep;

LockstepFirmware::LockstepFirmware() : link_(stack_), pipeline_(stack_), sdk_(stack_) {}

void LockstepFirmware::enable_vision(const OnboardVisionSources& sources) {
  if (!sources.any()) {
    pipeline_.attach_vision(nullptr);
    vision_.reset();
    return;
  }
  vision_ = std::make_unique<OnboardVision>(sources, vision::VisionPipeline::Mode::kSynchronous);
  pipeline_.attach_vision(vision_.get());
}

bool LockstepFirmware::set_signing_key_hex(const char* hex, std::size_t len) {
  link::SigningKey key;
  if (!link::parse_signing_key_hex(hex, len, key)) return false;
  link_.set_signing_key(key);
  return true;
}

void LockstepFirmware::queue(LockstepOutput& out, ls::Channel ch, const std::uint8_t* data, std::size_t len,
                             const std::uint8_t* prefix, std::size_t prefix_len) {
  if (out.n_datagrams >= ls::kMaxDatagramsPerMessage || prefix_len + len > ls::kMaxDatagram) return;
  ls::Datagram& d = out.datagrams[out.n_datagrams++];
  d.channel = ch;
  d.len = static_cast<std::uint16_t>(prefix_len + len);
  if (prefix_len) std::memcpy(d.data, prefix, prefix_len);
  std::memcpy(d.data + prefix_len, data, len);
}

void LockstepFirmware::handle(const ls::Datagram& d, TimeUs now, LockstepOutput& out) {
  switch (d.channel) {
    case ls::Channel::kAux: {
      AuxMeasurement m;
      if (simchan::decode_aux(d.data, d.len, m)) stack_.on_aux_measurement(m);
      break;
    }
    case ls::Channel::kConsole: {
      char line[256];
      const std::size_t n = d.len < sizeof line - 1 ? d.len : sizeof line - 1;
      std::memcpy(line, d.data, n);
      line[n] = '\0';
      char reply[320];
      int m = 0;
      unsigned long long ts = 0;
      if (std::strcmp(line, "sdk-server on") == 0) {
        // Off by default: the SDK protocol is unauthenticated (sdk_server.hpp).
        sdk_enabled_ = true;
        m = std::snprintf(reply, sizeof reply, "ok: SDK server on (unauthenticated)");
      } else if (std::sscanf(line, "link-peer %llu", &ts) == 1) {
        // The simulator's --mavlink address: telemetry goes there until a ground station talks.
        link_.endpoint().set_default_peer(ts);
        m = std::snprintf(reply, sizeof reply, "ok: link peer set");
      } else if (std::sscanf(line, "signing-time %llu", &ts) == 1) {
        // The simulator's stand-in for the drone's persisted signing clock (docs/link.md).
        link_.set_signing_time(ts, now);
        m = std::snprintf(reply, sizeof reply, "ok: signing time set");
      } else {
        const control::CommandResult r = stack_.console(line, now);
        m = std::snprintf(reply, sizeof reply, "%s: %s", r.accepted ? "ok" : "refused", r.reason);
      }
      if (m > 0) queue(out, ls::Channel::kConsole, reinterpret_cast<const std::uint8_t*>(reply), static_cast<std::size_t>(m));
      break;
    }
    case ls::Channel::kMavlink:
      if (d.len > 8) link_.on_datagram(d.data + 8, d.len - 8u, load_le64(d.data), now);
      break;
    case ls::Channel::kSdkAt:
      if (sdk_enabled_ && d.len > 8) sdk_.on_at_datagram(d.data + 8, d.len - 8u, now);
      break;
    case ls::Channel::kSdkNavdata:
      if (sdk_enabled_ && d.len >= 8) sdk_.on_navdata_request(load_le64(d.data), now);
      break;
    default:
      break;
  }
}

void LockstepFirmware::step(const ls::Tick& tick, const ls::Datagram* in, std::size_t n_in, const std::uint8_t* navboard,
                            std::size_t n_navboard, LockstepOutput& out) {
  out.n_datagrams = 0;
  out.motor_len = 0;
  const TimeUs now = tick.t_us;
  if (!started_) {
    stack_.start(now);
    started_ = true;
  }
  for (std::size_t i = 0; i < n_in; ++i) handle(in[i], now, out);
  stack_.on_battery(sensors::BatterySample{now, tick.battery_volts, tick.battery_valid});
  stack_.on_motor_cutout(tick.motor_cutout);
  const TimeUs t0 = hal::monotonic_us();
  out.motor_len = stack_.on_navboard_bytes(navboard, n_navboard, now, out.motor, sizeof out.motor);
  const TimeUs t1 = hal::monotonic_us();
  control::FlightEvent ev;
  while (stack_.flight().pop_event(ev)) {
    std::uint8_t b[simchan::kEventSize];
    simchan::encode_event(ev, b);
    queue(out, ls::Channel::kEvent, b, sizeof b);
    // Mode changes and failsafes also go to the ground station as STATUSTEXT.
    char text[link::MavlinkEndpoint::kTextLen];
    if (ev.is_failsafe) {
      std::snprintf(text, sizeof text, "failsafe: %s", control::failsafe_name(ev.failsafe));
      link_.endpoint().post_status(2 /* MAV_SEVERITY_CRITICAL */, text);
    }
  }
  pipeline_.on_flight_tick(now);
  if (cameras_) {
    hal::CameraFrame f;
    if (tick.front_slot >= 0 && cameras_->frame(true, tick.front_slot, tick.front_capture_us, front_seq_++, f))
      pipeline_.on_front_frame(f, now);
    if (tick.bottom_slot >= 0 && cameras_->frame(false, tick.bottom_slot, tick.bottom_capture_us, bottom_seq_++, f))
      pipeline_.on_bottom_frame(f, now);
  }
  pipeline_.update(now);
  std::size_t sn;
  while (out.n_datagrams < ls::kMaxDatagramsPerMessage / 2 &&
         (sn = pipeline_.poll_stream(now, stream_buf_, sizeof stream_buf_)) > 0)
    queue(out, ls::Channel::kFrameStream, stream_buf_, sn);
  if (sdk_enabled_) {
    std::uint64_t to = 0;
    const std::size_t nd = sdk_.poll_navdata(now, stream_buf_, sizeof stream_buf_ - 8, to);
    if (nd > 0) {
      std::uint8_t peer[8];
      store_le64(peer, to);
      queue(out, ls::Channel::kSdkNavdata, stream_buf_, nd, peer, sizeof peer);
    }
  }
  link_.update(now);
  link::OutDatagram od;
  while (out.n_datagrams < ls::kMaxDatagramsPerMessage && link_.poll(now, od)) {
    std::uint8_t peer[8];
    store_le64(peer, od.peer);
    queue(out, ls::Channel::kMavlink, od.data, od.len, peer, sizeof peer);
  }
  out.done = ls::Done{};
  out.done.motor_bytes = static_cast<std::uint32_t>(out.motor_len);
  out.done.processing_us = static_cast<std::uint32_t>(t1 - t0);
  const float* dbg = stack_.debug_record();
  for (std::size_t i = 0; i < kDbgCount && i < ls::kDebugValues; ++i) out.done.values[i] = dbg[i];
}

}  // namespace sp::app
