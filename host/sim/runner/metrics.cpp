#include "host/sim/runner/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/control/flight_manager.hpp"

namespace sp::sim {
namespace {

using control::FlightMode;

double dist_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 < 1e-12) return (p - a).norm();
  const double u = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return (p - (a + u * ab)).norm();
}

double rms(double sum_sq, std::size_t n) { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }

}  // namespace

void compute_flight_metrics(const std::vector<FlightSample>& s, const MetricsOptions& opt, nlohmann::json& report) {
  double hover_sq = 0, path_sq = 0, path_max = 0, est_sq = 0, est_z_sq = 0, est_vxy_sq = 0;
  std::size_t hover_n = 0, path_n = 0, est_n = 0;
  double hold_since = -1;
  Eigen::Vector3d seg_start = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_target = Eigen::Vector3d::Zero();
  bool have_target = false;

  struct Step {
    double t0 = 0, t_end = 0;
    Eigen::Vector3d from, to;
    double max_progress = 0;
    double settled_at = -1;
    bool open = true;
  };
  std::vector<Step> steps;

  for (const auto& x : s) {
    const bool flying = x.mode == static_cast<int>(FlightMode::kHold) || x.mode == static_cast<int>(FlightMode::kGoto) ||
                        x.mode == static_cast<int>(FlightMode::kExternal);
    if (flying) {
      est_sq += (x.p_est - x.p_true).squaredNorm();
      est_z_sq += (x.p_est.z() - x.p_true.z()) * (x.p_est.z() - x.p_true.z());
      est_vxy_sq += (x.v_est - x.v_true).head<2>().squaredNorm();
      ++est_n;
    }
    // A new target starts a new path segment (and, if it is a goto, a step).
    if (flying && (!have_target || (x.target - last_target).norm() > 1e-4)) {
      if (have_target) {
        if (!steps.empty() && steps.back().open) {
          steps.back().open = false;
          steps.back().t_end = x.t;
        }
        Step st;
        st.t0 = x.t;
        st.from = last_target;
        st.to = x.target;
        if ((st.to - st.from).norm() > 0.05) steps.push_back(st);
        seg_start = last_target;
      } else {
        seg_start = x.target;
      }
      last_target = x.target;
      have_target = true;
      hold_since = x.t;
    }
    if (!flying) hold_since = -1;
    if (flying && hold_since < 0) hold_since = x.t;
    if (flying && hold_since >= 0 && x.t - hold_since >= opt.hold_settle_s) {
      hover_sq += (x.p_true - x.target).squaredNorm();
      ++hover_n;
    }
    if (flying && have_target) {
      const double e = x.mode == static_cast<int>(FlightMode::kGoto) ? dist_to_segment(x.p_true, seg_start, x.target)
                                                                      : (x.p_true - x.target).norm();
      path_sq += e * e;
      path_max = std::max(path_max, e);
      ++path_n;
    }
    if (!steps.empty() && steps.back().open) {
      Step& st = steps.back();
      const Eigen::Vector3d d = st.to - st.from;
      const double len = d.norm();
      const double progress = (x.p_true - st.from).dot(d / len);
      st.max_progress = std::max(st.max_progress, progress);
      const double band = std::max(0.1 * len, 0.05);
      const bool inside = (x.p_true - st.to).norm() <= band;
      if (inside && st.settled_at < 0) st.settled_at = x.t;
      if (!inside) st.settled_at = -1;
      if (!flying) {
        st.open = false;
        st.t_end = x.t;
      }
    }
  }
  if (!steps.empty() && steps.back().open && !s.empty()) steps.back().t_end = s.back().t;

  report["hover_rmse_m"] = rms(hover_sq, hover_n);
  report["hover_samples"] = hover_n;
  report["path_rmse_m"] = rms(path_sq, path_n);
  report["path_max_error_m"] = path_max;
  nlohmann::json js = nlohmann::json::array();
  double max_over = 0, max_settle = 0;
  bool all_settled = true;
  for (const auto& st : steps) {
    const double len = (st.to - st.from).norm();
    const double over = std::max(0.0, st.max_progress - len) / len;
    const double settle = st.settled_at >= 0 ? st.settled_at - st.t0 : -1.0;
    max_over = std::max(max_over, over);
    if (settle < 0) all_settled = false;
    else max_settle = std::max(max_settle, settle);
    js.push_back({{"t", st.t0}, {"from", {st.from.x(), st.from.y(), st.from.z()}}, {"to", {st.to.x(), st.to.y(), st.to.z()}},
                  {"size_m", len}, {"overshoot_frac", over}, {"settling_s", settle}});
  }
  report["steps"] = js;
  report["max_overshoot_frac"] = max_over;
  report["max_settling_s"] = all_settled ? max_settle : -1.0;
  report["estimator"] = {{"position_rmse_m", rms(est_sq, est_n)}, {"height_rmse_m", rms(est_z_sq, est_n)},
                         {"velocity_xy_rmse_m_s", rms(est_vxy_sq, est_n)}};
}

}  // namespace sp::sim
