#include "firmware/vision/pipeline_calls.hpp"

#include <cerrno>
#include <cstring>
#include <memory>

namespace sp::vision {
namespace {

constexpr char kMagic[8] = {'S', 'P', 'V', 'O', 'C', 'A', 'L', '1'};
enum Record : std::uint8_t { kConfig = 1, kNav = 2, kFrame = 3, kPoll = 4, kEnd = 0xFF };

// Little-endian on both ends (x86-64 and ARM EABI are), so values go as their bytes; the
// format says little-endian so that a big-endian port knows to swap.
template <class T>
void put_value(std::vector<std::uint8_t>& b, T v) {
  std::uint8_t raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  b.insert(b.end(), raw, raw + sizeof(T));
}

void put_camera(std::vector<std::uint8_t>& b, const CameraIntrinsics& c) {
  put_value<std::int32_t>(b, c.width);
  put_value<std::int32_t>(b, c.height);
  for (float v : {c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3}) put_value(b, v);
}

class Reader {
 public:
  explicit Reader(std::FILE* f) : f_(f) {}
  template <class T>
  bool get(T* v) {
    return std::fread(v, sizeof(T), 1, f_) == 1;
  }
  bool bytes(void* p, std::size_t n) { return std::fread(p, 1, n, f_) == n; }
  bool camera(CameraIntrinsics* c) {
    std::int32_t w = 0, h = 0;
    if (!get(&w) || !get(&h)) return false;
    c->width = w;
    c->height = h;
    float* fields[] = {&c->fx, &c->fy, &c->cx, &c->cy, &c->k1, &c->k2, &c->p1, &c->p2, &c->k3};
    for (float* v : fields)
      if (!get(v)) return false;
    return true;
  }

 private:
  std::FILE* f_;
};

}  // namespace

bool PipelineCallWriter::open(const std::string& path, const PipelineConfig& cfg, double t0, std::string& error) {
  close();
  f_ = std::fopen(path.c_str(), "wb");
  if (f_ == nullptr) {
    error = "cannot create '" + path + "': " + std::strerror(errno);
    return false;
  }
  ok_ = true;
  std::vector<std::uint8_t> b(kMagic, kMagic + sizeof kMagic);
  b.push_back(kConfig);
  put_value(b, t0);
  put_camera(b, cfg.slam.camera);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) put_value(b, cfg.slam.R_body_cam(r, c));
  for (int i = 0; i < 3; ++i) put_value(b, cfg.slam.p_body_cam(i));
  put_value<std::int32_t>(b, cfg.slam.max_tracks);
  put_value(b, cfg.image_delay_s);
  b.push_back(cfg.enable_flow ? 1 : 0);
  put_camera(b, cfg.flow.camera);
  put(b.data(), b.size());
  return ok_;
}

void PipelineCallWriter::put(const void* p, std::size_t n) {
  if (f_ != nullptr && std::fwrite(p, 1, n, f_) != n) ok_ = false;
}

void PipelineCallWriter::nav(const NavSample& s) {
  std::vector<std::uint8_t> b;
  b.reserve(64);
  b.push_back(kNav);
  put_value<std::int64_t>(b, s.t_us);
  for (float v : {s.q_world_body.w(), s.q_world_body.x(), s.q_world_body.y(), s.q_world_body.z()}) put_value(b, v);
  for (int i = 0; i < 3; ++i) put_value(b, s.p_world(i));
  for (int i = 0; i < 3; ++i) put_value(b, s.v_world(i));
  for (float v : {s.height_agl, s.ground_z, s.height_sigma, s.pos_sigma}) put_value(b, v);
  b.push_back(s.valid ? 1 : 0);
  put(b.data(), b.size());
}

void PipelineCallWriter::gray(bool front, ImageView img, TimeUs t_capture_us, std::uint32_t seq) {
  std::vector<std::uint8_t> b;
  b.push_back(kFrame);
  b.push_back(front ? 0 : 1);
  b.push_back(0);
  put_value<std::int64_t>(b, t_capture_us);
  put_value<std::uint32_t>(b, seq);
  put_value<std::int32_t>(b, img.width);
  put_value<std::int32_t>(b, img.height);
  put(b.data(), b.size());
  for (int y = 0; y < img.height; ++y) put(img.data + static_cast<std::ptrdiff_t>(y) * img.stride, static_cast<std::size_t>(img.width));
}

void PipelineCallWriter::uyvy(bool front, const hal::CameraFrame& f) {
  std::vector<std::uint8_t> b;
  b.push_back(kFrame);
  b.push_back(front ? 0 : 1);
  b.push_back(1);
  put_value<std::int64_t>(b, f.t_capture_us);
  put_value<std::uint32_t>(b, f.seq);
  put_value<std::int32_t>(b, f.width);
  put_value<std::int32_t>(b, f.height);
  put(b.data(), b.size());
  for (int y = 0; y < f.height; ++y)
    put(f.uyvy + static_cast<std::ptrdiff_t>(y) * f.stride_bytes, static_cast<std::size_t>(f.width) * 2);
}

void PipelineCallWriter::poll(TimeUs now) {
  std::vector<std::uint8_t> b;
  b.push_back(kPoll);
  put_value<std::int64_t>(b, now);
  put(b.data(), b.size());
}

bool PipelineCallWriter::close() {
  if (f_ == nullptr) return ok_;
  const std::uint8_t end = kEnd;
  put(&end, 1);
  if (std::fclose(f_) != 0) ok_ = false;
  f_ = nullptr;
  return ok_;
}

bool replay_pipeline_calls(const std::string& path, PipelineReplay& out, std::string& error) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) {
    error = "cannot open '" + path + "': " + std::strerror(errno);
    return false;
  }
  Reader rd(file.get());
  char magic[8];
  std::uint8_t type = 0;
  if (!rd.bytes(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) {
    error = "'" + path + "' is not a pipeline call log (no SPVOCAL1 header)";
    return false;
  }
  PipelineConfig cfg;
  std::int32_t max_tracks = 0;
  std::uint8_t enable_flow = 0;
  bool ok = rd.get(&type) && type == kConfig && rd.get(&out.t0) && rd.camera(&cfg.slam.camera);
  for (int r = 0; ok && r < 3; ++r)
    for (int c = 0; ok && c < 3; ++c) ok = rd.get(&cfg.slam.R_body_cam(r, c));
  for (int i = 0; ok && i < 3; ++i) ok = rd.get(&cfg.slam.p_body_cam(i));
  ok = ok && rd.get(&max_tracks) && rd.get(&cfg.image_delay_s) && rd.get(&enable_flow) && rd.camera(&cfg.flow.camera);
  if (!ok || !cfg.slam.camera.valid()) {
    error = "'" + path + "': bad or truncated configuration record";
    return false;
  }
  cfg.slam.max_tracks = max_tracks;
  cfg.enable_flow = enable_flow != 0;
  auto pipe = std::make_unique<VisionPipeline>(cfg, VisionPipeline::Mode::kSynchronous);
  std::vector<std::uint8_t> pixels;
  VisionMeasurement ms[64];
  for (;;) {
    if (!rd.get(&type)) {
      error = "'" + path + "': truncated (no end record) after " + std::to_string(out.frames) + " frames";
      return false;
    }
    if (type == kEnd) break;
    if (type == kNav) {
      NavSample s;
      std::int64_t t = 0;
      float q[4], v[10];
      std::uint8_t valid = 0;
      if (!rd.get(&t) || !rd.bytes(q, sizeof q) || !rd.bytes(v, sizeof v) || !rd.get(&valid)) {
        error = "'" + path + "': truncated navigation record";
        return false;
      }
      s.t_us = t;
      s.q_world_body = Quatf(q[0], q[1], q[2], q[3]);
      s.p_world = Vec3f(v[0], v[1], v[2]);
      s.v_world = Vec3f(v[3], v[4], v[5]);
      s.height_agl = v[6];
      s.ground_z = v[7];
      s.height_sigma = v[8];
      s.pos_sigma = v[9];
      s.valid = valid != 0;
      pipe->on_nav_sample(s);
      ++out.navs;
    } else if (type == kFrame) {
      std::uint8_t cam = 0, fmt = 0;
      std::int64_t t = 0;
      std::uint32_t seq = 0;
      std::int32_t w = 0, h = 0;
      if (!rd.get(&cam) || !rd.get(&fmt) || !rd.get(&t) || !rd.get(&seq) || !rd.get(&w) || !rd.get(&h) || cam > 1 ||
          fmt > 1 || w <= 0 || h <= 0 || w > 4096 || h > 4096) {
        error = "'" + path + "': bad frame record after " + std::to_string(out.frames) + " frames";
        return false;
      }
      const std::size_t row = static_cast<std::size_t>(w) * (fmt == 1 ? 2 : 1);
      pixels.resize(row * static_cast<std::size_t>(h));
      if (!rd.bytes(pixels.data(), pixels.size())) {
        error = "'" + path + "': truncated frame " + std::to_string(out.frames);
        return false;
      }
      ++out.frames;
      if (fmt == 1) {
        hal::CameraFrame f;
        f.t_capture_us = t;
        f.seq = seq;
        f.width = w;
        f.height = h;
        f.stride_bytes = static_cast<int>(row);
        f.uyvy = pixels.data();
        if (cam == 0) pipe->on_front_frame(f);
        else pipe->on_bottom_frame(f);
      } else {
        const ImageView img{pixels.data(), w, h, w};
        if (cam == 0) pipe->on_front_gray(img, t);
        else pipe->on_bottom_gray(img, t);
      }
      if (cam == 0) out.front.push_back(ReplayedFront{to_seconds(pipe->last_front().t_us) + out.t0, pipe->last_front()});
    } else if (type == kPoll) {
      std::int64_t now = 0;
      if (!rd.get(&now)) {
        error = "'" + path + "': truncated poll record";
        return false;
      }
      pipe->poll(now, ms, 64);
      ++out.polls;
    } else {
      error = "'" + path + "': unknown record type " + std::to_string(type) + " after " + std::to_string(out.frames) + " frames";
      return false;
    }
  }
  pipe->slam().wait_for_mapping();
  return true;
}

void format_tum_line(double t, const slam::SlamFrameResult& r, char* out, std::size_t cap) {
  const Quatf q(r.T_map_cam.R);
  const Vec3f c = r.T_map_cam.t;
  std::snprintf(out, cap, "%.6f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n", t, c.x(), c.y(), c.z(), q.x(), q.y(), q.z(), q.w());
}

}  // namespace sp::vision
