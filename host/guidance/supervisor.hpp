#pragma once
// Supervised autonomy (thesis ch. 6, issue 10 §1): the drone explores, a stable target cluster
// becomes a question to the operator, "Staircase found at (x, y, z), N steps: go?", and only the
// operator's Go (or --auto-consent, in simulation and tests only, never the default) sends the
// drone there. It flies with its onboard controller, arrives and holds; the operator can land it.
// Abort is possible in every phase and always leaves the drone holding where it is.
//
//   idle --start--> exploring --stable cluster--> prompt --go--> approach --reached--> arrived
//     ^                 |  \--plan done--> not_found       |decline -> exploring       |land
//     |                 v                                   v                            v
//     +---reset--- aborted <----- abort (any phase), failsafe, emergency, timeout --- landing --> done
//
// Pure logic: step() takes the vehicle's state, the clustering and the time, and returns the
// commands to send (the service signs and sends them through the link client). No I/O, no clock.
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "firmware/link/vehicle_interface.hpp"
#include "host/guidance/approach.hpp"
#include "host/guidance/clustering.hpp"
#include "host/guidance/exploration.hpp"

namespace sp::guidance {

enum class Phase { kIdle, kExploring, kPrompt, kApproach, kArrived, kLanding, kDone, kNotFound, kAborted };
const char* phase_name(Phase p);  // "idle", "exploring", ...

// What guidance needs to know about the drone (from telemetry, our frames).
struct VehicleView {
  double t_s = 0.0;
  bool connected = false;  // telemetry arriving
  sp::link::FlightMode mode = sp::link::FlightMode::kInit;
  bool armed = false;
  bool position_valid = false;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  std::uint32_t failsafe_flags = 0;  // sp::link::failsafe bits
  bool in_air() const {
    using M = sp::link::FlightMode;
    return mode == M::kTakeoff || mode == M::kHold || mode == M::kGoto || mode == M::kLand;
  }
};

enum class ActionKind { kTakeoff, kGoto, kHold, kLand };
const char* action_name(ActionKind k);

struct Action {
  ActionKind kind = ActionKind::kHold;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();  // kGoto
  double yaw = NAN;                                   // kGoto, world [rad]
  std::string why;
};

struct Prompt {
  int id = 0;  // increases with every new question
  std::string text;  // "Staircase found at (x, y, z), N steps: go?"
  Cluster target;
  ApproachPlan plan;
};

struct SupervisorParams {
  bool auto_consent = false;  // Go without asking: simulation and tests only
  bool auto_land = false;     // land once arrived (the demo); otherwise the operator lands
  double reach_m = 0.15;      // a waypoint is reached within this distance [m]
  double reach_yaw_rad = 0.15;  // ... and this heading error (the firmware's own test is 5 deg)
  double waypoint_timeout_s = 25.0;  // abort when a waypoint is not reached in this time
  double resend_s = 3.0;      // resend the current goto when the drone is not flying it
  double takeoff_timeout_s = 15.0;
  // After the landing, the drone must have come down this close to the plan's landing point
  // (horizontally) and at its height for "landed at the top". A drone that slid off a tread or
  // was pushed down the stairs on touch-down is told as such; 0.3 m is the mission's own success
  // radius. The height allows for the detected top's own height error (up to ~0.2 m in the
  // mission table). What counts is the lowest point of the landing, not the position after the
  // disarm: on the ground the sonar's readings, and with them the estimated height, are not
  // trustworthy (in simulation the estimate jumped 1.2 m up once the motors stopped).
  double landed_within_m = 0.3;
  double landed_height_within_m = 0.25;
  ExploreParams explore;
  ApproachParams approach;
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorParams& p = {}) : p_(p) {}

  // ---- Operator (and the service's) requests; each returns false with a reason when refused.
  // Start the mission: take off if needed, then explore until stairs are found.
  bool start(const VehicleView& v, std::string& why);
  bool go(std::string& why);              // consent to the current prompt
  bool decline(std::string& why);         // "no": forget the prompt, keep exploring
  void abort(const std::string& reason);  // stop everything guidance does; the drone holds
  bool land(std::string& why);            // land where the drone is (at the goal: the mission's end)
  void reset();                           // back to idle (after done/aborted/not found)
  // The locked target changed (the operator's "Update cluster"): a pending prompt is asked again.
  void target_changed() { prompt_dirty_ = true; }

  // One step (call at ~10 Hz). `locked` is the clusterer's locked target; `seeing_targets` says
  // whether targets arrived recently (exploration dwells longer then).
  std::vector<Action> step(const VehicleView& v, const std::optional<LockedTarget>& locked, bool seeing_targets);

  Phase phase() const { return phase_; }
  const std::optional<Prompt>& prompt() const { return prompt_; }
  int prompts_issued() const { return prompts_issued_; }
  const std::string& status() const { return status_; }  // one line for the operator
  const std::optional<ApproachPlan>& plan() const { return plan_; }
  const std::vector<Waypoint>& waypoints() const { return wps_; }
  std::size_t waypoint_index() const { return wp_; }
  // Goal the drone is sent to now (for the map), if any.
  std::optional<Eigen::Vector3d> current_goal() const;
  const SupervisorParams& params() const { return p_; }
  // Done, and the drone's own position after the landing is at the landing point.
  bool landed_at_goal() const { return phase_ == Phase::kDone && landed_at_goal_; }

 private:
  void set_phase(Phase ph, const std::string& status);
  void begin_waypoints(std::vector<Waypoint> w, double t);
  // Follows wps_; returns true when the last one is done.
  bool follow(const VehicleView& v, bool seeing, std::vector<Action>& out);
  void send_current(double t, std::vector<Action>& out);

  SupervisorParams p_;
  Phase phase_ = Phase::kIdle;
  std::string status_ = "idle";
  bool taking_off_ = false;
  bool takeoff_sent_ = false;
  double phase_t_ = -1.0;
  std::vector<Waypoint> wps_;
  std::size_t wp_ = 0;
  double wp_sent_t_ = -1.0, wp_start_t_ = -1.0, wp_reached_t_ = -1.0;
  std::vector<Waypoint> explore_rest_;  // exploration waypoints left while a prompt is open
  std::optional<Prompt> prompt_;
  int prompts_issued_ = 0;
  int declined_revision_ = -1;  // the locked target the operator said no to
  bool prompt_dirty_ = false;
  bool go_pending_ = false;
  bool land_pending_ = false;
  bool abort_hold_pending_ = false;
  std::optional<ApproachPlan> plan_;
  bool landed_at_goal_ = false;
  std::optional<Eigen::Vector3d> landing_low_;  // lowest position seen while the drone was landing
  double now_ = 0.0;
  VehicleView last_;
};

}  // namespace sp::guidance
