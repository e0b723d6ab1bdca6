#pragma once
// A slow, obvious implementation of the live render (thesis Listings 5.2-5.3 with our edge
// tolerance; docs/depth.md), step by step as the documentation states it, with no scratch
// reuse, no threads and no shortcuts. LiveRenderer::render is checked against it
// (test_render.cpp) and the benchmark reports how far it is from it on real input. It uses the
// library only for the keyframe choice and the lens model, which are not what is under test.
#include <algorithm>
#include <cstdint>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "host/depth/render.hpp"

namespace sp::depth::test {

struct ReferenceRender {
  cv::Mat zbuf;     // CV_16U up-scaled min-z buffer after the hole fill [mm], 65535 = empty
  cv::Mat depth_m;  // CV_32F live size [m], 0 = no value
  std::vector<Eigen::Vector3f> p_cam;
  std::vector<float> idepth_var;
  std::size_t points_projected = 0;
};

inline ReferenceRender reference_render(const RenderParams& p, const CloudList& clouds,
                                        const Eigen::Isometry3d& T_world_cam, const Rectifier& lens) {
  constexpr std::uint16_t kEmpty = 65535;
  const int w = lens.lens().width, h = lens.lens().height;
  const int s = std::max(1, p.upscale);
  const int W = w * s, H = h * s;
  ReferenceRender r;
  cv::Mat z(H, W, CV_16U, cv::Scalar(kEmpty));

  // 5.2 and 5.3: every point of the nearest keyframes into the live camera, z range, through the
  // distorted lens, scaled to the up-scaled grid, rounded to the nearest pixel, nearest z kept.
  const auto sel = nearest_keyframes(clouds, T_world_cam, p.nearest_keyframes, p.kf_distance_lookahead);
  const float max_z = std::min(p.max_z, 65.0f);
  for (std::size_t k : sel) {
    const KeyframeCloud& c = *clouds[k];
    const Eigen::Isometry3f T = (T_world_cam.inverse() * c.T_world_cam).cast<float>();
    for (std::size_t i = 0; i < c.p_cam.size(); ++i) {
      const Eigen::Vector3f q = T.linear() * c.p_cam[i] + T.translation();
      if (!(q.z() > p.min_z && q.z() < max_z)) continue;
      r.p_cam.push_back(q);
      r.idepth_var.push_back(c.idepth_var[i]);
      float u, v;
      if (!lens.project_distorted(q, u, v)) continue;
      const float U = (u + 0.5f) * static_cast<float>(s) - 0.5f, V = (v + 0.5f) * static_cast<float>(s) - 0.5f;
      if (!(U > -0.5f && V > -0.5f && U < W - 0.5f && V < H - 0.5f)) continue;
      const int col = static_cast<int>(U + 0.5f), row = static_cast<int>(V + 0.5f);
      const auto mm = static_cast<std::uint16_t>(q.z() * 1000.0f + 0.5f);
      std::uint16_t& cell = z.at<std::uint16_t>(row, col);
      cell = std::min(cell, mm);
      ++r.points_projected;
    }
  }

  // Hole fill: an empty pixel takes the minimum over the ellipse around it (outside the image
  // counts as empty); filled pixels stay as they are.
  if (p.erode_w > 0 && p.erode_h > 0) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(p.erode_w, p.erode_h));
    const int ax = p.erode_w / 2, ay = p.erode_h / 2;
    cv::Mat filled = z.clone();
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (z.at<std::uint16_t>(y, x) != kEmpty) continue;
        std::uint16_t m = kEmpty;
        for (int ky = 0; ky < p.erode_h; ++ky)
          for (int kx = 0; kx < p.erode_w; ++kx) {
            const int yy = y + ky - ay, xx = x + kx - ax;
            if (kernel.at<std::uint8_t>(ky, kx) && yy >= 0 && yy < H && xx >= 0 && xx < W)
              m = std::min(m, z.at<std::uint16_t>(yy, xx));
          }
        filled.at<std::uint16_t>(y, x) = m;
      }
    z = filled;
  }
  r.zbuf = z;

  if (p.thesis_exact) {
    // The thesis: empty counts as 0 in a plain area average and a plain Gaussian.
    cv::Mat zero = z.clone();
    zero.setTo(0, z == kEmpty);
    cv::Mat zf;
    zero.convertTo(zf, CV_32F, 1e-3);
    cv::resize(zf, r.depth_m, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    if (p.blur_size > 1) cv::GaussianBlur(r.depth_m, r.depth_m, cv::Size(p.blur_size, p.blur_size), p.blur_sigma);
    return r;
  }

  // Each s x s block: the mean of its pixels within edge_tol_rel of the block's nearest one.
  r.depth_m = cv::Mat(h, w, CV_32F, cv::Scalar(0.0f));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      unsigned zmin = kEmpty;
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx) zmin = std::min<unsigned>(zmin, z.at<std::uint16_t>(y * s + dy, x * s + dx));
      if (zmin == kEmpty) continue;
      const float lim = static_cast<float>(zmin) * (1.0f + p.edge_tol_rel);
      double sum = 0.0;
      int n = 0;
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx) {
          const std::uint16_t v = z.at<std::uint16_t>(y * s + dy, x * s + dx);
          if (static_cast<float>(v) <= lim) {
            sum += v;
            ++n;
          }
        }
      r.depth_m.at<float>(y, x) = 1e-3f * static_cast<float>(sum) / static_cast<float>(n);
    }

  // Gaussian over the valid pixels only (blur of value / blur of the validity mask), taken only
  // where it moves a depth by at most edge_tol_rel.
  if (p.blur_size > 1) {
    cv::Mat valid(h, w, CV_32F);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) valid.at<float>(y, x) = r.depth_m.at<float>(y, x) > 0.0f ? 1.0f : 0.0f;
    cv::Mat bv, bm;
    const cv::Size ks(p.blur_size, p.blur_size);
    cv::GaussianBlur(r.depth_m, bv, ks, p.blur_sigma);
    cv::GaussianBlur(valid, bm, ks, p.blur_sigma);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        float& o = r.depth_m.at<float>(y, x);
        const float m = bm.at<float>(y, x);
        if (!(o > 0.0f) || !(m > 1e-6f)) continue;
        const float b = bv.at<float>(y, x) / m;
        if (std::abs(b - o) <= p.edge_tol_rel * o) o = b;
      }
  }
  return r;
}

}  // namespace sp::depth::test
