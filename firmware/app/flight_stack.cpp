#include "firmware/app/flight_stack.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace sp::app {

FlightStack::FlightStack() : FlightStack(FlightStackConfig{}) {}

FlightStack::FlightStack(const FlightStackConfig& cfg) : cfg_(cfg) {
  // The EKF's model of the inner loop must match the inner loop: a full roll/pitch command
  // means max_tilt, a full yaw command max_yaw_rate, a full gaz max_vz (tum's c4, c6, c8).
  auto& ec = ekf_.config();
  const auto& lim = attitude_ctrl_.limits();
  ec.c4 = rad2deg(lim.max_tilt_rad);
  ec.c6 = rad2deg(lim.max_yaw_rate_rad_s);
  ec.c8 = lim.max_vz_m_s;
  // Flat trim, as Parrot's FTRIM: the landed calibration takes the accelerometer's tilt as the
  // IMU's mounting error, so the drone must start from level ground (docs/flying.md). Without
  // it, the accelerometer bias (~0.1 m/s^2) is a ~0.01 rad attitude error, i.e. a drift the
  // position integral has to remove in the air.
  attitude_.config().level_trim = cfg_.flat_trim;
  attitude_ctrl_.register_params(params_);
  position_.register_params(params_);
  flight_.register_params(params_);
  ekf_.register_params(params_);
  params_.add("FS_NAV_LOST_S", &cfg_.nav_source_timeout_s, 0.2f, 10.0f,
              "in flight, no velocity/pose measurement for this long: estimator failsafe [s]");
}

void FlightStack::start(TimeUs now) {
  attitude_.reset();
  attitude_.begin_calibration();
  ekf_.reset(now, estimation::EkfInit{});
  decoder_.reset();
  baro_ = sensors::BaroState{};
  aux_.clear();
  last_tick_us_ = -1;
  inputs_.last_navboard_us = now;
  started_ = true;
}

control::CommandResult FlightStack::console(const char* line, TimeUs now) {
  float v[4];
  char word[16] = {};
  if (std::sscanf(line, "%15s", word) == 1 && std::strcmp(word, "origin") == 0) {
    if (std::sscanf(line, "%15s %f %f %f %f", word, &v[0], &v[1], &v[2], &v[3]) != 5)
      return control::CommandResult{false, "origin needs X Y Z YAW_DEG"};
    if (flight_.in_flight()) return control::CommandResult{false, "origin only on the ground"};
    estimation::EkfInit init;
    init.p_world = Vec3f(v[0], v[1], v[2]);
    init.yaw = wrap_pi(deg2rad(v[3]));
    init.ground_height = v[2];
    ekf_.reset(now, init);
    return control::CommandResult{true, "origin set"};
  }
  if (std::strcmp(word, "heartbeat") == 0) {
    on_link_alive(now);
    return control::CommandResult{true, "alive"};
  }
  if (std::strcmp(word, "param") == 0) {
    char name[20] = {};
    if (std::sscanf(line, "%15s %19s %f", word, name, &v[0]) != 3) return control::CommandResult{false, "param needs NAME VALUE"};
    switch (params_.set(name, v[0])) {
      case ParamSetResult::kOk: return control::CommandResult{true, "param set"};
      case ParamSetResult::kUnknownName: return control::CommandResult{false, "unknown parameter"};
      case ParamSetResult::kOutOfRange: return control::CommandResult{false, "value out of range"};
      case ParamSetResult::kNotFinite: return control::CommandResult{false, "value not finite"};
    }
  }
  if (std::strcmp(word, "external") == 0) {
    if (std::sscanf(line, "%15s %f %f %f %f", word, &v[0], &v[1], &v[2], &v[3]) != 5)
      return control::CommandResult{false, "external needs ROLL PITCH YAW_RATE GAZ"};
    return flight_.external(control::AttitudeCommand{v[0], v[1], v[2], v[3]}, now);
  }
  return flight_.submit_text(line, inputs_);
}

void FlightStack::on_battery(const sensors::BatterySample& b) {
  inputs_.battery_valid = b.valid && std::isfinite(b.volts);
  if (inputs_.battery_valid) inputs_.battery_volts = b.volts;
}

bool FlightStack::on_aux_measurement(const AuxMeasurement& m) {
  if (aux_.full()) return false;
  aux_.push_back(m);
  return true;
}

std::size_t FlightStack::on_navboard_bytes(const std::uint8_t* data, std::size_t len, TimeUs now, std::uint8_t* motor_out,
                                           std::size_t cap) {
  if (!started_) start(now);
  bool ticked = false;
  decoder_.feed_all(data, len, [&](const sensors::NavboardRaw& raw) {
    tick(raw, now);
    ticked = true;
  });
  if (!ticked && last_tick_us_ >= 0 && now - last_tick_us_ >= kWatchdogPeriodUs) {
    // No packet for a while: the HAL woke us on its read timeout. The flight manager still runs
    // so that a silent navboard becomes a failsafe instead of motors frozen at their last value.
    watchdog(now);
    ticked = true;
  }
  if (!ticked || cap < sensors::kMotorSpeedCommandSize) return 0;
  std::uint16_t pwm[4];
  for (int i = 0; i < 4; ++i) {
    const float p = motors_.pwm[i];
    pwm[i] = static_cast<std::uint16_t>(p <= 0.0f ? 0.0f : (p >= 511.0f ? 511.0f : p + 0.5f));
  }
  sensors::encode_motor_speeds(pwm, motor_out);
  return sensors::kMotorSpeedCommandSize;
}

void FlightStack::tick(const sensors::NavboardRaw& raw, TimeUs now) {
  using control::ControlSource;
  ++ticks_;
  float dt = last_tick_us_ < 0 ? 0.005f : static_cast<float>(now - last_tick_us_) * 1e-6f;
  // Several packets in one read share a receive time; treat them as back-to-back 200 Hz samples.
  if (!(dt > 0.0005f)) dt = 0.005f;
  if (dt > 0.05f) dt = 0.05f;
  last_tick_us_ = now;

  last_raw_ = raw;
  const sensors::NavboardSample s = sensors::to_sample(raw, calibration_, now, &baro_);
  inputs_.last_navboard_us = now;

  // 1. Attitude, 200 Hz. In flight the accelerometer measures thrust and rotor drag, not
  // gravity: a quadrotor that accelerates sideways reads almost level. Taking out the
  // kinematic acceleration the EKF sees (its velocity's derivative, low-passed) leaves the
  // gravity direction the attitude filter assumes.
  sensors::ImuSample imu = s.imu;
  {
    const Vec3f v = ekf_.state().v_world;
    if (have_prev_v_) {
      const Vec3f a = (v - prev_v_) / dt;
      const float alpha = dt / (cfg_.accel_comp_tau_s + dt);
      accel_world_ += alpha * (a - accel_world_);
    }
    prev_v_ = v;
    have_prev_v_ = true;
    if (flight_.in_flight() && all_finite(accel_world_)) {
      const auto& q = attitude_.state().q_world_body;
      imu.accel_m_s2 -= q.conjugate() * accel_world_;
    } else {
      accel_world_.setZero();
    }
  }
  attitude_.update(imu);
  if (cfg_.use_mag && s.mag_valid) attitude_.update_mag(s.mag_body, now);
  const auto& att = attitude_.state();

  // 2. Position EKF: predict to now, then the measurements that are due.
  ekf_.predict_to(now);
  if (att.valid && !attitude_.calibrating()) {
    ekf_.observe_attitude(now, att.roll, att.pitch, cfg_.attitude_sigma_rad);
    // Yaw rate about the world vertical from the body rates (Z-Y-X Euler kinematics).
    const float cr = std::cos(att.roll), sr = std::sin(att.roll), cp = std::cos(att.pitch);
    if (cp > 0.2f) {
      const float yaw_rate = (sr * att.rate_body.y() + cr * att.rate_body.z()) / cp;
      ekf_.observe_yaw_rate(now, yaw_rate, cfg_.yaw_rate_sigma_rad_s);
    }
  }
  if (s.sonar_fresh) ekf_.observe_sonar_range(now, s.sonar_range_m, cfg_.sonar_sigma_m);
  if (cfg_.use_baro && s.baro_fresh) ekf_.observe_baro(now, s.pressure_pa, cfg_.baro_sigma_m);
  while (!aux_.empty()) {
    const AuxMeasurement m = aux_.front();
    aux_.pop_front();
    if (m.kind == AuxMeasurement::kVelocity) {
      last_aux_velocity_us_ = now;
      ekf_.observe_body_velocity(m.t_capture_us, Vec2f(m.value.x(), m.value.y()), m.sigma);
    } else {
      last_aux_pose_us_ = now;
      estimation::VisualNoise n;
      n.sigma_xy = m.sigma;
      n.sigma_z = m.sigma_z;
      n.sigma_yaw = m.sigma_yaw;
      ekf_.observe_visual_pose(m.t_capture_us, m.value, m.yaw, n);
    }
  }
  const bool on_ground = !flight_.in_flight();
  const bool velocity_source = last_aux_velocity_us_ >= 0 && now - last_aux_velocity_us_ < 500000;
  if (on_ground) {
    // Standing on the ground the drone neither turns nor moves. Saying so keeps the EKF's yaw
    // and horizontal estimate from drifting before take-off, also while the attitude
    // estimator is still calibrating and gives no yaw rate.
    ekf_.observe_yaw_rate(now, 0.0f, cfg_.yaw_rate_sigma_rad_s);
    if (!velocity_source) ekf_.observe_body_velocity(now, Vec2f::Zero(), 0.02f);
  }
  const auto& e = ekf_.state();

  // 3. Flight manager.
  inputs_.t_us = now;
  inputs_.attitude_valid = att.valid && !attitude_.calibrating();
  {
    const TimeUs last_nav = last_aux_velocity_us_ > last_aux_pose_us_ ? last_aux_velocity_us_ : last_aux_pose_us_;
    const TimeUs timeout = static_cast<TimeUs>(cfg_.nav_source_timeout_s * 1e6f);
    const bool fresh = last_nav >= 0 && now - last_nav <= timeout;
    if (!flight_.in_flight()) nav_source_in_flight_ = false;
    else if (fresh) nav_source_in_flight_ = true;
    nav_source_lost_ = flight_.in_flight() && nav_source_in_flight_ && !fresh;
  }
  inputs_.estimator_healthy = ekf_.health().healthy && !nav_source_lost_;
  inputs_.roll = att.roll;
  inputs_.pitch = att.pitch;
  inputs_.yaw = e.yaw;
  inputs_.p_world = e.p_world;
  inputs_.v_world = e.v_world;
  inputs_.height_agl_m = e.height_above_ground;
  inputs_.height_agl_valid = std::isfinite(e.height_above_ground);
  const control::FlightOutputs out = flight_.step(inputs_);
  const bool flying = flight_.in_flight();
  if (flying && !was_flying_) {
    position_.reset();
    attitude_ctrl_.reset();
  }
  was_flying_ = flying;

  // 4. Position loop at its divided rate; the command holds in between.
  if (out.source == ControlSource::kPosition) {
    if (ticks_ % static_cast<std::uint64_t>(cfg_.position_divider) == 0) {
      const control::PositionEstimate pe{e.p_world, e.v_world, e.yaw};
      cmd_ = position_.update(out.target, pe, dt * static_cast<float>(cfg_.position_divider), out.tracking_good);
      if (out.level_hold) {
        cmd_.roll = cmd_.pitch = cmd_.yaw_rate = 0.0f;
      }
      if (out.vz_override) cmd_.gaz = clamp(out.vz_m_s / attitude_ctrl_.limits().max_vz_m_s, -1.0f, 1.0f);
    }
  } else if (out.source == ControlSource::kExternal) {
    cmd_ = out.external;
  } else {
    cmd_ = control::AttitudeCommand{};
    position_.reset();
  }
  if (flying) ekf_.add_control(estimation::ControlInput{now, cmd_.roll, cmd_.pitch, cmd_.yaw_rate, cmd_.gaz});

  // 5. Inner loop and mixer.
  if (out.source == ControlSource::kNone) {
    attitude_ctrl_.reset();
    motors_ = control::MotorOutput{};
  } else if (out.source == ControlSource::kIdle) {
    motors_ = attitude_ctrl_.idle();
  } else {
    control::AttitudeEstimate ae;
    ae.roll = att.roll;
    ae.pitch = att.pitch;
    ae.yaw = e.yaw;
    ae.rate_body = att.rate_body;
    ae.vz_world = e.v_world.z();
    float battery_scale = 1.0f;
    if (inputs_.battery_valid && inputs_.battery_volts > 6.0f) {
      const float r = attitude_ctrl_.airframe().volts_ref / inputs_.battery_volts;
      battery_scale = clamp(r * r, 0.8f, 1.6f);
    }
    motors_ = attitude_ctrl_.update(cmd_, ae, dt, battery_scale);
  }
  fill_debug(now);
}

void FlightStack::watchdog(TimeUs now) {
  inputs_.t_us = now;
  const control::FlightOutputs out = flight_.step(inputs_);
  if (out.source == control::ControlSource::kNone) {
    attitude_ctrl_.reset();
    motors_ = control::MotorOutput{};
  }
  // Otherwise the last motor values stand: a short gap is bridged, a long one ends in the
  // sensor-stall failsafe on a later call.
  last_tick_us_ = now;
  fill_debug(now);
}

void FlightStack::fill_debug(TimeUs now) {
  const auto& e = ekf_.state();
  const auto& att = attitude_.state();
  float* d = debug_;
  d[kDbgTime_s] = static_cast<float>(to_seconds(now));
  d[kDbgMode] = static_cast<float>(flight_.mode());
  d[kDbgFailsafes] = static_cast<float>(flight_.active_failsafes());
  d[kDbgPx] = e.p_world.x();
  d[kDbgPy] = e.p_world.y();
  d[kDbgPz] = e.p_world.z();
  d[kDbgVx] = e.v_world.x();
  d[kDbgVy] = e.v_world.y();
  d[kDbgVz] = e.v_world.z();
  d[kDbgRoll] = att.roll;
  d[kDbgPitch] = att.pitch;
  d[kDbgYaw] = e.yaw;
  d[kDbgTargetX] = flight_.target().p_world.x();
  d[kDbgTargetY] = flight_.target().p_world.y();
  d[kDbgTargetZ] = flight_.target().p_world.z();
  d[kDbgTargetYaw] = flight_.target().yaw;
  d[kDbgCmdRoll] = cmd_.roll;
  d[kDbgCmdPitch] = cmd_.pitch;
  d[kDbgCmdYawRate] = cmd_.yaw_rate;
  d[kDbgCmdGaz] = cmd_.gaz;
  for (int i = 0; i < 4; ++i) d[kDbgPwm1 + i] = motors_.pwm[i];
  d[kDbgHeightAgl] = e.height_above_ground;
  d[kDbgGround] = e.ground_height;
  d[kDbgBattery] = inputs_.battery_volts;
  d[kDbgEkfHealthy] = ekf_.health().healthy ? 1.0f : 0.0f;
  d[kDbgAttValid] = inputs_.attitude_valid ? 1.0f : 0.0f;
  d[kDbgNavPackets] = static_cast<float>(decoder_.packets() % (1u << 24));
  d[kDbgNavBadChecksum] = static_cast<float>(decoder_.bad_checksum() % (1u << 24));
  d[kDbgNavResyncs] = static_cast<float>(decoder_.resyncs() % (1u << 24));
  d[kDbgGyroBiasX] = att.gyro_bias.x();
  d[kDbgGyroBiasY] = att.gyro_bias.y();
  d[kDbgGyroBiasZ] = att.gyro_bias.z();
  std::uint32_t gated = 0;
  for (const auto& c : ekf_.health().source) gated += c.gated;
  d[kDbgEkfGated] = static_cast<float>(gated % (1u << 24));
}

}  // namespace sp::app
