#include "host/sim/render/scene.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <thread>
#include <tuple>

namespace sp::sim::render {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSurfaceOffset = 0.002;  // [m] light-map probes sit this far in front of the face
constexpr float kBounce = 0.3f;           // light an occluder sends back, relative to open sky


// --- A bounding-volume hierarchy over the solids, for the bake's rays -----------------------

struct Obb {
  Eigen::Vector3d c, h;
  Eigen::Matrix3d Rt;  // world -> box
  bool shell = false;  // part of the room's shell: casts no directional shadow (lamps are inside)
};

struct Node {
  Eigen::AlignedBox3d box;
  int left = -1, right = -1;  // children, or -1 for a leaf
  int first = 0, count = 0;   // leaf range in `order`
};

class Bvh {
 public:
  explicit Bvh(std::vector<Obb> obbs) : obbs_(std::move(obbs)) {
    bounds_.reserve(obbs_.size());
    for (const Obb& o : obbs_) {
      const Eigen::Vector3d ext = o.Rt.transpose().cwiseAbs() * o.h;
      bounds_.emplace_back(o.c - ext, o.c + ext);
    }
    order_.resize(obbs_.size());
    for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
    if (!order_.empty()) build(0, static_cast<int>(order_.size()));
  }

  // Closest hit with t in (0, max_t]; returns max_t + 1 when none. skip_shell ignores shell boxes.
  double closest(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_t, bool skip_shell) const {
    double best = max_t;
    bool hit = false;
    if (nodes_.empty()) return max_t + 1.0;
    const Eigen::Vector3d inv = d.cwiseInverse();
    int stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
      const Node& n = nodes_[static_cast<std::size_t>(stack[--sp])];
      if (!ray_aabb(n.box, o, inv, best)) continue;
      if (n.left < 0) {
        for (int k = 0; k < n.count; ++k) {
          const Obb& b = obbs_[static_cast<std::size_t>(order_[static_cast<std::size_t>(n.first + k)])];
          if (skip_shell && b.shell) continue;
          double t;
          if (ray_obb(b, o, d, best, t)) {
            best = t;
            hit = true;
          }
        }
      } else if (sp < 126) {
        stack[sp++] = n.left;
        stack[sp++] = n.right;
      }
    }
    return hit ? best : max_t + 1.0;
  }

  bool inside(const Eigen::Vector3d& p) const {
    if (nodes_.empty()) return false;
    int stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
      const Node& n = nodes_[static_cast<std::size_t>(stack[--sp])];
      if (!n.box.contains(p)) continue;
      if (n.left < 0) {
        for (int k = 0; k < n.count; ++k) {
          const Obb& b = obbs_[static_cast<std::size_t>(order_[static_cast<std::size_t>(n.first + k)])];
          const Eigen::Vector3d q = b.Rt * (p - b.c);
          if (std::abs(q.x()) < b.h.x() - 1e-6 && std::abs(q.y()) < b.h.y() - 1e-6 && std::abs(q.z()) < b.h.z() - 1e-6)
            return true;
        }
      } else if (sp < 126) {
        stack[sp++] = n.left;
        stack[sp++] = n.right;
      }
    }
    return false;
  }

 private:
  static bool ray_aabb(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& o, const Eigen::Vector3d& inv, double max_t) {
    double t0 = 0.0, t1 = max_t;
    for (int a = 0; a < 3; ++a) {
      double tn = (b.min()[a] - o[a]) * inv[a];
      double tf = (b.max()[a] - o[a]) * inv[a];
      if (tn > tf) std::swap(tn, tf);
      if (tn > t0) t0 = tn;
      if (tf < t1) t1 = tf;
      if (t0 > t1) return false;
    }
    return true;
  }
  static bool ray_obb(const Obb& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_t, double& t_hit) {
    const Eigen::Vector3d lo = b.Rt * (o - b.c);
    const Eigen::Vector3d ld = b.Rt * d;
    double t0 = 0.0, t1 = max_t;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(ld[a]) < 1e-15) {
        if (std::abs(lo[a]) > b.h[a]) return false;
        continue;
      }
      const double inv = 1.0 / ld[a];
      double tn = (-b.h[a] - lo[a]) * inv, tf = (b.h[a] - lo[a]) * inv;
      if (tn > tf) std::swap(tn, tf);
      if (tn > t0) t0 = tn;
      if (tf < t1) t1 = tf;
      if (t0 > t1) return false;
    }
    if (t0 <= 0.0) return false;  // starts inside or touching: not an occluder of this probe
    t_hit = t0;
    return true;
  }
  int build(int first, int count) {
    Node n;
    for (int k = 0; k < count; ++k) n.box.extend(bounds_[static_cast<std::size_t>(order_[static_cast<std::size_t>(first + k)])]);
    const int idx = static_cast<int>(nodes_.size());
    nodes_.push_back(n);
    if (count <= 4) {
      nodes_[static_cast<std::size_t>(idx)].first = first;
      nodes_[static_cast<std::size_t>(idx)].count = count;
      return idx;
    }
    int axis = 0;
    const Eigen::Vector3d ext = n.box.sizes();
    if (ext.y() > ext[axis]) axis = 1;
    if (ext.z() > ext[axis]) axis = 2;
    auto mid = order_.begin() + first + count / 2;
    std::nth_element(order_.begin() + first, mid, order_.begin() + first + count, [&](int a, int b) {
      return bounds_[static_cast<std::size_t>(a)].center()[axis] < bounds_[static_cast<std::size_t>(b)].center()[axis];
    });
    const int l = build(first, count / 2);
    const int r = build(first + count / 2, count - count / 2);
    nodes_[static_cast<std::size_t>(idx)].left = l;
    nodes_[static_cast<std::size_t>(idx)].right = r;
    return idx;
  }

  std::vector<Obb> obbs_;
  std::vector<Eigen::AlignedBox3d> bounds_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

// Ambient light arriving from direction d (unit, world): brighter from above, as from a lit
// ceiling or the sky. Normalised so that an open upward face gets 1.
double sky_weight(const Eigen::Vector3d& d) { return (0.75 + 0.25 * d.z()) / (0.75 + 0.25 * 2.0 / 3.0); }
// Mean of sky_weight over the cosine-weighted hemisphere around n: 0.75 + 0.25 * (2/3) n_z.
double open_sky(const Eigen::Vector3d& n) { return (0.75 + 0.25 * (2.0 / 3.0) * n.z()) / (0.75 + 0.25 * 2.0 / 3.0); }

void orthonormal(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  t1 = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n).normalized();
  t2 = n.cross(t1);
}

struct StyleKey {
  std::string texture;
  float r, g, b, scale;
  std::uint32_t seed;
  bool operator<(const StyleKey& o) const {
    return std::tie(texture, r, g, b, scale, seed) < std::tie(o.texture, o.r, o.g, o.b, o.scale, o.seed);
  }
};

// Process-wide texture cache, bounded so that a long-running process that sees many seeds does
// not grow without limit (the oldest entries go first).
std::shared_ptr<const Texture> cached_texture(const StyleKey& key, const SurfaceStyle& style) {
  constexpr std::size_t kMaxEntries = 64;
  static std::mutex m;
  static std::map<StyleKey, std::shared_ptr<const Texture>> cache;
  static std::vector<StyleKey> order;
  {
    std::lock_guard<std::mutex> lk(m);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
  }
  auto tex = std::make_shared<const Texture>(make_texture(style, style.seed));
  std::lock_guard<std::mutex> lk(m);
  auto [it, inserted] = cache.emplace(key, tex);
  if (inserted) {
    order.push_back(key);
    if (order.size() > kMaxEntries) {
      cache.erase(order.front());
      order.erase(order.begin());
    }
  }
  return it->second;
}

}  // namespace

float RenderScene::irradiance(const Face& f, double s, double t) const {
  if (f.lm_w == 0 || s < f.lm_s0 || s > f.lm_s1 || t < f.lm_t0 || t > f.lm_t1) return f.lm_outside;
  const double x = (s - f.lm_s0) / (f.lm_s1 - f.lm_s0) * f.lm_w - 0.5;
  const double y = (t - f.lm_t0) / (f.lm_t1 - f.lm_t0) * f.lm_h - 0.5;
  const double xc = std::clamp(x, 0.0, static_cast<double>(f.lm_w - 1));
  const double yc = std::clamp(y, 0.0, static_cast<double>(f.lm_h - 1));
  const int x0 = std::min(static_cast<int>(xc), f.lm_w - 1), y0 = std::min(static_cast<int>(yc), f.lm_h - 1);
  const int x1 = std::min(x0 + 1, f.lm_w - 1), y1 = std::min(y0 + 1, f.lm_h - 1);
  const double ax = xc - x0, ay = yc - y0;
  const float* m = &lightmap_[f.lm_offset];
  const double a = m[y0 * f.lm_w + x0] * (1 - ax) + m[y0 * f.lm_w + x1] * ax;
  const double b = m[y1 * f.lm_w + x0] * (1 - ax) + m[y1 * f.lm_w + x1] * ax;
  return static_cast<float>(a * (1 - ay) + b * ay);
}

RenderScene RenderScene::build(const World& world, const Scenario& scenario, const BakeOptions& options) {
  const Room& r = scenario.room;
  Eigen::AlignedBox3d interest(r.min, r.max);
  RenderScene s = build(world.solids(), world.styles(), scenario.lighting, interest, !r.ceiling, scenario.seed, options);
  return s;
}

RenderScene RenderScene::build(const std::vector<Solid>& solids, const std::vector<SurfaceStyle>& styles,
                               const Lighting& lighting, const Eigen::AlignedBox3d& interest, bool open_sky_flag,
                               std::uint64_t seed, const BakeOptions& opt) {
  RenderScene sc;
  sc.lighting_ = lighting;
  sc.background_.sky = open_sky_flag;

  // Textures, one per distinct style, generated in parallel (or found in the cache).
  std::map<StyleKey, int> tex_index;
  std::vector<int> style_tex(styles.size(), 0);
  std::vector<SurfaceStyle> unique;
  std::vector<StyleKey> unique_keys;
  for (std::size_t i = 0; i < styles.size(); ++i) {
    SurfaceStyle st = styles[i];
    if (st.seed == 0) st.seed = mix32(static_cast<std::uint32_t>(seed) * 2654435761u + static_cast<std::uint32_t>(i) + 1u) | 1u;
    const StyleKey key{st.texture, st.color.x(), st.color.y(), st.color.z(), st.scale, st.seed};
    auto it = tex_index.find(key);
    if (it == tex_index.end()) {
      it = tex_index.emplace(key, static_cast<int>(unique.size())).first;
      unique.push_back(st);
      unique_keys.push_back(key);
    }
    style_tex[i] = it->second;
  }
  if (unique.empty()) {
    unique.push_back(SurfaceStyle{});
    unique.back().seed = 1;
    unique_keys.push_back({unique.back().texture, 0.8f, 0.8f, 0.78f, 1.0f, 1u});
  }
  sc.textures_.resize(unique.size());
  {
    std::atomic<std::size_t> next_tex{0};
    auto gen = [&] {
      for (std::size_t k = next_tex++; k < unique.size(); k = next_tex++)
        sc.textures_[k] = cached_texture(unique_keys[k], unique[k]);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::max(1, opt.threads); ++t) pool.emplace_back(gen);
    gen();
    for (auto& th : pool) th.join();
  }

  // Solids -> boxes for the bake. Shell: boxes that do not reach into the interest box's inside.
  std::vector<Obb> obbs;
  obbs.reserve(solids.size());
  for (const Solid& so : solids) {
    Obb o;
    o.c = so.center;
    o.h = so.half_size;
    o.Rt = so.R_world_box.transpose();
    const Eigen::Vector3d ext = so.R_world_box.cwiseAbs() * so.half_size;
    const Eigen::Vector3d lo = so.center - ext, hi = so.center + ext;
    bool overlaps = true;
    for (int a = 0; a < 3; ++a)
      if (hi[a] <= interest.min()[a] + 1e-6 || lo[a] >= interest.max()[a] - 1e-6) overlaps = false;
    o.shell = !overlaps;
    obbs.push_back(o);
  }
  const Bvh bvh(obbs);

  // Faces.
  std::vector<Face> faces;
  for (std::size_t si = 0; si < solids.size(); ++si) {
    const Solid& so = solids[si];
    for (int k = 0; k < 6; ++k) {
      const int a = k / 2;
      const double sign = (k % 2 == 0) ? 1.0 : -1.0;
      Face f;
      f.normal = sign * so.R_world_box.col(a);
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      const Eigen::Vector3d ab = so.R_world_box.col(b), ac = so.R_world_box.col(c);
      const double hb = so.half_size[b], hc = so.half_size[c];
      Eigen::Vector3d u, v;
      double lu, lv;
      if (std::abs(f.normal.z()) < 0.5) {
        // Vertical-ish face: v is the in-plane axis closest to world down.
        const bool b_vertical = std::abs(ab.z()) >= std::abs(ac.z());
        v = b_vertical ? ab : ac;
        lv = 2.0 * (b_vertical ? hb : hc);
        lu = 2.0 * (b_vertical ? hc : hb);
        if (v.z() > 0) v = -v;
        u = f.normal.cross(v);
      } else {
        const bool b_long = hb >= hc;
        u = b_long ? ab : ac;
        lu = 2.0 * (b_long ? hb : hc);
        lv = 2.0 * (b_long ? hc : hb);
        if (u.x() + u.y() < 0) u = -u;
        v = u.cross(f.normal);
      }
      const Eigen::Vector3d centre = so.center + f.normal * so.half_size[a];
      f.axis_u = u.normalized();
      f.axis_v = v.normalized();
      f.len_u = lu;
      f.len_v = lv;
      f.origin = centre - 0.5 * lu * f.axis_u - 0.5 * lv * f.axis_v;
      const int style = so.face_style[static_cast<std::size_t>(k)];
      f.texture = (style >= 0 && static_cast<std::size_t>(style) < style_tex.size()) ? style_tex[static_cast<std::size_t>(style)] : 0;
      f.label = so.face_label[static_cast<std::size_t>(k)];
      f.solid = static_cast<int>(si);
      f.face = k;
      if (so.staircase >= 0) {
        // Stair parts are made board by board: each gets its own stretch of the texture along
        // its length, and across it the pattern starts at the board's edge (one plank per tread
        // when the plank is as wide as the tread, tiles laid from the nosing).
        // Along the board: a random stretch that stays inside one tile, so that a tread never
        // straddles the tile's seam (the wood texture's row 0 is one board per tile).
        const std::uint32_t h = mix32(static_cast<std::uint32_t>(si) * 0x9E3779B1u + static_cast<std::uint32_t>(k) + 77u);
        const Texture& tx = *sc.textures_[static_cast<std::size_t>(f.texture)];
        const double tile_u = tx.fit_to_face ? 0.0 : tx.levels[0].width * tx.texel_m;
        f.tex_s0 = std::max(0.0, tile_u - f.len_u - 0.01) * static_cast<double>(h >> 8) / 16777216.0 + 0.005;
        f.tex_t0 = 0.0;
      } else {
        f.tex_s0 = f.origin.dot(f.axis_u);
        f.tex_t0 = f.origin.dot(f.axis_v);
      }
      if (f.len_u > 1e-9 && f.len_v > 1e-9) faces.push_back(f);
    }
  }

  // Light maps.
  const Eigen::Vector3d to_light = -lighting.direction.normalized();
  Eigen::Vector3d lt1, lt2;
  orthonormal(to_light, lt1, lt2);
  const double light_r = std::tan(opt.light_radius_deg * kPi / 180.0);
  Eigen::AlignedBox3d region = interest;
  const bool enclosed = !open_sky_flag;
  const double margin = enclosed ? 0.05 : opt.interest_margin;
  region.min() -= Eigen::Vector3d::Constant(margin);
  region.max() += Eigen::Vector3d::Constant(margin);

  const double room_h = std::max(0.5, interest.max().z() - interest.min().z());
  auto ambient_at = [&](double z) {
    if (open_sky_flag) return static_cast<double>(lighting.ambient);
    const double a = std::clamp((z - interest.min().z()) / room_h, 0.0, 1.0);
    return lighting.ambient * (1.0 - 0.5 * opt.ambient_gradient + opt.ambient_gradient * a);
  };
  // Cosine-weighted stratified hemisphere directions around +z (radius by stratum, angle by the
  // golden ratio), shared by every texel.
  std::vector<Eigen::Vector3d> ao_dirs;
  for (int q = 0; q < opt.ao_rays; ++q) {
    const double u1 = (q + 0.5) / opt.ao_rays;
    const double ph = 2.0 * kPi * (q * 0.6180339887498949 - std::floor(q * 0.6180339887498949));
    const double rr = std::sqrt(u1);
    ao_dirs.emplace_back(rr * std::cos(ph), rr * std::sin(ph), std::sqrt(std::max(0.0, 1.0 - u1)));
  }
  std::vector<std::vector<float>> maps(faces.size());
  std::vector<char> hidden(faces.size(), 0);
  auto bake_face = [&](std::size_t fi) {
    Face& f = faces[fi];
    const double nl = std::max(0.0, f.normal.dot(to_light));
    const Eigen::Vector3d fc = f.origin + 0.5 * f.len_u * f.axis_u + 0.5 * f.len_v * f.axis_v;
    f.lm_outside = static_cast<float>(ambient_at(fc.z()) * open_sky(f.normal) + lighting.directional * nl);
    // The part of the face inside the region (projection of the region's corners: a superset).
    double s0 = std::numeric_limits<double>::infinity(), s1 = -s0, t0 = s0, t1 = -s0;
    for (int cidx = 0; cidx < 8; ++cidx) {
      const Eigen::Vector3d corner((cidx & 1) ? region.max().x() : region.min().x(), (cidx & 2) ? region.max().y() : region.min().y(),
                                   (cidx & 4) ? region.max().z() : region.min().z());
      const double s = (corner - f.origin).dot(f.axis_u), t = (corner - f.origin).dot(f.axis_v);
      s0 = std::min(s0, s);
      s1 = std::max(s1, s);
      t0 = std::min(t0, t);
      t1 = std::max(t1, t);
    }
    // And the face's plane must cross the region.
    const double dplane = f.normal.dot(f.origin);
    double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin;
    for (int cidx = 0; cidx < 8; ++cidx) {
      const Eigen::Vector3d corner((cidx & 1) ? region.max().x() : region.min().x(), (cidx & 2) ? region.max().y() : region.min().y(),
                                   (cidx & 4) ? region.max().z() : region.min().z());
      const double dd = f.normal.dot(corner) - dplane;
      dmin = std::min(dmin, dd);
      dmax = std::max(dmax, dd);
    }
    s0 = std::max(s0, 0.0);
    s1 = std::min(s1, f.len_u);
    t0 = std::max(t0, 0.0);
    t1 = std::min(t1, f.len_v);
    if (s1 - s0 < 1e-6 || t1 - t0 < 1e-6 || dmin > 1e-9 || dmax < -1e-9) return;  // never lit in detail
    const double ext = std::max(s1 - s0, t1 - t0);
    double ts = std::clamp(ext / 64.0, opt.texel_min, opt.texel_max);
    int w = std::max(2, static_cast<int>(std::ceil((s1 - s0) / ts)));
    int h = std::max(2, static_cast<int>(std::ceil((t1 - t0) / ts)));
    w = std::min(w, 256);
    h = std::min(h, 256);
    f.lm_w = w;
    f.lm_h = h;
    f.lm_s0 = s0;
    f.lm_s1 = s1;
    f.lm_t0 = t0;
    f.lm_t1 = t1;
    std::vector<float> m(static_cast<std::size_t>(w * h), 0.0f);
    std::vector<char> valid(static_cast<std::size_t>(w * h), 0);
    Eigen::Vector3d nt1, nt2;
    orthonormal(f.normal, nt1, nt2);
    int nvalid = 0;
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const double s = s0 + (i + 0.5) * (s1 - s0) / w, t = t0 + (j + 0.5) * (t1 - t0) / h;
        const Eigen::Vector3d p = f.origin + s * f.axis_u + t * f.axis_v + kSurfaceOffset * f.normal;
        if (bvh.inside(p)) continue;
        valid[static_cast<std::size_t>(j * w + i)] = 1;
        ++nvalid;
        const std::uint32_t hsh = mix32(static_cast<std::uint32_t>(fi) * 7919u + static_cast<std::uint32_t>(j * w + i));
        const double rot = (hsh >> 8) * (1.0 / 16777216.0);
        // Ambient with occlusion: cosine-weighted, stratified hemisphere rays, the pattern
        // turned by a per-texel angle against banding.
        double amb = 0.0;
        const double cr = std::cos(2.0 * kPi * rot), sr = std::sin(2.0 * kPi * rot);
        for (int q = 0; q < opt.ao_rays; ++q) {
          const Eigen::Vector3d& b = ao_dirs[static_cast<std::size_t>(q)];
          const double lx = cr * b.x() - sr * b.y(), ly = sr * b.x() + cr * b.y();
          const Eigen::Vector3d d = lx * nt1 + ly * nt2 + b.z() * f.normal;
          const double th = bvh.closest(p, d, opt.ao_radius, false);
          double wgt = sky_weight(d);
          if (th <= opt.ao_radius) {
            const double x = th / opt.ao_radius;
            wgt *= kBounce + (1.0 - kBounce) * x * x;
          }
          amb += wgt;
        }
        amb /= std::max(1, opt.ao_rays);
        // Directional light with a soft shadow from a light of angular radius light_r.
        double vis = 0.0;
        if (nl > 0.0 && lighting.directional > 0.0f) {
          for (int q = 0; q < opt.shadow_rays; ++q) {
            const double rr = light_r * std::sqrt((q + 0.5) / opt.shadow_rays);
            const double ph = q * 2.399963229728653 + 2.0 * kPi * rot;
            const Eigen::Vector3d d = (to_light + rr * std::cos(ph) * lt1 + rr * std::sin(ph) * lt2).normalized();
            if (d.dot(f.normal) <= 0.0) continue;
            if (bvh.closest(p, d, 1e4, true) > 1e4) vis += 1.0;
          }
          vis /= std::max(1, opt.shadow_rays);
        }
        m[static_cast<std::size_t>(j * w + i)] = static_cast<float>(ambient_at(p.z()) * amb + lighting.directional * nl * vis);
      }
    if (nvalid == 0) {
      hidden[fi] = 1;
      return;
    }
    // Texels inside other solids take their valid neighbours' values, so that bilinear lookups
    // near a contact line do not blend in darkness.
    for (int pass = 0; pass < 64 && nvalid < w * h; ++pass) {
      std::vector<char> nv = valid;
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          if (valid[static_cast<std::size_t>(j * w + i)]) continue;
          float sum = 0.0f;
          int cnt = 0;
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              const int ii = i + di, jj = j + dj;
              if (ii < 0 || jj < 0 || ii >= w || jj >= h || !valid[static_cast<std::size_t>(jj * w + ii)]) continue;
              sum += m[static_cast<std::size_t>(jj * w + ii)];
              ++cnt;
            }
          if (cnt > 0) {
            m[static_cast<std::size_t>(j * w + i)] = sum / static_cast<float>(cnt);
            nv[static_cast<std::size_t>(j * w + i)] = 1;
            ++nvalid;
          }
        }
      valid.swap(nv);
    }
    // One [1 2 1]/4 pass each way: the rays' noise averages out at the price of ~1 texel of
    // extra softness, which the soft shadows and AO have anyway.
    if (opt.smooth) {
      std::vector<float> t(m.size());
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const int il = std::max(0, i - 1), ir = std::min(w - 1, i + 1);
          t[static_cast<std::size_t>(j * w + i)] = 0.25f * (m[static_cast<std::size_t>(j * w + il)] + m[static_cast<std::size_t>(j * w + ir)]) +
                                                   0.5f * m[static_cast<std::size_t>(j * w + i)];
        }
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const int ju = std::max(0, j - 1), jd = std::min(h - 1, j + 1);
          m[static_cast<std::size_t>(j * w + i)] = 0.25f * (t[static_cast<std::size_t>(ju * w + i)] + t[static_cast<std::size_t>(jd * w + i)]) +
                                                   0.5f * t[static_cast<std::size_t>(j * w + i)];
        }
    }
    maps[fi] = std::move(m);
  };

  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t fi = next++; fi < faces.size(); fi = next++) bake_face(fi);
  };
  const int nthreads = std::max(1, opt.threads);
  std::vector<std::thread> pool;
  for (int t = 1; t < nthreads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();

  for (std::size_t fi = 0; fi < faces.size(); ++fi) {
    if (hidden[fi]) {
      ++sc.hidden_faces_;
      continue;
    }
    Face f = faces[fi];
    if (f.lm_w > 0) {
      f.lm_offset = sc.lightmap_.size();
      sc.lightmap_.insert(sc.lightmap_.end(), maps[fi].begin(), maps[fi].end());
    }
    sc.faces_.push_back(f);
  }
  return sc;
}

}  // namespace sp::sim::render
