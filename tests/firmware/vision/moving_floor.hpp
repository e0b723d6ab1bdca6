#pragma once
// A floor seen by the bottom camera (320x240 UYVY) for the flow tests: a window into a larger
// random block pattern, moved by whole pixels per frame, so the true image motion is exact.
// Blocks of 4 px, box-smoothed, give KLT gradients everywhere; a low `contrast` makes the weakly
// textured floors (plain tiles, painted concrete) that FAST's default threshold misses.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "firmware/hal/hal.hpp"

namespace sp::vision::testing {

class MovingFloor {
 public:
  static constexpr int kW = 320, kH = 240, kBig = 640;
  // `contrast` scales the texture's deviations from mid-grey (1: 40..220).
  explicit MovingFloor(float contrast = 1.0f) : tex_(kBig * kBig), uyvy_(static_cast<std::size_t>(kW) * kH * 2) {
    std::uint32_t r = 12345;
    std::vector<std::uint8_t> blocks((kBig / 4) * (kBig / 4));
    for (auto& b : blocks) {
      r = r * 1664525u + 1013904223u;
      b = static_cast<std::uint8_t>(40 + (r >> 24) % 180);
    }
    for (int y = 0; y < kBig; ++y)
      for (int x = 0; x < kBig; ++x) {
        int sum = 0, n = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = (x + dx + kBig) % kBig, yy = (y + dy + kBig) % kBig;
            sum += blocks[(yy / 4) * (kBig / 4) + xx / 4];
            ++n;
          }
        tex_[y * kBig + x] = static_cast<std::uint8_t>(130.0f + contrast * (static_cast<float>(sum / n) - 130.0f));
      }
  }
  // Frame whose top-left is (ox, oy) in the texture.
  hal::CameraFrame frame(int ox, int oy, TimeUs t, std::uint32_t seq) {
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        std::uint8_t* px = &uyvy_[static_cast<std::size_t>(y) * kW * 2 + x * 2];
        px[0] = 128;  // U or V
        px[1] = tex_[((oy + y) % kBig) * kBig + (ox + x) % kBig];
      }
    hal::CameraFrame f;
    f.t_capture_us = t;
    f.seq = seq;
    f.width = kW;
    f.height = kH;
    f.stride_bytes = kW * 2;
    f.uyvy = uyvy_.data();
    return f;
  }

 private:
  std::vector<std::uint8_t> tex_;
  std::vector<std::uint8_t> uyvy_;
};

}  // namespace sp::vision::testing
