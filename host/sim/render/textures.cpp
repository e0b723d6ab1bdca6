#include "host/sim/render/textures.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace sp::sim::render {
namespace {

constexpr float kTwoPi = 6.28318530717958647692f;

std::uint32_t hash4(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t seed) {
  return mix32(mix32(a * 0x9E3779B1U + b * 0x85EBCA77U) ^ (c * 0xC2B2AE3DU + seed * 0x27D4EB2FU));
}
float u01(std::uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

// A small deterministic generator for the layout decisions (plank lengths, book widths).
struct Rng {
  std::uint32_t state;
  explicit Rng(std::uint32_t s) : state(mix32(s ^ 0xA511E9B3U)) {}
  float next() {
    state = mix32(state + 0x6D2B79F5U);
    return u01(state);
  }
  float range(float a, float b) { return a + (b - a) * next(); }
  int irange(int a, int b) { return a + static_cast<int>(next() * static_cast<float>(b - a + 1)) % (b - a + 1); }
};

float fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

// Value noise on a periodic lattice of cx x cy cells over the unit tile; x, y in [0,1) tile units.
float vnoise(float x, float y, int cx, int cy, std::uint32_t seed) {
  const float fx = x * static_cast<float>(cx), fy = y * static_cast<float>(cy);
  const float flx = std::floor(fx), fly = std::floor(fy);
  const float tx = fade(fx - flx), ty = fade(fy - fly);
  auto wrap = [](int i, int n) { return ((i % n) + n) % n; };
  const int ix = static_cast<int>(flx), iy = static_cast<int>(fly);
  const std::uint32_t x0 = static_cast<std::uint32_t>(wrap(ix, cx)), x1 = static_cast<std::uint32_t>(wrap(ix + 1, cx));
  const std::uint32_t y0 = static_cast<std::uint32_t>(wrap(iy, cy)), y1 = static_cast<std::uint32_t>(wrap(iy + 1, cy));
  // One mix per lattice point: the noise only needs decorrelated values, and this runs ~10^7
  // times per texture.
  const std::uint32_t s = seed * 0x9E3779B1u;
  auto v = [&](std::uint32_t a, std::uint32_t b) { return u01(mix32(a * 0x85EBCA77u ^ b * 0xC2B2AE3Du ^ s)) * 2.0f - 1.0f; };
  const float a = v(x0, y0) + (v(x1, y0) - v(x0, y0)) * tx;
  const float b = v(x0, y1) + (v(x1, y1) - v(x0, y1)) * tx;
  return a + (b - a) * ty;
}

// Fractal sum of octaves; each octave doubles the cell counts so the sum stays tileable. Result
// roughly in [-1, 1].
float fbm(float x, float y, int cx, int cy, int octaves, std::uint32_t seed, float gain = 0.5f) {
  float sum = 0.0f, amp = 1.0f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * vnoise(x, y, cx << o, cy << o, seed + 101u * static_cast<std::uint32_t>(o));
    norm += amp;
    amp *= gain;
  }
  return sum / norm;
}

// A linear-albedo image being generated.
struct Canvas {
  int w, h;
  std::vector<Eigen::Vector3f> px;
  Canvas(int w_, int h_, const Eigen::Vector3f& fill) : w(w_), h(h_), px(static_cast<std::size_t>(w_ * h_), fill) {}
  Eigen::Vector3f& at(int x, int y) { return px[static_cast<std::size_t>(((y % h + h) % h) * w + ((x % w + w) % w))]; }
  float fx(int x) const { return (static_cast<float>(x) + 0.5f) / static_cast<float>(w); }
  float fy(int y) const { return (static_cast<float>(y) + 0.5f) / static_cast<float>(h); }
};

Eigen::Vector3f lin(const Eigen::Vector3f& srgb) {
  return {srgb_to_linear(srgb.x()), srgb_to_linear(srgb.y()), srgb_to_linear(srgb.z())};
}

// Small tint around 1 per channel (for per-plank, per-tile, per-book variation).
Eigen::Vector3f tint(Rng& r, float amount, float hue) {
  const float g = 1.0f + amount * (2.0f * r.next() - 1.0f);
  return {g * (1.0f + hue * (2.0f * r.next() - 1.0f)), g, g * (1.0f + hue * (2.0f * r.next() - 1.0f))};
}

void box_blur3(Canvas& c) {
  Canvas t = c;
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) t.at(x, y) = (c.at(x - 1, y) + c.at(x, y) * 2.0f + c.at(x + 1, y)) * 0.25f;
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) c.at(x, y) = (t.at(x, y - 1) + t.at(x, y) * 2.0f + t.at(x, y + 1)) * 0.25f;
}

void gen_paint(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      // Uneven coats and roller marks (low frequency) plus the stipple of the paint (fine).
      const float m = 1.0f + 0.035f * fbm(fx, fy, 3, 3, 5, seed) + 0.025f * fbm(fx, fy, 96, 96, 2, seed + 7u) +
                      0.015f * (u01(hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 3u, seed)) - 0.5f);
      c.at(x, y) = base * m;
    }
}

void gen_wood(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  // Planks along u; 14 rows per tile, 1..3 planks per row with staggered ends.
  const int rows = 14;
  Rng rng(seed);
  struct Plank {
    Eigen::Vector3f tint;
    float phase, ring_freq;
  };
  struct Row {
    int count;
    float offset;
    std::vector<Plank> planks;
  };
  std::vector<Row> row(rows);
  for (int ri = 0; ri < rows; ++ri) {
    Row& r = row[static_cast<std::size_t>(ri)];
    r.count = rng.irange(1, 3);
    r.offset = rng.next();
    if (ri == 0) {
      // Row 0 is one board with its ends at the tile's edge: stair treads are laid out on it
      // (RenderScene places each tread within one tile), so they show no joint.
      r.count = 1;
      r.offset = 0.0f;
    }
    for (int pw = 0; pw < r.count; ++pw) {
      Rng pr(hash4(static_cast<std::uint32_t>(ri), static_cast<std::uint32_t>(pw), 5u, seed));
      Plank pl;
      pl.tint = tint(pr, 0.16f, 0.04f);
      pl.phase = pr.range(0.0f, 100.0f);
      pl.ring_freq = pr.range(2.0f, 5.0f);
      r.planks.push_back(pl);
    }
  }
  const float row_px = static_cast<float>(c.h) / rows;
  for (int y = 0; y < c.h; ++y) {
    const float fy = c.fy(y);
    const float rowf = fy * rows;
    const int ri = std::min(rows - 1, static_cast<int>(rowf));
    const Row& r = row[static_cast<std::size_t>(ri)];
    const float in_row = rowf - static_cast<float>(ri);  // 0..1 across the plank's width
    const float edge_dist_y = std::min(in_row, 1.0f - in_row) * row_px;
    const float plank_px = static_cast<float>(c.w) / static_cast<float>(r.count);
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x);
      const float along = fx * static_cast<float>(r.count) + r.offset;
      const int pi = static_cast<int>(std::floor(along));
      const float in_plank = along - std::floor(along);
      const float edge_dist_x = std::min(in_plank, 1.0f - in_plank) * plank_px;
      const int pw = pi % r.count;  // the plank past the tile's end is the first one again
      const Plank& pl = r.planks[static_cast<std::size_t>(pw)];
      // Growth rings seen edge-on: bands along the plank, bent by low-frequency noise.
      const float warp = 0.6f * fbm(fx, fy, 3, 12, 3, seed + 11u + static_cast<std::uint32_t>(pw));
      const float ring = 0.5f + 0.5f * std::sin(kTwoPi * (in_row * pl.ring_freq + warp) + pl.phase);
      // Fine streaks: stretched noise, long along u, short across.
      const float streak = fbm(fx, fy, 4, 220, 3, seed + 13u);
      const float pores = u01(hash4(static_cast<std::uint32_t>(x / 3), static_cast<std::uint32_t>(y), 9u, seed)) < 0.03f ? 0.85f : 1.0f;
      float m = (0.86f + 0.14f * ring) * (1.0f + 0.08f * streak) * pores;
      const float seam = std::min(edge_dist_x, edge_dist_y);
      if (seam < 1.0f) m *= 0.45f;
      else if (seam < 2.0f) m *= 0.8f;
      c.at(x, y) = base.cwiseProduct(pl.tint) * m;
    }
  }
}

void gen_concrete(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 21u, seed);
      float m = 1.0f + 0.12f * fbm(fx, fy, 2, 2, 6, seed) + 0.06f * fbm(fx, fy, 64, 64, 2, seed + 3u) +
                0.10f * (u01(h) - 0.5f);
      c.at(x, y) = base * m;
    }
  // Pores and aggregate: small dark and light dots.
  Rng rng(seed + 99u);
  const int dots = c.w * c.h / 180;
  for (int i = 0; i < dots; ++i) {
    const int x = static_cast<int>(rng.next() * static_cast<float>(c.w)), y = static_cast<int>(rng.next() * static_cast<float>(c.h));
    const float k = rng.next() < 0.6f ? rng.range(0.45f, 0.8f) : rng.range(1.1f, 1.35f);
    const int r = rng.next() < 0.8f ? 0 : 1;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) c.at(x + dx, y + dy) *= k;
  }
  box_blur3(c);
}

void gen_carpet(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 31u, seed);
      const float loops = 0.05f * std::sin(kTwoPi * fx * 64.0f) * std::sin(kTwoPi * fy * 64.0f);
      const float m = 1.0f + 0.36f * (u01(h) - 0.5f) + loops + 0.07f * fbm(fx, fy, 4, 4, 4, seed + 5u);
      // Flecks of other fibre colours.
      const std::uint32_t h2 = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 37u, seed);
      Eigen::Vector3f col = base * m;
      if (u01(h2) < 0.03f) col = col.cwiseProduct(Eigen::Vector3f(1.3f, 1.2f, 1.1f));
      c.at(x, y) = col;
    }
  box_blur3(c);
}

void gen_tiles(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  const int tiles = 2;  // per tile side of the texture
  const float grout_px = 3.4f;
  const Eigen::Vector3f grout = Eigen::Vector3f::Constant(0.5f * base.mean() + 0.12f);
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float tx = c.fx(x) * tiles, ty = c.fy(y) * tiles;
      const int ix = static_cast<int>(tx), iy = static_cast<int>(ty);
      const float px = static_cast<float>(c.w) / tiles;
      const float dx = std::min(tx - static_cast<float>(ix), 1.0f - (tx - static_cast<float>(ix))) * px;
      const float dy = std::min(ty - static_cast<float>(iy), 1.0f - (ty - static_cast<float>(iy))) * px;
      const float d = std::min(dx, dy);
      if (d < grout_px * 0.5f) {
        const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 41u, seed);
        c.at(x, y) = grout * (0.9f + 0.2f * u01(h));
        continue;
      }
      Rng tr(hash4(static_cast<std::uint32_t>(ix), static_cast<std::uint32_t>(iy), 43u, seed));
      const Eigen::Vector3f t = tint(tr, 0.06f, 0.015f);
      const float fx = c.fx(x), fy = c.fy(y);
      // Terrazzo-like speckle and a faint cloudiness in the glaze.
      const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 47u, seed);
      float m = 1.0f + 0.05f * fbm(fx, fy, 8, 8, 3, seed + 1u) + 0.06f * (u01(h) - 0.5f);
      if (u01(hash4(static_cast<std::uint32_t>(x / 2), static_cast<std::uint32_t>(y / 2), 49u, seed)) < 0.02f) m *= 0.7f;
      const float bevel = d < grout_px * 0.5f + 2.0f ? 0.88f : 1.0f;
      c.at(x, y) = base.cwiseProduct(t) * (m * bevel);
    }
}

void gen_poster(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  Rng rng(seed);
  const Eigen::Vector3f paper = Eigen::Vector3f::Constant(0.8f).cwiseMax(base * 0.3f + Eigen::Vector3f::Constant(0.62f));
  for (auto& p : c.px) p = paper;
  auto fill_rect = [&](int x0, int y0, int x1, int y1, const Eigen::Vector3f& col) {
    for (int y = std::max(0, y0); y < std::min(c.h, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(c.w, x1); ++x) c.at(x, y) = col;
  };
  auto rand_col = [&](float sat) {
    Eigen::Vector3f col(rng.next(), rng.next(), rng.next());
    const float m = col.mean();
    col = (col - Eigen::Vector3f::Constant(m)) * (1.0f + sat) + Eigen::Vector3f::Constant(m);
    return lin(col.cwiseMax(0.02f).cwiseMin(0.98f));
  };
  // A picture area: a gradient with soft blobs (a photo seen from afar).
  const int mx = c.w / 12;
  const int px0 = mx, px1 = c.w - mx, py0 = c.h / 5, py1 = c.h * 3 / 5 + rng.irange(0, c.h / 8);
  const Eigen::Vector3f g0 = rand_col(0.8f), g1 = base.cwiseMax(0.02f);
  for (int y = py0; y < py1; ++y)
    for (int x = px0; x < px1; ++x) {
      const float t = static_cast<float>(y - py0) / static_cast<float>(py1 - py0);
      c.at(x, y) = g0 * (1.0f - t) + g1 * t;
    }
  const int blobs = rng.irange(3, 7);
  for (int b = 0; b < blobs; ++b) {
    const float bx = rng.range(static_cast<float>(px0), static_cast<float>(px1));
    const float by = rng.range(static_cast<float>(py0), static_cast<float>(py1));
    const float br = rng.range(0.05f, 0.18f) * static_cast<float>(c.w);
    const Eigen::Vector3f col = rand_col(1.0f);
    const bool square = rng.next() < 0.4f;
    for (int y = py0; y < py1; ++y)
      for (int x = px0; x < px1; ++x) {
        const float dx = static_cast<float>(x) - bx, dy = static_cast<float>(y) - by;
        const float d = square ? std::max(std::abs(dx), std::abs(dy)) : std::sqrt(dx * dx + dy * dy);
        if (d < br) {
          const float a = std::min(1.0f, (br - d) / 3.0f);
          c.at(x, y) = c.at(x, y) * (1.0f - a) + col * a;
        }
      }
  }
  // Title: big block letters.
  const Eigen::Vector3f ink = rand_col(0.5f) * 0.25f;
  int x = mx;
  const int ty0 = c.h / 16, ty1 = ty0 + c.h / 14;
  while (x < c.w - mx) {
    const int lw = rng.irange(c.w / 40, c.w / 22);
    if (rng.next() < 0.15f) {
      x += lw;
      continue;
    }
    fill_rect(x, ty0, x + lw, ty1, ink);
    // A notch makes blocks read as letters rather than bars.
    fill_rect(x + lw / 3, ty0 + (ty1 - ty0) / 3, x + 2 * lw / 3, ty1 - (ty1 - ty0) / 3, paper);
    x += lw + c.w / 90 + 1;
  }
  // Body text: lines of words.
  for (int y = py1 + c.h / 30; y < c.h - c.h / 20; y += c.h / 28) {
    int xx = mx;
    const int lh = std::max(2, c.h / 70);
    const int end = c.w - mx - rng.irange(0, c.w / 4);
    while (xx < end) {
      const int ww = rng.irange(c.w / 60, c.w / 14);
      fill_rect(xx, y, std::min(xx + ww, end), y + lh, ink * 1.5f);
      xx += ww + c.w / 70;
    }
  }
}

void gen_metal(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      const float brushed = fbm(fx, fy, 2, 180, 3, seed);
      const float m = 1.0f + 0.10f * brushed + 0.05f * fbm(fx, fy, 3, 3, 3, seed + 1u);
      c.at(x, y) = base * m;
    }
}

void gen_fabric(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      // Plain weave: warp over weft in a checker of 2-texel threads.
      const bool over = (((x / 2) + (y / 2)) & 1) != 0;
      const float thread = over ? 1.06f : 0.9f;
      const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 61u, seed);
      const float m = thread * (1.0f + 0.08f * fbm(fx, fy, 6, 6, 4, seed) + 0.08f * (u01(h) - 0.5f));
      c.at(x, y) = base * m;
    }
}

void gen_blinds(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  const int slats = 20;  // per tile height: a 51 mm pitch at the default 2 mm texel
  for (int y = 0; y < c.h; ++y) {
    const float p = c.fy(y) * slats - std::floor(c.fy(y) * slats);
    // Curved slats catch more light in the middle; the gap between them is dark.
    float m = 0.72f + 0.38f * std::sin(3.14159265f * std::min(1.0f, p / 0.92f));
    if (p > 0.92f) m = 0.22f;
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      float mm = m * (1.0f + 0.03f * fbm(fx, fy, 4, 40, 2, seed));
      // Ladder cords every half tile.
      const int cx = x % (c.w / 2);
      if (cx >= c.w / 4 - 1 && cx <= c.w / 4 + 1) mm *= 0.55f;
      c.at(x, y) = base * mm;
    }
  }
}

void gen_shelf(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  const int boards = 6;  // one every 0.34 m at the default 2 mm texel
  const float pitch = static_cast<float>(c.h) / boards;
  const int thick = std::max(4, static_cast<int>(pitch / 14.0f));
  const Eigen::Vector3f back = base * 0.28f;
  for (auto& p : c.px) p = back;
  Rng rng(seed);
  for (int b = 0; b < boards; ++b) {
    // Board b's front edge occupies [y_board, y_board + thick); the books of the gap above it
    // stand on y_board. Positions wrap (Canvas::at), so the tile repeats in v.
    const int y_board = static_cast<int>(std::lround((static_cast<float>(b) + 0.5f) * pitch));
    for (int y = y_board; y < y_board + thick; ++y)
      for (int x = 0; x < c.w; ++x) {
        const float edge = (y == y_board) ? 1.25f : (y == y_board + thick - 1 ? 0.6f : 1.0f);
        const std::uint32_t h = hash4(static_cast<std::uint32_t>(x / 6), static_cast<std::uint32_t>(y), 71u, seed);
        c.at(x, y) = base * (edge * (0.95f + 0.1f * u01(h)));
      }
    const int gap = static_cast<int>(pitch) - thick;
    int x = 0;
    while (x < c.w) {
      if (rng.next() < 0.07f) {  // an empty stretch
        x += rng.irange(30, 90);
        continue;
      }
      const int bw = std::min(rng.irange(9, 30), c.w - x);
      const int bh = static_cast<int>(static_cast<float>(gap) * rng.range(0.55f, 0.93f));
      Eigen::Vector3f col(rng.next(), rng.next(), rng.next());
      col = lin((col * 0.8f + Eigen::Vector3f::Constant(0.1f)).eval());
      const int band_y = y_board - bh + rng.irange(bh / 10, bh / 4);
      const int band_h = std::max(2, bh / 16);
      for (int y = y_board - bh; y < y_board; ++y)
        for (int xx = x; xx < x + bw; ++xx) {
          float m = 1.0f;
          if (xx == x || xx == x + bw - 1) m = 0.55f;  // the shadowed edge between books
          if (y >= band_y && y < band_y + band_h) m *= 1.6f;  // title band on the spine
          c.at(xx, y) = col * m;
        }
      x += bw + rng.irange(0, 3);
    }
  }
}

void gen_grass(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 81u, seed);
      const float patch = fbm(fx, fy, 3, 3, 4, seed);
      const float blade = fbm(fx, fy, 90, 30, 2, seed + 3u);
      const float m = 0.8f + 0.25f * patch + 0.25f * blade + 0.3f * (u01(h) - 0.5f);
      Eigen::Vector3f col = base * m;
      if (patch < -0.35f) col = col.cwiseProduct(Eigen::Vector3f(1.35f, 1.1f, 0.8f));  // dry patches
      c.at(x, y) = col;
    }
}

void gen_asphalt(Canvas& c, const Eigen::Vector3f& base, std::uint32_t seed) {
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const float fx = c.fx(x), fy = c.fy(y);
      const std::uint32_t h = hash4(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 91u, seed);
      const float r = u01(h);
      float m = 1.0f + 0.10f * fbm(fx, fy, 2, 2, 5, seed + 1u);
      if (r < 0.12f) m *= 1.7f;
      else if (r > 0.88f) m *= 0.55f;
      c.at(x, y) = base * m;
    }
  box_blur3(c);
}

struct KindInfo {
  const char* name;
  int w, h;
  double texel_m;  // at scale 1
  bool fit;
  void (*gen)(Canvas&, const Eigen::Vector3f&, std::uint32_t);
};

const std::array<KindInfo, 12>& kinds() {
  static const std::array<KindInfo, 12> k = {{
      {"paint", 512, 512, 0.004, false, gen_paint},
      {"wood", 1024, 1024, 0.002, false, gen_wood},
      {"concrete", 512, 512, 0.003, false, gen_concrete},
      {"carpet", 256, 256, 0.002, false, gen_carpet},
      {"tiles", 512, 512, 0.6 / 512.0, false, gen_tiles},
      {"poster", 512, 512, 0.0, true, gen_poster},
      {"metal", 256, 256, 0.002, false, gen_metal},
      {"fabric", 256, 256, 0.001, false, gen_fabric},
      {"blinds", 512, 512, 0.002, false, gen_blinds},
      {"shelf", 1024, 1024, 0.002, false, gen_shelf},
      {"grass", 512, 512, 0.003, false, gen_grass},
      {"asphalt", 512, 512, 0.002, false, gen_asphalt},
  }};
  return k;
}

std::uint32_t encode(const Eigen::Vector3f& a) {
  std::uint32_t v = 0;
  for (int ch = 0; ch < 3; ++ch) {
    const float e = std::sqrt(std::clamp(a[ch], 0.0f, 1.0f));
    v |= static_cast<std::uint32_t>(std::lround(e * 255.0f)) << (8 * ch);
  }
  return v | 0xFF000000u;
}

}  // namespace

const std::vector<std::string>& texture_kinds() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& k : kinds()) n.emplace_back(k.name);
    return n;
  }();
  return names;
}

bool is_texture_kind(const std::string& kind) {
  for (const auto& k : kinds())
    if (kind == k.name) return true;
  return false;
}

Texture make_texture(const SurfaceStyle& style, std::uint32_t seed) {
  const KindInfo* info = &kinds()[0];
  for (const auto& k : kinds())
    if (style.texture == k.name) info = &k;
  const std::uint32_t s = style.seed != 0 ? style.seed : seed;
  const Eigen::Vector3f base = lin(style.color.cwiseMax(0.0f).cwiseMin(1.0f));
  Canvas canvas(info->w, info->h, base);
  info->gen(canvas, base, s);

  Texture tex;
  tex.kind = info->name;
  tex.fit_to_face = info->fit;
  tex.texel_m = info->texel_m * std::max(0.05, static_cast<double>(style.scale));
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (auto& p : canvas.px) {
    p = p.cwiseMax(0.0f).cwiseMin(1.0f);
    sum += p;
  }
  tex.mean_albedo = sum / static_cast<float>(canvas.px.size());

  TextureLevel l0;
  l0.width = canvas.w;
  l0.height = canvas.h;
  l0.texels.resize(canvas.px.size());
  for (int y = 0; y < canvas.h; ++y)
    for (int x = 0; x < canvas.w; ++x) l0.texels[l0.index(x, y)] = encode(canvas.px[static_cast<std::size_t>(y * canvas.w + x)]);
  tex.levels.push_back(std::move(l0));
  // Mip chain: 2x2 means in linear albedo.
  std::vector<Eigen::Vector3f> cur = std::move(canvas.px);
  int w = canvas.w, h = canvas.h;
  while (w > 1 || h > 1) {
    const int nw = std::max(1, w / 2), nh = std::max(1, h / 2);
    std::vector<Eigen::Vector3f> nxt(static_cast<std::size_t>(nw * nh));
    for (int y = 0; y < nh; ++y)
      for (int x = 0; x < nw; ++x) {
        const int x0 = std::min(2 * x, w - 1), x1 = std::min(2 * x + 1, w - 1);
        const int y0 = std::min(2 * y, h - 1), y1 = std::min(2 * y + 1, h - 1);
        nxt[static_cast<std::size_t>(y * nw + x)] =
            (cur[static_cast<std::size_t>(y0 * w + x0)] + cur[static_cast<std::size_t>(y0 * w + x1)] +
             cur[static_cast<std::size_t>(y1 * w + x0)] + cur[static_cast<std::size_t>(y1 * w + x1)]) * 0.25f;
      }
    TextureLevel L;
    L.width = nw;
    L.height = nh;
    L.texels.resize(nxt.size());
    for (int y = 0; y < nh; ++y)
      for (int x = 0; x < nw; ++x) L.texels[L.index(x, y)] = encode(nxt[static_cast<std::size_t>(y * nw + x)]);
    tex.levels.push_back(std::move(L));
    cur = std::move(nxt);
    w = nw;
    h = nh;
  }
  return tex;
}

}  // namespace sp::sim::render
