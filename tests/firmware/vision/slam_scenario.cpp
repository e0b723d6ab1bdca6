#include "slam_scenario.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include <Eigen/SVD>

namespace sp::vision::testing {

double total_duration(const std::vector<Segment>& segs) {
  double d = 0;
  for (const Segment& s : segs) d += s.duration;
  return d;
}

BodyState body_at(const std::vector<Segment>& segs, const BodyState& start, double t, double tilt_amp) {
  BodyState b = start;
  double t0 = 0;
  for (const Segment& s : segs) {
    const double dt = t - t0 < s.duration ? (t - t0 > 0 ? t - t0 : 0) : s.duration;
    b.x += s.vx * dt;
    b.y += s.vy * dt;
    b.z += s.vz * dt;
    b.yaw += s.yaw_rate * dt;
    if (t < t0 + s.duration) {
      b.vx = s.vx;
      b.vy = s.vy;
      b.vz = s.vz;
      b.yaw_rate = s.yaw_rate;
      break;
    }
    b.vx = b.vy = b.vz = b.yaw_rate = 0;
    t0 += s.duration;
  }
  double s1, c1, s2, c2;
  det_sincos(2.0 * 3.14159265358979 * 0.7 * t, &s1, &c1);
  det_sincos(2.0 * 3.14159265358979 * 0.43 * t, &s2, &c2);
  b.pitch = tilt_amp * s1;
  b.roll = tilt_amp * c2;
  b.t = t;
  return b;
}

std::vector<SlamRunFrame> run_slam(const SyntheticWorld& world, const std::vector<Segment>& segs,
                                   const BodyState& start, const SlamRunOptions& opt, slam::Slam* slam_in) {
  std::unique_ptr<slam::Slam> own;
  slam::Slam* slam = slam_in;
  if (!slam) {
    own = std::make_unique<slam::Slam>(opt.cfg, opt.mode);
    slam = own.get();
  }
  const CameraIntrinsics& cam = slam->config().camera;
  const std::vector<double> rays = make_rays(cam);
  std::vector<std::uint8_t> img(static_cast<std::size_t>(cam.width) * cam.height);
  std::vector<SlamRunFrame> out;
  const int frames = static_cast<int>(total_duration(segs) * opt.fps);
  for (int k = 0; k < frames; ++k) {
    const double t = k / opt.fps;
    const BodyState b = body_at(segs, start, t, opt.tilt_amp);
    const Pose P = camera_pose(b.x, b.y, b.z, b.yaw, b.pitch, b.roll, slam->config().R_body_cam,
                               slam->config().p_body_cam);
    if (t >= opt.blank_from && t < opt.blank_to) {
      std::fill(img.begin(), img.end(), std::uint8_t{128});
    } else {
      world.render(rays, cam, P, img.data(), cam.width);
    }
    NavSample nav;
    nav.t_us = from_seconds(t);
    nav.q_world_body = quat_from_euler<float>(static_cast<float>(b.roll), static_cast<float>(b.pitch),
                                              static_cast<float>(b.yaw));
    nav.p_world = Vec3f(static_cast<float>(b.x), static_cast<float>(b.y), static_cast<float>(b.z));
    nav.v_world = Vec3f(static_cast<float>(b.vx), static_cast<float>(b.vy), static_cast<float>(b.vz));
    nav.height_agl = static_cast<float>(b.z);
    nav.valid = true;
    SlamRunFrame f;
    f.t = t;
    f.truth = b;
    f.res = slam->process_gray(ImageView{img.data(), cam.width, cam.height, cam.width}, from_seconds(t),
                               opt.with_nav ? &nav : nullptr);
    if (opt.after_frame) opt.after_frame(*slam, f, opt.user);
    out.push_back(f);
  }
  slam->wait_for_mapping();
  return out;
}

double align_sim3(const double* a, const double* b, int n, double* s_out, double R_out[9], double t_out[3],
                  bool with_scale) {
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    ma += Eigen::Vector3d(a + 3 * i);
    mb += Eigen::Vector3d(b + 3 * i);
  }
  ma /= n;
  mb /= n;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double vb = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d da = Eigen::Vector3d(a + 3 * i) - ma, db = Eigen::Vector3d(b + 3 * i) - mb;
    C += da * db.transpose();
    vb += db.squaredNorm();
  }
  C /= n;
  vb /= n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * S * svd.matrixV().transpose();
  const double s = with_scale && vb > 1e-12 ? (svd.singularValues().asDiagonal() * S).trace() / vb : 1.0;
  const Eigen::Vector3d t = ma - s * R * mb;
  double se = 0;
  for (int i = 0; i < n; ++i) se += (Eigen::Vector3d(a + 3 * i) - (s * R * Eigen::Vector3d(b + 3 * i) + t)).squaredNorm();
  if (s_out) *s_out = s;
  if (R_out)
    for (int i = 0; i < 9; ++i) R_out[i] = R(i / 3, i % 3);
  if (t_out)
    for (int i = 0; i < 3; ++i) t_out[i] = t(i);
  return n > 0 ? std::sqrt(se / n) : 0.0;
}

SlamRunSummary summarise(const std::vector<SlamRunFrame>& run, const slam::SlamConfig& cfg) {
  SlamRunSummary s;
  s.frames = static_cast<int>(run.size());
  std::vector<double> a, b;
  bool init = false;
  double se = 0;
  int n = 0;
  double prev[3] = {0, 0, 0};
  bool have_prev = false;
  for (const SlamRunFrame& f : run) {
    if (f.res.initialised_now && !init) {
      init = true;
      s.t_init = f.t;
    }
    if (!init) continue;
    if (f.res.state == slam::TrackingState::kLost || f.res.state == slam::TrackingState::kInitialising) ++s.lost_after_init;
    if (f.res.state == slam::TrackingState::kWeak) ++s.weak;
    if (f.res.keyframe) ++s.keyframes;
    if (!f.res.pose_valid) continue;
    const Pose P = camera_pose(f.truth.x, f.truth.y, f.truth.z, f.truth.yaw, f.truth.pitch, f.truth.roll,
                               cfg.R_body_cam, cfg.p_body_cam);
    const Vec3f c = f.res.T_map_cam.t;
    for (int i = 0; i < 3; ++i) {
      a.push_back(P.c[i]);
      b.push_back(c(i));
    }
    se += (Eigen::Vector3d(P.c) - c.cast<double>()).squaredNorm();
    ++n;
    if (have_prev) s.path_m += std::sqrt((P.c[0] - prev[0]) * (P.c[0] - prev[0]) + (P.c[1] - prev[1]) * (P.c[1] - prev[1]) +
                                         (P.c[2] - prev[2]) * (P.c[2] - prev[2]));
    for (int i = 0; i < 3; ++i) prev[i] = P.c[i];
    have_prev = true;
    Eigen::Matrix3d Rt;
    for (int i = 0; i < 9; ++i) Rt(i / 3, i % 3) = P.R_wc[i];
    const Eigen::Matrix3d dR = Rt.transpose() * f.res.T_map_cam.R.cast<double>();
    const double ang = std::acos(std::max(-1.0, std::min(1.0, (dR.trace() - 1) / 2))) * 180.0 / 3.14159265358979;
    s.max_rot_err_deg = std::max(s.max_rot_err_deg, ang);
  }
  s.ate_m = n > 0 ? std::sqrt(se / n) : 0.0;
  if (n >= 3) s.ate_sim3_m = align_sim3(a.data(), b.data(), n, nullptr, nullptr, nullptr, true);
  return s;
}

}  // namespace sp::vision::testing
