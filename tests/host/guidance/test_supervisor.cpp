// Supervised autonomy against a small kinematic stand-in of the drone (it flies every goto at
// 1 m/s, turns at 90 deg/s, takes off to 1 m and lands at 0.5 m/s): the phases, the operator's
// consent, abort in every phase, failsafes and refusals.
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "host/guidance/supervisor.hpp"

using namespace sp::guidance;
using sp::link::FlightMode;

namespace {

struct FakeDrone {
  VehicleView v;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double target_yaw = 0.0;
  bool frozen = false;  // ignores gotos (a drone that refuses)
  int gotos = 0, holds = 0, lands = 0, takeoffs = 0;
  double ground_z = 0.0;
  Eigen::Vector3d land_drift = Eigen::Vector3d::Zero();  // horizontal drift while landing [m/s]
  double disarm_z_jump = 0.0;  // the estimated height after the disarm (sonar on the ground)

  FakeDrone() {
    v.connected = true;
    v.mode = FlightMode::kDisarmed;
    v.position_valid = true;
  }
  void apply(const std::vector<Action>& acts) {
    for (const Action& a : acts) {
      switch (a.kind) {
        case ActionKind::kTakeoff:
          ++takeoffs;
          v.mode = FlightMode::kTakeoff;
          target = v.p_world + Eigen::Vector3d(0, 0, 1);
          target_yaw = v.yaw;
          break;
        case ActionKind::kGoto:
          ++gotos;
          if (frozen) break;
          v.mode = FlightMode::kGoto;
          target = a.p_world;
          target_yaw = std::isfinite(a.yaw) ? a.yaw : v.yaw;
          break;
        case ActionKind::kHold:
          ++holds;
          v.mode = FlightMode::kHold;
          target = v.p_world;
          target_yaw = v.yaw;
          break;
        case ActionKind::kLand:
          ++lands;
          v.mode = FlightMode::kLand;
          break;
      }
    }
  }
  void advance(double dt) {
    v.t_s += dt;
    if (v.mode == FlightMode::kLand) {
      v.p_world += land_drift * dt;
      v.p_world.z() = std::max(ground_z, v.p_world.z() - 0.5 * dt);
      if (v.p_world.z() <= ground_z) {
        v.mode = FlightMode::kDisarmed;
        v.p_world.z() += disarm_z_jump;
      }
      return;
    }
    if (!v.in_air()) return;
    const Eigen::Vector3d d = target - v.p_world;
    const double step = 1.0 * dt;
    v.p_world = d.norm() <= step ? target : Eigen::Vector3d(v.p_world + d.normalized() * step);
    const double e = std::atan2(std::sin(target_yaw - v.yaw), std::cos(target_yaw - v.yaw));
    const double ys = 1.5708 * dt;
    v.yaw = std::abs(e) <= ys ? target_yaw : v.yaw + std::copysign(ys, e);
    if ((v.p_world - target).norm() < 1e-9 && std::abs(e) < 1e-9 &&
        (v.mode == FlightMode::kGoto || v.mode == FlightMode::kTakeoff))
      v.mode = FlightMode::kHold;
  }
};

LockedTarget target_at(const Eigen::Vector3d& p, int steps = 8) {
  LockedTarget l;
  l.cluster.mean = p;
  l.cluster.steps = steps;
  l.cluster.ascent_world = Eigen::Vector3d::UnitX();
  l.revision = 1;
  return l;
}

// Runs the loop at 10 Hz until `until` holds or `max_s` passes; `locked` may change with time.
void run(Supervisor& s, FakeDrone& d, double max_s, const std::function<bool()>& until,
         const std::function<std::optional<LockedTarget>(double)>& locked = [](double) { return std::nullopt; }) {
  for (double t = 0; t < max_s && !until(); t += 0.1) {
    d.apply(s.step(d.v, locked(d.v.t_s), false));
    d.advance(0.1);
  }
}

// The auto-consent, auto-land mission of simulation and tests: the staircase top appears at
// 4 s; runs until done (or 60 s).
SupervisorParams auto_mission() {
  SupervisorParams p;
  p.auto_consent = true;
  p.auto_land = true;
  return p;
}
void fly_auto_mission(Supervisor& s, FakeDrone& d, const Eigen::Vector3d& top, int steps) {
  std::string why;
  ASSERT_TRUE(s.start(d.v, why)) << why;
  auto locked = [&](double t) -> std::optional<LockedTarget> {
    if (t < 4.0) return std::nullopt;
    return target_at(top, steps);
  };
  run(s, d, 60, [&] { return s.phase() == Phase::kDone; }, locked);
}

}  // namespace

TEST(Supervisor, AutoConsentIsOffByDefault) {
  const SupervisorParams p;
  EXPECT_FALSE(p.auto_consent);
  EXPECT_FALSE(p.auto_land);
}

TEST(Supervisor, PromptWaitsForTheOperatorThenFliesToTheTopAndHolds) {
  Supervisor s;
  FakeDrone d;
  std::string why;
  ASSERT_TRUE(s.start(d.v, why)) << why;
  run(s, d, 5, [&] { return s.phase() == Phase::kExploring && d.v.mode == FlightMode::kHold && d.gotos > 0; });
  EXPECT_EQ(d.takeoffs, 1);
  const Eigen::Vector3d top(3.96, 0.0, 1.36);
  auto locked = [&](double t) -> std::optional<LockedTarget> {
    if (t < 8.0) return std::nullopt;
    return target_at(top);
  };
  run(s, d, 20, [&] { return s.phase() == Phase::kPrompt; }, locked);
  ASSERT_EQ(s.phase(), Phase::kPrompt);
  ASSERT_TRUE(s.prompt().has_value());
  EXPECT_EQ(s.prompt()->text, "Staircase found at (3.96, 0.00, 1.36), 8 steps: go?");
  EXPECT_EQ(s.prompts_issued(), 1);
  // Without consent nothing moves the drone, however long we wait.
  const int gotos = d.gotos;
  const Eigen::Vector3d p_wait = d.v.p_world;
  run(s, d, 60, [] { return false; }, locked);
  EXPECT_EQ(s.phase(), Phase::kPrompt);
  EXPECT_EQ(d.gotos, gotos);
  EXPECT_LT((d.v.p_world - p_wait).norm(), 1e-9);
  EXPECT_EQ(s.prompts_issued(), 1);  // one question per lock
  ASSERT_TRUE(s.go(why)) << why;
  run(s, d, 30, [&] { return s.phase() == Phase::kArrived; }, locked);
  ASSERT_EQ(s.phase(), Phase::kArrived);
  // Above the landing point: 0.15 m past the edge, 0.6 m above it.
  EXPECT_NEAR((d.v.p_world - Eigen::Vector3d(4.11, 0.0, 1.96)).norm(), 0.0, 0.15);
  EXPECT_NEAR(d.v.yaw, 0.0, 0.15);  // facing up the stairs
  // It holds there: no landing without the operator.
  run(s, d, 10, [] { return false; }, locked);
  EXPECT_EQ(s.phase(), Phase::kArrived);
  EXPECT_EQ(d.lands, 0);
  d.ground_z = 1.36;
  ASSERT_TRUE(s.land(why));
  run(s, d, 10, [&] { return s.phase() == Phase::kDone; }, locked);
  EXPECT_EQ(s.phase(), Phase::kDone);
  EXPECT_EQ(d.lands, 1);
  EXPECT_NEAR((d.v.p_world - Eigen::Vector3d(4.11, 0.0, 1.36)).norm(), 0.0, 0.15);
  EXPECT_TRUE(s.landed_at_goal());
  EXPECT_EQ(s.status(), "landed at the top");
}

TEST(Supervisor, ALandingThatEndsDownTheStairsIsNotCalledAtTheTop) {
  // As in the 35-degree off-axis scene: the drone touched a tread, slid back off it and came
  // down on the floor 1.4 m away. Its own position says so; the mission must not claim the top.
  Supervisor s(auto_mission());
  FakeDrone d;
  d.ground_z = 0.0;  // the floor, not the tread the plan lands on
  d.land_drift = Eigen::Vector3d(-0.6, -0.3, 0.0);
  fly_auto_mission(s, d, Eigen::Vector3d(2.5, 1.0, 0.6), 3);
  ASSERT_EQ(s.phase(), Phase::kDone);
  EXPECT_FALSE(s.landed_at_goal());
  EXPECT_NE(s.status().find("not at the top"), std::string::npos) << s.status();
  EXPECT_NE(s.status().find("below"), std::string::npos) << s.status();
  // Reset forgets it.
  s.reset();
  EXPECT_FALSE(s.landed_at_goal());
}

TEST(Supervisor, AHeightThatJumpsAfterTheDisarmDoesNotUndoALandingAtTheTop) {
  // In simulation the estimated height jumped 1.2 m up once the drone stood on the top and its
  // motors stopped (the sonar on the ground); the landing itself was 7 cm from the top.
  Supervisor s(auto_mission());
  FakeDrone d;
  d.ground_z = 1.0;
  d.disarm_z_jump = 1.2;
  fly_auto_mission(s, d, Eigen::Vector3d(2.5, 1.0, 1.0), 6);
  ASSERT_EQ(s.phase(), Phase::kDone);
  EXPECT_GT(d.v.p_world.z(), 2.1) << "the fake's jump happened";
  EXPECT_TRUE(s.landed_at_goal()) << s.status();
  EXPECT_EQ(s.status(), "landed at the top");
}

TEST(Supervisor, AutoConsentGoesAndLandsWithoutAsking) {
  Supervisor s(auto_mission());
  FakeDrone d;
  d.ground_z = 1.0;
  fly_auto_mission(s, d, Eigen::Vector3d(2.5, 1.0, 1.0), 6);
  EXPECT_EQ(s.phase(), Phase::kDone);
  EXPECT_EQ(s.prompts_issued(), 1);
  EXPECT_NEAR(d.v.p_world.x(), 2.65, 0.15);
}

TEST(Supervisor, AbortInEveryPhaseHoldsAndStopsCommanding) {
  for (Phase target_phase : {Phase::kExploring, Phase::kPrompt, Phase::kApproach, Phase::kArrived}) {
    SCOPED_TRACE(phase_name(target_phase));
    Supervisor s;
    FakeDrone d;
    std::string why;
    ASSERT_TRUE(s.start(d.v, why));
    auto locked = [](double t) -> std::optional<LockedTarget> {
      if (t < 6.0) return std::nullopt;
      return target_at(Eigen::Vector3d(3.0, 0.0, 1.2));
    };
    run(s, d, 60, [&] {
      if (s.phase() == Phase::kPrompt && target_phase != Phase::kPrompt) {
        std::string w;
        s.go(w);
      }
      return s.phase() == target_phase && d.v.in_air() && d.v.t_s > 3.0;
    }, locked);
    ASSERT_EQ(s.phase(), target_phase);
    const int holds = d.holds;
    s.abort("operator");
    EXPECT_EQ(s.phase(), Phase::kAborted);
    d.apply(s.step(d.v, locked(d.v.t_s), false));
    EXPECT_EQ(d.holds, holds + 1);
    const int gotos = d.gotos;
    run(s, d, 20, [] { return false; }, locked);
    EXPECT_EQ(d.gotos, gotos);
    EXPECT_EQ(s.phase(), Phase::kAborted);
    EXPECT_FALSE(s.go(why));
  }
}

TEST(Supervisor, FailsafeEmergencyAndLostTelemetryAbort) {
  struct Case {
    const char* name;
    std::function<void(FakeDrone&)> upset;
    const char* status;
  } cases[] = {
      {"failsafe", [](FakeDrone& d) { d.v.failsafe_flags = sp::link::failsafe::kLinkLost; }, "aborted: failsafe: LINK LOST"},
      {"emergency", [](FakeDrone& d) { d.v.mode = FlightMode::kEmergency; }, "aborted: motors cut (emergency)"},
      {"telemetry", [](FakeDrone& d) { d.v.connected = false; }, "aborted: telemetry lost"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Supervisor s;
    FakeDrone d;
    std::string why;
    ASSERT_TRUE(s.start(d.v, why));
    run(s, d, 4, [] { return false; });
    ASSERT_EQ(s.phase(), Phase::kExploring);
    c.upset(d);
    const auto acts = s.step(d.v, std::nullopt, false);
    EXPECT_EQ(s.phase(), Phase::kAborted);
    EXPECT_EQ(s.status(), c.status);
    for (const Action& a : acts) EXPECT_NE(a.kind, ActionKind::kGoto);
  }
}

TEST(Supervisor, DeclineKeepsExploringAndDoesNotAskAgainForTheSameLock) {
  Supervisor s;
  FakeDrone d;
  std::string why;
  ASSERT_TRUE(s.start(d.v, why));
  auto locked = [](double t) -> std::optional<LockedTarget> {
    if (t < 4.0) return std::nullopt;
    return target_at(Eigen::Vector3d(3.0, 0.0, 1.2));
  };
  run(s, d, 20, [&] { return s.phase() == Phase::kPrompt; }, locked);
  ASSERT_EQ(s.phase(), Phase::kPrompt);
  ASSERT_TRUE(s.decline(why));
  EXPECT_EQ(s.phase(), Phase::kExploring);
  const int gotos = d.gotos;
  run(s, d, 10, [] { return false; }, locked);
  EXPECT_EQ(s.prompts_issued(), 1);
  EXPECT_GT(d.gotos, gotos);  // the scan went on
  // A new lock (the operator's Update cluster, or a fresh cluster after a reset) asks again.
  auto relocked = [](double) -> std::optional<LockedTarget> {
    LockedTarget l = target_at(Eigen::Vector3d(3.1, 0.0, 1.2));
    l.revision = 2;
    return l;
  };
  run(s, d, 2, [&] { return s.phase() == Phase::kPrompt; }, relocked);
  EXPECT_EQ(s.phase(), Phase::kPrompt);
  EXPECT_EQ(s.prompts_issued(), 2);
}

TEST(Supervisor, ExplorationWithoutStairsEndsWithoutAPrompt) {
  SupervisorParams p;
  p.auto_consent = true;
  p.auto_land = true;
  Supervisor s(p);
  FakeDrone d;
  std::string why;
  ASSERT_TRUE(s.start(d.v, why));
  run(s, d, 300, [&] { return s.phase() == Phase::kNotFound && !d.v.in_air(); });
  EXPECT_EQ(s.phase(), Phase::kNotFound);
  EXPECT_EQ(s.prompts_issued(), 0);
  EXPECT_EQ(d.lands, 1);
  // The plan: look ahead, 2 sway points, 12 headings, 2 x 3 lateral, back = 22 gotos at least.
  EXPECT_GE(d.gotos, 22);
}

TEST(Supervisor, AWaypointNeverReachedAborts) {
  Supervisor s;
  FakeDrone d;
  std::string why;
  ASSERT_TRUE(s.start(d.v, why));
  run(s, d, 5, [&] { return d.v.mode == FlightMode::kHold; });
  d.frozen = true;
  d.v.p_world.x() += 1.0;  // away from the first waypoint; the drone ignores gotos from now on
  run(s, d, 40, [&] { return s.phase() == Phase::kAborted; });
  EXPECT_EQ(s.phase(), Phase::kAborted);
  EXPECT_NE(s.status().find("not reached"), std::string::npos) << s.status();
  EXPECT_GT(d.gotos, 2);  // it resent the goto before giving up
}

TEST(Supervisor, StartIsRefusedWithoutTelemetryOrAfterEmergency) {
  Supervisor s;
  FakeDrone d;
  std::string why;
  d.v.connected = false;
  EXPECT_FALSE(s.start(d.v, why));
  EXPECT_EQ(why, "no telemetry from the drone");
  d.v.connected = true;
  d.v.mode = FlightMode::kEmergency;
  EXPECT_FALSE(s.start(d.v, why));
  d.v.mode = FlightMode::kDisarmed;
  EXPECT_TRUE(s.start(d.v, why));
  EXPECT_FALSE(s.start(d.v, why));  // already running
  EXPECT_FALSE(s.go(why));          // nothing to consent to
}
