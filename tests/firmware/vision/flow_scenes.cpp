#include "flow_scenes.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/vision/optical_flow.hpp"

namespace sp::vision::testing {

void FlowMotion::at(double t, double* p, double* yaw, double* pitch, double* roll) const {
  p[0] = x0 + vx * t;
  p[1] = y0 + vy * t;
  p[2] = z;
  *yaw = yaw_rate * t;
  double s, c;
  det_sincos(2.0 * 3.14159265358979 * tilt_hz * t, &s, &c);
  *pitch = tilt_amp * s;
  *roll = 0.7 * tilt_amp * c;
}

namespace {

FlowMotion motion(double x0, double z, double vx, double vy, double yaw_rate, double tilt_amp) {
  FlowMotion m;
  m.x0 = x0;
  m.z = z;
  m.vx = vx;
  m.vy = vy;
  m.yaw_rate = yaw_rate;
  m.tilt_amp = tilt_amp;
  return m;
}

// FNV-1a over the bytes of everything that decides a scene's pixels.
std::uint64_t fingerprint(const FlowScene& s) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&h](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  const double m[9] = {s.motion.x0,       s.motion.y0,       s.motion.z,        s.motion.vx,     s.motion.vy,
                       s.motion.yaw_rate, s.motion.tilt_amp, s.motion.tilt_hz, kFlowFrameRateHz};
  add(m, sizeof m);
  const std::int32_t w = static_cast<std::int32_t>(s.world), n = s.frames;
  add(&w, sizeof w);
  add(&n, sizeof n);
  return h;
}

constexpr char kMagic[8] = {'S', 'P', 'F', 'L', 'O', 'W', '0', '1'};

struct Header {
  char magic[8];
  char name[24];
  std::int32_t frames, width, height, reserved;
  std::uint64_t fingerprint;
};

Header header_of(const FlowScene& s) {
  const FlowConfig cfg;
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  std::snprintf(h.name, sizeof h.name, "%s", s.name);
  h.frames = s.frames;
  h.width = cfg.camera.width;
  h.height = cfg.camera.height;
  h.fingerprint = fingerprint(s);
  return h;
}

}  // namespace

const std::vector<FlowScene>& flow_scenes() {
  static const std::vector<FlowScene> scenes = {
      // The hovering drone rocks: rotation must not look like motion.
      {"hover", FlowWorld::kFloor, motion(0, 1.0, 0, 0, 0, 0.05), 90},
      // 1 m/s over the floor while yawing and tilting.
      {"floor_yaw_tilt", FlowWorld::kFloor, motion(0, 1.0, 0.8, -0.6, 0.8, 0.08), 120},
      // 1.9 m above the floor along the staircase: the ground height under the drone (the EKF's
      // step-aware g) jumps at each riser.
      {"stairs", FlowWorld::kStairs, motion(0, 1.9, 1.0, 0, 0, 0.05), 180},
      // 1 m/s straight, no rotation: the height-bias test.
      {"floor_1ms", FlowWorld::kFloor, motion(0, 1.0, 1.0, 0, 0, 0), 40},
  };
  return scenes;
}

const FlowScene& flow_scene(const std::string& name) {
  for (const FlowScene& s : flow_scenes())
    if (name == s.name) return s;
  std::fprintf(stderr, "flow_scene: no scene named '%s'\n", name.c_str());
  std::abort();
}

SyntheticWorld flow_world(FlowWorld w) {
  if (w == FlowWorld::kStairs) return SyntheticWorld::stairs(1.0, 8, 0.17, 0.28);  // 0.17 m rise, 0.28 m run
  SyntheticWorld floor;
  floor.add_room(-20, -10, 0, 40, 10, 4, 5);
  return floor;
}

void render_flow_frame(const FlowScene& s, const SyntheticWorld& world, const std::vector<double>& rays, int k,
                       std::uint8_t* out) {
  const FlowConfig cfg;
  double p[3], yaw, pitch, roll;
  s.motion.at(k / kFlowFrameRateHz, p, &yaw, &pitch, &roll);
  const Pose P = camera_pose(p[0], p[1], p[2], yaw, pitch, roll, cfg.R_body_cam, cfg.p_body_cam);
  world.render(rays, cfg.camera, P, out, cfg.camera.width);
}

std::string flow_frames_path(const std::string& dir, const FlowScene& s) {
  return dir + "/flow-" + s.name + ".frames";
}

bool write_flow_frames(const std::string& path, const FlowScene& s, const std::vector<std::uint8_t>& frames) {
  const Header h = header_of(s);
  if (frames.size() != static_cast<std::size_t>(h.frames) * h.width * h.height) return false;
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  bool ok = std::fwrite(&h, sizeof h, 1, f) == 1 && std::fwrite(frames.data(), 1, frames.size(), f) == frames.size();
  ok = (std::fclose(f) == 0) && ok;
  // Renamed into place only when complete, so a reader never sees a torn file.
  return ok && std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool read_flow_frames(const std::string& path, const FlowScene& s, std::vector<std::uint8_t>& frames,
                      std::string* why) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    *why = "no file " + path;
    return false;
  }
  const Header want = header_of(s);
  Header got{};
  bool ok = std::fread(&got, sizeof got, 1, f) == 1;
  if (!ok || std::memcmp(&got, &want, sizeof got) != 0) {
    std::fclose(f);
    *why = path + " holds other frames than scene '" + s.name + "' (magic, size or parameters differ)";
    return false;
  }
  frames.resize(static_cast<std::size_t>(want.frames) * want.width * want.height);
  ok = std::fread(frames.data(), 1, frames.size(), f) == frames.size();
  std::fclose(f);
  if (!ok) *why = path + " is truncated";
  return ok;
}

}  // namespace sp::vision::testing
