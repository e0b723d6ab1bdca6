#include "host/sim/render/renderer.hpp"
#include "host/sim/render/textures.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <mutex>
#include <thread>

namespace sp::sim::render {
namespace {

constexpr float kNear = 0.01f;  // [m] near clipping plane


// log2 of a positive normal float, good to ~0.01 (enough to pick a mip level), from its bits.
inline float fast_log2(float x) {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 255u) - 127);
  bits = (bits & 0x007FFFFFu) | 0x3F800000u;  // mantissa in [1, 2)
  float m;
  std::memcpy(&m, &bits, sizeof m);
  return e + (m - 1.0f) * (1.0f + 0.34f * (2.0f - m));
}

// A face as seen from one camera pose.
struct CamFace {
  float n[3], d;       // plane n . p = d in the camera frame (d < 0: facing the camera)
  float o[3], u[3], v[3];
  float len_u, len_v;
  float tex_u0, tex_v0;  // texture offset in level-0 texels (wrapped)
  float inv_texel_u, inv_texel_v;  // texels per metre along u and v
  float texel_m;                   // for the mip level
  const Face* face;
  const Texture* tex;
  // Light map (RenderScene::irradiance, in float for the inner loop).
  const float* lm;  // null: no map, lm_outside everywhere
  int lm_w, lm_h;
  float lm_wm1, lm_hm1, lm_sx, lm_sy, lm_s0, lm_s1, lm_t0, lm_t1, lm_outside;
  std::uint8_t label;
};

// Per-thread scratch.
struct Scratch {
  std::vector<CamFace> faces;
  std::vector<float> iz;
  std::vector<int> id;
  std::vector<float> post;  // horizontally blurred rows
};

struct Band {
  int r0, r1;  // output rows
  int p0, p1;  // canvas rows
  double t;    // time of the band after t = 0
  Eigen::Isometry3d T_world_cam;
};

// The tone curve: linear radiance -> display value in [0, 1] (sRGB-like gamma with a soft
// shoulder so that highlights roll off instead of clipping hard).
struct ToneLut {
  static constexpr int kSize = 4096;
  static constexpr float kMax = 4.0f;
  float v[kSize + 1];
  ToneLut() {
    for (int i = 0; i <= kSize; ++i) {
      const float x = kMax * static_cast<float>(i) / kSize;
      const float knee = 0.8f;
      const float y = x <= knee ? x : knee + (1.0f - knee) * (1.0f - std::exp(-(x - knee) / (1.0f - knee)));
      v[i] = 255.0f * std::pow(std::min(1.0f, y), 1.0f / 2.2f);
    }
  }
  float operator()(float x) const {
    const float f = std::clamp(x, 0.0f, kMax) * (kSize / kMax);
    const int i = std::min(static_cast<int>(f), kSize - 1);
    const float a = f - static_cast<float>(i);
    return v[i] + (v[i + 1] - v[i]) * a;
  }
};
const ToneLut& tone() {
  static const ToneLut lut;
  return lut;
}

}  // namespace

// ------------------------------------------------------------------------------------------
struct SimCamera::Data {
  CameraModel model;
  Imaging imaging;
  int W = 0, H = 0;
  // Per output pixel.
  std::vector<float> rx, ry;      // undistorted normalised ray (z = 1)
  std::vector<float> cu, cv;      // position on the canvas
  std::vector<float> jxu, jyu, jxv, jyv;  // d(ray)/d(pixel): sub-pixel samples
  std::vector<float> scale;       // ray-plane size of the pixel: footprint for mip levels
  std::vector<float> vignette;
  std::vector<std::uint8_t> ok;   // the lens model is invertible at this pixel
  std::vector<float> row_cv_min, row_cv_max;  // canvas rows each output row touches
  // Canvas: pinhole with the same focal lengths.
  int Wc = 0, Hc = 0;
  float fcx = 0, fcy = 0, ccx = 0, ccy = 0;
  // Frame buffers.
  std::vector<float> linear, linear2;  // W*H*3 linear radiance
  std::vector<int> row_band;           // band index of each row (current frame)
  std::vector<Band> bands;
};

SimCamera::SimCamera(const CameraModel& model, const Imaging& imaging) : d_(std::make_unique<Data>()) {
  Data& d = *d_;
  d.model = model;
  d.imaging = imaging;
  d.W = model.width;
  d.H = model.height;
  const std::size_t n = static_cast<std::size_t>(d.W) * static_cast<std::size_t>(d.H);
  d.rx.resize(n);
  d.ry.resize(n);
  d.ok.assign(n, 1);
  const bool pinhole = model.distortion.is_zero();
  for (int r = 0; r < d.H; ++r)
    for (int c = 0; c < d.W; ++c) {
      Eigen::Vector3d ray;
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(d.W) + static_cast<std::size_t>(c);
      if (!model.unproject({static_cast<double>(c), static_cast<double>(r)}, ray)) {
        d.ok[i] = 0;
        ray = {(c - model.cx) / model.fx, (r - model.cy) / model.fy, 1.0};
      }
      d.rx[i] = static_cast<float>(ray.x());
      d.ry[i] = static_cast<float>(ray.y());
    }
  // Canvas: the bounding box of every output pixel's footprint, plus a margin.
  d.fcx = static_cast<float>(model.fx);
  d.fcy = static_cast<float>(model.fy);
  if (pinhole) {
    d.Wc = d.W;
    d.Hc = d.H;
    d.ccx = static_cast<float>(model.cx);
    d.ccy = static_cast<float>(model.cy);
  } else {
    double umin = 1e30, umax = -1e30, vmin = 1e30, vmax = -1e30;
    auto extend = [&](double u, double v) {
      Eigen::Vector3d ray;
      if (!model.unproject({u, v}, ray)) return;
      const double cu = model.fx * ray.x(), cv = model.fy * ray.y();
      umin = std::min(umin, cu);
      umax = std::max(umax, cu);
      vmin = std::min(vmin, cv);
      vmax = std::max(vmax, cv);
    };
    for (int c = 0; c <= d.W; ++c) {
      extend(c - 0.5, -0.5);
      extend(c - 0.5, d.H - 0.5);
    }
    for (int r = 0; r <= d.H; ++r) {
      extend(-0.5, r - 0.5);
      extend(d.W - 0.5, r - 0.5);
    }
    for (std::size_t i = 0; i < n; ++i) {
      umin = std::min(umin, model.fx * d.rx[i]);
      umax = std::max(umax, model.fx * d.rx[i]);
      vmin = std::min(vmin, model.fy * d.ry[i]);
      vmax = std::max(vmax, model.fy * d.ry[i]);
    }
    const int margin = 3;
    d.ccx = static_cast<float>(-std::floor(umin) + margin);
    d.ccy = static_cast<float>(-std::floor(vmin) + margin);
    d.Wc = static_cast<int>(std::ceil(umax) - std::floor(umin)) + 2 * margin + 1;
    d.Hc = static_cast<int>(std::ceil(vmax) - std::floor(vmin)) + 2 * margin + 1;
  }
  d.cu.resize(n);
  d.cv.resize(n);
  d.row_cv_min.assign(static_cast<std::size_t>(d.H), 1e30f);
  d.row_cv_max.assign(static_cast<std::size_t>(d.H), -1e30f);
  for (int r = 0; r < d.H; ++r)
    for (int c = 0; c < d.W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(d.W) + static_cast<std::size_t>(c);
      if (pinhole) {
        d.cu[i] = static_cast<float>(c);
        d.cv[i] = static_cast<float>(r);
      } else {
        d.cu[i] = d.fcx * d.rx[i] + d.ccx;
        d.cv[i] = d.fcy * d.ry[i] + d.ccy;
      }
      d.row_cv_min[static_cast<std::size_t>(r)] = std::min(d.row_cv_min[static_cast<std::size_t>(r)], d.cv[i]);
      d.row_cv_max[static_cast<std::size_t>(r)] = std::max(d.row_cv_max[static_cast<std::size_t>(r)], d.cv[i]);
    }
  // Ray derivatives by central differences (one-sided at the border).
  d.jxu.resize(n);
  d.jyu.resize(n);
  d.jxv.resize(n);
  d.jyv.resize(n);
  d.scale.resize(n);
  d.vignette.resize(n);
  const double half_diag = std::hypot(0.5 * d.W, 0.5 * d.H);
  for (int r = 0; r < d.H; ++r)
    for (int c = 0; c < d.W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(d.W) + static_cast<std::size_t>(c);
      const int cl = std::max(0, c - 1), cr = std::min(d.W - 1, c + 1);
      const int ru = std::max(0, r - 1), rd = std::min(d.H - 1, r + 1);
      const std::size_t il = static_cast<std::size_t>(r * d.W + cl), ir = static_cast<std::size_t>(r * d.W + cr);
      const std::size_t iu = static_cast<std::size_t>(ru * d.W + c), id = static_cast<std::size_t>(rd * d.W + c);
      d.jxu[i] = (d.rx[ir] - d.rx[il]) / static_cast<float>(cr - cl);
      d.jyu[i] = (d.ry[ir] - d.ry[il]) / static_cast<float>(cr - cl);
      d.jxv[i] = (d.rx[id] - d.rx[iu]) / static_cast<float>(rd - ru);
      d.jyv[i] = (d.ry[id] - d.ry[iu]) / static_cast<float>(rd - ru);
      d.scale[i] = std::sqrt(std::abs(d.jxu[i] * d.jyv[i] - d.jxv[i] * d.jyu[i]));
      // cos^4-like falloff of the relative illumination, scaled so the corner loses `vignetting`.
      const double rr = std::hypot(c - 0.5 * (d.W - 1), r - 0.5 * (d.H - 1)) / half_diag;
      d.vignette[i] = static_cast<float>(1.0 - imaging.vignetting * rr * rr * (2.0 - rr * rr));
    }
  d.linear.assign(n * 3, 0.0f);
  d.linear2.assign(n * 3, 0.0f);
  d.row_band.assign(static_cast<std::size_t>(d.H), 0);
}

SimCamera::~SimCamera() = default;
SimCamera::SimCamera(SimCamera&&) noexcept = default;
SimCamera& SimCamera::operator=(SimCamera&&) noexcept = default;
const CameraModel& SimCamera::model() const { return d_->model; }
const Imaging& SimCamera::imaging() const { return d_->imaging; }
void SimCamera::set_imaging(const Imaging& imaging) {
  const float old_vig = d_->imaging.vignetting;
  d_->imaging = imaging;
  if (imaging.vignetting != old_vig) {
    Data& d = *d_;
    const double half_diag = std::hypot(0.5 * d.W, 0.5 * d.H);
    for (int r = 0; r < d.H; ++r)
      for (int c = 0; c < d.W; ++c) {
        const double rr = std::hypot(c - 0.5 * (d.W - 1), r - 0.5 * (d.H - 1)) / half_diag;
        d.vignette[static_cast<std::size_t>(r * d.W + c)] = static_cast<float>(1.0 - imaging.vignetting * rr * rr * (2.0 - rr * rr));
      }
  }
}
int SimCamera::canvas_width() const { return d_->Wc; }
int SimCamera::canvas_height() const { return d_->Hc; }

Imaging imaging_from_scenario(const Scenario& sc) {
  Imaging im;
  im.noise_std = static_cast<float>(sc.noise.image_noise);
  im.motion_blur = sc.noise.motion_blur;
  im.rolling_shutter = sc.noise.rolling_shutter;
  im.readout_s = sc.noise.rolling_shutter_ms * 1e-3;
  im.noise_seed = sc.seed;
  return im;
}

std::function<Eigen::Isometry3d(double)> camera_trajectory(std::function<Eigen::Isometry3d(double)> T_world_body_at,
                                                           const Eigen::Isometry3d& T_body_cam) {
  return [f = std::move(T_world_body_at), T_body_cam](double t) { return f(t) * T_body_cam; };
}

// ------------------------------------------------------------------------------------------
// Thread pool: the caller plus threads-1 workers run numbered tasks.
struct Renderer::Pool {
  std::vector<std::thread> workers;
  std::mutex m;
  std::condition_variable cv_start, cv_done;
  std::function<void(int, int)> fn;  // (task, thread)
  int tasks = 0;
  std::atomic<int> next{0};
  int running = 0;
  std::uint64_t generation = 0;
  bool stop = false;
  int nthreads = 1;
  std::vector<Scratch> scratch;  // one per thread, kept between frames

  explicit Pool(int n) : nthreads(std::max(1, n)), scratch(static_cast<std::size_t>(nthreads)) {
    for (int t = 1; t < nthreads; ++t) workers.emplace_back([this, t] { loop(t); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lk(m);
      stop = true;
    }
    cv_start.notify_all();
    for (auto& w : workers) w.join();
  }
  void loop(int tid) {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lk(m);
        cv_start.wait(lk, [&] { return stop || generation != seen; });
        if (stop) return;
        seen = generation;
      }
      drain(tid);
      {
        std::lock_guard<std::mutex> lk(m);
        if (--running == 0) cv_done.notify_all();
      }
    }
  }
  void drain(int tid) {
    for (int k = next++; k < tasks; k = next++) fn(k, tid);
  }
  void run(int n, std::function<void(int, int)> f) {
    if (n <= 0) return;
    {
      std::lock_guard<std::mutex> lk(m);
      fn = std::move(f);
      tasks = n;
      next = 0;
      running = static_cast<int>(workers.size());
      ++generation;
    }
    cv_start.notify_all();
    drain(0);
    std::unique_lock<std::mutex> lk(m);
    cv_done.wait(lk, [&] { return running == 0; });
  }
};

namespace {


void transform_faces(const RenderScene& scene, const Eigen::Isometry3d& T_world_cam, std::vector<CamFace>& out) {
  out.clear();
  const Eigen::Isometry3d T = T_world_cam.inverse();
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d tr = T.translation();
  for (const Face& f : scene.faces()) {
    const Eigen::Vector3d n = R * f.normal;
    const Eigen::Vector3d o = R * f.origin + tr;
    const double d = n.dot(o);
    if (d >= -1e-7) continue;  // back-facing, or the camera is in the face's plane
    const Eigen::Vector3d u = R * f.axis_u, v = R * f.axis_v;
    // Quick reject: all four corners behind the near plane.
    const double z0 = o.z(), z1 = o.z() + f.len_u * u.z(), z2 = z1 + f.len_v * v.z(), z3 = o.z() + f.len_v * v.z();
    if (z0 < kNear && z1 < kNear && z2 < kNear && z3 < kNear) continue;
    CamFace c;
    for (int k = 0; k < 3; ++k) {
      c.n[k] = static_cast<float>(n[k]);
      c.o[k] = static_cast<float>(o[k]);
      c.u[k] = static_cast<float>(u[k]);
      c.v[k] = static_cast<float>(v[k]);
    }
    c.d = static_cast<float>(d);
    c.len_u = static_cast<float>(f.len_u);
    c.len_v = static_cast<float>(f.len_v);
    const Texture& tex = scene.texture(f.texture);
    const TextureLevel& L0 = tex.levels[0];
    if (tex.fit_to_face) {
      c.inv_texel_u = static_cast<float>(L0.width / f.len_u);
      c.inv_texel_v = static_cast<float>(L0.height / f.len_v);
      c.tex_u0 = c.tex_v0 = 0.0f;
      c.texel_m = static_cast<float>(std::max(f.len_u / L0.width, f.len_v / L0.height));
    } else {
      c.inv_texel_u = c.inv_texel_v = static_cast<float>(1.0 / tex.texel_m);
      c.tex_u0 = static_cast<float>(std::fmod(f.tex_s0 / tex.texel_m, static_cast<double>(L0.width)));
      c.tex_v0 = static_cast<float>(std::fmod(f.tex_t0 / tex.texel_m, static_cast<double>(L0.height)));
      if (c.tex_u0 < 0) c.tex_u0 += static_cast<float>(L0.width);
      if (c.tex_v0 < 0) c.tex_v0 += static_cast<float>(L0.height);
      c.texel_m = static_cast<float>(tex.texel_m);
    }
    c.face = &f;
    c.tex = &tex;
    c.lm = f.lm_w > 0 ? scene.lightmap_pool().data() + f.lm_offset : nullptr;
    c.lm_w = f.lm_w;
    c.lm_h = f.lm_h;
    c.lm_wm1 = static_cast<float>(f.lm_w - 1);
    c.lm_hm1 = static_cast<float>(f.lm_h - 1);
    c.lm_sx = f.lm_w > 0 ? static_cast<float>(f.lm_w / (f.lm_s1 - f.lm_s0)) : 0.0f;
    c.lm_sy = f.lm_h > 0 ? static_cast<float>(f.lm_h / (f.lm_t1 - f.lm_t0)) : 0.0f;
    c.lm_s0 = static_cast<float>(f.lm_s0);
    c.lm_s1 = static_cast<float>(f.lm_s1);
    c.lm_t0 = static_cast<float>(f.lm_t0);
    c.lm_t1 = static_cast<float>(f.lm_t1);
    c.lm_outside = f.lm_outside;
    c.label = static_cast<std::uint8_t>(f.label);
    out.push_back(c);
  }
}

// Clips a face to z >= kNear, projects it onto the canvas and fills its pixels in rows [p0, p1).
void raster_face(const CamFace& c, int idx, const SimCamera::Data& d, int p0, int p1, float* iz, int* ids) {
  float px[12][3];
  int n = 0;
  const float corners[4][3] = {
      {c.o[0], c.o[1], c.o[2]},
      {c.o[0] + c.len_u * c.u[0], c.o[1] + c.len_u * c.u[1], c.o[2] + c.len_u * c.u[2]},
      {c.o[0] + c.len_u * c.u[0] + c.len_v * c.v[0], c.o[1] + c.len_u * c.u[1] + c.len_v * c.v[1],
       c.o[2] + c.len_u * c.u[2] + c.len_v * c.v[2]},
      {c.o[0] + c.len_v * c.v[0], c.o[1] + c.len_v * c.v[1], c.o[2] + c.len_v * c.v[2]},
  };
  for (int k = 0; k < 4; ++k) {
    const float* a = corners[k];
    const float* b = corners[(k + 1) % 4];
    const bool ain = a[2] >= kNear, bin = b[2] >= kNear;
    if (ain) {
      px[n][0] = a[0];
      px[n][1] = a[1];
      px[n][2] = a[2];
      ++n;
    }
    if (ain != bin) {
      const float t = (kNear - a[2]) / (b[2] - a[2]);
      px[n][0] = a[0] + t * (b[0] - a[0]);
      px[n][1] = a[1] + t * (b[1] - a[1]);
      px[n][2] = kNear;
      ++n;
    }
  }
  if (n < 3) return;
  float X[12], Y[12];
  float ymin = 1e30f, ymax = -1e30f, xmin = 1e30f, xmax = -1e30f;
  for (int k = 0; k < n; ++k) {
    X[k] = d.fcx * px[k][0] / px[k][2] + d.ccx;
    Y[k] = d.fcy * px[k][1] / px[k][2] + d.ccy;
    ymin = std::min(ymin, Y[k]);
    ymax = std::max(ymax, Y[k]);
    xmin = std::min(xmin, X[k]);
    xmax = std::max(xmax, X[k]);
  }
  if (xmax < 0.0f || xmin > static_cast<float>(d.Wc - 1)) return;
  const int j0 = std::max(p0, static_cast<int>(std::ceil(ymin)));
  const int j1 = std::min(p1 - 1, static_cast<int>(std::floor(ymax)));
  if (j0 > j1) return;
  // 1/z is affine on the canvas: 1/z = (n . ray) / d with ray = ((x - ccx)/fcx, (y - ccy)/fcy, 1).
  const float A = c.n[0] / (d.fcx * c.d);
  const float B = c.n[1] / (d.fcy * c.d);
  const float C = (c.n[2] - c.n[0] * d.ccx / d.fcx - c.n[1] * d.ccy / d.fcy) / c.d;
  for (int j = j0; j <= j1; ++j) {
    const float y = static_cast<float>(j);
    float xl = 1e30f, xr = -1e30f;
    for (int k = 0; k < n; ++k) {
      const int k2 = (k + 1) % n;
      const float ya = Y[k], yb = Y[k2];
      if ((ya <= y && y < yb) || (yb <= y && y < ya)) {
        const float x = X[k] + (y - ya) * (X[k2] - X[k]) / (yb - ya);
        xl = std::min(xl, x);
        xr = std::max(xr, x);
      }
    }
    if (xl > xr) continue;
    const int i0 = std::max(0, static_cast<int>(std::ceil(xl)));
    const int i1 = std::min(d.Wc, static_cast<int>(std::ceil(xr)));
    float* zrow = iz + static_cast<std::size_t>(j - p0) * static_cast<std::size_t>(d.Wc);
    int* irow = ids + static_cast<std::size_t>(j - p0) * static_cast<std::size_t>(d.Wc);
    const float base = B * y + C;
    for (int i = i0; i < i1; ++i) {
      const float z = base + A * static_cast<float>(i);
      if (z > zrow[i]) {
        zrow[i] = z;
        irow[i] = idx;
      }
    }
  }
}

// Radiance of face c along camera ray (rx, ry, 1) at depth z. footprint: ray-plane pixel size.
inline void shade(const CamFace& c, const RenderScene& /*scene*/, float rx, float ry, float z, float den, float footprint,
                  float out[3]) {
  const float p[3] = {z * rx, z * ry, z};
  const float q[3] = {p[0] - c.o[0], p[1] - c.o[1], p[2] - c.o[2]};
  const float s = q[0] * c.u[0] + q[1] * c.u[1] + q[2] * c.u[2];
  const float t = q[0] * c.v[0] + q[1] * c.v[1] + q[2] * c.v[2];
  const float rn = std::sqrt(rx * rx + ry * ry + 1.0f);
  const float cos_inc = std::max(0.05f, std::abs(den) / rn);
  const float texels = z * rn * footprint / (std::sqrt(cos_inc) * c.texel_m);
  const float lod = texels > 1.0f ? fast_log2(texels) : 0.0f;
  float alb[3];
  sample_texture(*c.tex, s * c.inv_texel_u + c.tex_u0, t * c.inv_texel_v + c.tex_v0, lod, alb);
  float e = c.lm_outside;
  if (c.lm) {
    const float lx = std::clamp((s - c.lm_s0) * c.lm_sx - 0.5f, 0.0f, c.lm_wm1);
    const float ly = std::clamp((t - c.lm_t0) * c.lm_sy - 0.5f, 0.0f, c.lm_hm1);
    if (s >= c.lm_s0 - 1e-3f && s <= c.lm_s1 + 1e-3f && t >= c.lm_t0 - 1e-3f && t <= c.lm_t1 + 1e-3f) {
      const int x0 = static_cast<int>(lx), y0 = static_cast<int>(ly);
      const int x1 = std::min(x0 + 1, c.lm_w - 1), y1 = std::min(y0 + 1, c.lm_h - 1);
      const float ax = lx - static_cast<float>(x0), ay = ly - static_cast<float>(y0);
      const float* r0 = c.lm + y0 * c.lm_w;
      const float* r1 = c.lm + y1 * c.lm_w;
      e = (r0[x0] + (r0[x1] - r0[x0]) * ax) * (1.0f - ay) + (r1[x0] + (r1[x1] - r1[x0]) * ax) * ay;
    }
  }
  out[0] = alb[0] * e;
  out[1] = alb[1] * e;
  out[2] = alb[2] * e;
}

inline void background(const RenderScene& scene, const Eigen::Matrix3f& R_world_cam, float rx, float ry, float out[3]) {
  const Background& bg = scene.background();
  if (!bg.sky) {
    out[0] = out[1] = out[2] = 0.0f;
    return;
  }
  const Eigen::Vector3f d = (R_world_cam * Eigen::Vector3f(rx, ry, 1.0f)).normalized();
  Eigen::Vector3f c;
  if (d.z() >= 0.0f) {
    const float a = std::sqrt(d.z());
    c = bg.horizon * (1.0f - a) + bg.zenith * a;
  } else {
    const float a = std::min(1.0f, -d.z() * 8.0f);
    c = bg.horizon * (1.0f - a) + bg.ground * a;
  }
  out[0] = c.x();
  out[1] = c.y();
  out[2] = c.z();
}

// Depth of face c along the ray, and whether the ray's point lies on the face (within tol).
inline bool hit_face(const CamFace& c, float rx, float ry, float& z, float& den) {
  den = c.n[0] * rx + c.n[1] * ry + c.n[2];
  if (den >= -1e-9f) return false;
  z = c.d / den;
  if (z < kNear) return false;
  const float q[3] = {z * rx - c.o[0], z * ry - c.o[1], z - c.o[2]};
  const float s = q[0] * c.u[0] + q[1] * c.u[1] + q[2] * c.u[2];
  const float t = q[0] * c.v[0] + q[1] * c.v[1] + q[2] * c.v[2];
  const float tol = 2e-6f + 1e-6f * z;  // float error of s, t is ~1e-7 * z: keep the edge sharp
  return s >= -tol && s <= c.len_u + tol && t >= -tol && t <= c.len_v + tol;
}

void render_band(const RenderScene& scene, SimCamera::Data& d, const Band& b, RenderedFrame& out, Scratch& sc) {
  transform_faces(scene, b.T_world_cam, sc.faces);
  const int rows = b.p1 - b.p0;
  const std::size_t cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(d.Wc);
  if (sc.iz.size() < cells) {
    sc.iz.resize(cells);
    sc.id.resize(cells);
  }
  std::fill(sc.iz.begin(), sc.iz.begin() + static_cast<std::ptrdiff_t>(cells), 0.0f);
  std::fill(sc.id.begin(), sc.id.begin() + static_cast<std::ptrdiff_t>(cells), -1);
  for (std::size_t k = 0; k < sc.faces.size(); ++k)
    raster_face(sc.faces[k], static_cast<int>(k), d, b.p0, b.p1, sc.iz.data(), sc.id.data());

  const Eigen::Matrix3f R_world_cam = b.T_world_cam.linear().cast<float>();
  const float gain = scene.lighting().exposure * d.imaging.exposure;
  const int Wc = d.Wc;
  auto id_at = [&](int i, int j) {
    i = std::clamp(i, 0, Wc - 1);
    j = std::clamp(j, b.p0, b.p1 - 1);
    return sc.id[static_cast<std::size_t>(j - b.p0) * static_cast<std::size_t>(Wc) + static_cast<std::size_t>(i)];
  };
  for (int r = b.r0; r < b.r1; ++r) {
    float* drow = out.depth.ptr<float>(r);
    std::uint8_t* lrow = out.labels.ptr<std::uint8_t>(r);
    for (int col = 0; col < d.W; ++col) {
      const std::size_t p = static_cast<std::size_t>(r) * static_cast<std::size_t>(d.W) + static_cast<std::size_t>(col);
      float* rgb = &d.linear[3 * p];
      if (!d.ok[p]) {
        rgb[0] = rgb[1] = rgb[2] = 0.0f;
        drow[col] = 0.0f;
        lrow[col] = 0;
        continue;
      }
      const float rx = d.rx[p], ry = d.ry[p];
      const float fu = d.cu[p], fv = d.cv[p];
      const int i0 = floor_int(fu), j0 = floor_int(fv);
      const int a = id_at(i0, j0), bb = id_at(i0 + 1, j0), cc = id_at(i0, j0 + 1), dd = id_at(i0 + 1, j0 + 1);
      float col3[3];
      if (a == bb && a == cc && a == dd) {
        float z, den;
        if (a >= 0) {
          const CamFace& f = sc.faces[static_cast<std::size_t>(a)];
          den = f.n[0] * rx + f.n[1] * ry + f.n[2];
          z = den < -1e-9f ? f.d / den : -1.0f;
          if (z >= kNear) {
            shade(f, scene, rx, ry, z, den, d.scale[p], col3);
            drow[col] = z;
            lrow[col] = f.label;
          } else {
            background(scene, R_world_cam, rx, ry, col3);
            drow[col] = 0.0f;
            lrow[col] = 0;
          }
        } else {
          background(scene, R_world_cam, rx, ry, col3);
          drow[col] = 0.0f;
          lrow[col] = 0;
        }
      } else {
        // An edge: resolve the pixel centre and four sub-pixel samples among the faces seen here.
        int cand[4];
        int nc = 0;
        for (int v : {a, bb, cc, dd}) {
          if (v < 0) continue;
          bool dup = false;
          for (int k = 0; k < nc; ++k) dup |= cand[k] == v;
          if (!dup) cand[nc++] = v;
        }
        auto resolve = [&](float sx, float sy, float& z_out, float& den_out) {
          int best = -1;
          float bz = std::numeric_limits<float>::infinity();
          for (int k = 0; k < nc; ++k) {
            float z, den;
            if (hit_face(sc.faces[static_cast<std::size_t>(cand[k])], sx, sy, z, den) && z < bz) {
              bz = z;
              best = cand[k];
              den_out = den;
            }
          }
          z_out = bz;
          return best;
        };
        const bool has_bg = a < 0 || bb < 0 || cc < 0 || dd < 0;
        float zc = 0.0f, denc = -1.0f;
        int centre = resolve(rx, ry, zc, denc);
        if (centre < 0) {
          // Nothing passed the exact test: keep the nearest canvas pixel's face.
          const int nn = id_at(static_cast<int>(std::lround(fu)), static_cast<int>(std::lround(fv)));
          if (nn >= 0) {
            const CamFace& f = sc.faces[static_cast<std::size_t>(nn)];
            denc = f.n[0] * rx + f.n[1] * ry + f.n[2];
            if (denc < -1e-9f && f.d / denc >= kNear) {
              centre = nn;
              zc = f.d / denc;
            }
          }
        }
        drow[col] = centre >= 0 ? zc : 0.0f;
        lrow[col] = centre >= 0 ? sc.faces[static_cast<std::size_t>(centre)].label : 0;
        col3[0] = col3[1] = col3[2] = 0.0f;
        // Four sub-pixel samples, resolved exactly, then shaded once per face they landed on
        // (at their mean ray, weighted by their count): an edge pixel costs two shadings, not four.
        static const float kOff[4][2] = {{-0.25f, -0.25f}, {0.25f, -0.25f}, {-0.25f, 0.25f}, {0.25f, 0.25f}};
        int sf[4];
        float sxs[4], sys[4];
        for (int k = 0; k < 4; ++k) {
          const float sx = rx + kOff[k][0] * d.jxu[p] + kOff[k][1] * d.jxv[p];
          const float sy = ry + kOff[k][0] * d.jyu[p] + kOff[k][1] * d.jyv[p];
          float z = 0.0f, den = -1.0f;
          int f = resolve(sx, sy, z, den);
          if (f < 0 && !has_bg && centre >= 0) {
            // A sub-sample that left every candidate without background nearby: float noise at a
            // shared edge. It belongs to the centre's face.
            f = centre;
          }
          sf[k] = f;
          sxs[k] = sx;
          sys[k] = sy;
        }
        bool done[4] = {false, false, false, false};
        for (int k = 0; k < 4; ++k) {
          if (done[k]) continue;
          float mx = 0.0f, my = 0.0f;
          int n = 0;
          for (int k2 = k; k2 < 4; ++k2)
            if (!done[k2] && sf[k2] == sf[k]) {
              mx += sxs[k2];
              my += sys[k2];
              ++n;
              done[k2] = true;
            }
          mx /= static_cast<float>(n);
          my /= static_cast<float>(n);
          float c3[3];
          bool shaded = false;
          if (sf[k] >= 0) {
            const CamFace& cf = sc.faces[static_cast<std::size_t>(sf[k])];
            const float den = cf.n[0] * mx + cf.n[1] * my + cf.n[2];
            if (den < -1e-9f && cf.d / den >= kNear) {
              shade(cf, scene, mx, my, cf.d / den, den, 0.5f * d.scale[p], c3);
              shaded = true;
            }
          }
          if (!shaded) background(scene, R_world_cam, mx, my, c3);
          const float w = 0.25f * static_cast<float>(n);
          col3[0] += w * c3[0];
          col3[1] += w * c3[1];
          col3[2] += w * c3[2];
        }
      }
      const float g = gain * d.vignette[p];
      rgb[0] = col3[0] * g;
      rgb[1] = col3[1] * g;
      rgb[2] = col3[2] * g;
    }
  }
}

// Motion blur: average the sharp image along each pixel's image motion over the exposure,
// found by reprojecting its 3D point into the poses at the start and end of the exposure
// (occlusion changes during the exposure are ignored).
void motion_blur_rows(SimCamera::Data& d, const RenderedFrame& out, const std::function<Eigen::Isometry3d(double)>& traj, int r0,
                      int r1) {
  const int kMaxSamples = 8;
  const double te = d.imaging.exposure_time_s;
  const CameraModel& m = d.model;
  int last_band = -1;
  Eigen::Matrix3f Ra = Eigen::Matrix3f::Identity(), Rb = Eigen::Matrix3f::Identity();
  Eigen::Vector3f ta = Eigen::Vector3f::Zero(), tb = Eigen::Vector3f::Zero();
  for (int r = r0; r < r1; ++r) {
    const int bi = d.row_band[static_cast<std::size_t>(r)];
    if (bi != last_band) {
      // Camera motion over the exposure of this band, as transforms from the band's camera frame.
      const Band& b = d.bands[static_cast<std::size_t>(bi)];
      const Eigen::Isometry3d Ta = traj(b.t - 0.5 * te).inverse() * b.T_world_cam;
      const Eigen::Isometry3d Tb = traj(b.t + 0.5 * te).inverse() * b.T_world_cam;
      Ra = Ta.linear().cast<float>();
      ta = Ta.translation().cast<float>();
      Rb = Tb.linear().cast<float>();
      tb = Tb.translation().cast<float>();
      last_band = bi;
    }
    const float* drow = out.depth.ptr<float>(r);
    for (int c = 0; c < d.W; ++c) {
      const std::size_t p = static_cast<std::size_t>(r) * static_cast<std::size_t>(d.W) + static_cast<std::size_t>(c);
      float* dst = &d.linear2[3 * p];
      const float* src = &d.linear[3 * p];
      const float z = drow[c] > 0.0f ? drow[c] : 1000.0f;
      const Eigen::Vector3f P(z * d.rx[p], z * d.ry[p], z);
      const Eigen::Vector3f A = Ra * P + ta, B = Rb * P + tb;
      if (!(A.z() > 1e-3f) || !(B.z() > 1e-3f)) {
        dst[0] = src[0];
        dst[1] = src[1];
        dst[2] = src[2];
        continue;
      }
      // Image positions at the start and end of the exposure (lens model in float).
      auto proj = [&](const Eigen::Vector3f& X, float& u, float& v) {
        const float x = X.x() / X.z(), y = X.y() / X.z();
        const float r2 = x * x + y * y;
        const float k1 = static_cast<float>(m.distortion.k1), k2 = static_cast<float>(m.distortion.k2);
        const float k3 = static_cast<float>(m.distortion.k3), p1 = static_cast<float>(m.distortion.p1);
        const float p2 = static_cast<float>(m.distortion.p2);
        const float rad = 1.0f + r2 * (k1 + r2 * (k2 + r2 * k3));
        u = static_cast<float>(m.fx) * (x * rad + 2.0f * p1 * x * y + p2 * (r2 + 2.0f * x * x)) + static_cast<float>(m.cx);
        v = static_cast<float>(m.fy) * (y * rad + p1 * (r2 + 2.0f * y * y) + 2.0f * p2 * x * y) + static_cast<float>(m.cy);
      };
      float ua, va, ub, vb;
      proj(A, ua, va);
      proj(B, ub, vb);
      const float len = std::hypot(ub - ua, vb - va);
      if (len < 0.5f) {  // less than half a pixel of motion: the sharp pixel is the answer
        dst[0] = src[0];
        dst[1] = src[1];
        dst[2] = src[2];
        continue;
      }
      // About one sample per pixel of motion.
      const int n = std::min(kMaxSamples, static_cast<int>(len) + 1);
      float acc[3] = {0, 0, 0};
      for (int k = 0; k < n; ++k) {
        const float t = (static_cast<float>(k) + 0.5f) / static_cast<float>(n);
        const float x = std::clamp(ua + t * (ub - ua), 0.0f, static_cast<float>(d.W) - 1.001f);
        const float y = std::clamp(va + t * (vb - va), 0.0f, static_cast<float>(d.H) - 1.001f);
        const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
        const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
        const float* s00 = &d.linear[3 * static_cast<std::size_t>(y0 * d.W + x0)];
        const float* s10 = s00 + 3;
        const float* s01 = s00 + 3 * d.W;
        const float* s11 = s01 + 3;
        for (int ch = 0; ch < 3; ++ch)
          acc[ch] += (s00[ch] * (1 - ax) + s10[ch] * ax) * (1 - ay) + (s01[ch] * (1 - ax) + s11[ch] * ax) * ay;
      }
      for (int ch = 0; ch < 3; ++ch) dst[ch] = acc[ch] / static_cast<float>(n);
    }
  }
}

// Standard-normal quantiles at (i + 0.5) / 1024: Gaussian noise from 10 random bits.
struct GaussTable {
  float v[1024];
  GaussTable() {
    for (int i = 0; i < 1024; ++i) {
      // Inverse of the normal CDF by bisection on erfc (set-up only).
      const double p = (i + 0.5) / 1024.0;
      double lo = -8.0, hi = 8.0;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p) lo = mid;
        else hi = mid;
      }
      v[i] = static_cast<float>(0.5 * (lo + hi));
    }
  }
};
const GaussTable& gauss() {
  static const GaussTable t;
  return t;
}

// Optical softness (separable 3-tap Gaussian), tone curve, noise, 8-bit BGR.
void finish_rows(SimCamera::Data& d, const std::vector<float>& src, RenderedFrame& out, std::uint64_t frame, int r0, int r1,
                 std::vector<float>& tmp) {
  const float sigma = d.imaging.blur_sigma_px;
  float w1 = 0.0f, w0 = 1.0f;
  if (sigma > 0.0f) {
    w1 = std::exp(-0.5f / (sigma * sigma));
    const float norm = 1.0f + 2.0f * w1;
    w0 = 1.0f / norm;
    w1 /= norm;
  }
  const int W = d.W;
  // Horizontal pass over rows r0-1 .. r1 (clamped) into tmp.
  const int h0 = std::max(0, r0 - 1), h1 = std::min(d.H, r1 + 1);
  tmp.resize(static_cast<std::size_t>(h1 - h0) * static_cast<std::size_t>(W) * 3);
  for (int r = h0; r < h1; ++r) {
    const float* s = &src[static_cast<std::size_t>(r) * static_cast<std::size_t>(W) * 3];
    float* t = &tmp[static_cast<std::size_t>(r - h0) * static_cast<std::size_t>(W) * 3];
    for (int c = 0; c < W; ++c) {
      const float* l = s + 3 * std::max(0, c - 1);
      const float* m = s + 3 * c;
      const float* rr = s + 3 * std::min(W - 1, c + 1);
      for (int ch = 0; ch < 3; ++ch) t[3 * c + ch] = w1 * (l[ch] + rr[ch]) + w0 * m[ch];
    }
  }
  const ToneLut& lut = tone();
  const float* g = gauss().v;
  const float nstd = d.imaging.noise_std;
  const std::uint32_t seed = mix32(static_cast<std::uint32_t>(d.imaging.noise_seed) ^
                                   mix32(static_cast<std::uint32_t>(d.imaging.noise_seed >> 32) + 0x51ED27u)) ^
                             mix32(static_cast<std::uint32_t>(frame) * 0x9E3779B1u + static_cast<std::uint32_t>(frame >> 32));
  for (int r = r0; r < r1; ++r) {
    std::uint8_t* o = out.bgr.ptr<std::uint8_t>(r);
    const float* up = &tmp[static_cast<std::size_t>(std::max(0, r - 1) - h0) * static_cast<std::size_t>(W) * 3];
    const float* mid = &tmp[static_cast<std::size_t>(r - h0) * static_cast<std::size_t>(W) * 3];
    const float* dn = &tmp[static_cast<std::size_t>(std::min(d.H - 1, r + 1) - h0) * static_cast<std::size_t>(W) * 3];
    for (int c = 0; c < W; ++c) {
      const std::uint32_t h = mix32(seed ^ static_cast<std::uint32_t>(r * W + c) * 0x85EBCA77u);
      for (int ch = 0; ch < 3; ++ch) {
        const int k = 3 * c + ch;
        const float v = w1 * (up[k] + dn[k]) + w0 * mid[k];
        const float noise = nstd > 0.0f ? nstd * g[(h >> (10 * ch)) & 1023u] : 0.0f;
        const float val = std::clamp(lut(v) + noise, 0.0f, 255.0f);
        o[3 * c + (2 - ch)] = static_cast<std::uint8_t>(val + 0.5f);  // BGR order
      }
    }
  }
}

}  // namespace

Renderer::Renderer(const RenderScene& scene, int threads) : scene_(scene), pool_(std::make_unique<Pool>(threads)) {}
Renderer::~Renderer() = default;

void Renderer::render(SimCamera& camera, const Shot& shot, RenderedFrame& out) {
  std::vector<Job> jobs{{&camera, shot, &out}};
  render(jobs);
}

void Renderer::render(std::vector<Job>& jobs) {
  struct Task {
    int job, band;
  };
  std::vector<Task> tasks;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    Job& job = jobs[j];
    SimCamera::Data& d = job.camera->data();
    const Imaging& im = d.imaging;
    RenderedFrame& out = *job.out;
    out.bgr.create(d.H, d.W, CV_8UC3);
    out.depth.create(d.H, d.W, CV_32FC1);
    out.labels.create(d.H, d.W, CV_8UC1);
    const bool moving = static_cast<bool>(job.shot.T_world_cam_at);
    const bool rolling = im.rolling_shutter && moving;
    // Bands: per-pose bands under rolling shutter; otherwise chunks to spread over the threads.
    const int band_rows = rolling ? std::max(1, im.band_rows) : std::max(16, (d.H + 7) / 8);
    d.bands.clear();
    for (int r0 = 0; r0 < d.H; r0 += band_rows) {
      Band b;
      b.r0 = r0;
      b.r1 = std::min(d.H, r0 + band_rows);
      float vmin = 1e30f, vmax = -1e30f;
      for (int r = b.r0; r < b.r1; ++r) {
        vmin = std::min(vmin, d.row_cv_min[static_cast<std::size_t>(r)]);
        vmax = std::max(vmax, d.row_cv_max[static_cast<std::size_t>(r)]);
      }
      b.p0 = std::clamp(static_cast<int>(std::floor(vmin)) - 1, 0, d.Hc - 1);
      b.p1 = std::clamp(static_cast<int>(std::ceil(vmax)) + 2, b.p0 + 1, d.Hc);
      const double row_mid = 0.5 * (b.r0 + b.r1 - 1);
      b.t = 0.5 * im.exposure_time_s + (rolling ? im.readout_s * row_mid / std::max(1, d.H - 1) : 0.0);
      b.T_world_cam = moving ? job.shot.T_world_cam_at(b.t) : job.shot.T_world_cam;
      for (int r = b.r0; r < b.r1; ++r) d.row_band[static_cast<std::size_t>(r)] = static_cast<int>(d.bands.size());
      d.bands.push_back(b);
    }
    out.t_image = 0.5 * im.exposure_time_s + (rolling ? 0.5 * im.readout_s : 0.0);
    out.T_world_cam = moving ? job.shot.T_world_cam_at(out.t_image) : job.shot.T_world_cam;
    for (std::size_t b = 0; b < d.bands.size(); ++b) tasks.push_back({static_cast<int>(j), static_cast<int>(b)});
  }
  // Largest bands first keeps both threads busy to the end.
  std::stable_sort(tasks.begin(), tasks.end(), [&](const Task& a, const Task& b) {
    const Band& ba = jobs[static_cast<std::size_t>(a.job)].camera->data().bands[static_cast<std::size_t>(a.band)];
    const Band& bb = jobs[static_cast<std::size_t>(b.job)].camera->data().bands[static_cast<std::size_t>(b.band)];
    const long wa = static_cast<long>(ba.r1 - ba.r0) * jobs[static_cast<std::size_t>(a.job)].camera->data().W;
    const long wb = static_cast<long>(bb.r1 - bb.r0) * jobs[static_cast<std::size_t>(b.job)].camera->data().W;
    return wa > wb;
  });
  std::vector<Scratch>& scratch = pool_->scratch;
  pool_->run(static_cast<int>(tasks.size()), [&](int k, int tid) {
    const Task& t = tasks[static_cast<std::size_t>(k)];
    Job& job = jobs[static_cast<std::size_t>(t.job)];
    SimCamera::Data& d = job.camera->data();
    render_band(scene_, d, d.bands[static_cast<std::size_t>(t.band)], *job.out, scratch[static_cast<std::size_t>(tid)]);
  });

  // Post-processing in row chunks.
  struct Chunk {
    int job, r0, r1;
  };
  std::vector<Chunk> chunks;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const int H = jobs[j].camera->data().H;
    const int step = std::max(16, (H + 3) / 4);
    for (int r0 = 0; r0 < H; r0 += step) chunks.push_back({static_cast<int>(j), r0, std::min(H, r0 + step)});
  }
  bool any_blur = false;
  for (const Job& job : jobs) any_blur |= job.camera->data().imaging.motion_blur && static_cast<bool>(job.shot.T_world_cam_at);
  if (any_blur) {
    pool_->run(static_cast<int>(chunks.size()), [&](int k, int) {
      const Chunk& c = chunks[static_cast<std::size_t>(k)];
      Job& job = jobs[static_cast<std::size_t>(c.job)];
      SimCamera::Data& d = job.camera->data();
      if (d.imaging.motion_blur && job.shot.T_world_cam_at) motion_blur_rows(d, *job.out, job.shot.T_world_cam_at, c.r0, c.r1);
    });
  }
  pool_->run(static_cast<int>(chunks.size()), [&](int k, int tid) {
    const Chunk& c = chunks[static_cast<std::size_t>(k)];
    Job& job = jobs[static_cast<std::size_t>(c.job)];
    SimCamera::Data& d = job.camera->data();
    const bool blurred = d.imaging.motion_blur && static_cast<bool>(job.shot.T_world_cam_at);
    finish_rows(d, blurred ? d.linear2 : d.linear, *job.out, job.shot.frame_index, c.r0, c.r1,
                scratch[static_cast<std::size_t>(tid)].post);
  });
}

}  // namespace sp::sim::render
