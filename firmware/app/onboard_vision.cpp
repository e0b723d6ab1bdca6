#include "firmware/app/onboard_vision.hpp"

#include <cstring>

namespace sp::app {

bool parse_vision_sources(const char* text, OnboardVisionSources* out) {
  if (text == nullptr || out == nullptr) return false;
  OnboardVisionSources s;
  if (std::strcmp(text, "off") == 0) {
    *out = s;
    return true;
  }
  // A comma-separated list of "flow" and "slam", each at most once.
  const char* p = text;
  while (*p != '\0') {
    const char* comma = std::strchr(p, ',');
    const std::size_t n = comma ? static_cast<std::size_t>(comma - p) : std::strlen(p);
    if (n == 4 && std::strncmp(p, "flow", 4) == 0 && !s.flow) {
      s.flow = true;
    } else if (n == 4 && std::strncmp(p, "slam", 4) == 0 && !s.slam) {
      s.slam = true;
    } else {
      return false;
    }
    if (comma == nullptr) break;
    p = comma + 1;
    if (*p == '\0') return false;  // trailing comma
  }
  if (!s.any()) return false;
  *out = s;
  return true;
}

const char* to_string(const OnboardVisionSources& s) {
  if (s.flow && s.slam) return "flow,slam";
  if (s.flow) return "flow";
  if (s.slam) return "slam";
  return "off";
}

AuxMeasurement to_aux_measurement(const vision::VisionMeasurement& m) {
  AuxMeasurement a;
  a.t_capture_us = m.t_capture_us;
  if (m.kind == vision::VisionMeasurement::kBodyVelocity) {
    a.kind = AuxMeasurement::kVelocity;
    a.value = Vec3f(m.v_heading.x(), m.v_heading.y(), 0.0f);
    a.sigma = m.sigma_m_s;
  } else {
    a.kind = AuxMeasurement::kPose;
    a.value = m.p_world;
    a.yaw = m.yaw;
    a.sigma = m.noise.sigma_xy;
    a.sigma_z = m.noise.sigma_z;
    a.sigma_yaw = m.noise.sigma_yaw;
  }
  return a;
}

vision::PipelineConfig OnboardVision::configure(const OnboardVisionSources& s, vision::PipelineConfig c) {
  c.enable_flow = s.flow;
  c.enable_slam = s.slam;
  // The scale pairs need the integrated flow; without it the map keeps the scale its
  // initialisation took from the EKF's motion.
  if (!s.flow) c.use_scale_estimator = false;
  return c;
}

OnboardVision::OnboardVision(const OnboardVisionSources& sources, vision::VisionPipeline::Mode mode,
                             const vision::PipelineConfig& base)
    : sources_(sources), pipeline_(configure(sources, base), mode) {}

void OnboardVision::on_front_frame(const hal::CameraFrame& f) {
  if (sources_.slam) pipeline_.on_front_frame(f);
}

void OnboardVision::on_bottom_frame(const hal::CameraFrame& f) {
  if (sources_.flow) pipeline_.on_bottom_frame(f);
}

int OnboardVision::poll(TimeUs now, AuxMeasurement* out, int cap) {
  vision::VisionMeasurement m[16];
  int n_out = 0;
  while (n_out < cap) {
    const int want = cap - n_out < 16 ? cap - n_out : 16;
    const int n = pipeline_.poll(now, m, want);
    for (int i = 0; i < n; ++i) {
      out[n_out++] = to_aux_measurement(m[i]);
      if (m[i].kind == vision::VisionMeasurement::kBodyVelocity) ++stats_.velocities;
      else ++stats_.poses;
    }
    if (n < want) break;
  }
  return n_out;
}

int OnboardVision::apply(TimeUs now, FlightStack& stack) {
  AuxMeasurement a[16];
  const int n = poll(now, a, 16);
  for (int i = 0; i < n; ++i)
    if (!stack.on_aux_measurement(a[i])) ++stats_.refused;
  return n;
}

}  // namespace sp::app
