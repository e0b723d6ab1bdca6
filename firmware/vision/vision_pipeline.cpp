#include "firmware/vision/vision_pipeline.hpp"

#include <cmath>
#include <cstring>

namespace sp::vision {
namespace {

float yaw_of(const Mat3f& R) { return std::atan2(R(1, 0), R(0, 0)); }

}  // namespace

estimation::ObserveResult apply_to_ekf(estimation::PositionEkf& ekf, const VisionMeasurement& m) {
  if (m.kind == VisionMeasurement::kBodyVelocity) return ekf.observe_body_velocity(m.t_capture_us, m.v_heading, m.sigma_m_s);
  return ekf.observe_visual_pose(m.t_capture_us, m.p_world, m.yaw, m.noise);
}

VisionPipeline::VisionPipeline(const PipelineConfig& cfg, Mode mode)
    : cfg_(cfg),
      mode_(mode),
      flow_(cfg.flow),
      slam_(cfg.slam, mode == Mode::kThreaded ? slam::Slam::Mode::kThreaded : slam::Slam::Mode::kSynchronous),
      pair_builder_(cfg.pairs),
      scale_est_(cfg.scale, 3) {
  publish_world_from_map();
}

std::size_t VisionPipeline::memory_bytes() { return sizeof(VisionPipeline); }

void VisionPipeline::publish_world_from_map() {
  const std::uint32_t s = wfm_seq_.load(std::memory_order_relaxed);
  wfm_seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  const float v[8] = {wfm_.s, wfm_.origin_world.x(), wfm_.origin_world.y(), wfm_.origin_world.z(),
                      wfm_.origin_map.x(), wfm_.origin_map.y(), wfm_.origin_map.z(), wfm_.sigma};
  for (int i = 0; i < 8; ++i) wfm_shared_[i].store(v[i], std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  wfm_seq_.store(s + 2, std::memory_order_release);
  units_for_slam_.store(wfm_.s, std::memory_order_release);
}

VisionPipeline::WorldFromMap VisionPipeline::read_world_from_map() const {
  WorldFromMap w;
  for (;;) {
    const std::uint32_t a = wfm_seq_.load(std::memory_order_acquire);
    if (a & 1u) continue;
    float v[8];
    for (int i = 0; i < 8; ++i) v[i] = wfm_shared_[i].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (wfm_seq_.load(std::memory_order_relaxed) != a) continue;
    w.s = v[0];
    w.origin_world = Vec3f(v[1], v[2], v[3]);
    w.origin_map = Vec3f(v[4], v[5], v[6]);
    w.sigma = v[7];
    return w;
  }
}

void VisionPipeline::on_ekf_state(const estimation::EkfState& s) {
  NavSample n;
  n.t_us = s.t_us;
  n.q_world_body = quat_from_euler(s.roll, s.pitch, s.yaw);
  n.p_world = s.p_world;
  n.v_world = s.v_world;
  n.height_agl = s.height_above_ground;
  n.ground_z = s.ground_height;
  n.height_sigma = std::sqrt(std::max(0.0f, s.p_cov(2, 2) + s.ground_var));
  n.pos_sigma = std::sqrt(std::max(0.0f, s.p_cov(0, 0) + s.p_cov(1, 1)));
  n.valid = true;
  on_nav_sample(n);
}

void VisionPipeline::on_nav_sample(const NavSample& s) {
  if (mode_ == Mode::kThreaded) {
    nav_front_q_.push(s);
    nav_bottom_q_.push(s);
  } else {
    nav_front_.push(s);
    nav_bottom_.push(s);
  }
}

// The caller's sample when it gives one (host tools, tests), else the camera's own history at
// the instant the image stands for.
bool VisionPipeline::nav_for_frame(SpscQueue<NavSample, 512>& q, NavHistory& h, TimeUs t_img, const NavSample* nav_in,
                                   NavSample* out) {
  if (mode_ == Mode::kThreaded) drain_nav(q, h);
  if (nav_in) {
    *out = *nav_in;
    return out->valid;
  }
  return h.at(t_img, out);
}

void VisionPipeline::drain_nav(SpscQueue<NavSample, 512>& q, NavHistory& h) {
  NavSample s;
  while (q.pop(s)) h.push(s);
}

void VisionPipeline::emit(SpscQueue<Pending, 64>& q, const Pending& p, std::uint32_t* dropped) {
  if (mode_ == Mode::kThreaded) {
    if (!q.push(p)) ++*dropped;
    return;
  }
  // Keep waiting_ sorted by release time.
  if (waiting_.full()) {
    ++stats_.dropped_waiting;
    waiting_.pop_front();
  }
  waiting_.push_back(p);
  for (std::size_t i = waiting_.size() - 1; i > 0 && waiting_[i - 1].m.t_release_us > waiting_[i].m.t_release_us; --i) {
    const Pending tmp = waiting_[i];
    waiting_[i] = waiting_[i - 1];
    waiting_[i - 1] = tmp;
  }
}

void VisionPipeline::on_front_frame(const hal::CameraFrame& f) {
  if (!cfg_.enable_slam || f.uyvy == nullptr) return;
  if (mode_ == Mode::kThreaded) drain_nav(nav_front_q_, nav_front_);
  ++stats_.front_frames;
  const TimeUs t_img = f.t_capture_us + from_seconds(cfg_.image_delay_s);
  NavSample nav;
  const bool have = nav_front_.at(t_img, &nav);
  if (!have) ++stats_.front_no_nav;
  slam_.set_map_units_per_metre(units_for_slam_.load(std::memory_order_acquire));
  front_seq_ = f.seq;
  const slam::SlamFrameResult r =
      slam_.process_uyvy(f.uyvy, f.stride_bytes, f.width, f.height, t_img, have ? &nav : nullptr);
  handle_front(r, f.t_capture_us, have ? &nav : nullptr);
}

slam::SlamFrameResult VisionPipeline::on_front_gray(ImageView gray, TimeUs t_capture_us, const NavSample* nav_in) {
  slam::SlamFrameResult r;
  if (!cfg_.enable_slam) return r;
  ++stats_.front_frames;
  const TimeUs t_img = t_capture_us + from_seconds(cfg_.image_delay_s);
  NavSample nav;
  const bool have = nav_for_frame(nav_front_q_, nav_front_, t_img, nav_in, &nav);
  if (!have) ++stats_.front_no_nav;
  slam_.set_map_units_per_metre(units_for_slam_.load(std::memory_order_acquire));
  ++front_seq_;
  r = slam_.process_gray(gray, t_img, have ? &nav : nullptr);
  handle_front(r, t_capture_us, have ? &nav : nullptr);
  return r;
}

void VisionPipeline::handle_front(const slam::SlamFrameResult& r, TimeUs t_capture, const NavSample* nav) {
  last_front_ = r;
  if (r.keyframe) keep_keyframe(r, t_capture, front_seq_);
  Pending p;
  p.m.kind = VisionMeasurement::kVisualPose;
  p.m.t_capture_us = r.t_us;
  p.m.t_release_us = t_capture + from_seconds(cfg_.front_latency_s);
  p.map_epoch = r.map_epoch;
  p.z_metric = nav ? nav->p_world.z() : NAN;
  p.m.quality = r.quality;
  if (r.pose_valid) {
    const Mat3f R_map_body = r.T_map_cam.R * cfg_.slam.R_body_cam.transpose();
    p.p_map = r.T_map_cam.t - R_map_body * cfg_.slam.p_body_cam;
    p.yaw = yaw_of(R_map_body);
    p.sigma_map = std::sqrt(std::max(0.0f, r.covariance.topLeftCorner<3, 3>().trace() / 3.0f));
    p.good = r.state == slam::TrackingState::kTracking;
    p.apply = true;
    ++stats_.poses;
  } else {
    p.apply = false;
    p.good = false;
  }
  emit(out_front_q_, p, &stats_.dropped_front);
}

void VisionPipeline::on_bottom_frame(const hal::CameraFrame& f) {
  if (!cfg_.enable_flow || f.uyvy == nullptr) return;
  if (mode_ == Mode::kThreaded) drain_nav(nav_bottom_q_, nav_bottom_);
  ++stats_.bottom_frames;
  const TimeUs t_img = f.t_capture_us + from_seconds(cfg_.image_delay_s);
  NavSample nav;
  const bool have = nav_bottom_.at(t_img, &nav);
  if (!have) ++stats_.bottom_no_nav;
  const FlowVelocity v = flow_.process_uyvy(f.uyvy, f.stride_bytes, f.width, f.height, t_img, have ? nav : NavSample{});
  handle_flow(v, f.t_capture_us, have ? &nav : nullptr);
}

FlowVelocity VisionPipeline::on_bottom_gray(ImageView gray, TimeUs t_capture_us, const NavSample* nav_in) {
  if (!cfg_.enable_flow) return FlowVelocity{};
  ++stats_.bottom_frames;
  const TimeUs t_img = t_capture_us + from_seconds(cfg_.image_delay_s);
  NavSample nav;
  const bool have = nav_for_frame(nav_bottom_q_, nav_bottom_, t_img, nav_in, &nav);
  if (!have) ++stats_.bottom_no_nav;
  const FlowVelocity v = flow_.process_gray(gray, t_img, have ? nav : NavSample{});
  handle_flow(v, t_capture_us, have ? &nav : nullptr);
  return v;
}

void VisionPipeline::handle_flow(const FlowVelocity& v, TimeUs t_capture, const NavSample* nav) {
  last_flow_ = v;
  const auto st = static_cast<std::size_t>(v.status);
  if (st < sizeof stats_.flow_status / sizeof stats_.flow_status[0]) ++stats_.flow_status[st];
  if (!v.valid()) return;
  ++stats_.flow_valid;
  Pending p;
  p.m.kind = VisionMeasurement::kBodyVelocity;
  p.m.t_capture_us = v.t_us;
  p.m.t_release_us = t_capture + from_seconds(cfg_.bottom_latency_s);
  p.m.v_heading = v.v_heading;
  p.m.sigma_m_s = v.sigma_m_s;
  p.m.quality = 1.0f;
  p.yaw = nav ? yaw_of(nav->q_world_body.toRotationMatrix()) : 0.0f;
  p.z_metric = nav ? nav->p_world.z() : NAN;
  emit(out_bottom_q_, p, &stats_.dropped_bottom);
}

void VisionPipeline::fusion(Pending& p) {
  if (p.m.kind == VisionMeasurement::kBodyVelocity) {
    // Integrated flow (world frame) + EKF height: the metric side of the scale pairs.
    const TimeUs t = p.m.t_capture_us;
    if (have_metric_ && t > metric_t_ && t - metric_t_ < 200000) {
      const float dt = static_cast<float>(to_seconds(t - metric_t_));
      const float c = std::cos(p.yaw), s = std::sin(p.yaw);
      metric_xy_ += Vec2f(c * p.m.v_heading.x() - s * p.m.v_heading.y(), s * p.m.v_heading.x() + c * p.m.v_heading.y()) * dt;
    }
    metric_t_ = std::max(metric_t_, t);
    have_metric_ = true;
    if (std::isfinite(p.z_metric)) pair_builder_.add_metric(t, Vec3f(metric_xy_.x(), metric_xy_.y(), p.z_metric));
    return;
  }
  if (p.map_epoch != map_epoch_) {
    // A new map: metric from its own initialisation, anchored in the world frame.
    map_epoch_ = p.map_epoch;
    wfm_ = WorldFromMap{};
    scale_ = 1.0f;
    scale_sigma_ = -1.0f;
    pair_builder_.reset();
    scale_est_.clear();
    publish_world_from_map();
    ++stats_.map_resets;
  }
  if (!p.apply) {
    pair_builder_.add_visual(p.m.t_capture_us, p.p_map, false);
    return;
  }
  if (cfg_.use_scale_estimator && pair_builder_.add_visual(p.m.t_capture_us, p.p_map, p.good)) {
    scale_est_.add_pair(pair_builder_.last_pair());
    const estimation::ScaleResult& r = scale_est_.estimate();
    if (r.valid && r.n_inliers >= cfg_.scale_min_pairs && r.accuracy >= cfg_.scale_min_accuracy && r.ml > 0.0f &&
        std::isfinite(r.ml)) {
      // Re-anchor so that the current position does not jump, then change the scale.
      const Vec3f here = wfm_.apply(p.p_map);
      wfm_.origin_world = here;
      wfm_.origin_map = p.p_map;
      wfm_.s = r.ml;
      wfm_.sigma = r.ml_std;
      scale_ = r.ml;
      scale_sigma_ = r.ml_std;
      publish_world_from_map();
      ++stats_.scale_updates;
    }
  }
  p.m.p_world = wfm_.apply(p.p_map);
  p.m.yaw = p.yaw;
  const float k = p.good ? 1.0f : cfg_.weak_noise_factor;
  const float slam_sigma = p.sigma_map / wfm_.s;
  p.m.noise.sigma_xy = k * std::max(cfg_.pose_sigma_xy, slam_sigma);
  p.m.noise.sigma_z = k * std::max(cfg_.pose_sigma_z, slam_sigma);
  p.m.noise.sigma_yaw = k * cfg_.pose_sigma_yaw;
}

int VisionPipeline::poll(TimeUs now, VisionMeasurement* out, int cap) {
  if (mode_ == Mode::kThreaded) {
    Pending p;
    for (auto* q : {&out_bottom_q_, &out_front_q_}) {
      while (q->pop(p)) {
        p.m.t_release_us = now;
        if (waiting_.full()) {
          ++stats_.dropped_waiting;
          waiting_.pop_front();
        }
        waiting_.push_back(p);
      }
    }
    // Capture-time order.
    for (std::size_t i = 1; i < waiting_.size(); ++i)
      for (std::size_t j = i; j > 0 && waiting_[j - 1].m.t_capture_us > waiting_[j].m.t_capture_us; --j) {
        const Pending tmp = waiting_[j];
        waiting_[j] = waiting_[j - 1];
        waiting_[j - 1] = tmp;
      }
  }
  int n = 0;
  while (!waiting_.empty() && n < cap && waiting_.front().m.t_release_us <= now) {
    Pending p = waiting_.front();
    waiting_.pop_front();
    fusion(p);
    if (p.apply) out[n++] = p.m;
  }
  return n;
}

void VisionPipeline::keep_keyframe(const slam::SlamFrameResult& r, TimeUs t_capture, std::uint32_t frame_id) {
  const slam::KeyframeOut& kf = slam_.last_keyframe();
  if (!kf.valid) return;
  ++stats_.keyframes;
  if (kf_slot_.full.load(std::memory_order_acquire)) {
    ++stats_.keyframes_dropped;
    return;
  }
  if (kf.image.width > 640 || kf.image.height > 360 || !kf.image.valid()) return;
  const WorldFromMap w = read_world_from_map();
  KeyframeSlot& s = kf_slot_;
  for (int y = 0; y < kf.image.height; ++y)
    std::memcpy(s.image + static_cast<std::size_t>(y) * kf.image.width, kf.image.row(y),
                static_cast<std::size_t>(kf.image.width));
  link::FrameDesc& d = s.desc;
  d = link::FrameDesc{};
  d.type = link::StreamFrameType::kKeyframe;
  d.t_capture_us = t_capture;
  d.frame_id = frame_id;
  d.keyframe_id = kf.id;
  d.camera = 0;
  d.decimation = 1;
  d.gray = s.image;
  d.width = kf.image.width;
  d.height = kf.image.height;
  d.stride = kf.image.width;
  const CameraIntrinsics& cam = cfg_.slam.camera;
  d.fx = cam.fx;
  d.fy = cam.fy;
  d.cx = cam.cx;
  d.cy = cam.cy;
  d.p_world_cam = w.apply(kf.T_map_cam.t);
  d.q_world_cam = Quatf(kf.T_map_cam.R).normalized();
  // Covariance [dp (m), dtheta (rad)], upper triangle row by row; positions scaled to metres.
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      const float si = i < 3 ? 1.0f / w.s : 1.0f, sj = j < 3 ? 1.0f / w.s : 1.0f;
      d.cov[k++] = kf.covariance(i, j) * si * sj;
    }
  d.scale = w.s;
  d.scale_sigma = w.sigma >= 0.0f ? w.sigma : -1.0f;
  for (int i = 0; i < kf.n_features; ++i) {
    const slam::KeyframeFeature& f = kf.features[i];
    link::FeatureRecord& o = s.features[i];
    o.id = f.id;
    o.u = f.u;
    o.v = f.v;
    o.depth_m = f.depth / w.s;
    o.depth_sigma_m = f.depth_sigma / w.s;
    o.score = f.score;
  }
  d.features = s.features;
  d.feature_count = static_cast<std::uint32_t>(kf.n_features);
  (void)r;
  s.full.store(true, std::memory_order_release);
}

bool VisionPipeline::keyframe_desc(link::FrameDesc* d) {
  if (!kf_slot_.full.load(std::memory_order_acquire)) return false;
  *d = kf_slot_.desc;
  return true;
}

void VisionPipeline::release_keyframe() { kf_slot_.full.store(false, std::memory_order_release); }

}  // namespace sp::vision
