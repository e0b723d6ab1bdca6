#include "firmware/app/camera_pipeline.hpp"

#include "firmware/link/image_decimate.hpp"

namespace sp::app {

CameraPipeline::CameraPipeline(FlightStack& stack, const CameraPipelineConfig& cfg, const link::FrameStreamConfig& stream_cfg)
    : stack_(stack), cfg_(cfg), stream_(stream_cfg) {
  stream_.register_params(stack.params());
  stack.params().add("CAM_LIVE_HZ", &cfg_.live_rate_hz, 0.0f, 30.0f, "live frames to the host per second");
}

void CameraPipeline::on_flight_tick(TimeUs now) {
  (void)now;
  if (vision_ != nullptr) vision_->on_ekf_state(stack_.ekf().state());
}

void CameraPipeline::update(TimeUs now) {
  if (vision_ == nullptr) return;
  vision_->apply(now, stack_);
  link::FrameDesc d;
  if (vision_->pipeline().keyframe_desc(&d)) {
    // submit() copies the frame, so the pipeline's slot is free again at once.
    if (stream_.submit(d, now)) ++keyframes_sent_;
    vision_->pipeline().release_keyframe();
  }
}

void CameraPipeline::on_front_frame(const hal::CameraFrame& f, TimeUs now) {
  ++front_frames_;
  if (vision_ != nullptr) vision_->on_front_frame(f);
  if (cfg_.live_rate_hz <= 0.0f || now < next_live_us_ || f.width > kMaxW || f.height > kMaxH) return;
  // A frame larger than the live image (1280x720 on the drone) is halved on the way.
  const int factor = f.width > kMaxW || f.height > kMaxH ? 2 : 1;
  if (!link::decimate_uyvy_luma(f.uyvy, f.width, f.height, f.stride_bytes, factor, gray_)) return;
  next_live_us_ = now + static_cast<TimeUs>(1e6f / cfg_.live_rate_hz);

  // Camera pose at capture from the EKF (its latest state; the frame is a few ms old at most).
  const auto& e = stack_.ekf().state();
  const Quatf q_world_body = quat_from_euler(e.roll, e.pitch, e.yaw);
  // Front camera axes: x_cam = -y_body, y_cam = -z_body, z_cam = x_body.
  Mat3f R_body_cam;
  R_body_cam << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  link::FrameDesc d;
  d.type = link::StreamFrameType::kLive;
  d.t_capture_us = f.t_capture_us;
  d.frame_id = f.seq;
  d.camera = 0;
  d.decimation = static_cast<std::uint8_t>(factor);
  d.gray = gray_;
  d.width = f.width / factor;
  d.height = f.height / factor;
  d.stride = d.width;
  d.fx = cfg_.fx / factor;
  d.fy = cfg_.fy / factor;
  d.cx = cfg_.cx / factor;
  d.cy = cfg_.cy / factor;
  d.p_world_cam = e.p_world + q_world_body * Vec3f(cfg_.front_forward_m, 0, 0);
  d.q_world_cam = Quatf(q_world_body.toRotationMatrix() * R_body_cam);
  d.cov[0] = e.p_cov(0, 0);
  d.cov[6] = e.p_cov(1, 1);
  d.cov[11] = e.p_cov(2, 2);
  d.cov[20] = e.yaw_var;
  stream_.submit(d, now);
}

void CameraPipeline::on_bottom_frame(const hal::CameraFrame& f, TimeUs now) {
  (void)now;
  ++bottom_frames_;
  if (vision_ != nullptr) vision_->on_bottom_frame(f);
}

}  // namespace sp::app
