#include "host/guidance/supervisor.hpp"

#include <cstdio>

namespace sp::guidance {
namespace {

using sp::link::FlightMode;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

bool active(Phase p) {
  return p == Phase::kExploring || p == Phase::kPrompt || p == Phase::kApproach || p == Phase::kArrived;
}

std::string failsafe_text(std::uint32_t bits) {
  std::string s;
  for (int i = 0; i < sp::link::failsafe::kCount; ++i)
    if ((bits >> i) & 1u) s += (s.empty() ? "" : ", ") + std::string(sp::link::failsafe::name(i));
  return s;
}

}  // namespace

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::kIdle: return "idle";
    case Phase::kExploring: return "exploring";
    case Phase::kPrompt: return "prompt";
    case Phase::kApproach: return "approach";
    case Phase::kArrived: return "arrived";
    case Phase::kLanding: return "landing";
    case Phase::kDone: return "done";
    case Phase::kNotFound: return "not_found";
    case Phase::kAborted: return "aborted";
  }
  return "?";
}

const char* action_name(ActionKind k) {
  switch (k) {
    case ActionKind::kTakeoff: return "takeoff";
    case ActionKind::kGoto: return "goto";
    case ActionKind::kHold: return "hold";
    case ActionKind::kLand: return "land";
  }
  return "?";
}

void Supervisor::set_phase(Phase ph, const std::string& status) {
  if (ph == Phase::kLanding && phase_ != Phase::kLanding) landing_low_.reset();
  phase_ = ph;
  status_ = status;
  phase_t_ = now_;
}

bool Supervisor::start(const VehicleView& v, std::string& why) {
  if (active(phase_) || phase_ == Phase::kLanding) {
    why = std::string("already running (") + phase_name(phase_) + ")";
    return false;
  }
  if (!v.connected) {
    why = "no telemetry from the drone";
    return false;
  }
  if (v.mode == FlightMode::kEmergency || v.mode == FlightMode::kInit) {
    why = v.mode == FlightMode::kEmergency ? "motors were cut: disarm first" : "the drone is still initialising";
    return false;
  }
  now_ = v.t_s;
  last_ = v;
  prompt_.reset();
  plan_.reset();
  declined_revision_ = -1;
  go_pending_ = land_pending_ = false;
  wps_.clear();
  wp_ = 0;
  taking_off_ = !v.in_air();
  takeoff_sent_ = false;
  set_phase(Phase::kExploring, taking_off_ ? "taking off" : "exploring");
  if (!taking_off_) begin_waypoints(plan_exploration(v.p_world, v.yaw, p_.explore), v.t_s);
  return true;
}

bool Supervisor::go(std::string& why) {
  if (phase_ != Phase::kPrompt || !prompt_) {
    why = "no staircase waiting for consent";
    return false;
  }
  go_pending_ = true;
  return true;
}

bool Supervisor::decline(std::string& why) {
  if (phase_ != Phase::kPrompt || !prompt_) {
    why = "no staircase waiting for consent";
    return false;
  }
  declined_revision_ = prompt_->id;
  prompt_.reset();
  wps_ = explore_rest_;
  wp_ = 0;
  wp_sent_t_ = wp_start_t_ = wp_reached_t_ = -1.0;
  set_phase(Phase::kExploring, "declined: exploring on");
  return true;
}

void Supervisor::abort(const std::string& reason) {
  if (active(phase_) || phase_ == Phase::kLanding) abort_hold_pending_ = last_.in_air() && phase_ != Phase::kLanding;
  go_pending_ = land_pending_ = false;
  prompt_.reset();
  taking_off_ = false;
  set_phase(Phase::kAborted, "aborted: " + reason);
}

bool Supervisor::land(std::string& why) {
  if (!last_.in_air()) {
    why = "not flying";
    return false;
  }
  land_pending_ = true;
  return true;
}

void Supervisor::reset() {
  if (active(phase_)) abort("reset");
  prompt_.reset();
  plan_.reset();
  landed_at_goal_ = false;
  wps_.clear();
  wp_ = 0;
  set_phase(Phase::kIdle, "idle");
}

std::optional<Eigen::Vector3d> Supervisor::current_goal() const {
  if ((phase_ == Phase::kExploring || phase_ == Phase::kApproach) && wp_ < wps_.size()) return wps_[wp_].p_world;
  if (phase_ == Phase::kArrived && plan_) return plan_->hover;
  if (phase_ == Phase::kLanding && plan_) return plan_->land_point;
  return std::nullopt;
}

void Supervisor::begin_waypoints(std::vector<Waypoint> w, double t) {
  wps_ = std::move(w);
  wp_ = 0;
  wp_sent_t_ = wp_start_t_ = wp_reached_t_ = -1.0;
  (void)t;
}

void Supervisor::send_current(double t, std::vector<Action>& out) {
  const Waypoint& w = wps_[wp_];
  Action a;
  a.kind = ActionKind::kGoto;
  a.p_world = w.p_world;
  a.yaw = w.yaw;
  a.why = w.label;
  out.push_back(a);
  wp_sent_t_ = t;
  if (wp_start_t_ < 0) wp_start_t_ = t;
}

bool Supervisor::follow(const VehicleView& v, bool seeing, std::vector<Action>& out) {
  if (wp_ >= wps_.size()) return true;
  if (wp_sent_t_ < 0) send_current(v.t_s, out);
  const Waypoint& w = wps_[wp_];
  if (wp_reached_t_ < 0) {
    const double d = (v.p_world - w.p_world).norm();
    const double e = std::abs(wrap(v.yaw - w.yaw));
    if (d < p_.reach_m && e < p_.reach_yaw_rad) {
      wp_reached_t_ = v.t_s;
    } else if (v.t_s - wp_start_t_ > p_.waypoint_timeout_s) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "waypoint '%s' not reached in %.0f s (%.2f m, %.0f deg off)", w.label,
                    p_.waypoint_timeout_s, d, e * 57.2957795);
      abort(buf);
      return false;
    } else if (v.t_s - wp_sent_t_ > p_.resend_s && v.mode != FlightMode::kGoto) {
      send_current(v.t_s, out);  // refused, lost, or finished early by the drone's own test
    }
  }
  if (wp_reached_t_ >= 0) {
    const double dwell = w.extend_while_seeing && seeing ? std::max(w.dwell_s, p_.explore.dwell_max_s) : w.dwell_s;
    if (v.t_s - wp_reached_t_ >= dwell) {
      ++wp_;
      wp_sent_t_ = wp_start_t_ = wp_reached_t_ = -1.0;
      if (wp_ < wps_.size()) send_current(v.t_s, out);
    }
  }
  return wp_ >= wps_.size();
}

std::vector<Action> Supervisor::step(const VehicleView& v, const std::optional<LockedTarget>& locked, bool seeing) {
  std::vector<Action> out;
  now_ = v.t_s;
  last_ = v;
  if (active(phase_) || phase_ == Phase::kLanding) {
    if (v.mode == FlightMode::kEmergency) abort("motors cut (emergency)");
    else if (!v.connected) abort("telemetry lost");
    else if (v.failsafe_flags != 0 && phase_ != Phase::kLanding) abort("failsafe: " + failsafe_text(v.failsafe_flags));
  }
  if (abort_hold_pending_) {
    abort_hold_pending_ = false;
    if (v.in_air() && v.mode != FlightMode::kLand) out.push_back(Action{ActionKind::kHold, {}, NAN, "abort"});
  }
  if (land_pending_) {
    land_pending_ = false;
    if (v.in_air()) {
      const bool at_goal = phase_ == Phase::kArrived;
      out.push_back(Action{ActionKind::kLand, {}, NAN, at_goal ? "land at the top" : "operator land"});
      prompt_.reset();
      set_phase(Phase::kLanding, at_goal ? "landing at the top" : "landing");
      if (!at_goal) plan_.reset();
      return out;
    }
  }
  switch (phase_) {
    case Phase::kExploring: {
      if (taking_off_) {
        if (!takeoff_sent_) {
          out.push_back(Action{ActionKind::kTakeoff, {}, NAN, "mission start"});
          takeoff_sent_ = true;
        }
        if (v.mode == FlightMode::kHold && v.position_valid) {
          taking_off_ = false;
          status_ = "exploring";
          begin_waypoints(plan_exploration(v.p_world, v.yaw, p_.explore), v.t_s);
        } else if (v.t_s - phase_t_ > p_.takeoff_timeout_s) {
          abort("take-off did not complete");
        }
        break;
      }
      if (locked && locked->revision != declined_revision_) {
        Prompt pr;
        pr.id = ++prompts_issued_;
        pr.target = locked->cluster;
        pr.plan = plan_approach(pr.target, v.p_world, v.yaw, p_.approach);
        char buf[200];
        const Eigen::Vector3d& t = pr.target.mean;
        if (pr.target.steps >= 0)
          std::snprintf(buf, sizeof buf, "Staircase found at (%.2f, %.2f, %.2f), %d steps: go?", t.x(), t.y(), t.z(), pr.target.steps);
        else
          std::snprintf(buf, sizeof buf, "Staircase found at (%.2f, %.2f, %.2f), steps unknown: go?", t.x(), t.y(), t.z());
        pr.text = buf;
        prompt_ = pr;
        declined_revision_ = locked->revision;  // one question per lock
        explore_rest_.assign(wps_.begin() + static_cast<std::ptrdiff_t>(std::min(wp_, wps_.size())), wps_.end());
        out.push_back(Action{ActionKind::kHold, {}, NAN, "staircase found: waiting for the operator"});
        set_phase(Phase::kPrompt, pr.text);
        break;
      }
      if (follow(v, seeing, out) && phase_ == Phase::kExploring) {
        set_phase(Phase::kNotFound, "explored: no staircase found");
        if (p_.auto_land && v.in_air()) out.push_back(Action{ActionKind::kLand, {}, NAN, "nothing found"});
      }
      break;
    }
    case Phase::kPrompt: {
      if (prompt_dirty_ && locked) {
        prompt_dirty_ = false;
        prompt_->id = ++prompts_issued_;
        prompt_->target = locked->cluster;
        declined_revision_ = locked->revision;
        const Eigen::Vector3d& t = prompt_->target.mean;
        char buf[200];
        std::snprintf(buf, sizeof buf, "Staircase found at (%.2f, %.2f, %.2f), %d steps: go?", t.x(), t.y(), t.z(), prompt_->target.steps);
        prompt_->text = buf;
        status_ = prompt_->text;
      }
      if (p_.auto_consent || go_pending_) {
        go_pending_ = false;
        plan_ = plan_approach(prompt_->target, v.p_world, v.yaw, p_.approach);
        begin_waypoints(plan_->waypoints, v.t_s);
        prompt_.reset();
        set_phase(Phase::kApproach, p_.auto_consent ? "approach (auto-consent)" : "approach (operator consent)");
        follow(v, false, out);
      }
      break;
    }
    case Phase::kApproach:
      if (follow(v, false, out) && phase_ == Phase::kApproach) set_phase(Phase::kArrived, "arrived: holding above the top");
      break;
    case Phase::kArrived:
      if (p_.auto_land) {
        out.push_back(Action{ActionKind::kLand, {}, NAN, "land at the top (auto)"});
        set_phase(Phase::kLanding, "landing at the top");
      }
      break;
    case Phase::kLanding:
      if (v.mode == FlightMode::kLand && v.position_valid && (!landing_low_ || v.p_world.z() < landing_low_->z()))
        landing_low_ = v.p_world;
      if (v.in_air() && v.mode != FlightMode::kLand && v.t_s - phase_t_ > p_.resend_s) {
        out.push_back(Action{ActionKind::kLand, {}, NAN, "land (again)"});
        phase_t_ = v.t_s;
      }
      if (v.mode == FlightMode::kDisarmed || v.mode == FlightMode::kArmed) {
        if (!plan_) {
          set_phase(Phase::kIdle, "landed");
          break;
        }
        const Eigen::Vector3d d = landing_low_.value_or(v.p_world) - plan_->land_point;
        const double off = d.head<2>().norm();
        landed_at_goal_ = off <= p_.landed_within_m && std::abs(d.z()) <= p_.landed_height_within_m;
        if (landed_at_goal_) {
          set_phase(Phase::kDone, "landed at the top");
        } else {
          char buf[200];
          std::snprintf(buf, sizeof buf, "landed, but not at the top: %.2f m from the landing point, %.2f m %s it", off,
                        std::abs(d.z()), d.z() < 0 ? "below" : "above");
          set_phase(Phase::kDone, buf);
        }
      }
      break;
    case Phase::kIdle:
    case Phase::kDone:
    case Phase::kNotFound:
    case Phase::kAborted:
      break;
  }
  return out;
}

}  // namespace sp::guidance
