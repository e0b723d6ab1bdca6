#pragma once
// Lens model of an incoming image and the rectified pinhole camera the depth filter works in.
//
// Choice (docs/depth.md, "Rectification"): every image is rectified once, on arrival, with
// cv::initUndistortRectifyMap maps built once per lens, so epipolar lines are straight and the
// per-pixel search is a 1-D walk. The rectified camera has the same size as the input and the
// focal length cv::getOptimalNewCameraMatrix gives for `alpha` (0: every rectified pixel sees the
// scene; the AR.Drone's strong barrel distortion then costs ~19 % focal length in the centre).
// Output depth is rendered back into the *distorted* pixel grid of the live camera by projecting
// 3-D points through the plumb-bob model, so it lines up with the recorded depth files.
//
// Pixel convention (OpenCV's): the centre of pixel (col, row) is at u = col, v = row.
// Camera frame: x right, y down, z forward.
#include <memory>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace sp::depth {

// A camera as delivered: pinhole intrinsics of *this* image (pixels) and OpenCV plumb-bob
// distortion k1 k2 p1 p2 k3 on normalised coordinates (resolution independent).
struct Lens {
  int width = 0, height = 0;          // [px]
  double fx = 0, fy = 0, cx = 0, cy = 0;  // [px]
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  bool valid() const;
  bool has_distortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
  // Undistorted normalised coordinates -> distorted normalised coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& xn) const;
  // Same lens at another resolution over the same field of view (pixel-centre rule
  // c' = (c + 0.5) s - 0.5).
  Lens scaled(int new_width, int new_height) const;
  bool same_as(const Lens& o) const;
};

// The thesis calibration of the AR.Drone 2.0 front camera at 640x360 (REFERENCE.md / PLATFORM.md):
// the lens of frame-stream images, whose headers carry fx fy cx cy but no distortion.
Lens ardrone2_front_lens();

// Pinhole intrinsics of a rectified image.
struct Pinhole {
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Matrix3f K() const;
  Eigen::Matrix3f K_inv() const;
};

// Rectifier::project_distorted with the lens's constants cast to float once, inline: the live
// render runs it for every point of 15 keyframes (~10^6 a render), where a call per point and
// the casts inside it were a large part of the time. Same operations in the same order, so
// both give bit-identical pixels.
struct DistortedProjection {
  float fx = 0, fy = 0, cx = 0, cy = 0, k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0, max_r2 = 4.0f;
  bool operator()(const Eigen::Vector3f& p, float& u, float& v) const {
    if (!(p.z() > 1e-6f)) return false;
    const float iz = 1.0f / p.z();
    const float x = p.x() * iz, y = p.y() * iz;
    const float r2 = x * x + y * y;
    if (r2 > max_r2) return false;
    const float radial = 1.0f + r2 * (k1 + r2 * (k2 + r2 * k3));
    const float xd = x * radial + 2.0f * p1 * x * y + p2 * (r2 + 2.0f * x * x);
    const float yd = y * radial + p1 * (r2 + 2.0f * y * y) + 2.0f * p2 * x * y;
    u = fx * xd + cx;
    v = fy * yd + cy;
    return true;
  }
};

class Rectifier {
 public:
  // alpha as in cv::getOptimalNewCameraMatrix (0: no invalid pixels, 1: every source pixel kept).
  Rectifier(const Lens& lens, double alpha);

  const Lens& lens() const { return lens_; }
  const Pinhole& rectified() const { return rect_; }
  // Distorted CV_8U image of lens() size -> rectified CV_8U image (bilinear).
  void rectify(const cv::Mat& gray_distorted, cv::Mat& gray_rectified) const;

  // Camera-frame point -> distorted pixel of lens(). False when behind the camera or outside the
  // radius where the model is used (the undistorted radius of the image corners + 10 %), so a
  // point far outside the field of view cannot fold back into the image.
  bool project_distorted(const Eigen::Vector3f& p_cam, float& u, float& v) const { return projection()(p_cam, u, v); }
  DistortedProjection projection() const;
  float max_r2() const { return max_r2_; }

 private:
  Lens lens_;
  Pinhole rect_;
  cv::Mat map1_, map2_;  // CV_16SC2 + CV_16UC1 fixed-point maps (cv::remap's fast path)
  float max_r2_ = 4.0f;
};

// Rectifiers are costly to build (two maps); the engine keeps one per distinct lens.
class RectifierCache {
 public:
  explicit RectifierCache(double alpha) : alpha_(alpha) {}
  std::shared_ptr<const Rectifier> get(const Lens& lens);

 private:
  double alpha_;
  std::shared_ptr<const Rectifier> items_[4];
  int next_ = 0;
};

}  // namespace sp::depth
