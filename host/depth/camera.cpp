#include "host/depth/camera.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace sp::depth {

bool Lens::valid() const {
  const double v[] = {fx, fy, cx, cy, k1, k2, p1, p2, k3};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return width > 0 && height > 0 && width <= 8192 && height <= 8192 && fx > 0 && fy > 0;
}

Eigen::Vector2d Lens::distort(const Eigen::Vector2d& xn) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Lens Lens::scaled(int new_width, int new_height) const {
  Lens l = *this;
  const double sx = static_cast<double>(new_width) / width, sy = static_cast<double>(new_height) / height;
  l.width = new_width;
  l.height = new_height;
  l.fx = fx * sx;
  l.fy = fy * sy;
  l.cx = (cx + 0.5) * sx - 0.5;
  l.cy = (cy + 0.5) * sy - 0.5;
  return l;
}

bool Lens::same_as(const Lens& o) const {
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(a)); };
  return width == o.width && height == o.height && close(fx, o.fx) && close(fy, o.fy) && close(cx, o.cx) &&
         close(cy, o.cy) && close(k1, o.k1) && close(k2, o.k2) && close(p1, o.p1) && close(p2, o.p2) &&
         close(k3, o.k3);
}

Lens ardrone2_front_lens() {
  Lens l;
  l.width = 640;
  l.height = 360;
  l.fx = 559.987;
  l.fy = 560.596;
  l.cx = 325.026;
  l.cy = 207.533;
  l.k1 = -0.513762;
  l.k2 = 0.286297;
  l.p1 = -0.002095;
  l.p2 = -0.002213;
  l.k3 = 0.0;
  return l;
}

Eigen::Matrix3f Pinhole::K() const {
  Eigen::Matrix3f k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Matrix3f Pinhole::K_inv() const {
  Eigen::Matrix3f k;
  k << 1.0f / fx, 0, -cx / fx, 0, 1.0f / fy, -cy / fy, 0, 0, 1;
  return k;
}

Rectifier::Rectifier(const Lens& lens, double alpha) : lens_(lens) {
  const cv::Size size(lens.width, lens.height);
  const cv::Matx33d K(lens.fx, 0, lens.cx, 0, lens.fy, lens.cy, 0, 0, 1);
  const cv::Vec<double, 5> D(lens.k1, lens.k2, lens.p1, lens.p2, lens.k3);
  cv::Matx33d Kr = K;
  if (lens.has_distortion()) Kr = cv::getOptimalNewCameraMatrix(K, D, size, alpha, size);
  rect_.width = lens.width;
  rect_.height = lens.height;
  rect_.fx = static_cast<float>(Kr(0, 0));
  rect_.fy = static_cast<float>(Kr(1, 1));
  rect_.cx = static_cast<float>(Kr(0, 2));
  rect_.cy = static_cast<float>(Kr(1, 2));
  if (lens.has_distortion()) cv::initUndistortRectifyMap(K, D, cv::noArray(), Kr, size, CV_16SC2, map1_, map2_);

  // Radius (normalised, undistorted) of the image's corners and edge midpoints.
  std::vector<cv::Point2f> border;
  const float w = static_cast<float>(lens.width) - 0.5f, h = static_cast<float>(lens.height) - 0.5f;
  for (float u : {-0.5f, 0.5f * w, w})
    for (float v : {-0.5f, 0.5f * h, h}) border.emplace_back(u, v);
  std::vector<cv::Point2f> und;
  if (lens.has_distortion()) {
    cv::undistortPoints(border, und, K, D);
  } else {
    for (const auto& p : border)
      und.emplace_back(static_cast<float>((p.x - lens.cx) / lens.fx), static_cast<float>((p.y - lens.cy) / lens.fy));
  }
  float r2 = 0.0f;
  for (const auto& p : und) r2 = std::max(r2, p.x * p.x + p.y * p.y);
  max_r2_ = r2 * 1.21f;
}

void Rectifier::rectify(const cv::Mat& in, cv::Mat& out) const {
  if (map1_.empty()) {
    in.copyTo(out);
    return;
  }
  cv::remap(in, out, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

DistortedProjection Rectifier::projection() const {
  DistortedProjection d;
  d.fx = static_cast<float>(lens_.fx);
  d.fy = static_cast<float>(lens_.fy);
  d.cx = static_cast<float>(lens_.cx);
  d.cy = static_cast<float>(lens_.cy);
  d.k1 = static_cast<float>(lens_.k1);
  d.k2 = static_cast<float>(lens_.k2);
  d.k3 = static_cast<float>(lens_.k3);
  d.p1 = static_cast<float>(lens_.p1);
  d.p2 = static_cast<float>(lens_.p2);
  d.max_r2 = max_r2_;
  return d;
}

std::shared_ptr<const Rectifier> RectifierCache::get(const Lens& lens) {
  for (const auto& r : items_)
    if (r && r->lens().same_as(lens)) return r;
  auto r = std::make_shared<const Rectifier>(lens, alpha_);
  items_[next_] = r;
  next_ = (next_ + 1) % 4;
  return r;
}

}  // namespace sp::depth
