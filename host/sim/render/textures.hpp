#pragma once
// Procedural surface textures: wood, concrete, carpet, tiles, paint, poster, metal, fabric,
// blinds, shelf, grass, asphalt (the names of SurfaceStyle::texture). Each is generated once per
// (texture, colour, scale, seed) as a tileable image with a mip chain, so that rendering only
// samples memory. They are built to give real image features (grain, grout, speckle, book spines,
// slats) rather than flat colour, because feature trackers and line detectors are judged on them.
//
// Storage: RGBA8 per texel holding sqrt(linear albedo) (a gamma-2 encoding: 8 bits would band in
// dark albedos if stored linearly); samplers return linear albedo. Level 0 is a power of two on
// both sides so that tiling is a bit mask.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "host/sim/scenario.hpp"

namespace sp::sim::render {

// 32-bit integer hash (xorshift-multiply finaliser). Textures, scene layout and image noise all
// draw their pseudo-random values from it, so that a render depends on its seeds alone.
inline std::uint32_t mix32(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

struct TextureLevel {
  int width = 0, height = 0;            // powers of two
  // Bytes R G B A (A unused) in 4x4 blocks (each block one 64-byte cache line, blocks row-major)
  // when both sides are >= 4, else row-major: neighbouring rows of a lookup then share cache
  // lines, which matters for floors seen at grazing angles.
  std::vector<std::uint32_t> texels;
  std::size_t index(int x, int y) const {
    if (width < 4 || height < 4) return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
    return (static_cast<std::size_t>(y >> 2) * static_cast<std::size_t>(width >> 2) + static_cast<std::size_t>(x >> 2)) * 16u +
           static_cast<std::size_t>((y & 3) * 4 + (x & 3));
  }
  std::uint32_t texel(int x, int y) const { return texels[index(x, y)]; }
};

struct Texture {
  std::string kind;                     // SurfaceStyle::texture
  std::vector<TextureLevel> levels;     // levels[0] full size, each next one half size
  // World size of one texel of level 0 [m]. Tiled textures repeat every width*texel_m metres.
  double texel_m = 0.002;
  // True for textures stretched once over the whole face (posters) instead of tiled in metres.
  bool fit_to_face = false;
  Eigen::Vector3f mean_albedo{0.5f, 0.5f, 0.5f};  // linear; for the far-away/background shading
};

// Names accepted by make_texture (SurfaceStyle::texture).
const std::vector<std::string>& texture_kinds();
bool is_texture_kind(const std::string& kind);

// Generates the texture of a style. `seed` replaces style.seed when that is 0. Unknown kinds
// fall back to "paint" (the scenario loader rejects them before this is reached).
Texture make_texture(const SurfaceStyle& style, std::uint32_t seed);

// sRGB-ish colour of a scenario file ([0,1], what a person picks) -> linear albedo.
inline float srgb_to_linear(float c) { return std::pow(std::fmax(c, 0.0f), 2.2f); }

// Bilinear sample of one level, accumulated into acc[3] (gamma-2 encoded, 0..255 scale) with
// weight wl. Weights are 8-bit fixed point so that red and blue share one multiply (the
// 0x00FF00FF lanes); the error is below 1/256 of a level.
// floor() without a library call on baseline x86-64 (no SSE4.1 round instruction).
inline int floor_int(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}

inline void sample_level(const TextureLevel& L, float x, float y, float wl, float acc[3]) {
  const int xi = floor_int(x), yi = floor_int(y);
  const int ax = static_cast<int>((x - static_cast<float>(xi)) * 256.0f), ay = static_cast<int>((y - static_cast<float>(yi)) * 256.0f);
  const int mx = L.width - 1, my = L.height - 1;
  const int x0 = xi & mx, y0 = yi & my;
  const int x1 = (x0 + 1) & mx, y1 = (y0 + 1) & my;
  const std::uint32_t* t = L.texels.data();
  const std::uint32_t t00 = t[L.index(x0, y0)], t10 = t[L.index(x1, y0)], t01 = t[L.index(x0, y1)], t11 = t[L.index(x1, y1)];
  // Horizontal lerps with weights (256 - ax, ax): lanes hold at most 255 * 256.
  const std::uint32_t wa = static_cast<std::uint32_t>(256 - ax), wb = static_cast<std::uint32_t>(ax);
  const std::uint32_t rb0 = (t00 & 0x00FF00FFu) * wa + (t10 & 0x00FF00FFu) * wb;
  const std::uint32_t g0 = ((t00 >> 8) & 0xFFu) * wa + ((t10 >> 8) & 0xFFu) * wb;
  const std::uint32_t rb1 = (t01 & 0x00FF00FFu) * wa + (t11 & 0x00FF00FFu) * wb;
  const std::uint32_t g1 = ((t01 >> 8) & 0xFFu) * wa + ((t11 >> 8) & 0xFFu) * wb;
  const float fy1 = static_cast<float>(ay) * (1.0f / 256.0f), fy0 = 1.0f - fy1;
  const float s = wl * (1.0f / 256.0f);
  acc[0] += s * (fy0 * static_cast<float>(rb0 & 0xFFFFu) + fy1 * static_cast<float>(rb1 & 0xFFFFu));
  acc[1] += s * (fy0 * static_cast<float>(g0) + fy1 * static_cast<float>(g1));
  acc[2] += s * (fy0 * static_cast<float>(rb0 >> 16) + fy1 * static_cast<float>(rb1 >> 16));
}

// Trilinear sample: u, v in level-0 texels (wrapping), lod = log2(texels per pixel) >= 0. The
// blend between levels is squeezed into the middle 70% of each level step.
// Writes linear albedo.
inline void sample_texture(const Texture& tex, float u, float v, float lod, float rgb[3]) {
  const int nlev = static_cast<int>(tex.levels.size());
  if (lod < 0.0f) lod = 0.0f;
  int l0 = static_cast<int>(lod);
  float fl = lod - static_cast<float>(l0);
  // Near a level, sample that level alone: a third fewer lookups, and the blend weight it skips
  // is below 0.15.
  if (fl < 0.15f) {
    fl = 0.0f;
  } else if (fl > 0.85f) {
    fl = 0.0f;
    ++l0;
  } else {
    fl = (fl - 0.15f) / 0.7f;
  }
  if (l0 >= nlev - 1) {
    l0 = nlev - 1;
    fl = 0.0f;
  }
  float acc[3] = {0.0f, 0.0f, 0.0f};
  const float s0 = 1.0f / static_cast<float>(1 << l0);
  sample_level(tex.levels[static_cast<std::size_t>(l0)], u * s0 - 0.5f, v * s0 - 0.5f, 1.0f - fl, acc);
  if (fl > 0.0f) {
    const float s1 = 0.5f * s0;
    sample_level(tex.levels[static_cast<std::size_t>(l0 + 1)], u * s1 - 0.5f, v * s1 - 0.5f, fl, acc);
  }
  constexpr float kInv = 1.0f / 255.0f;
  for (int c = 0; c < 3; ++c) {
    const float e = acc[c] * kInv;
    rgb[c] = e * e;
  }
}

}  // namespace sp::sim::render
