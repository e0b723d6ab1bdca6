#include "host/sim/runner/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <thread>

#include <sys/mman.h>
#include <unistd.h>

#include "firmware/app/debug_record.hpp"
#include "firmware/app/flight_stack.hpp"
#include "firmware/app/onboard_vision.hpp"
#include "firmware/app/sim_channels.hpp"
#include "firmware/common/math.hpp"
#include "firmware/control/flight_manager.hpp"
#include "firmware/common/bytes.hpp"
#include "firmware/control/position_controller.hpp"
#include "host/link/udp.hpp"
#include "host/sim/random.hpp"
#include "firmware/hal/sim/camera_shm.hpp"
#include "host/sim/render/sequence.hpp"
#include "host/sim/render/uyvy.hpp"
#include "host/sim/runner/camera_rig.hpp"
#include "host/sim/runner/metrics.hpp"
#include "host/sim/simulator.hpp"

namespace sp::sim {
namespace ls = hal::lockstep;
using nlohmann::json;

namespace {

constexpr TimeUs kStepUs = 1000;  // the runner's tick: the physics step

// Tags of what travels over the simulated Wi-Fi (WifiLink channels).
constexpr int kWifiEstimate = 100;   // delay experiment: estimates up
constexpr int kWifiConsole = 101;    // console text down (external commands, heartbeat)
constexpr int kWifiMavlink = 110;    // MAVLink, both ways; 8-byte peer prefix as on the lockstep channel
constexpr int kWifiFrames = 111;     // the perception frame stream, drone to host
constexpr int kWifiSdkAt = 120;      // SDK server: AT commands down (8-byte sender prefix)
constexpr int kWifiSdkNavdata = 121; // SDK server: navdata requests down, navdata up (prefix)

// The camera memory shared with the firmware (firmware/hal/sim/camera_shm.hpp): a file in
// /dev/shm, removed when the run ends.
struct CameraMemory {
  std::string path;
  std::uint8_t* base = nullptr;
  std::size_t size = 0;
  hal::lockstep::CameraShmLayout layout;
  int next_front = 0, next_bottom = 0;

  bool create(std::string& err) {
    char tmpl[] = "/dev/shm/stairpilot-cameras-XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd < 0) {
      err = std::string("cannot create camera memory in /dev/shm: ") + std::strerror(errno);
      return false;
    }
    path = tmpl;
    size = layout.total_bytes();
    if (ftruncate(fd, static_cast<off_t>(size)) != 0) {
      err = std::string("cannot size camera memory: ") + std::strerror(errno);
      close(fd);
      return false;
    }
    void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    if (p == MAP_FAILED) {
      err = std::string("cannot map camera memory: ") + std::strerror(errno);
      return false;
    }
    base = static_cast<std::uint8_t*>(p);
    hal::lockstep::write_camera_shm_header(base, layout);
    return true;
  }
  // Writes a rendered frame into the camera's next slot; returns the slot or -1.
  int put(bool front, const cv::Mat& bgr) {
    int& next = front ? next_front : next_bottom;
    const int slot = next;
    next = (next + 1) % hal::lockstep::CameraShmLayout::kSlots;
    const int w = front ? layout.front_width : layout.bottom_width;
    const std::size_t bytes = front ? layout.front_slot_bytes() : layout.bottom_slot_bytes();
    if (bgr.cols != w) return -1;
    return render::bgr_to_uyvy(bgr, base + layout.offset(front, slot), bytes, w * 2) ? slot : -1;
  }
  ~CameraMemory() {
    if (base) munmap(base, size);
    if (!path.empty()) unlink(path.c_str());
  }
};

ls::Datagram text_datagram(ls::Channel ch, const std::string& text) {
  ls::Datagram d;
  d.channel = ch;
  d.len = static_cast<std::uint16_t>(std::min(text.size(), ls::kMaxDatagram));
  std::memcpy(d.data, text.data(), d.len);
  return d;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(idx);
  const double f = idx - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// Degraded truth in place of the vision measurements (runner.hpp).
class StandInVisionSource {
 public:
  StandInVisionSource(const StandInVision& p, std::uint64_t seed) : p_(p), rng_(seed, 0x5157) {}

  // Measurements captured up to now are scheduled for delivery after their latency.
  void update(const TruthState& truth) {
    if (!p_.enabled) return;
    const TimeUs t = truth.t_us;
    const double yaw = euler_from_quat(truth.q_world_body).z();
    if (p_.velocity && t >= next_vel_) {
      const double c = std::cos(yaw), s = std::sin(yaw);
      const Eigen::Vector3d v = truth.v_world;
      app::AuxMeasurement m;
      m.kind = app::AuxMeasurement::kVelocity;
      m.t_capture_us = t;
      m.value = Vec3f(static_cast<float>(c * v.x() + s * v.y() + rng_.normal(0, p_.velocity_sigma)),
                      static_cast<float>(-s * v.x() + c * v.y() + rng_.normal(0, p_.velocity_sigma)), 0.0f);
      m.sigma = static_cast<float>(p_.velocity_sigma);
      pending_.push_back({t + from_ms(p_.velocity_latency_ms), m});
      next_vel_ = t + from_seconds(1.0 / p_.velocity_rate_hz);
    }
    if (p_.pose && t >= next_pose_) {
      app::AuxMeasurement m;
      m.kind = app::AuxMeasurement::kPose;
      m.t_capture_us = t;
      m.value = Vec3f(static_cast<float>(truth.p_world.x() + rng_.normal(0, p_.pose_sigma_xy)),
                      static_cast<float>(truth.p_world.y() + rng_.normal(0, p_.pose_sigma_xy)),
                      static_cast<float>(truth.p_world.z() + rng_.normal(0, p_.pose_sigma_z)));
      m.yaw = static_cast<float>(wrap_pi(yaw + rng_.normal(0, p_.pose_sigma_yaw)));
      m.sigma = static_cast<float>(p_.pose_sigma_xy);
      m.sigma_z = static_cast<float>(p_.pose_sigma_z);
      m.sigma_yaw = static_cast<float>(p_.pose_sigma_yaw);
      pending_.push_back({t + from_ms(p_.pose_latency_ms), m});
      next_pose_ = t + from_seconds(1.0 / p_.pose_rate_hz);
    }
  }

  void due(TimeUs now, std::vector<ls::Datagram>& out) {
    // Deliveries are in capture order per kind; the two kinds interleave, so scan.
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (it->first <= now) {
        ls::Datagram d;
        d.channel = ls::Channel::kAux;
        d.len = static_cast<std::uint16_t>(app::simchan::encode_aux(it->second, d.data));
        out.push_back(d);
        it = pending_.erase(it);
      } else {
        ++it;
      }
    }
  }

 private:
  StandInVision p_;
  Rng rng_;
  TimeUs next_vel_ = 0, next_pose_ = 0;
  std::deque<std::pair<TimeUs, app::AuxMeasurement>> pending_;
};

// The run's CSVs. truth.csv and estimates.csv have the recorded-sequence format
// (docs/sequence-format.md); with cameras the SequenceWriter writes them, with the images.
// firmware.csv is the firmware's whole per-tick record (debug_record.hpp).
struct Recorder {
  std::ofstream truth, est, fw;
  render::SequenceWriter* seq = nullptr;

  bool open(const std::string& dir, render::SequenceWriter* writer, std::string& err) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      err = "cannot create record folder '" + dir + "': " + ec.message();
      return false;
    }
    seq = writer;
    if (!seq) {
      truth.open(dir + "/truth.csv");
      est.open(dir + "/estimates.csv");
      truth << "t,x,y,z,qx,qy,qz,qw,vx,vy,vz\n";
      est << "t,source,x,y,z,qx,qy,qz,qw,vx,vy,vz\n";
    }
    fw.open(dir + "/firmware.csv");
    if (!fw || (!seq && (!truth || !est))) {
      err = "cannot write into '" + dir + "'";
      return false;
    }
    fw << "t,mode,x,y,z,vx,vy,vz,roll,pitch,yaw,target_x,target_y,target_z,target_yaw,cmd_roll,cmd_pitch,cmd_yaw_rate,"
          "cmd_gaz,pwm1,pwm2,pwm3,pwm4,height_agl,ground,ekf_healthy,battery_v,true_x,true_y,true_z\n";
    return true;
  }
  bool is_open() const { return fw.is_open(); }

  void write(const TruthState& tr, const float* d) {
    using namespace app;
    const double t = to_seconds(tr.t_us);
    render::PoseRecord truth_row;
    truth_row.t = t;
    truth_row.p_world = tr.p_world;
    truth_row.q_world_body = tr.q_world_body;
    truth_row.v_world = tr.v_world;
    truth_row.has_velocity = true;
    render::PoseRecord est_row;
    est_row.t = t;
    est_row.source = "ekf";
    est_row.p_world = Eigen::Vector3d(d[kDbgPx], d[kDbgPy], d[kDbgPz]);
    est_row.q_world_body = quat_from_euler<double>(d[kDbgRoll], d[kDbgPitch], d[kDbgYaw]);
    est_row.v_world = Eigen::Vector3d(d[kDbgVx], d[kDbgVy], d[kDbgVz]);
    est_row.has_velocity = true;
    char line[640];
    if (seq) {
      seq->add_truth(truth_row);
      seq->add_estimate(est_row);
    } else {
      for (auto* r : {&truth_row, &est_row}) {
        const bool is_est = r == &est_row;
        std::snprintf(line, sizeof line, "%.4f,%s%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f\n", t,
                      is_est ? "ekf," : "", r->p_world.x(), r->p_world.y(), r->p_world.z(), r->q_world_body.x(),
                      r->q_world_body.y(), r->q_world_body.z(), r->q_world_body.w(), r->v_world.x(), r->v_world.y(),
                      r->v_world.z());
        (is_est ? est : truth) << line;
      }
    }
    std::snprintf(line, sizeof line,
                  "%.4f,%d,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.1f,%.1f,%.1f,%.1f,"
                  "%.4f,%.4f,%d,%.3f,%.5f,%.5f,%.5f\n",
                  t, static_cast<int>(d[kDbgMode]), d[kDbgPx], d[kDbgPy], d[kDbgPz], d[kDbgVx], d[kDbgVy], d[kDbgVz],
                  d[kDbgRoll], d[kDbgPitch], d[kDbgYaw], d[kDbgTargetX], d[kDbgTargetY], d[kDbgTargetZ], d[kDbgTargetYaw],
                  d[kDbgCmdRoll], d[kDbgCmdPitch], d[kDbgCmdYawRate], d[kDbgCmdGaz], d[kDbgPwm1], d[kDbgPwm2], d[kDbgPwm3],
                  d[kDbgPwm4], d[kDbgHeightAgl], d[kDbgGround], static_cast<int>(d[kDbgEkfHealthy]), tr.battery_volts,
                  tr.p_world.x(), tr.p_world.y(), tr.p_world.z());
    fw << line;
  }
};

}  // namespace

RunResult run_simulation(const RunOptions& opt) {
  RunResult res;
  Scenario sc = opt.scenario;
  if (opt.override_wifi) sc.wifi = opt.wifi;
  const std::uint64_t seed = opt.seed_given ? opt.seed : sc.seed;
  const double duration = opt.duration_s > 0 ? opt.duration_s : sc.duration;
  Simulator sim(sc, seed);
  CameraMemory cam_mem;
  FirmwareSpec fw_spec = opt.firmware;
  StandInVision stand_in = opt.vision;
  if (!fw_spec.vision.empty() && fw_spec.vision != "off") {
    app::OnboardVisionSources v;
    if (!app::parse_vision_sources(fw_spec.vision.c_str(), &v)) {
      res.error = "onboard vision '" + fw_spec.vision + "': expected off, flow, slam or flow,slam";
      return res;
    }
    if (!opt.cameras) {
      res.error = "onboard vision '" + fw_spec.vision + "' needs the cameras (--cameras)";
      return res;
    }
    // What the firmware measures itself, the stand-in no longer supplies.
    if (v.flow) stand_in.velocity = false;
    if (v.slam) stand_in.pose = false;
  }
  if (opt.cameras) {
    if (!cam_mem.create(res.error)) return res;
    fw_spec.camera_shm = cam_mem.path;
  }
  std::unique_ptr<FirmwareDriver> fw = make_firmware_driver(fw_spec, res.error);
  if (!fw) return res;
  std::unique_ptr<CameraRig> rig;
  std::unique_ptr<render::SequenceWriter> seq;
  if (opt.cameras) {
    rig = std::make_unique<CameraRig>(sim, CameraRigOptions{});
    if (!opt.record_dir.empty()) {
      seq = std::make_unique<render::SequenceWriter>();
      const auto& bm = rig->bottom_model();
      if (!seq->open(opt.record_dir, sc, rig->front_model(), rig->T_body_front(), &bm, rig->T_body_bottom(),
                     render::SequenceWriter::Options{}, res.error) ||
          !seq->write_stairs(sim.world().stairs(), res.error))
        return res;
    }
  }
  Recorder rec;
  if (!opt.record_dir.empty() && !rec.open(opt.record_dir, seq.get(), res.error)) return res;
  std::vector<CapturedFrame> frames;
  // MAVLink to and from a real UDP peer (a ground station, pymavlink, the operator service).
  host::link::UdpSocket mav;
  link::PeerId mav_default = link::kNoPeer;
  if (!opt.mavlink_url.empty()) {
    if (!host::link::parse_udp_url(opt.mavlink_url, mav_default, res.error)) return res;
    if (!mav.open("0.0.0.0", opt.mavlink_bind_port, res.error)) return res;
    std::fprintf(stderr, "sim: MAVLink to %s, drone side listening on UDP %u\n", opt.mavlink_url.c_str(), mav.local_port());
  }
  std::vector<std::uint8_t> udp_buf(4096);
  host::link::UdpSocket frame_sock;
  link::PeerId frame_peer = link::kNoPeer;
  if (!opt.frame_stream_url.empty()) {
    if (!opt.cameras) {
      res.error = "--frame-stream needs --cameras";
      return res;
    }
    if (!host::link::parse_udp_url(opt.frame_stream_url, frame_peer, res.error)) return res;
    if (!frame_sock.open("0.0.0.0", 0, res.error)) return res;
  }
  host::link::UdpSocket sdk_at, sdk_nav;
  if (opt.sdk_server) {
    if (!sdk_at.open("0.0.0.0", opt.sdk_at_port, res.error) || !sdk_nav.open("0.0.0.0", opt.sdk_navdata_port, res.error))
      return res;
    std::fprintf(stderr, "sim: SDK-compatible server (UNAUTHENTICATED): AT on UDP %u, navdata on UDP %u\n",
                 sdk_at.local_port(), sdk_nav.local_port());
  }
  int pending_front = -1, pending_bottom = -1;
  TimeUs pending_front_t = 0, pending_bottom_t = 0;
  StandInVisionSource vision(stand_in, seed);

  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<std::uint8_t> nav(16384);
  std::vector<FlightSample> samples;
  samples.reserve(static_cast<std::size_t>(duration * 200) + 16);
  std::vector<double> latency_ms;
  json transitions = json::array(), failsafes = json::array(), console = json::array();
  std::deque<std::string> mission;
  for (const auto& p : opt.params) {
    const auto eq = p.find('=');
    mission.push_back("param " + (eq == std::string::npos ? p : p.substr(0, eq) + " " + p.substr(eq + 1)));
  }
  if (opt.schedule.empty()) {
    mission.insert(mission.end(), sc.mission.begin(), sc.mission.end());
  } else {
    mission.push_back("takeoff");
    if (opt.placement == ControlPlacement::kOnboard) {
      // Each scheduled setpoint becomes a goto that completes on arrival, so the next one
      // starts at its own time instead of waiting in the queue.
      mission.push_back("setStayTime 0");
      mission.push_back("setReference 0 0 0 0");
    }
  }
  std::size_t next_sched = 0;
  const bool host_control = opt.placement == ControlPlacement::kHost;
  control::PositionController host_pc;
  TimeUs next_host_send = 0;
  TimeUs next_heartbeat = 0;
  TimeUs last_tick_sent = 0;
  bool host_active = false;
  bool origin_sent = false, mission_started = false;
  bool crashed = false;
  double crash_t = -1;
  float last_dbg[ls::kDebugValues] = {};
  TickIn in;
  TickOut out;
  double next_progress = 1.0;
  const TimeUs end_us = from_seconds(duration);

  while (sim.now() < end_us) {
    sim.advance(kStepUs);
    const TimeUs now = sim.now();
    vision.update(sim.truth());
    if (rig) {
      frames.clear();
      rig->update(sim, frames);
      for (const auto& f : frames) {
        // To the firmware's cameras, then to the recording.
        const int slot = cam_mem.put(f.front, f.image.bgr);
        if (f.front) {
          pending_front = slot;
          pending_front_t = f.t_capture_us;
        } else {
          pending_bottom = slot;
          pending_bottom_t = f.t_capture_us;
        }
        if (!seq) continue;
        if (f.front) seq->add_front(to_seconds(f.t_capture_us), f.image);
        else seq->add_bottom(to_seconds(f.t_capture_us), f.image);
      }
    }
    in.datagrams.clear();
    if (!origin_sent) {
      const auto& tr = sim.truth();
      const double yaw = rad2deg(euler_from_quat(tr.q_world_body).z());
      char line[128];
      std::snprintf(line, sizeof line, "origin %.5f %.5f %.5f %.4f", tr.p_world.x(), tr.p_world.y(), tr.p_world.z(), yaw);
      in.datagrams.push_back(text_datagram(ls::Channel::kConsole, line));
      // The drone's signing clock starts at the host's wall clock (docs/link.md).
      const auto unix_us = std::chrono::duration_cast<std::chrono::microseconds>(
                               std::chrono::system_clock::now().time_since_epoch()).count();
      std::snprintf(line, sizeof line, "signing-time %llu",
                    static_cast<unsigned long long>(link::signing_timestamp_from_unix_us(unix_us)));
      in.datagrams.push_back(text_datagram(ls::Channel::kConsole, line));
      if (mav.is_open()) {
        std::snprintf(line, sizeof line, "link-peer %llu", static_cast<unsigned long long>(mav_default));
        in.datagrams.push_back(text_datagram(ls::Channel::kConsole, line));
      }
      if (opt.sdk_server) in.datagrams.push_back(text_datagram(ls::Channel::kConsole, "sdk-server on"));
      origin_sent = true;
    }
    // The mission starts once the firmware reports a calibrated attitude and a healthy EKF.
    if (!mission_started && last_dbg[app::kDbgAttValid] > 0.5f && last_dbg[app::kDbgEkfHealthy] > 0.5f) {
      mission_started = true;
    }
    while (mission_started && !mission.empty() && in.datagrams.size() + 4 < ls::kMaxDatagramsPerMessage) {
      in.datagrams.push_back(text_datagram(ls::Channel::kConsole, mission.front()));
      mission.pop_front();
    }
    // Scheduled setpoints (experiments).
    const double t_s = to_seconds(now);
    Eigen::Vector3d host_target = sim.truth().p_world;
    if (!opt.schedule.empty()) {
      while (mission_started && mission.empty() && next_sched < opt.schedule.size() && t_s >= opt.schedule[next_sched].t) {
        if (!host_control) {
          const auto& p = opt.schedule[next_sched].p_world;
          char line[96];
          std::snprintf(line, sizeof line, "goto %.4f %.4f %.4f 0", p.x(), p.y(), p.z());
          in.datagrams.push_back(text_datagram(ls::Channel::kConsole, line));
        }
        ++next_sched;
      }
      if (next_sched > 0) host_target = opt.schedule[next_sched - 1].p_world;
    }
    if (opt.ground_station && now >= next_heartbeat) {
      static const char kBeat[] = "heartbeat";
      sim.downlink().send(now, reinterpret_cast<const std::uint8_t*>(kBeat), sizeof kBeat - 1, kWifiConsole);
      next_heartbeat = now + kUsPerS / 5;  // 5 Hz: the 1 s link-loss timeout needs several messages per second
    }
    if (host_control) {
      const int mode = static_cast<int>(last_dbg[app::kDbgMode]);
      const bool hovering = mode == static_cast<int>(control::FlightMode::kHold) ||
                            mode == static_cast<int>(control::FlightMode::kExternal);
      // Estimates up the link at the host rate once the drone hovers after its take-off.
      if (hovering && next_sched > 0 && now >= next_host_send) {
        std::uint8_t b[40];
        store_le64(b, static_cast<std::uint64_t>(now));
        const int idx[7] = {app::kDbgPx, app::kDbgPy, app::kDbgPz, app::kDbgVx, app::kDbgVy, app::kDbgVz, app::kDbgYaw};
        for (int i = 0; i < 7; ++i) store_lef32(b + 8 + 4 * i, last_dbg[idx[i]]);
        sim.uplink().send(now, b, 36, kWifiEstimate);
        next_host_send = now + from_seconds(1.0 / opt.host_rate_hz);
      }
    }
    // What the Wi-Fi delivers to the host side: estimates (delay experiment) and MAVLink.
    {
      WifiDatagram dg;
      while (sim.uplink().receive(now, dg)) {
        if (dg.channel == kWifiSdkNavdata) {
          if (sdk_nav.is_open() && dg.data.size() > 8) sdk_nav.send_to(load_le64(dg.data.data()), dg.data.data() + 8, dg.data.size() - 8);
          continue;
        }
        if (dg.channel == kWifiFrames) {
          if (frame_sock.is_open()) frame_sock.send_to(frame_peer, dg.data.data(), dg.data.size());
          continue;
        }
        if (dg.channel == kWifiMavlink) {
          if (mav.is_open() && dg.data.size() > 8) {
            link::PeerId to = load_le64(dg.data.data());
            if (to == link::kNoPeer) to = mav_default;
            mav.send_to(to, dg.data.data() + 8, dg.data.size() - 8);
          }
          continue;
        }
        if (!host_control || dg.channel != kWifiEstimate || dg.data.size() != 36) continue;
        // The host controller answers every estimate that arrives.
        const TimeUs t_est = static_cast<TimeUs>(load_le64(dg.data.data()));
        float v[7];
        for (int i = 0; i < 7; ++i) v[i] = load_lef32(dg.data.data() + 8 + 4 * i);
        // The host knows the age because the simulator shares one clock; on a real link that is
        // what the time synchronisation (issue 7) provides.
        const float age = opt.host_predict ? static_cast<float>(to_seconds(now - t_est)) : 0.0f;
        control::PositionEstimate pe;
        pe.v_world = Vec3f(v[3], v[4], v[5]);
        pe.p_world = Vec3f(v[0], v[1], v[2]) + pe.v_world * age;
        pe.yaw = v[6];
        control::PositionTarget tgt;
        tgt.p_world = host_target.cast<float>();
        const control::AttitudeCommand c = host_pc.update(tgt, pe, static_cast<float>(1.0 / opt.host_rate_hz));
        char line[96];
        const int n = std::snprintf(line, sizeof line, "external %.5f %.5f %.5f %.5f", c.roll, c.pitch, c.yaw_rate, c.gaz);
        sim.downlink().send(now, reinterpret_cast<const std::uint8_t*>(line), static_cast<std::size_t>(n), kWifiConsole);
        host_active = true;
      }
    }
    // SDK clients' datagrams enter the simulated Wi-Fi with their sender, as MAVLink's do.
    for (auto* sock : {&sdk_at, &sdk_nav}) {
      if (!sock->is_open()) continue;
      link::PeerId from = link::kNoPeer;
      int n_udp;
      while ((n_udp = sock->recv_from(udp_buf.data() + 8, udp_buf.size() - 8, from, 0)) > 0) {
        store_le64(udp_buf.data(), from);
        sim.downlink().send(now, udp_buf.data(), static_cast<std::size_t>(n_udp) + 8,
                            sock == &sdk_at ? kWifiSdkAt : kWifiSdkNavdata);
      }
    }
    // A real ground station's datagrams enter the simulated Wi-Fi with their sender.
    if (mav.is_open()) {
      link::PeerId from = link::kNoPeer;
      int n_udp;
      while ((n_udp = mav.recv_from(udp_buf.data() + 8, udp_buf.size() - 8, from, 0)) > 0) {
        store_le64(udp_buf.data(), from);
        sim.downlink().send(now, udp_buf.data(), static_cast<std::size_t>(n_udp) + 8, kWifiMavlink);
      }
    }
    {
      WifiDatagram dg;
      while (sim.downlink().receive(now, dg) && in.datagrams.size() < ls::kMaxDatagramsPerMessage - 4) {
        if (dg.channel == kWifiMavlink || dg.channel == kWifiSdkAt || dg.channel == kWifiSdkNavdata) {
          ls::Datagram d;
          d.channel = dg.channel == kWifiMavlink ? ls::Channel::kMavlink
                      : dg.channel == kWifiSdkAt ? ls::Channel::kSdkAt
                                                 : ls::Channel::kSdkNavdata;
          d.len = static_cast<std::uint16_t>(std::min(dg.data.size(), ls::kMaxDatagram));
          std::memcpy(d.data, dg.data.data(), d.len);
          in.datagrams.push_back(d);
        } else {
          in.datagrams.push_back(text_datagram(ls::Channel::kConsole, std::string(dg.data.begin(), dg.data.end())));
        }
      }
    }
    vision.due(now, in.datagrams);
    const std::size_t n = sim.take_navboard_bytes(nav.data(), nav.size());
    // The firmware's HAL loop wakes on its read timeout even when the navboard is silent.
    const bool timeout_wake = now - last_tick_sent >= app::FlightStack::kWatchdogPeriodUs;
    const bool frame_due = pending_front >= 0 || pending_bottom >= 0;
    if (n == 0 && in.datagrams.empty() && !timeout_wake && !frame_due) continue;
    last_tick_sent = now;

    in.tick = ls::Tick{};
    in.tick.t_us = now;
    in.tick.navboard_bytes = static_cast<std::uint32_t>(n);
    in.tick.battery_volts = sim.battery_volts();
    in.tick.battery_valid = true;
    in.tick.motor_cutout = sim.motor_cutout();
    in.tick.front_slot = pending_front;
    in.tick.front_capture_us = pending_front_t;
    in.tick.bottom_slot = pending_bottom;
    in.tick.bottom_capture_us = pending_bottom_t;
    pending_front = pending_bottom = -1;
    in.navboard = nav.data();
    if (!fw->step(in, out)) {
      res.error = std::string("firmware (") + fw->kind() + "): " + fw->error();
      fw->finish();
      return res;
    }
    if (!out.motor.empty()) sim.set_motor_bytes(out.motor.data(), out.motor.size());
    for (const auto& d : out.datagrams) {
      if (d.channel == ls::Channel::kEvent) {
        control::FlightEvent e;
        if (!app::simchan::decode_event(d.data, d.len, e)) continue;
        if (e.is_failsafe) {
          failsafes.push_back({to_seconds(e.t_us), control::failsafe_name(e.failsafe)});
        } else {
          transitions.push_back({to_seconds(e.t_us), control::mode_name(e.from), control::mode_name(e.to)});
        }
      } else if (d.channel == ls::Channel::kSdkNavdata) {
        sim.uplink().send(now, d.data, d.len, kWifiSdkNavdata);
      } else if (d.channel == ls::Channel::kFrameStream) {
        sim.uplink().send(now, d.data, d.len, kWifiFrames);
      } else if (d.channel == ls::Channel::kMavlink) {
        // Onto the simulated Wi-Fi; the peer prefix rides along.
        sim.uplink().send(now, d.data, d.len, kWifiMavlink);
      } else if (d.channel == ls::Channel::kConsole) {
        std::string reply(reinterpret_cast<const char*>(d.data), d.len);
        if (reply != "ok: external" && reply != "ok: alive" && reply != "ok: signing time set" && reply != "ok: link peer set" && reply.rfind("ok: SDK server", 0) != 0) console.push_back({to_seconds(now), std::move(reply)});
      }
    }
    if (out.done.motor_bytes > 0) {
      latency_ms.push_back(out.done.processing_us * 1e-3);
      std::copy(out.done.values, out.done.values + ls::kDebugValues, last_dbg);
      const auto& tr = sim.truth();
      FlightSample fs;
      fs.t = to_seconds(now);
      fs.mode = static_cast<int>(last_dbg[app::kDbgMode]);
      fs.p_true = tr.p_world;
      fs.p_est = Eigen::Vector3d(last_dbg[app::kDbgPx], last_dbg[app::kDbgPy], last_dbg[app::kDbgPz]);
      fs.v_true = tr.v_world;
      fs.v_est = Eigen::Vector3d(last_dbg[app::kDbgVx], last_dbg[app::kDbgVy], last_dbg[app::kDbgVz]);
      fs.target = Eigen::Vector3d(last_dbg[app::kDbgTargetX], last_dbg[app::kDbgTargetY], last_dbg[app::kDbgTargetZ]);
      // Under host control the setpoint is the host's, not the firmware's (frozen) hold target.
      // (Also while the firmware has fallen back to hold after a late command: the setpoint the
      // experiment flies is still the host's.)
      if (host_control && host_active) fs.target = host_target;
      samples.push_back(fs);
      if (rec.is_open()) rec.write(tr, last_dbg);
    }
    if (sim.truth().crashed && !crashed) {
      crashed = true;
      crash_t = to_seconds(now);
    }
    if (opt.realtime) {
      const auto target = wall_start + std::chrono::microseconds(now);
      std::this_thread::sleep_until(target);
    }
    if (opt.progress && to_seconds(now) >= next_progress) {
      opt.progress(to_seconds(now), duration);
      next_progress += 1.0;
    }
    // A crashed drone stays crashed: a second more shows the aftermath, then stop.
    if (crashed && to_seconds(now) > crash_t + 1.0) break;
  }
  fw->finish();
  if (seq && !seq->close(res.error)) return res;
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  json& r = res.report;
  r["scenario"] = sc.name;
  r["scenario_file"] = sc.file;
  r["seed"] = seed;
  r["firmware"] = fw->kind();
  r["duration_s"] = to_seconds(sim.now());
  r["crashed"] = crashed;
  r["crash_time_s"] = crash_t;
  r["mode_transitions"] = transitions;
  r["failsafes"] = failsafes;
  r["final_mode"] = control::mode_name(static_cast<control::FlightMode>(static_cast<int>(last_dbg[app::kDbgMode])));
  const auto& tr = sim.truth();
  r["final_position"] = {tr.p_world.x(), tr.p_world.y(), tr.p_world.z()};
  r["landed"] = tr.landed;
  r["console"] = console;
  r["mission_left"] = mission.size();
  r["control"] = host_control ? "host" : "onboard";
  // Where the EKF's velocity and pose observations came from.
  r["vision"] = {{"onboard", fw_spec.vision.empty() ? "off" : fw_spec.vision},
                 {"stand_in_velocity", stand_in.enabled && stand_in.velocity},
                 {"stand_in_pose", stand_in.enabled && stand_in.pose}};
  FirmwareDriver::VisionCounts vc;
  if (fw->vision_counts(&vc))
    r["vision"]["counts"] = {{"bottom_frames", vc.bottom_frames}, {"front_frames", vc.front_frames},
                             {"flow_valid", vc.flow_valid}, {"velocities", vc.velocities},
                             {"poses", vc.poses}, {"refused", vc.refused},
                             {"keyframes_sent", vc.keyframes_sent}, {"scale", vc.scale},
                             {"scale_sigma", vc.scale_sigma}, {"scale_updates", vc.scale_updates},
                             {"map_resets", vc.map_resets}, {"front_no_nav", vc.front_no_nav},
                             {"bottom_no_nav", vc.bottom_no_nav}, {"slam_state", vc.slam_state},
                             {"slam_tracks", vc.slam_tracks}, {"slam_inliers", vc.slam_inliers}};
  if (fw->vision_counts(&vc)) {
    json fs = json::object();
    for (int i = 0; i < 6; ++i) fs[vision::to_string(static_cast<vision::FlowStatus>(i))] = vc.flow_status[i];
    r["vision"]["counts"]["flow_status"] = fs;
  }
  if (mav.is_open()) r["mavlink"] = {{"url", opt.mavlink_url}, {"local_port", mav.local_port()}};
  r["host_control_active"] = host_active;
  r["wifi"] = {{"delay_ms", sc.wifi.delay_ms}, {"jitter_ms", sc.wifi.jitter_ms}, {"loss", sc.wifi.loss},
               {"uplink_delivered", sim.uplink().stats().delivered}, {"downlink_delivered", sim.downlink().stats().delivered}};
  r["navboard"] = {{"packets_sent", sim.counters().navboard_packets},
                   {"bytes_garbled", sim.counters().garbled_bytes},
                   {"bytes_dropped", sim.counters().dropped_bytes},
                   {"packets_decoded", static_cast<std::uint64_t>(last_dbg[app::kDbgNavPackets])},
                   {"bad_checksum", static_cast<std::uint64_t>(last_dbg[app::kDbgNavBadChecksum])},
                   {"resyncs", static_cast<std::uint64_t>(last_dbg[app::kDbgNavResyncs])}};
  r["battery_final_v"] = tr.battery_volts;
  r["camera_frames"] = rig ? rig->frames_rendered() : 0;
  compute_flight_metrics(samples, MetricsOptions{}, r);
  r["wall"] = {{"seconds", wall_s},
               {"sim_speed_x", wall_s > 0 ? to_seconds(sim.now()) / wall_s : 0.0},
               {"loop_latency_ms",
                {{"p50", percentile(latency_ms, 0.5)},
                 {"p99", percentile(latency_ms, 0.99)},
                 {"max", latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end())}}}};
  res.ok = true;
  return res;
}

}  // namespace sp::sim
