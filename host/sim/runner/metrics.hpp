#pragma once
// Flight-quality figures of a run, from per-tick samples of truth and the firmware's own record.
// Definitions (docs/simulator.md, "Report"):
//   hover error   |p_true - target| while holding a setpoint: flying (hold, goto, external) with
//                 the target unchanged for at least hold_settle_s;
//   path error    distance from p_true to the commanded path: during a goto, the segment from
//                 the previous target to the goto's target; during hold, the target point;
//   step response per goto: overshoot = max progress beyond the target along the step direction,
//                 as a fraction of the step length; settling = time from the goto until p_true
//                 stays within max(10 % of the step, 0.05 m) of the target (to the goto's end).
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace sp::sim {

struct FlightSample {
  double t = 0.0;
  int mode = 0;                    // control::FlightMode
  Eigen::Vector3d p_true = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_est = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_true = Eigen::Vector3d::Zero();  // world frame
  Eigen::Vector3d v_est = Eigen::Vector3d::Zero();   // the EKF's, world frame
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
};

struct MetricsOptions {
  double hold_settle_s = 3.0;
};

// Adds hover_rmse_m, path_rmse_m, path_max_error_m, steps[], max_overshoot_frac,
// max_settling_s, estimator.{position_rmse_m, height_rmse_m, velocity_xy_rmse_m_s} to `report`.
void compute_flight_metrics(const std::vector<FlightSample>& samples, const MetricsOptions& opt, nlohmann::json& report);

}  // namespace sp::sim
