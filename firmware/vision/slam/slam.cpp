#include "firmware/vision/slam/slam.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "firmware/vision/convert.hpp"

namespace sp::vision::slam {
namespace {

float median_inplace(float* v, int n) {
  if (n <= 0) return 0.0f;
  std::nth_element(v, v + n / 2, v + n);
  return v[n / 2];
}

Vec3f ray(const Vec2f& xn) { return Vec3f(xn.x(), xn.y(), 1.0f); }

// Image-plane angle of the world's up direction, for steering BRIEF: 0 for a level camera
// (up = -y on screen), positive when the content is turned clockwise on screen.
float up_angle(const SE3f& T_cw) {
  const Vec3f u = T_cw.R * Vec3f(0, 0, 1);
  if (u.x() * u.x() + u.y() * u.y() < 1e-6f) return 0.0f;
  return std::atan2(u.x(), -u.y());
}

}  // namespace

const char* to_string(TrackingState s) {
  switch (s) {
    case TrackingState::kNotStarted: return "not_started";
    case TrackingState::kInitialising: return "initialising";
    case TrackingState::kTracking: return "tracking";
    case TrackingState::kWeak: return "weak";
    case TrackingState::kLost: return "lost";
  }
  return "?";
}

Slam::Slam(const SlamConfig& cfg, Mode mode) : cfg_(cfg), mode_(mode) {
  cfg_.max_tracks = clamp(cfg_.max_tracks, 16, kMaxTracks);
  cfg_.klt_levels = clamp(cfg_.klt_levels, 1, kMaxPyramidLevels);
  cfg_.max_keyframes = clamp(cfg_.max_keyframes, 4, kMaxKeyframes);
  focal_ = cfg_.camera.focal();
  cfg_.ba.focal_px = focal_;
  cfg_.ba.sigma_px = cfg_.sigma_px;
  cfg_.ba.huber_px = cfg_.huber_px;
  cfg_.ba.outlier_px = cfg_.outlier_px;
  fast_threshold_ = clamp(cfg_.fast_threshold, kFastMinThreshold, kFastMaxThreshold);
  if (mode_ == Mode::kThreaded) thread_ = std::thread(&Slam::worker, this);
}

Slam::~Slam() {
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lk(job_mutex_);
      stop_ = true;
    }
    job_cv_.notify_all();
    thread_.join();
  }
}

std::size_t Slam::memory_bytes() { return sizeof(Slam); }

void Slam::map_size(int* keyframes, int* points) {
  std::lock_guard<std::mutex> lk(map_.mutex());
  *keyframes = map_.keyframe_count();
  *points = map_.point_count();
}

void Slam::wait_for_mapping() {
  if (mode_ != Mode::kThreaded) return;
  std::unique_lock<std::mutex> lk(job_mutex_);
  job_cv_.wait(lk, [this] { return !job_pending_ && !job_busy_; });
}

void Slam::reset() {
  wait_for_mapping();
  n_tracks_ = 0;
  in_map_init_ = false;
  state_ = TrackingState::kNotStarted;
  have_velocity_ = false;
  ++epoch_;
  job_.kind = Job::kReset;
  job_.epoch = epoch_;
  submit(Job::kReset);
}

SE3f Slam::level_pose() const {
  SE3f T;
  T.R = cfg_.R_body_cam.transpose();
  T.t = Vec3f::Zero();
  return T;
}

SE3f Slam::camera_pose_from_nav(const NavSample& nav) const {
  const Mat3f R_wb = nav.q_world_body.toRotationMatrix();
  const Mat3f R_wc = R_wb * cfg_.R_body_cam;
  const Vec3f c = nav.p_world + R_wb * cfg_.p_body_cam;
  SE3f T;
  T.R = R_wc.transpose();
  T.t = -(T.R * c);
  return T;
}

// ---------------------------------------------------------------------------------------------
// Frames

SlamFrameResult Slam::process_uyvy(const std::uint8_t* uyvy, int stride_bytes, int width, int height, TimeUs t_image,
                                   const NavSample* nav) {
  SlamFrameResult out;
  out.t_us = t_image;
  out.state = state_;
  const int w = cfg_.camera.width, h = cfg_.camera.height;
  MutableImageView l0 = cur_->begin(w, h);
  bool ok = l0.data != nullptr;
  if (ok && width == 2 * w && height == 2 * h) {
    ok = uyvy_to_gray_half(uyvy, stride_bytes, width, height, l0);
  } else if (ok && width == w && height == h) {
    ok = uyvy_to_gray(uyvy, stride_bytes, width, height, l0);
  } else {
    ok = false;
  }
  if (!ok || cur_->build(cfg_.klt_levels) == 0) return out;
  return run(t_image, nav);
}

SlamFrameResult Slam::process_gray(ImageView gray, TimeUs t_image, const NavSample* nav) {
  SlamFrameResult out;
  out.t_us = t_image;
  out.state = state_;
  if (!gray.valid() || gray.width != cfg_.camera.width || gray.height != cfg_.camera.height) return out;
  if (cur_->assign(gray, cfg_.klt_levels) == 0) return out;
  return run(t_image, nav);
}

SlamFrameResult Slam::run(TimeUs t, const NavSample* nav_in) {
  const NavSample* nav = (nav_in && nav_in->valid) ? nav_in : nullptr;
  ++stats_.frames;
  kf_out_.valid = false;
  smooth_valid_ = false;
  apply_results();
  SlamFrameResult out;
  out.t_us = t;

  if (state_ == TrackingState::kNotStarted || (have_prev_frame_ && t <= t_prev_)) {
    start_initialisation(t, nav, ImageView{});
  } else {
    SE3f T_pred;
    Mat3f R_c1c0;
    bool prior = false;
    predict(t, nav, &T_pred, &R_c1c0, &prior);
    klt_all(R_c1c0, T_pred);
    if (state_ == TrackingState::kInitialising) {
      R_ref_cur_ = R_c1c0 * R_ref_cur_;
      bool back_in_map = false;
      if (in_map_init_ && !nav) in_map_init_ = false;  // no prior to carry the pose: a new map
      if (in_map_init_) {
        // The prior carries the pose through the loss; the old map may come back into view.
        T_cw_ = T_pred;
        ++lost_frames_;
        if (cfg_.reinit_reloc_every_frames <= 1 || lost_frames_ % cfg_.reinit_reloc_every_frames == 0)
          back_in_map = try_relocalise(t, true, out);
      }
      if (!back_in_map) try_initialise(t, nav, out);
    } else if (state_ == TrackingState::kLost) {
      T_cw_ = T_pred;
      relocalise(t, nav, out);
    } else {
      track_frame(t, nav, T_pred, out);
    }
  }

  out.state = state_;
  out.pose_valid = state_ == TrackingState::kTracking || state_ == TrackingState::kWeak;
  out.T_map_cam = T_cw_.inverse();
  out.covariance = cov_;
  out.tracks = n_tracks_;
  int mt = 0;
  for (int i = 0; i < n_tracks_; ++i) mt += tracks_[i].has_point ? 1 : 0;
  out.map_tracks = mt;
  out.quality = out.pose_valid ? std::min(1.0f, static_cast<float>(out.inliers) / static_cast<float>(cfg_.good_inliers))
                               : 0.0f;
  out.map_epoch = epoch_;
  if (state_ == TrackingState::kLost) ++stats_.lost_frames;
  if (state_ == TrackingState::kWeak) ++stats_.weak_frames;

  have_prev_frame_ = true;
  T_cw_prev_ = T_cw_;
  t_prev_ = t;
  nav_prev_valid_ = nav != nullptr;
  if (nav) nav_prev_ = *nav;
  ++frames_since_kf_;
  std::swap(cur_, prev_);
  return out;
}

void Slam::predict(TimeUs t, const NavSample* nav, SE3f* T_pred, Mat3f* R_c1c0, bool* have_prior) {
  (void)t;
  *have_prior = false;
  if (nav && nav_prev_valid_) {
    const Mat3f R_wb0 = nav_prev_.q_world_body.toRotationMatrix();
    const Mat3f R_wb1 = nav->q_world_body.toRotationMatrix();
    const Mat3f R_wc0 = R_wb0 * cfg_.R_body_cam;
    const Mat3f R_wc1 = R_wb1 * cfg_.R_body_cam;
    *R_c1c0 = R_wc1.transpose() * R_wc0;
    // The camera centre's motion, lever arm included (a yaw moves the camera 0.2 m ahead of the
    // body on a circle), in map units.
    const Vec3f dc = (nav->p_world + R_wb1 * cfg_.p_body_cam) - (nav_prev_.p_world + R_wb0 * cfg_.p_body_cam);
    const Vec3f c0 = -(T_cw_.R.transpose() * T_cw_.t);
    const Vec3f c1 = c0 + dc * units_per_metre_;
    T_pred->R = *R_c1c0 * T_cw_.R;
    T_pred->t = -(T_pred->R * c1);
    *have_prior = true;
  } else if (have_velocity_) {
    *R_c1c0 = T_delta_.R;
    *T_pred = T_delta_ * T_cw_;
  } else {
    *R_c1c0 = Mat3f::Identity();
    *T_pred = T_cw_;
  }
}

void Slam::klt_all(const Mat3f& R_c1c0, const SE3f& T_pred) {
  const CameraIntrinsics& cam = cfg_.camera;
  const float slack = 32.0f;
  for (int i = 0; i < n_tracks_; ++i) {
    Track& tr = tracks_[i];
    klt_prev_[i] = tr.px;
    Vec2f g = tr.px;
    bool have = false;
    if (tr.has_point) {
      Vec2f px;
      if (cam.project(T_pred * tr.p_w, &px)) {
        g = px;
        have = true;
      }
    } else if (tr.anchor_kf != kNoId) {
      const Vec3f c_a = -(tr.anchor_T_cw.R.transpose() * tr.anchor_T_cw.t);
      const Vec3f X = c_a + tr.anchor_T_cw.R.transpose() * (ray(tr.anchor_xn) * tr.anchor_depth);
      Vec2f px;
      if (cam.project(T_pred * X, &px)) {
        g = px;
        have = true;
      }
    }
    if (!have) {
      const Vec3f r = R_c1c0 * ray(tr.xn);
      if (r.z() > 0.05f) g = cam.to_pixel(Vec2f(r.x() / r.z(), r.y() / r.z()));
    }
    if (!g.allFinite() || g.x() < -slack || g.y() < -slack || g.x() > cam.width + slack || g.y() > cam.height + slack)
      g = tr.px;
    klt_next_[i] = g;
  }
  KltParams kp;
  kp.levels = std::min(cfg_.klt_levels, std::min(prev_->levels(), cur_->levels()));
  klt_track(*prev_, *cur_, klt_prev_, klt_next_, klt_status_, n_tracks_, kp);
  int k = 0;
  for (int i = 0; i < n_tracks_; ++i) {
    if (klt_status_[i] != KltStatus::kTracked) continue;
    Vec2f xn;
    if (!cam.unproject(klt_next_[i], &xn)) continue;
    Track& tr = tracks_[i];
    tr.px = klt_next_[i];
    tr.xn = xn;
    tr.inlier = false;
    if (k != i) tracks_[k] = tr;
    ++k;
  }
  n_tracks_ = k;
}

void Slam::compact_tracks() {
  int k = 0;
  for (int i = 0; i < n_tracks_; ++i) {
    if (tracks_[i].uid == 0) continue;
    if (k != i) tracks_[k] = tracks_[i];
    ++k;
  }
  n_tracks_ = k;
}

// ---------------------------------------------------------------------------------------------
// Detection

void Slam::adapt_threshold(int nms_count) {
  if (nms_count > cfg_.fast_target * 3 / 2) fast_threshold_ += 2;
  else if (nms_count < cfg_.fast_target * 3 / 5) fast_threshold_ -= 2;
  fast_threshold_ = clamp(fast_threshold_, 6, 80);
}

int Slam::detect_new(bool quota_from_tracks) {
  const ImageView img = cur_->level(0);
  FastParams fp;
  fp.threshold = fast_threshold_;
  fp.cell_width = fp.cell_height = cfg_.cell_size;
  fp.max_per_cell = clamp(cfg_.per_cell, 1, FastDetector::kMaxPerCell);
  fp.margin = std::max(cfg_.margin, kBriefRadius + 1);
  int cx = 0, cy = 0;
  FastDetector::grid_size(img.width, img.height, fp.cell_width, fp.cell_height, &cx, &cy);
  static_assert(FastDetector::kMaxCells <= 4096, "quota buffer");
  std::uint8_t quota[FastDetector::kMaxCells];
  const int cells = cx * cy;
  n_corners_ = 0;
  if (cells <= 0 || cells > FastDetector::kMaxCells) return 0;
  for (int i = 0; i < cells; ++i) quota[i] = static_cast<std::uint8_t>(fp.max_per_cell);
  if (quota_from_tracks) {
    for (int i = 0; i < n_tracks_; ++i) {
      const int gx = clamp(static_cast<int>(tracks_[i].px.x()) / fp.cell_width, 0, cx - 1);
      const int gy = clamp(static_cast<int>(tracks_[i].px.y()) / fp.cell_height, 0, cy - 1);
      std::uint8_t& q = quota[gy * cx + gx];
      if (q > 0) --q;
    }
  }
  if (fast_.detect(img, fp, kBestImpl, quota) != FastStatus::kOk) return 0;
  adapt_threshold(fast_.nms_count());
  const int n = std::min(fast_.count(), 2048);
  std::memcpy(corners_, fast_.corners(), sizeof(Corner) * static_cast<std::size_t>(n));
  n_corners_ = n;
  return n;
}

void Slam::describe_corners(int n) {
  const ImageView l0 = cur_->level(0);
  if (!smooth_valid_) {
    smooth_.resize(l0.width, l0.height);
    gaussian5(l0, smooth_.mut());
    smooth_valid_ = true;
  }
  brief_.describe_all(smooth_.view(), corners_, n, up_angle(T_cw_), corner_desc_, corner_ok_);
}

// The corners come in cell order (fast.hpp): cell_first_[c] .. cell_first_[c + 1] are cell c's.
void Slam::index_corners() {
  const ImageView img = cur_->level(0);
  int gx = 0, gy = 0;
  FastDetector::grid_size(img.width, img.height, cfg_.cell_size, cfg_.cell_size, &gx, &gy);
  const int cells = gx * gy;
  for (int i = 0; i <= cells; ++i) cell_first_[i] = static_cast<std::int16_t>(n_corners_);
  for (int i = n_corners_ - 1; i >= 0; --i) {
    const int cell = (corners_[i].y / cfg_.cell_size) * gx + corners_[i].x / cfg_.cell_size;
    if (cell >= 0 && cell < cells) cell_first_[cell] = static_cast<std::int16_t>(i);
    corner_used_[i] = false;
  }
  for (int c = cells - 1; c >= 0; --c)
    if (cell_first_[c] > cell_first_[c + 1]) cell_first_[c] = cell_first_[c + 1];
}

// ---------------------------------------------------------------------------------------------
// Initialisation

void Slam::start_initialisation(TimeUs t, const NavSample* nav, const ImageView&) {
  ++stats_.reference_resets;
  n_tracks_ = 0;
  state_ = TrackingState::kInitialising;
  have_velocity_ = false;
  t_ref_ = t;
  nav_ref_valid_ = nav != nullptr;
  if (nav) nav_ref_ = *nav;
  // In the kept map the reference is where the prior has carried the camera (map frame and
  // units); a new map is anchored at the EKF pose, or level at the origin without navigation.
  if (!in_map_init_) T_ref_world_cw_ = nav ? camera_pose_from_nav(*nav) : level_pose();
  else T_ref_world_cw_ = T_cw_;
  T_cw_ = T_ref_world_cw_;
  R_ref_cur_ = Mat3f::Identity();
  const int n = detect_new(false);
  describe_corners(n);
  const CameraIntrinsics& cam = cfg_.camera;
  for (int i = 0; i < n && n_tracks_ < cfg_.max_tracks; ++i) {
    if (!corner_ok_[i]) continue;
    Vec2f xn;
    const Vec2f px(corners_[i].x, corners_[i].y);
    if (!cam.unproject(px, &xn)) continue;
    Track& tr = tracks_[n_tracks_++];
    tr = Track{};
    tr.uid = next_uid_++;
    tr.px = px;
    tr.xn = xn;
    tr.anchor_xn = xn;  // reference-frame observation
    tr.desc = corner_desc_[i];
    tr.score = corners_[i].score;
  }
}

bool Slam::try_initialise(TimeUs t, const NavSample* nav, SlamFrameResult& out) {
  // The mapper may still be busy clearing an old map (threaded mode): take its answer before
  // the tracks are rewritten below (rare: once per map).
  if (mode_ == Mode::kThreaded) {
    std::lock_guard<std::mutex> lk(job_mutex_);
    if (job_pending_ || job_busy_) return false;
  }
  const int min_tracks = in_map_init_ ? cfg_.reinit_min_tracks : cfg_.init_min_tracks;
  const int min_points = in_map_init_ ? cfg_.reinit_min_points : cfg_.init_min_points;
  if (n_tracks_ < min_tracks || to_seconds(t - t_ref_) > cfg_.init_max_age_s) {
    start_initialisation(t, nav, ImageView{});
    return false;
  }
  const bool have_rot = nav && nav_ref_valid_;
  Mat3d R21 = Mat3d::Identity();
  if (have_rot) {
    const Mat3f R_wc0 = nav_ref_.q_world_body.toRotationMatrix() * cfg_.R_body_cam;
    const Mat3f R_wc1 = nav->q_world_body.toRotationMatrix() * cfg_.R_body_cam;
    R21 = (R_wc1.transpose() * R_wc0).cast<double>();
  }
  // Rotation-compensated parallax of each track since the reference.
  float* ang = scratch_;
  Vec2f* x1 = x1_;
  Vec2f* x2 = x2_;
  for (int i = 0; i < n_tracks_; ++i) {
    const Vec3f a = (R21.cast<float>() * ray(tracks_[i].anchor_xn)).normalized();
    const Vec3f b = ray(tracks_[i].xn).normalized();
    ang[i] = std::acos(clamp(a.dot(b), -1.0f, 1.0f));
    x1[i] = tracks_[i].anchor_xn;
    x2[i] = tracks_[i].xn;
  }
  const float med = median_inplace(ang, n_tracks_);
  if (med < cfg_.init_parallax_rad) return false;
  // The metric baseline, when the EKF knows it.
  float baseline = 1.0f;
  if (have_rot) {
    const Vec3f c0 = nav_ref_.p_world + nav_ref_.q_world_body.toRotationMatrix() * cfg_.p_body_cam;
    const Vec3f c1 = nav->p_world + nav->q_world_body.toRotationMatrix() * cfg_.p_body_cam;
    baseline = (c1 - c0).norm();
    if (baseline < cfg_.init_min_baseline_m) return false;
  }
  ++stats_.init_attempts;

  RansacParams rp;
  const double th_px = 1.5 * cfg_.sigma_px;
  rp.threshold = (th_px / focal_) * (th_px / focal_);
  rp.max_iterations = 200;
  std::uint8_t* inl = inl_;
  std::uint8_t* inl_h = inl_h_;
  std::uint8_t* good = good_;
  Vec3f* X = X_;
  Mat3d Rs[8];
  Vec3d ts[8];
  int candidates = 0;
  const int n = n_tracks_;
  if (have_rot) {
    const RansacResult rt = ransac_translation(x1, x2, n, R21, rp, rng_, inl);
    if (rt.inliers < min_points) return false;
    Rs[0] = R21;
    ts[0] = rt.t;
    Rs[1] = R21;
    ts[1] = -rt.t;
    candidates = 2;
  } else {
    const RansacResult re = ransac_essential(x1, x2, n, rp, rng_, inl);
    const RansacResult rh = ransac_homography(x1, x2, n, rp, rng_, inl_h);
    const double se = std::max(re.score, 0.0), sh = std::max(rh.score, 0.0);
    const double ratio = (se + sh) > 0 ? sh / (se + sh) : 1.0;
    if (ratio > 0.45) {
      Vec3d nrm[8];
      candidates = decompose_homography(rh.M, Rs, ts, nrm);
      std::memcpy(inl, inl_h, static_cast<std::size_t>(n));
    } else {
      decompose_essential(re.M, Rs, ts);
      candidates = 4;
    }
    if (candidates == 0) return false;
  }
  int n_good = 0;
  const double tri_th = (2.0 * cfg_.outlier_px / focal_) * (2.0 * cfg_.outlier_px / focal_);
  const int sel = select_pose(x1, x2, n, inl, Rs, ts, candidates, tri_th, cfg_.min_parallax_rad, X, good, &n_good);
  if (sel < 0 || n_good < min_points) return false;

  // Metric (or unit) scale, and the world placement of the reference camera. A new map is in
  // metres (as far as the EKF's baseline is right), whatever the scale of an earlier one; a
  // cluster in the kept map takes the map's units, so that the fusion's scale stays valid.
  if (!in_map_init_) units_per_metre_ = 1.0f;
  const float s = baseline * units_per_metre_;
  SE3f T10;
  T10.R = Rs[sel].cast<float>();
  T10.t = ts[sel].cast<float>() * s;
  const SE3f T0 = T_ref_world_cw_;
  const SE3f T1 = T10 * T0;
  const SE3f T0_inv = T0.inverse();
  const Vec3f c0 = T0_inv.t;
  const Vec3f c1 = T1.inverse().t;

  // Job: both keyframes and the points with enough parallax.
  job_.kind = Job::kInit;
  job_.keep_map = in_map_init_;
  job_.epoch = in_map_init_ ? epoch_ : ++epoch_;
  if (in_map_init_) ++stats_.reinits_in_map;
  in_map_init_ = false;
  job_.kf0_id = next_kf_id_++;
  job_.kf_id = next_kf_id_++;
  job_.t0_us = t_ref_;
  job_.T0_cw = T0;
  job_.t_us = t;
  job_.T_cw = T1;
  job_.n_init = 0;
  job_.n_obs = 0;
  job_.n_cand = 0;
  float depths[kMaxTracks];
  int nd = 0;
  const double half_par = 0.5 * cfg_.min_parallax_rad;
  for (int i = 0; i < n; ++i) {
    Track& tr = tracks_[i];
    if (!good[i]) {
      tr.uid = 0;
      continue;
    }
    const Vec3f Xw = T0_inv * (X[i] * s);
    if (parallax_angle(c0.cast<double>(), c1.cast<double>(), Xw.cast<double>()) < half_par) {
      tr.uid = 0;
      continue;
    }
    JobInitPoint& ip = job_.init[job_.n_init++];
    ip.uid = tr.uid;
    ip.p_w = Xw;
    ip.xn0 = tr.anchor_xn;
    ip.xn1 = tr.xn;
    ip.desc = tr.desc;
    tr.has_point = true;
    tr.p_w = Xw;
    tr.slot = -1;
    tr.pid = kNoId;
    tr.anchor_kf = kNoId;
    depths[nd++] = (T1 * Xw).z();
  }
  compact_tracks();
  median_depth_ = nd > 0 ? median_inplace(depths, nd) : 1.0f;
  submit(Job::kInit);

  T_cw_ = T1;
  cov_ = Eigen::Matrix<float, 6, 6>::Identity() * 1e-4f;
  state_ = TrackingState::kTracking;
  have_velocity_ = false;
  last_kf_id_ = job_.kf_id;
  last_kf_T_cw_ = T1;
  last_kf_t_ = t;
  last_kf_inliers_ = n_tracks_;
  frames_since_kf_ = 0;
  lost_frames_ = 0;
  ++stats_.initialisations;
  ++stats_.keyframes;
  out.initialised_now = true;
  out.keyframe = true;
  out.keyframe_id = last_kf_id_;
  out.inliers = n_tracks_;
  // New candidates on this frame, anchored at the second keyframe.
  const int nc = detect_new(true);
  describe_corners(nc);
  const CameraIntrinsics& cam = cfg_.camera;
  for (int i = 0; i < nc && n_tracks_ < cfg_.max_tracks; ++i) {
    if (!corner_ok_[i]) continue;
    Vec2f xn;
    const Vec2f px(corners_[i].x, corners_[i].y);
    if (!cam.unproject(px, &xn)) continue;
    Track& tr = tracks_[n_tracks_++];
    tr = Track{};
    tr.uid = next_uid_++;
    tr.px = px;
    tr.xn = xn;
    tr.anchor_kf = last_kf_id_;
    tr.anchor_xn = xn;
    tr.anchor_T_cw = T1;
    tr.anchor_depth = median_depth_;
    tr.desc = corner_desc_[i];
    tr.score = corners_[i].score;
  }
  fill_keyframe_out(t);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Tracking

void Slam::track_frame(TimeUs t, const NavSample* nav, const SE3f& T_pred, SlamFrameResult& out) {
  const bool prior_available = nav && nav_prev_valid_;
  // Refresh the tracks' point positions from the map (the mapper may have refined them).
  {
    std::lock_guard<std::mutex> lk(map_.mutex());
    for (int i = 0; i < n_tracks_; ++i) {
      Track& tr = tracks_[i];
      if (!tr.has_point || tr.slot < 0) continue;
      if (map_.point_valid(tr.slot, tr.pid)) {
        tr.p_w = map_.point(tr.slot).p;
      } else {
        tr.uid = 0;  // the point was culled: the track goes
      }
    }
  }
  compact_tracks();
  int n = 0;
  for (int i = 0; i < n_tracks_; ++i) {
    if (!tracks_[i].has_point) continue;
    pose_obs_[n].p_w = tracks_[i].p_w;
    pose_obs_[n].xn = tracks_[i].xn;
    pose_track_[n] = i;
    ++n;
  }
  PoseOptParams pp;
  pp.focal_px = focal_;
  pp.sigma_px = cfg_.sigma_px;
  pp.huber_px = cfg_.huber_px;
  pp.outlier_px = cfg_.outlier_px;
  PosePrior prior;
  const float dt = static_cast<float>(to_seconds(t - t_prev_));
  if (prior_available) {
    prior.active = true;
    prior.T_cw = T_pred;
    const float sr = cfg_.prior_rot_sigma_rad * std::max(1.0f, dt / 0.033f);
    const float sp = cfg_.prior_pos_sigma_m * units_per_metre_ * std::max(1.0f, dt / 0.033f);
    prior.information.setZero();
    prior.information.diagonal() << 1 / (sp * sp), 1 / (sp * sp), 1 / (sp * sp), 1 / (sr * sr), 1 / (sr * sr),
        1 / (sr * sr);
  }
  PoseResult res = optimize_pose(pose_obs_, n, T_pred, pp, prior.active ? &prior : nullptr, pose_inlier_);
  if (res.ok && prior_available && res.inliers < cfg_.good_inliers) {
    // Few points: lean on the EKF for the translation as well.
    const float sp = cfg_.prior_weak_pos_sigma_m * units_per_metre_;
    prior.information.topLeftCorner<3, 3>() = Mat3f::Identity() / (sp * sp);
    res = optimize_pose(pose_obs_, n, T_pred, pp, &prior, pose_inlier_);
  }
  const int inl = res.ok ? res.inliers : 0;
  out.inliers = inl;
  out.rms_px = res.rms_px;
  TrackingState next = TrackingState::kLost;
  if (res.ok && inl >= cfg_.good_inliers) {
    next = TrackingState::kTracking;
  } else if (res.ok && (inl >= cfg_.weak_inliers || (prior_available && inl >= cfg_.weak_inliers_prior))) {
    next = TrackingState::kWeak;
  }
  if (next == TrackingState::kLost) {
    state_ = TrackingState::kLost;
    lost_since_ = t;
    lost_frames_ = 0;
    T_cw_ = T_pred;
    n_tracks_ = 0;
    have_velocity_ = false;
    return;
  }
  state_ = next;
  T_cw_ = res.T_cw;
  cov_ = camera_pose_covariance(res.T_cw, res.covariance);
  T_delta_ = T_cw_ * T_cw_prev_.inverse();
  have_velocity_ = true;
  // Drop outlier map tracks; check candidates against their anchor's epipolar line.
  for (int k = 0; k < n; ++k) {
    Track& tr = tracks_[pose_track_[k]];
    tr.inlier = pose_inlier_[k] != 0;
    if (!tr.inlier) tr.uid = 0;
  }
  const double epi_th = (2.0 * cfg_.outlier_px / focal_) * (2.0 * cfg_.outlier_px / focal_);
  float depths[kMaxTracks];
  int nd = 0;
  for (int i = 0; i < n_tracks_; ++i) {
    Track& tr = tracks_[i];
    if (tr.uid == 0) continue;
    if (tr.has_point) {
      const float z = (T_cw_ * tr.p_w).z();
      if (z > 0) depths[nd++] = z;
      continue;
    }
    if (tr.anchor_kf == kNoId) continue;
    const Mat3f Rr = T_cw_.R * tr.anchor_T_cw.R.transpose();
    const Vec3f tt = T_cw_.t - Rr * tr.anchor_T_cw.t;
    if (tt.norm() < 1e-6f * median_depth_) continue;
    const Mat3d E = (skew<float>(tt.normalized()) * Rr).cast<double>();
    if (sampson_error(E, tr.anchor_xn.cast<double>(), tr.xn.cast<double>()) > epi_th) tr.uid = 0;
  }
  compact_tracks();
  if (nd > 0) median_depth_ = median_inplace(depths, nd);

  // Keyframe?
  bool mapper_free = true;
  if (mode_ == Mode::kThreaded) {
    std::lock_guard<std::mutex> lk(job_mutex_);
    mapper_free = !job_pending_ && !job_busy_;
  }
  if (frames_since_kf_ + 1 < cfg_.kf_min_frames) return;
  int n_map_inl = 0;
  for (int i = 0; i < n_tracks_; ++i) n_map_inl += (tracks_[i].has_point && tracks_[i].inlier) ? 1 : 0;
  const float rot = rotation_angle<float>(T_cw_.R * last_kf_T_cw_.R.transpose());
  const Vec3f c = -(T_cw_.R.transpose() * T_cw_.t);
  const Vec3f c_kf = -(last_kf_T_cw_.R.transpose() * last_kf_T_cw_.t);
  const float trans = (c - c_kf).norm() / std::max(median_depth_, 1e-6f);
  const bool need = n_map_inl < cfg_.kf_tracked_ratio * static_cast<float>(last_kf_inliers_) ||
                    n_map_inl < cfg_.kf_min_inliers || rot > cfg_.kf_max_rotation_rad ||
                    trans > cfg_.kf_translation_ratio ||
                    (to_seconds(t - last_kf_t_) > cfg_.kf_max_interval_s && trans > 0.2f * cfg_.kf_translation_ratio);
  if (!need) return;
  if (!mapper_free) {
    ++stats_.jobs_skipped_busy;
    return;
  }
  make_keyframe(t, out);
}

void Slam::make_keyframe(TimeUs t, SlamFrameResult& out) {
  // A previous job's answer may have arrived since the start of the frame: take it before its
  // buffer is reused.
  apply_results();
  const std::uint32_t kf_id = next_kf_id_++;
  const CameraIntrinsics& cam = cfg_.camera;
  const int nc = detect_new(true);
  describe_corners(nc);
  index_corners();
  const ImageView img = cur_->level(0);
  int gx = 0, gy = 0;
  FastDetector::grid_size(img.width, img.height, cfg_.cell_size, cfg_.cell_size, &gx, &gy);
  const std::int16_t* cell_first = cell_first_;
  bool* used = corner_used_;

  // Re-find local map points that are not tracked: project, search nearby corners by BRIEF.
  {
    std::uint8_t* tracked_mark = tracked_mark_;
    std::memset(tracked_mark_, 0, sizeof tracked_mark_);
    for (int i = 0; i < n_tracks_; ++i)
      if (tracks_[i].slot >= 0) tracked_mark[tracks_[i].slot] = 1;
    std::lock_guard<std::mutex> lk(map_.mutex());
    const float r2 = 12.0f * 12.0f;
    for (int s = 0; s < kMaxPoints && n_tracks_ < cfg_.max_tracks; ++s) {
      const MapPoint& m = map_.point(s);
      if (!m.alive || tracked_mark[s]) continue;
      const Vec3f pc = T_cw_ * m.p;
      if (!(pc.z() > 0.05f * median_depth_) || pc.z() > cfg_.max_point_depth_ratio * median_depth_) continue;
      Vec2f px;
      if (!cam.project(pc, &px)) continue;
      if (px.x() < cfg_.margin || px.y() < cfg_.margin || px.x() >= cam.width - cfg_.margin ||
          px.y() >= cam.height - cfg_.margin)
        continue;
      const int cx = static_cast<int>(px.x()) / cfg_.cell_size, cy = static_cast<int>(px.y()) / cfg_.cell_size;
      int best = -1, bd = 257, second = 257;
      for (int yy = std::max(0, cy - 1); yy <= std::min(gy - 1, cy + 1); ++yy) {
        for (int xx = std::max(0, cx - 1); xx <= std::min(gx - 1, cx + 1); ++xx) {
          const int cell = yy * gx + xx;
          for (int i = cell_first[cell]; i < cell_first[cell + 1]; ++i) {
            if (used[i] || !corner_ok_[i]) continue;
            const float dx = corners_[i].x - px.x(), dy = corners_[i].y - px.y();
            if (dx * dx + dy * dy > r2) continue;
            const int d = hamming(m.desc, corner_desc_[i]);
            if (d < bd) {
              second = bd;
              bd = d;
              best = i;
            } else if (d < second) {
              second = d;
            }
          }
        }
      }
      if (best < 0 || bd > 50 || (second < 257 && bd > 0.8f * second)) continue;
      Vec2f xn;
      const Vec2f cpx(corners_[best].x, corners_[best].y);
      if (!cam.unproject(cpx, &xn)) continue;
      used[best] = true;
      Track& tr = tracks_[n_tracks_++];
      tr = Track{};
      tr.uid = next_uid_++;
      tr.px = cpx;
      tr.xn = xn;
      tr.has_point = true;
      tr.p_w = m.p;
      tr.slot = s;
      tr.pid = m.id;
      tr.inlier = true;
      tr.desc = m.desc;
      tr.score = corners_[best].score;
    }
  }

  // The job: observations of the map tracks, candidates with enough parallax.
  job_.kind = Job::kInsert;
  job_.epoch = epoch_;
  job_.kf_id = kf_id;
  job_.t_us = t;
  job_.T_cw = T_cw_;
  job_.n_obs = 0;
  job_.n_cand = 0;
  job_.n_init = 0;
  const Mat3f R_wc = T_cw_.R.transpose();
  for (int i = 0; i < n_tracks_; ++i) {
    Track& tr = tracks_[i];
    if (tr.has_point) {
      if (tr.slot >= 0 && tr.inlier && job_.n_obs < kMaxObsPerKeyframe) job_.obs[job_.n_obs++] = {tr.slot, tr.pid, tr.xn};
      continue;
    }
    if (tr.anchor_kf == kNoId || tr.submitted) continue;
    const Vec3f a = (tr.anchor_T_cw.R.transpose() * ray(tr.anchor_xn)).normalized();
    const Vec3f b = (R_wc * ray(tr.xn)).normalized();
    const float par = std::acos(clamp(a.dot(b), -1.0f, 1.0f));
    if (par < cfg_.min_parallax_rad) continue;
    JobCandidate& c = job_.cand[job_.n_cand++];
    c.uid = tr.uid;
    c.anchor_kf = tr.anchor_kf;
    c.anchor_xn = tr.anchor_xn;
    c.xn = tr.xn;
    c.desc = tr.desc;
    tr.submitted = true;
  }
  // New candidates from the corners nobody took.
  for (int i = 0; i < nc && n_tracks_ < cfg_.max_tracks; ++i) {
    if (used[i] || !corner_ok_[i]) continue;
    Vec2f xn;
    const Vec2f px(corners_[i].x, corners_[i].y);
    if (!cam.unproject(px, &xn)) continue;
    Track& tr = tracks_[n_tracks_++];
    tr = Track{};
    tr.uid = next_uid_++;
    tr.px = px;
    tr.xn = xn;
    tr.anchor_kf = kf_id;
    tr.anchor_xn = xn;
    tr.anchor_T_cw = T_cw_;
    tr.anchor_depth = median_depth_;
    tr.desc = corner_desc_[i];
    tr.score = corners_[i].score;
  }
  int n_map_inl = 0;
  for (int i = 0; i < n_tracks_; ++i) n_map_inl += (tracks_[i].has_point && tracks_[i].inlier) ? 1 : 0;
  last_kf_id_ = kf_id;
  last_kf_T_cw_ = T_cw_;
  last_kf_t_ = t;
  last_kf_inliers_ = n_map_inl;
  frames_since_kf_ = 0;
  ++stats_.keyframes;
  out.keyframe = true;
  out.keyframe_id = kf_id;
  fill_keyframe_out(t);
  submit(Job::kInsert);
}

void Slam::fill_keyframe_out(TimeUs t) {
  kf_out_.valid = true;
  kf_out_.id = last_kf_id_;
  kf_out_.t_us = t;
  kf_out_.image = cur_->level(0);
  kf_out_.T_map_cam = T_cw_.inverse();
  kf_out_.covariance = cov_;
  int k = 0;
  for (int i = 0; i < n_tracks_ && k < KeyframeOut::kMaxFeatures; ++i) {
    const Track& tr = tracks_[i];
    KeyframeFeature& f = kf_out_.features[k++];
    f.u = tr.px.x();
    f.v = tr.px.y();
    f.score = tr.score;
    if (tr.has_point) {
      f.id = tr.pid != kNoId ? tr.pid : (0x40000000u | tr.uid);
      f.depth = (T_cw_ * tr.p_w).z();
      // Depth noise of a triangulated point: depth x angular noise / parallax, with the parallax
      // of a typical keyframe baseline (the points' own angles are in the map).
      f.depth_sigma = f.depth * (cfg_.sigma_px / focal_) / std::max(cfg_.min_parallax_rad, 1e-3f);
    } else {
      f.id = 0x80000000u | tr.uid;
      f.depth = NAN;
      f.depth_sigma = NAN;
    }
  }
  kf_out_.n_features = k;
}

// ---------------------------------------------------------------------------------------------
// Relocalisation

bool Slam::relocalise(TimeUs t, const NavSample* nav, SlamFrameResult& out) {
  ++lost_frames_;
  if (nav && cfg_.reinit_in_map && to_seconds(t - lost_since_) > cfg_.reinit_in_map_after_lost_s) {
    in_map_init_ = true;
    start_initialisation(t, nav, ImageView{});
    return false;
  }
  if (to_seconds(t - lost_since_) > cfg_.reinit_after_lost_s) {
    ++stats_.map_resets;
    wait_for_mapping();
    ++epoch_;
    job_.kind = Job::kReset;
    job_.epoch = epoch_;
    submit(Job::kReset);
    start_initialisation(t, nav, ImageView{});
    return false;
  }
  if (cfg_.reloc_every_frames > 1 && lost_frames_ % cfg_.reloc_every_frames != 0) return false;
  return try_relocalise(t, nav != nullptr, out);
}

bool Slam::try_relocalise(TimeUs t, bool with_nav, SlamFrameResult& out) {
  const CameraIntrinsics& cam = cfg_.camera;
  const int min_inliers = with_nav ? cfg_.reloc_min_inliers_nav : cfg_.reloc_min_inliers;
  const int nc = detect_new(false);
  describe_corners(nc);
  if (nc < min_inliers) return false;
  // Candidate matches: for every corner the best map point whose prior projection is within the
  // search radius (guided), else among all points (global), by Hamming distance with a ratio test.
  RelocCandidate* cand = reloc_;
  int n_cand = 0;
  {
    int* best_pt = reloc_best_;
    int* best_d = reloc_d1_;
    int* second_d = reloc_d2_;
    for (int i = 0; i < nc; ++i) {
      best_pt[i] = -1;
      best_d[i] = 257;
      second_d[i] = 257;
    }
    std::lock_guard<std::mutex> lk(map_.mutex());
    const float r2 = cfg_.reloc_radius_px * cfg_.reloc_radius_px;
    for (int pass = 0; pass < 2 && n_cand < min_inliers; ++pass) {
      // pass 0: guided by the prior pose; pass 1: all points (every 5th lost frame: costly).
      if (pass == 1 && lost_frames_ % 5 != 1) break;
      int visited = 0;
      for (int s = 0; s < kMaxPoints; ++s) {
        const MapPoint& m = map_.point(s);
        if (!m.alive) continue;
        // The global pass looks at established points only, at most 1500 of them (its cost is
        // points x corners Hamming distances: ~15 M ARM instructions at this cap).
        if (pass == 1 && (m.n_obs < 3 || ++visited > 1500)) continue;
        Vec2f px = Vec2f::Zero();
        if (pass == 0) {
          const Vec3f pc = T_cw_ * m.p;
          if (!cam.project(pc, &px)) continue;
          if (px.x() < -cfg_.reloc_radius_px || px.y() < -cfg_.reloc_radius_px ||
              px.x() > cam.width + cfg_.reloc_radius_px || px.y() > cam.height + cfg_.reloc_radius_px)
            continue;
        }
        for (int i = 0; i < nc; ++i) {
          if (!corner_ok_[i]) continue;
          if (pass == 0) {
            const float dx = corners_[i].x - px.x(), dy = corners_[i].y - px.y();
            if (dx * dx + dy * dy > r2) continue;
          }
          const int d = hamming(m.desc, corner_desc_[i]);
          if (d < best_d[i]) {
            second_d[i] = best_d[i];
            best_d[i] = d;
            best_pt[i] = s;
          } else if (d < second_d[i]) {
            second_d[i] = d;
          }
        }
      }
      n_cand = 0;
      for (int i = 0; i < nc; ++i) {
        if (best_pt[i] < 0 || best_d[i] > cfg_.reloc_max_hamming) continue;
        if (second_d[i] < 257 && best_d[i] > cfg_.reloc_ratio * second_d[i]) continue;
        const MapPoint& m = map_.point(best_pt[i]);
        cand[n_cand++] = {i, best_pt[i], m.id, m.p};
      }
    }
  }
  if (n_cand < min_inliers) return false;
  // 2-point RANSAC with the gravity direction of the prior pose, then the pose optimiser.
  Vec2f* xn = reloc_xn_;
  for (int k = 0; k < n_cand; ++k) {
    if (!cam.unproject(Vec2f(corners_[cand[k].corner].x, corners_[cand[k].corner].y), &xn[k])) xn[k] = Vec2f(1e6f, 1e6f);
  }
  const Mat3d R_cl = T_cw_.R.cast<double>();
  const double th = (cfg_.outlier_px * 1.5 / focal_) * (cfg_.outlier_px * 1.5 / focal_);
  int best_inl = 0;
  SE3d best_T;
  for (int it = 0; it < cfg_.reloc_ransac_iterations; ++it) {
    const int a = rng_.below(n_cand), b = rng_.below(n_cand);
    if (a == b) continue;
    SE3d sol[2];
    const int ns = absolute_pose_2pt(R_cl, xn[a].cast<double>(), cand[a].p_w.cast<double>(), xn[b].cast<double>(),
                                     cand[b].p_w.cast<double>(), sol);
    for (int q = 0; q < ns; ++q) {
      int cnt = 0;
      for (int k = 0; k < n_cand; ++k) {
        const Vec3d pc = sol[q].R * cand[k].p_w.cast<double>() + sol[q].t;
        if (!(pc.z() > 0)) continue;
        const Vec2d e(xn[k].x() - pc.x() / pc.z(), xn[k].y() - pc.y() / pc.z());
        cnt += e.squaredNorm() < th ? 1 : 0;
      }
      if (cnt > best_inl) {
        best_inl = cnt;
        best_T = sol[q];
      }
    }
  }
  if (best_inl < min_inliers) return false;
  int n = 0;
  for (int k = 0; k < n_cand && n < kMaxTracks; ++k) {
    pose_obs_[n].p_w = cand[k].p_w;
    pose_obs_[n].xn = xn[k];
    pose_track_[n] = k;
    ++n;
  }
  PoseOptParams pp;
  pp.focal_px = focal_;
  pp.sigma_px = cfg_.sigma_px;
  pp.huber_px = cfg_.huber_px;
  pp.outlier_px = cfg_.outlier_px;
  const PoseResult res = optimize_pose(pose_obs_, n, best_T.cast<float>(), pp, nullptr, pose_inlier_);
  if (!res.ok || res.inliers < min_inliers) return false;
  // Relocalised: the inliers become map tracks.
  n_tracks_ = 0;
  for (int k = 0; k < n && n_tracks_ < cfg_.max_tracks; ++k) {
    if (!pose_inlier_[k]) continue;
    const RelocCandidate& c = cand[pose_track_[k]];
    Track& tr = tracks_[n_tracks_++];
    tr = Track{};
    tr.uid = next_uid_++;
    tr.px = Vec2f(corners_[c.corner].x, corners_[c.corner].y);
    tr.xn = xn[pose_track_[k]];
    tr.has_point = true;
    tr.p_w = c.p_w;
    tr.slot = c.slot;
    tr.pid = c.pid;
    tr.inlier = true;
    tr.score = corners_[c.corner].score;
  }
  T_cw_ = res.T_cw;
  cov_ = camera_pose_covariance(res.T_cw, res.covariance);
  state_ = res.inliers >= cfg_.good_inliers ? TrackingState::kTracking : TrackingState::kWeak;
  have_velocity_ = false;
  in_map_init_ = false;
  ++stats_.relocalisations;
  out.relocalised_now = true;
  out.inliers = res.inliers;
  out.rms_px = res.rms_px;
  last_kf_inliers_ = res.inliers;
  // Seed new candidates at once (a keyframe), unless the mapper is busy.
  bool mapper_free = true;
  if (mode_ == Mode::kThreaded) {
    std::lock_guard<std::mutex> lk(job_mutex_);
    mapper_free = !job_pending_ && !job_busy_;
  }
  if (mapper_free) make_keyframe(t, out);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Mapping

void Slam::submit(Job::Kind kind) {
  job_.kind = kind;
  if (mode_ == Mode::kSynchronous) {
    job_busy_ = true;
    mapping_step(job_);
    job_busy_ = false;
    apply_results();
    return;
  }
  {
    std::unique_lock<std::mutex> lk(job_mutex_);
    job_cv_.wait(lk, [this] { return !job_pending_ && !job_busy_; });
    job_pending_ = true;
  }
  job_cv_.notify_all();
}

void Slam::worker() {
  for (;;) {
    {
      std::unique_lock<std::mutex> lk(job_mutex_);
      job_cv_.wait(lk, [this] { return stop_ || job_pending_; });
      if (stop_) return;
      job_pending_ = false;
      job_busy_ = true;
    }
    mapping_step(job_);
    {
      std::lock_guard<std::mutex> lk(job_mutex_);
      job_busy_ = false;
    }
    job_cv_.notify_all();
  }
}

void Slam::apply_results() {
  std::unique_lock<std::mutex> lk(job_mutex_, std::defer_lock);
  if (mode_ == Mode::kThreaded) lk.lock();
  if (!result_.ready) return;
  result_.ready = false;
  if (result_.epoch != epoch_) return;
  // Tracks and results are both in increasing uid order: merge.
  int i = 0;
  for (int k = 0; k < result_.n; ++k) {
    const auto& c = result_.created[k];
    while (i < n_tracks_ && tracks_[i].uid < c.uid) ++i;
    if (i >= n_tracks_) break;
    if (tracks_[i].uid != c.uid) continue;
    Track& tr = tracks_[i];
    tr.has_point = true;
    tr.slot = c.slot;
    tr.pid = c.pid;
    tr.p_w = c.p_w;
    tr.anchor_kf = kNoId;
    tr.submitted = false;
  }
  i = 0;
  for (int k = 0; k < result_.n_rejected; ++k) {
    const std::uint32_t uid = result_.rejected[k];
    while (i < n_tracks_ && tracks_[i].uid < uid) ++i;
    if (i >= n_tracks_) break;
    if (tracks_[i].uid == uid) {
      tracks_[i].submitted = false;
      if (result_.rejected_drop[k]) tracks_[i].uid = 0;
    }
  }
  // Every job answers all the points it was given: a track still waiting for its point after
  // the answer had it removed (e.g. by the initial BA).
  for (int q = 0; q < n_tracks_; ++q)
    if (tracks_[q].has_point && tracks_[q].slot < 0) tracks_[q].uid = 0;
  compact_tracks();
  stats_.last_ba = result_.ba;
}

// The least useful old keyframes go until `n` new ones fit (see cull below). Map lock held.
void Slam::make_room_for_keyframes(int n) {
  while (map_.keyframe_count() > cfg_.max_keyframes - n) {
    int slots[kMaxKeyframes];
    const int nk = map_.keyframes_by_id(slots, kMaxKeyframes);
    const int protect = std::min(nk, cfg_.ba.window + 1);
    int victim = -1;
    float best_red = -1.0f;
    for (int q = 0; q < nk - protect; ++q) {
      const Keyframe& kf = map_.keyframe(slots[q]);
      if (kf.fixed || kf.n_obs == 0) {
        if (!kf.fixed && victim < 0) victim = slots[q];
        continue;
      }
      int red = 0;
      for (int j = 0; j < kf.n_obs; ++j) red += map_.point(kf.obs[j].point).n_obs >= 4 ? 1 : 0;
      const float frac = static_cast<float>(red) / static_cast<float>(kf.n_obs);
      if (frac > best_red) {
        best_red = frac;
        victim = slots[q];
      }
    }
    if (victim < 0 && nk > protect) victim = slots[nk - protect - 1];
    if (victim < 0) break;
    map_.remove_keyframe(victim, 2);
  }
}

void Slam::mapping_step(Job& job) {
  JobResult& res = result_;
  // res is ours until `ready` is set (the tracker only looks at it then).
  res.n = 0;
  res.n_rejected = 0;
  res.ba = BaStats{};
  res.epoch = job.epoch;
  res.kf_id = job.kf_id;
  const float f = focal_;
  const double th2 = (static_cast<double>(cfg_.outlier_px) / f) * (static_cast<double>(cfg_.outlier_px) / f);
  BaParams bp = cfg_.ba;

  if (job.kind == Job::kReset) {
    std::lock_guard<std::mutex> lk(map_.mutex());
    map_.clear();
  } else if (job.kind == Job::kInit) {
    {
      std::lock_guard<std::mutex> lk(map_.mutex());
      if (!job.keep_map) map_.clear();
      make_room_for_keyframes(2);
      const int k0 = map_.add_keyframe(job.kf0_id);
      const int k1 = k0 >= 0 ? map_.add_keyframe(job.kf_id) : -1;
      if (k1 < 0 && k0 >= 0) map_.remove_keyframe(k0, 2);
      // No room (only a map smaller than the BA window can refuse): nothing is created, the
      // tracker's points stay pending and it loses track again.
      if (k1 >= 0) {
        map_.keyframe(k0).T_cw = job.T0_cw;
        map_.keyframe(k0).t_us = job.t0_us;
        map_.keyframe(k0).fixed = true;
        map_.keyframe(k1).T_cw = job.T_cw;
        map_.keyframe(k1).t_us = job.t_us;
        const Vec3d c0 = job.T0_cw.inverse().t.cast<double>(), c1 = job.T_cw.inverse().t.cast<double>();
        for (int i = 0; i < job.n_init; ++i) {
          const JobInitPoint& ip = job.init[i];
          const int s = map_.add_point(ip.p_w, ip.desc, job.kf0_id);
          if (s < 0) break;
          map_.add_observation(k0, s, ip.xn0);
          map_.add_observation(k1, s, ip.xn1);
          map_.point(s).parallax_rad = static_cast<float>(parallax_angle(c0, c1, ip.p_w.cast<double>()));
          res.created[res.n++] = {ip.uid, s, map_.point(s).id, ip.p_w};
        }
      }
    }
    bp.iterations = std::max(bp.iterations, 10);
    res.ba = ba_.run(map_, bp, mode_ == Mode::kThreaded);
  } else if (job.kind == Job::kInsert) {
    int k = -1;
    {
      std::lock_guard<std::mutex> lk(map_.mutex());
      make_room_for_keyframes(1);
      k = map_.add_keyframe(job.kf_id);
      if (k >= 0) {
        map_.keyframe(k).T_cw = job.T_cw;
        map_.keyframe(k).t_us = job.t_us;
        for (int i = 0; i < job.n_obs; ++i) {
          const JobObs& o = job.obs[i];
          if (map_.point_valid(o.slot, o.pid)) map_.add_observation(k, o.slot, o.xn);
        }
      }
    }
    if (k >= 0) {
      // Triangulate the candidates against their anchor keyframes (poses as refined by BA).
      const SE3d T2 = job.T_cw.cast<double>();
      const Vec3d c2 = T2.inverse().t;
      float med = map_.keyframe(k).median_depth;
      {
        float depths[kMaxObsPerKeyframe];
        int nd = 0;
        const Keyframe& kf = map_.keyframe(k);
        for (int j = 0; j < kf.n_obs && nd < kMaxObsPerKeyframe; ++j) {
          const float z = (kf.T_cw * map_.point(kf.obs[j].point).p).z();
          if (z > 0) depths[nd++] = z;
        }
        if (nd > 0) med = median_inplace(depths, nd);
      }
      for (int i = 0; i < job.n_cand; ++i) {
        const JobCandidate& c = job.cand[i];
        const int ka = map_.find_keyframe(c.anchor_kf);
        bool ok = false;
        Vec3d X;
        double par = 0.0;
        if (ka >= 0) {
          const SE3d T1 = map_.keyframe(ka).T_cw.cast<double>();
          if (triangulate(T1, T2, c.anchor_xn.cast<double>(), c.xn.cast<double>(), &X)) {
            const Vec3d p1 = T1.R * X + T1.t, p2 = T2.R * X + T2.t;
            ok = p1.z() > 0 && p2.z() > 0 && p2.z() < cfg_.max_point_depth_ratio * med;
            if (ok) {
              const Vec2d e1 = p1.head<2>() / p1.z() - c.anchor_xn.cast<double>();
              const Vec2d e2 = p2.head<2>() / p2.z() - c.xn.cast<double>();
              par = parallax_angle(T1.inverse().t, c2, X);
              ok = e1.squaredNorm() < th2 && e2.squaredNorm() < th2 && par >= cfg_.min_parallax_rad;
            }
          }
        }
        if (!ok) {
          if (res.n_rejected < kMaxTracks) {
            res.rejected_drop[res.n_rejected] = ka < 0 ? 1 : 0;
            res.rejected[res.n_rejected++] = c.uid;
          }
          continue;
        }
        std::lock_guard<std::mutex> lk(map_.mutex());
        const int s = map_.add_point(X.cast<float>(), c.desc, c.anchor_kf);
        if (s < 0) {
          if (res.n_rejected < kMaxTracks) {
            res.rejected_drop[res.n_rejected] = 0;
            res.rejected[res.n_rejected++] = c.uid;
          }
          continue;
        }
        map_.add_observation(ka, s, c.anchor_xn);
        map_.add_observation(k, s, c.xn);
        map_.point(s).parallax_rad = static_cast<float>(par);
        res.created[res.n++] = {c.uid, s, map_.point(s).id, X.cast<float>()};
      }
      res.ba = ba_.run(map_, bp, mode_ == Mode::kThreaded);
      {
        std::lock_guard<std::mutex> lk(map_.mutex());
        map_.keyframe(k).median_depth = med;
      }
      res.median_depth = med;
    }
  }
  // Report the refined positions; points removed by BA are reported as such (slot dead).
  for (int i = 0; i < res.n; ++i) {
    auto& c = res.created[i];
    if (map_.point_valid(c.slot, c.pid)) {
      c.p_w = map_.point(c.slot).p;
    } else {
      c.slot = -1;
      c.pid = kNoId;
    }
  }
  // Drop the failed ones from the list (the tracker then discards those tracks).
  int w = 0;
  for (int i = 0; i < res.n; ++i)
    if (res.created[i].slot >= 0) res.created[w++] = res.created[i];
  res.n = w;
  std::unique_lock<std::mutex> lk(job_mutex_, std::defer_lock);
  if (mode_ == Mode::kThreaded) lk.lock();
  res.ready = true;
}

}  // namespace sp::vision::slam
