#include "synthetic_world.hpp"

#include <cmath>

namespace sp::vision::testing {
namespace {

constexpr double kPiD = 3.14159265358979323846;

std::uint32_t hash3(std::int32_t a, std::int32_t b, std::uint32_t seed) {
  std::uint32_t h = seed * 0x9E3779B1u;
  h ^= static_cast<std::uint32_t>(a) * 0x85EBCA77u;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<std::uint32_t>(b) * 0xC2B2AE3Du;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}

double lattice(std::int32_t a, std::int32_t b, std::uint32_t seed) { return (hash3(a, b, seed) & 0xFFFF) / 65535.0; }

double fl(double x) { return std::floor(x); }

// Smooth value noise at frequency f (cells per metre).
double value_noise(double u, double v, double f, std::uint32_t seed) {
  const double x = u * f, y = v * f;
  const double fx = fl(x), fy = fl(y);
  const std::int32_t ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0 - 2.0 * tx);
  ty = ty * ty * (3.0 - 2.0 * ty);
  const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

// Random-grey tiles with soft edges (corners for FAST), frequency f.
double tiles(double u, double v, double f, std::uint32_t seed) {
  const double x = u * f, y = v * f;
  const double fx = fl(x), fy = fl(y);
  const std::int32_t ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  const std::uint32_t h = hash3(ix, iy, seed ^ 0xA5A5u);
  // Each tile holds a smaller square of another grey at a random offset.
  const double inner_lo = 0.15 + 0.3 * ((h >> 8) & 0xFF) / 255.0;
  const double inner_hi = inner_lo + 0.35;
  const double tx = x - fx, ty = y - fy;
  const double e = 0.06;  // edge softness in tile units
  auto soft = [e](double t, double lo, double hi) {
    double a = (t - lo) / e + 0.5, b = (hi - t) / e + 0.5;
    a = a < 0 ? 0 : (a > 1 ? 1 : a);
    b = b < 0 ? 0 : (b > 1 ? 1 : b);
    return a < b ? a : b;
  };
  const double in = soft(tx, inner_lo, inner_hi) * soft(ty, inner_lo, inner_hi);
  const double g0 = (h & 0xFF) / 255.0;
  const double g1 = ((h >> 16) & 0xFF) / 255.0;
  return g0 + (g1 - g0) * in;
}

}  // namespace

void det_sincos(double a, double* s, double* c) {
  // Reduce to [-pi, pi], then to [-pi/4, pi/4] with quadrant symmetry.
  const double two_pi = 2.0 * kPiD;
  double k = fl(a / two_pi + 0.5);
  double x = a - k * two_pi;
  int q = 0;
  const double half_pi = 0.5 * kPiD;
  double qf = fl(x / half_pi + 0.5);
  x -= qf * half_pi;
  q = static_cast<int>(qf) & 3;
  double x2 = x * x;
  double sn = x, term = x;
  double cs = 1.0, tc = 1.0;
  for (int i = 1; i < 12; ++i) {
    term *= -x2 / ((2.0 * i) * (2.0 * i + 1.0));
    sn += term;
    tc *= -x2 / ((2.0 * i - 1.0) * (2.0 * i));
    cs += tc;
  }
  switch (q) {
    case 0: *s = sn; *c = cs; break;
    case 1: *s = cs; *c = -sn; break;
    case 2: *s = -sn; *c = -cs; break;
    default: *s = -cs; *c = sn; break;
  }
}

Pose camera_pose(double x, double y, double z, double yaw, double pitch, double roll, const Mat3f& R_bc,
                 const Vec3f& p_bc) {
  double sy, cy, sp, cp, sr, cr;
  det_sincos(yaw, &sy, &cy);
  det_sincos(pitch, &sp, &cp);
  det_sincos(roll, &sr, &cr);
  // R_wb = Rz(yaw) Ry(pitch) Rx(roll).
  const double Rwb[9] = {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
                         sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
                         -sp,     cp * sr,                cp * cr};
  Pose P;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double acc = 0.0;
      for (int k = 0; k < 3; ++k) acc += Rwb[3 * i + k] * static_cast<double>(R_bc(k, j));
      P.R_wc[3 * i + j] = acc;
    }
    double acc = 0.0;
    for (int k = 0; k < 3; ++k) acc += Rwb[3 * i + k] * static_cast<double>(p_bc(k));
    P.c[i] = (i == 0 ? x : (i == 1 ? y : z)) + acc;
  }
  return P;
}

void SyntheticWorld::add_room(double x0, double y0, double z0, double x1, double y1, double z1, std::uint32_t seed) {
  boxes_.push_back(Box{{x0, y0, z0}, {x1, y1, z1}, seed, true});
}

void SyntheticWorld::add_box(double x0, double y0, double z0, double x1, double y1, double z1, std::uint32_t seed) {
  boxes_.push_back(Box{{x0, y0, z0}, {x1, y1, z1}, seed, false});
}

SyntheticWorld SyntheticWorld::office() {
  SyntheticWorld w;
  w.add_room(-4, -3, 0, 4, 3, 3, 11);
  w.add_box(2.5, -1.0, 0.0, 3.2, 0.2, 0.8, 21);   // desk ahead
  w.add_box(2.8, 1.2, 0.0, 3.6, 2.4, 1.9, 22);    // shelf ahead-left
  w.add_box(-1.0, 2.2, 0.0, 0.6, 2.9, 1.2, 23);   // cabinet left
  w.add_box(-0.5, -2.9, 0.0, 1.5, -2.3, 0.7, 24); // bench right
  w.add_box(-3.6, -1.0, 0.0, -3.0, 1.0, 1.6, 25); // box behind
  w.add_box(1.2, -0.4, 0.0, 1.6, 0.0, 0.45, 26);  // small crate
  return w;
}

SyntheticWorld SyntheticWorld::stairs(double x0, int steps, double rise, double run) {
  SyntheticWorld w;
  w.add_room(-3, -2.5, 0, 3 + x0 + steps * run, 2.5, 3.2 + steps * rise, 31);
  for (int i = 0; i < steps; ++i) {
    const double xs = x0 + i * run;
    w.add_box(xs, -0.6, 0.0, x0 + steps * run + 1.0, 0.6, (i + 1) * rise, 40 + static_cast<std::uint32_t>(i));
  }
  return w;
}

namespace {

// The slab test against one box whose corners are given relative to the ray origin (so a render
// subtracts the camera centre once per frame, not once per pixel), with the ray's per-axis
// reciprocal (one division per ray instead of six per box: the divisions dominated the cost
// under qemu, whose floating point is emulated). `best` is the nearest hit so far: a solid box
// is dropped as soon as its entry lies beyond it.
inline bool slab_hit(const double lo[3], const double hi[3], bool room, const double d[3], const double inv[3],
                     double best, double* t_out, int* face_out) {
  double tn = -1e30, tf = 1e30;
  int fn = -1, ff = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (lo[a] > 0.0 || hi[a] < 0.0) return false;
      continue;
    }
    double t0 = lo[a] * inv[a], t1 = hi[a] * inv[a];
    int f0 = 2 * a, f1 = 2 * a + 1;
    if (t0 > t1) {
      const double tt = t0;
      t0 = t1;
      t1 = tt;
      const int q = f0;
      f0 = f1;
      f1 = q;
    }
    if (t0 > tn) {
      tn = t0;
      fn = f0;
    }
    if (t1 < tf) {
      tf = t1;
      ff = f1;
    }
    if (tn > tf || (!room && tn >= best)) return false;
  }
  // For the room the exit point, for solid boxes the entry point.
  const double t = room ? tf : tn;
  if (!(t > 1e-9 && t < best)) return false;
  *t_out = t;
  *face_out = room ? ff : fn;
  return true;
}

}  // namespace

void SyntheticWorld::corners_relative_to(const double o[3], std::vector<double>& rel) const {
  rel.resize(6 * boxes_.size());
  for (std::size_t b = 0; b < boxes_.size(); ++b)
    for (int a = 0; a < 3; ++a) {
      rel[6 * b + a] = boxes_[b].lo[a] - o[a];
      rel[6 * b + 3 + a] = boxes_[b].hi[a] - o[a];
    }
}

bool SyntheticWorld::nearest(const std::vector<double>& rel, const double d[3], double* t_out, int* box_out,
                             int* face_out) const {
  const double inv[3] = {d[0] != 0.0 ? 1.0 / d[0] : 0.0, d[1] != 0.0 ? 1.0 / d[1] : 0.0,
                         d[2] != 0.0 ? 1.0 / d[2] : 0.0};
  double best = 1e30;
  int bb = -1, bf = -1;
  for (std::size_t b = 0; b < boxes_.size(); ++b) {
    double t;
    int f;
    if (slab_hit(&rel[6 * b], &rel[6 * b + 3], boxes_[b].room, d, inv, best, &t, &f)) {
      best = t;
      bb = static_cast<int>(b);
      bf = f;
    }
  }
  if (bb < 0) return false;
  *t_out = best;
  *box_out = bb;
  *face_out = bf;
  return true;
}

double SyntheticWorld::texture(const double hit[3], int box, int face) const {
  const int axis = face / 2;
  const double u = hit[axis == 0 ? 1 : 0];
  const double v = hit[axis == 2 ? 1 : 2];
  const std::uint32_t seed = boxes_[static_cast<std::size_t>(box)].seed * 7u + static_cast<std::uint32_t>(face);
  const double n = 0.45 * value_noise(u, v, 6.0, seed) + 0.55 * tiles(u, v, 9.0, seed + 1000u);
  return 25.0 + 205.0 * n;
}

void SyntheticWorld::render(const std::vector<double>& rays, const CameraIntrinsics& cam, const Pose& P,
                            std::uint8_t* out, int stride) const {
  std::vector<double> rel;  // once per frame, not once per pixel
  corners_relative_to(P.c, rel);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const double* r = &rays[3 * (static_cast<std::size_t>(y) * cam.width + x)];
      double d[3];
      for (int i = 0; i < 3; ++i) d[i] = P.R_wc[3 * i] * r[0] + P.R_wc[3 * i + 1] * r[1] + P.R_wc[3 * i + 2] * r[2];
      double t;
      int b, f;
      double v = 0.0;
      if (nearest(rel, d, &t, &b, &f)) {
        const double hit[3] = {P.c[0] + t * d[0], P.c[1] + t * d[1], P.c[2] + t * d[2]};
        v = texture(hit, b, f);
      }
      const int q = static_cast<int>(v + 0.5);
      out[static_cast<std::size_t>(y) * stride + x] = static_cast<std::uint8_t>(q < 0 ? 0 : (q > 255 ? 255 : q));
    }
  }
}

double SyntheticWorld::ground_height(double x, double y) const {
  double g = 0.0;
  for (const Box& B : boxes_) {
    if (B.room) {
      if (x >= B.lo[0] && x <= B.hi[0] && y >= B.lo[1] && y <= B.hi[1] && B.lo[2] > g) g = B.lo[2];
      continue;
    }
    if (x >= B.lo[0] && x <= B.hi[0] && y >= B.lo[1] && y <= B.hi[1] && B.hi[2] > g) g = B.hi[2];
  }
  return g;
}

std::vector<double> make_rays(const CameraIntrinsics& cam) {
  std::vector<double> rays(3 * static_cast<std::size_t>(cam.width) * cam.height);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      Vec2f xn;
      if (!cam.unproject(Vec2f(static_cast<float>(x), static_cast<float>(y)), &xn)) xn = Vec2f(0, 0);
      double* r = &rays[3 * (static_cast<std::size_t>(y) * cam.width + x)];
      r[0] = xn.x();
      r[1] = xn.y();
      r[2] = 1.0;
    }
  }
  return rays;
}

}  // namespace sp::vision::testing
