#include "firmware/vision/optical_flow.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/vision/convert.hpp"

namespace sp::vision {
namespace {

float median_of(float* v, int n) {
  if (n <= 0) return 0.0f;
  std::nth_element(v, v + n / 2, v + n);
  const float hi = v[n / 2];
  if (n % 2 == 1) return hi;
  const float lo = *std::max_element(v, v + n / 2);
  return 0.5f * (lo + hi);
}

float yaw_of(const Mat3f& R) { return std::atan2(R(1, 0), R(0, 0)); }

}  // namespace

const char* to_string(FlowStatus s) {
  switch (s) {
    case FlowStatus::kOk: return "ok";
    case FlowStatus::kFirstFrame: return "first_frame";
    case FlowStatus::kNoNav: return "no_nav";
    case FlowStatus::kBadHeight: return "bad_height";
    case FlowStatus::kTooFewTracks: return "too_few_tracks";
    case FlowStatus::kBadImage: return "bad_image";
  }
  return "?";
}

OpticalFlow::OpticalFlow(const FlowConfig& cfg) : cfg_(cfg), threshold_(cfg.fast_threshold) {
  cfg_.max_features = clamp(cfg_.max_features, 1, kMaxTracks);
  cfg_.klt_levels = clamp(cfg_.klt_levels, 1, kMaxPyramidLevels);
}

FlowVelocity OpticalFlow::process_uyvy(const std::uint8_t* uyvy, int stride_bytes, int width, int height,
                                       TimeUs t_image, const NavSample& nav) {
  FlowVelocity out;
  if (width != cfg_.camera.width || height != cfg_.camera.height || width > kWidth || height > kHeight) {
    out.status = FlowStatus::kBadImage;
    return out;
  }
  MutableImageView l0 = cur_->begin(width, height);
  if (!l0.data || !uyvy_to_gray(uyvy, stride_bytes, width, height, l0)) {
    out.status = FlowStatus::kBadImage;
    return out;
  }
  if (cur_->build(cfg_.klt_levels) == 0) {
    out.status = FlowStatus::kBadImage;
    return out;
  }
  return run(t_image, nav);
}

FlowVelocity OpticalFlow::process_gray(ImageView gray, TimeUs t_image, const NavSample& nav) {
  FlowVelocity out;
  if (!gray.valid() || gray.width != cfg_.camera.width || gray.height != cfg_.camera.height || gray.width > kWidth ||
      gray.height > kHeight) {
    out.status = FlowStatus::kBadImage;
    return out;
  }
  if (cur_->assign(gray, cfg_.klt_levels) == 0) {
    out.status = FlowStatus::kBadImage;
    return out;
  }
  return run(t_image, nav);
}

void OpticalFlow::detect(const PyramidLevels& pyr) {
  FastParams fp;
  fp.threshold = threshold_;
  fp.cell_width = cfg_.cell_size;
  fp.cell_height = cfg_.cell_size;
  fp.max_per_cell = clamp(cfg_.per_cell, 1, FastDetector::kMaxPerCell);
  fp.margin = cfg_.margin;
  const ImageView img = pyr.level(0);
  int cx = 0, cy = 0;
  FastDetector::grid_size(img.width, img.height, fp.cell_width, fp.cell_height, &cx, &cy);
  // Cells that already hold a track get no new corner, so the tracks stay spread.
  std::uint8_t quota[FastDetector::kMaxCells];
  const int cells = cx * cy;
  if (cells <= 0 || cells > FastDetector::kMaxCells) return;
  for (int i = 0; i < cells; ++i) quota[i] = static_cast<std::uint8_t>(fp.max_per_cell);
  for (int i = 0; i < n_tracks_; ++i) {
    const int gx = clamp(static_cast<int>(pts_[i].x()) / fp.cell_width, 0, cx - 1);
    const int gy = clamp(static_cast<int>(pts_[i].y()) / fp.cell_height, 0, cy - 1);
    quota[gy * cx + gx] = 0;
  }
  if (fast_.detect(img, fp, kBestImpl, quota) != FastStatus::kOk) return;
  // Corners come in cell order, best first per cell: take the first of each cell, then the
  // second, so a shortage of slots does not fill the top rows only.
  const Corner* c = fast_.corners();
  const int n = fast_.count();
  for (int round = 0; round < fp.max_per_cell && n_tracks_ < cfg_.max_features; ++round) {
    int prev_cell = -1, rank = 0;
    for (int i = 0; i < n && n_tracks_ < cfg_.max_features; ++i) {
      const int cell = (c[i].y / fp.cell_height) * cx + c[i].x / fp.cell_width;
      rank = cell == prev_cell ? rank + 1 : 0;
      prev_cell = cell;
      if (rank != round) continue;
      pts_[n_tracks_++] = Vec2f(c[i].x, c[i].y);
    }
  }
  if (n_tracks_ < cfg_.redetect_below) {
    threshold_ = std::max(cfg_.min_fast_threshold, threshold_ - 2);
  } else if (n >= 2 * cfg_.max_features && threshold_ < cfg_.fast_threshold) {
    threshold_ = std::min(cfg_.fast_threshold, threshold_ + 1);
  }
}

FlowVelocity OpticalFlow::run(TimeUs t_image, const NavSample& nav) {
  FlowVelocity out;
  out.t_us = t_image;
  const bool nav_ok = nav.valid && nav.q_world_body.coeffs().allFinite() && nav.p_world.allFinite();
  const float dt = static_cast<float>(to_seconds(t_image - t_prev_));
  if (!have_prev_ || !(dt > 0.0f) || dt > cfg_.max_dt_s) {
    n_tracks_ = 0;
    detect(*cur_);
    std::swap(cur_, prev_);
    have_prev_ = true;
    t_prev_ = t_image;
    nav_prev_ = nav;
    out.status = FlowStatus::kFirstFrame;
    return out;
  }

  const bool geometry_ok = nav_ok && nav_prev_.valid;
  const Mat3f R_wb0 = nav_prev_.q_world_body.toRotationMatrix();
  const Mat3f R_wb1 = nav.q_world_body.toRotationMatrix();
  const Mat3f R_wc0 = R_wb0 * cfg_.R_body_cam;
  const Mat3f R_wc1 = R_wb1 * cfg_.R_body_cam;
  const Vec3f c0 = nav_prev_.p_world + R_wb0 * cfg_.p_body_cam;
  const Vec3f c1 = nav.p_world + R_wb1 * cfg_.p_body_cam;
  // One ground plane for both frames: the newer sample's ground height (see the header).
  const float g = nav.ground_z;
  const float h0 = c0.z() - g;
  const float h1 = c1.z() - g;
  const bool height_ok = geometry_ok && h0 >= cfg_.min_height_m && h1 >= cfg_.min_height_m &&
                         h0 <= cfg_.max_height_m && h1 <= cfg_.max_height_m;
  out.height_m = h1;

  // Guesses: the previous ray's ground point seen from the predicted camera (EKF velocity), so
  // rotation and most of the translation are not left for the pyramid to find.
  const Vec3f c1_pred = c0 + nav_prev_.v_world * dt;
  for (int i = 0; i < n_tracks_; ++i) {
    next_[i] = pts_[i];
    if (!height_ok) continue;
    Vec2f xn;
    if (!cfg_.camera.unproject(pts_[i], &xn)) continue;
    const Vec3f r = R_wc0 * Vec3f(xn.x(), xn.y(), 1.0f);
    if (r.z() > -cfg_.min_ray_down * r.norm()) continue;
    const Vec3f G = c0 + r * ((g - c0.z()) / r.z());
    Vec2f px;
    if (cfg_.camera.project(R_wc1.transpose() * (G - c1_pred), &px)) next_[i] = px;
  }
  KltParams kp;
  kp.levels = cfg_.klt_levels;
  out.tracked = klt_track(*prev_, *cur_, pts_, next_, status_, n_tracks_, kp);

  // Per-track velocity.
  for (int i = 0; i < n_tracks_; ++i) {
    centre_[i] = false;
    vel_[i] = Vec2f(NAN, NAN);
    if (status_[i] != KltStatus::kTracked || !height_ok) continue;
    Vec2f xa, xb;
    if (!cfg_.camera.unproject(pts_[i], &xa) || !cfg_.camera.unproject(next_[i], &xb)) continue;
    const Vec3f ra = R_wc0 * Vec3f(xa.x(), xa.y(), 1.0f);
    const Vec3f rb = R_wc1 * Vec3f(xb.x(), xb.y(), 1.0f);
    if (ra.z() > -cfg_.min_ray_down * ra.norm() || rb.z() > -cfg_.min_ray_down * rb.norm()) continue;
    const Vec3f da = ra * ((g - c0.z()) / ra.z());  // G - c0
    const Vec3f db = rb * ((g - c1.z()) / rb.z());  // G - c1
    const Vec3f dc_cam = da - db;
    const Vec3f dc_body = dc_cam - (R_wb1 - R_wb0) * cfg_.p_body_cam;
    vel_[i] = Vec2f(dc_body.x(), dc_body.y()) / dt;
    centre_[i] = Vec2f(db.x(), db.y()).norm() < cfg_.centre_radius * h1;
  }

  // Robust estimate: median, gate by a robust spread, mean of the inliers.
  int n_centre = 0;
  for (int i = 0; i < n_tracks_; ++i) n_centre += (centre_[i] && std::isfinite(vel_[i].x())) ? 1 : 0;
  const bool centre_only = n_centre >= cfg_.min_centre;
  auto use = [&](int i) { return std::isfinite(vel_[i].x()) && (!centre_only || centre_[i]); };
  Vec2f v_med = Vec2f::Zero();
  int n_use = 0;
  for (int axis = 0; axis < 2; ++axis) {
    n_use = 0;
    for (int i = 0; i < n_tracks_; ++i)
      if (use(i)) scratch_[n_use++] = vel_[i][axis];
    v_med[axis] = median_of(scratch_, n_use);
  }
  int n_res = 0;
  for (int i = 0; i < n_tracks_; ++i)
    if (use(i)) scratch_[n_res++] = (vel_[i] - v_med).norm();
  const float mad = median_of(scratch_, n_res);
  const float gate = std::max(cfg_.inlier_gate_m_s, 3.0f * 1.4826f * mad);
  Vec2f sum = Vec2f::Zero();
  Vec2f sum2 = Vec2f::Zero();
  int n_in = 0;
  for (int i = 0; i < n_tracks_; ++i) {
    if (!use(i) || (vel_[i] - v_med).norm() > gate) continue;
    sum += vel_[i];
    sum2 += vel_[i].cwiseProduct(vel_[i]);
    ++n_in;
  }
  out.used = n_use;
  out.inliers = n_in;
  out.centre_only = centre_only;

  if (!geometry_ok) {
    out.status = FlowStatus::kNoNav;
  } else if (!height_ok) {
    out.status = FlowStatus::kBadHeight;
  } else if (n_in < cfg_.min_inliers) {
    out.status = FlowStatus::kTooFewTracks;
  } else {
    const Vec2f mean = sum / static_cast<float>(n_in);
    const Vec2f var = (sum2 / static_cast<float>(n_in) - mean.cwiseProduct(mean)).cwiseMax(0.0f);
    const float spread = std::sqrt(0.5f * (var.x() + var.y()));
    // The mean's noise, plus what the height's uncertainty does to the scale.
    const float rel_h = nav.height_sigma / std::max(h1, 1e-3f);
    const float s2 = spread * spread / static_cast<float>(n_in) + (rel_h * mean.norm()) * (rel_h * mean.norm()) +
                     cfg_.sigma_floor_m_s * cfg_.sigma_floor_m_s;
    // Heading frame of the middle of the interval.
    const float yaw0 = yaw_of(R_wb0), yaw1 = yaw_of(R_wb1);
    const float yaw = yaw0 + 0.5f * wrap_pi(yaw1 - yaw0);
    const float cy = std::cos(yaw), sy = std::sin(yaw);
    out.v_heading = Vec2f(cy * mean.x() + sy * mean.y(), -sy * mean.x() + cy * mean.y());
    out.sigma_m_s = std::sqrt(s2);
    out.t_us = t_prev_ + (t_image - t_prev_) / 2;
    out.status = FlowStatus::kOk;
  }

  // Keep the tracks that worked and agree (gross outliers: moving objects, wrong minima); the
  // non-central ones are kept as long as they are within a factor of the estimate (other treads).
  const Vec2f v_ref = out.valid() ? (sum / static_cast<float>(std::max(n_in, 1))) : v_med;
  int k = 0;
  for (int i = 0; i < n_tracks_; ++i) {
    if (status_[i] != KltStatus::kTracked) continue;
    if (std::isfinite(vel_[i].x())) {
      const float lim = 0.3f + 0.5f * v_ref.norm();
      if ((vel_[i] - v_ref).norm() > lim) continue;
    }
    pts_[k++] = next_[i];
  }
  n_tracks_ = k;
  if (n_tracks_ < cfg_.redetect_below) detect(*cur_);

  std::swap(cur_, prev_);
  t_prev_ = t_image;
  nav_prev_ = nav;
  return out;
}

}  // namespace sp::vision
