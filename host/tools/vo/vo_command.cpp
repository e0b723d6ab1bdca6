// stairpilot vo: the onboard vision (firmware/vision: optical flow, SLAM, scale, fusion) run on
// the host over a recorded sequence, writing the camera trajectory in TUM format.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "firmware/vision/pipeline_calls.hpp"
#include "firmware/vision/vision_pipeline.hpp"
#include "host/common/cli_support.hpp"
#include "host/sim/render/sequence.hpp"
#include "host/sim/render/uyvy.hpp"
#include "host/tools/vo/vo_input.hpp"

namespace {

using sp::tools::vo::VoFrame;
using sp::tools::vo::VoInput;
namespace vision = sp::vision;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Sonar stand-in for simulated sequences: the true range to the surface under the bottom camera
// (median depth of the central 9 x 9 pixels of the recorded depth image, which is z along the
// optical axis), plus 1 cm of Gaussian noise.
bool sonar_range(const std::string& depth_path, double* range) {
  const cv::Mat mm = cv::imread(depth_path, cv::IMREAD_UNCHANGED);
  if (mm.empty() || mm.type() != CV_16UC1) return false;
  std::vector<double> v;
  const int cx = mm.cols / 2, cy = mm.rows / 2;
  for (int y = cy - 4; y <= cy + 4; ++y)
    for (int x = cx - 4; x <= cx + 4; ++x)
      if (mm.at<std::uint16_t>(y, x) > 0) v.push_back(mm.at<std::uint16_t>(y, x) * 1e-3);
  if (v.size() < 10) return false;
  *range = median(v);
  return true;
}

struct FrameRef {
  double t_capture;
  bool bottom;
  std::size_t index;
};

}  // namespace

int vo_command(int argc, char** argv) {
  CLI::App app{
      "Runs the drone's vision (firmware/vision: bottom-camera optical flow, front-camera SLAM, monocular scale) "
      "over a recorded sequence and writes the front camera's trajectory in TUM format (t x y z qx qy qz qw: "
      "camera centre and orientation, camera x right, y down, z forward) in the SLAM map frame, one line per "
      "tracked frame. With --format sim the navigation the drone would have is used: its recorded EKF estimates "
      "(attitude, position, velocity; estimates.csv) and, as a stand-in for the sonar, the true range under the "
      "bottom camera from the recorded depth (+1 cm noise); never the true pose. kitti and euroc run on the images "
      "alone (scale arbitrary). docs/slam.md has the details.",
      "vo"};
  std::string seq_dir, format = "sim", out_path, metric_path, flow_path, frames_path, report_path, calls_path;
  int max_frames = 0;
  double start_s = 0.0;
  bool no_nav = false, threaded = false, no_flow = false;
  int max_tracks = 0;
  std::vector<float> pair_weights;
  app.add_option("--sequence", seq_dir, "sequence folder")->required();
  app.add_option("--format", format, "sim | kitti | euroc (default sim)")
      ->check(CLI::IsMember({"sim", "kitti", "euroc"}));
  app.add_option("--out", out_path, "trajectory to write (TUM format, map frame)")->required();
  app.add_option("--metric-out", metric_path, "also the trajectory in the world frame in metres (sim: scale applied)");
  app.add_option("--flow-out", flow_path, "sim: bottom-camera velocities CSV (t,vx,vy,sigma,status,height,inliers)");
  app.add_option("--frames-out", frames_path,
                 "per front frame: t,state,tracks,map_tracks,inliers,rms_px,keyframe,map_epoch,yaw_deg (CSV)");
  app.add_option("--report", report_path, "JSON summary (default: stdout)");
  app.add_option("--max-frames", max_frames, "stop after this many front frames (0: all)")->check(CLI::NonNegativeNumber);
  app.add_option("--start", start_s, "skip frames before this time [s]")->check(CLI::NonNegativeNumber);
  app.add_option("--max-tracks", max_tracks, "SLAM tracks per frame (default: the firmware's)")->check(CLI::Range(16, 400));
  app.add_option("--pair-weights", pair_weights,
                 "scale pairs: weights of x/y and z, e.g. 1,1 (default: the thesis's 0.05,3; docs/slam.md)")
      ->delimiter(',')
      ->expected(2)
      ->check(CLI::Range(0.001, 1000.0));
  app.add_flag("--no-nav", no_nav, "sim: ignore the navigation (vision only, like kitti/euroc)");
  app.add_flag("--no-flow", no_flow, "sim: do not run the bottom-camera flow");
  app.add_option("--record-calls", calls_path,
                 "also record every call into the vision pipeline there (firmware/vision/pipeline_calls.hpp), for "
                 "vo_replay on another build (the drone's under qemu-arm)");
  app.add_flag("--threaded", threaded, "map on a worker thread as on the drone (results then depend on timing)");
  if (const int rc = sp::cli::parse(app, argc, argv); rc >= 0) return rc;

  VoInput in;
  std::string error;
  bool ok = false;
  if (format == "sim") ok = sp::tools::vo::read_sim(seq_dir, in, error);
  else if (format == "kitti") ok = sp::tools::vo::read_kitti(seq_dir, in, error);
  else ok = sp::tools::vo::read_euroc(seq_dir, in, error);
  if (!ok) return sp::cli::bad_input("vo", error);
  if (no_nav) in.nav.clear();
  if (no_flow) in.has_bottom = false;
  // Image size from the first frame where the format does not say it.
  const cv::Mat first = cv::imread(in.front_frames.front().image, cv::IMREAD_GRAYSCALE);
  if (first.empty()) return sp::cli::bad_input("vo", "cannot read image '" + in.front_frames.front().image + "'");
  if (in.front.width == 0) {
    in.front.width = first.cols;
    in.front.height = first.rows;
  }
  if (first.cols != in.front.width || first.rows != in.front.height)
    return sp::cli::bad_input("vo", "image '" + in.front_frames.front().image + "' is " + std::to_string(first.cols) + "x" +
                                        std::to_string(first.rows) + ", the calibration says " +
                                        std::to_string(in.front.width) + "x" + std::to_string(in.front.height));
  if (!in.front.valid() || in.front.width > vision::kMaxWidth || in.front.height > vision::kMaxHeight)
    return sp::cli::bad_input("vo", "camera of '" + seq_dir + "' is not usable (size up to 1280x720, positive focal lengths)");
  if (in.has_bottom && (in.bottom.width != vision::OpticalFlow::kWidth || in.bottom.height != vision::OpticalFlow::kHeight))
    in.has_bottom = false;

  vision::PipelineConfig cfg;
  cfg.slam.camera = in.front;
  cfg.slam.R_body_cam = in.R_body_front;
  cfg.slam.p_body_cam = in.p_body_front;
  if (max_tracks > 0) cfg.slam.max_tracks = max_tracks;
  cfg.image_delay_s = static_cast<float>(in.image_delay_s);
  cfg.enable_flow = in.has_bottom;
  if (pair_weights.size() == 2) cfg.pairs.weights = Eigen::Vector3f(pair_weights[0], pair_weights[0], pair_weights[1]);
  if (in.has_bottom) cfg.flow.camera = in.bottom;
  auto pipe = std::make_unique<vision::VisionPipeline>(
      cfg, threaded ? vision::VisionPipeline::Mode::kThreaded : vision::VisionPipeline::Mode::kSynchronous);

  // One time line of front and bottom frames, in capture order.
  std::vector<FrameRef> order;
  int front_count = 0;
  for (std::size_t i = 0; i < in.front_frames.size(); ++i) {
    if (in.front_frames[i].t_capture < start_s) continue;
    if (max_frames > 0 && front_count >= max_frames) break;
    order.push_back({in.front_frames[i].t_capture, false, i});
    ++front_count;
  }
  const double t_end = order.empty() ? 0.0 : order.back().t_capture;
  if (in.has_bottom)
    for (std::size_t i = 0; i < in.bottom_frames.size(); ++i)
      if (in.bottom_frames[i].t_capture >= start_s && in.bottom_frames[i].t_capture <= t_end)
        order.push_back({in.bottom_frames[i].t_capture, true, i});
  std::stable_sort(order.begin(), order.end(), [](const FrameRef& a, const FrameRef& b) { return a.t_capture < b.t_capture; });
  if (order.empty()) return sp::cli::bad_input("vo", "no frames after --start " + std::to_string(start_s));
  const double t0 = order.front().t_capture;  // times inside relative to the first frame (float precision)

  std::FILE* out = std::fopen(out_path.c_str(), "w");
  if (!out) return sp::cli::bad_input("vo", "cannot write '" + out_path + "'");
  std::FILE* mout = metric_path.empty() ? nullptr : std::fopen(metric_path.c_str(), "w");
  if (!metric_path.empty() && !mout) return sp::cli::bad_input("vo", "cannot write '" + metric_path + "'");
  std::FILE* fout = flow_path.empty() ? nullptr : std::fopen(flow_path.c_str(), "w");
  if (!flow_path.empty() && !fout) return sp::cli::bad_input("vo", "cannot write '" + flow_path + "'");
  if (fout) std::fprintf(fout, "t,vx,vy,sigma,status,height,inliers\n");
  std::FILE* frout = frames_path.empty() ? nullptr : std::fopen(frames_path.c_str(), "w");
  if (!frames_path.empty() && !frout) return sp::cli::bad_input("vo", "cannot write '" + frames_path + "'");
  if (frout) std::fprintf(frout, "t,state,tracks,map_tracks,inliers,rms_px,keyframe,map_epoch,yaw_deg\n");
  vision::PipelineCallWriter calls;
  if (!calls_path.empty()) {
    if (threaded) return sp::cli::bad_input("vo", "--record-calls needs the synchronous pipeline (no --threaded)");
    if (!calls.open(calls_path, cfg, t0, error)) return sp::cli::bad_input("vo", error);
  }

  std::mt19937 rng(12345);
  std::normal_distribution<double> sonar_noise(0.0, 0.01);
  double ground_z = 0.0;  // world z of the surface below, from the sonar stand-in
  std::size_t nav_i = 0;
  auto push_nav_until = [&](double t) {
    while (nav_i < in.nav.size() && sp::to_seconds(in.nav[nav_i].t_us) <= t) {
      vision::NavSample s = in.nav[nav_i++];
      s.t_us = sp::from_seconds(sp::to_seconds(s.t_us) - t0);
      s.ground_z = static_cast<float>(ground_z);
      s.height_agl = s.p_world.z() - s.ground_z;
      s.height_sigma = 0.02f;
      s.pos_sigma = 0.05f;
      if (calls.is_open()) calls.nav(s);
      pipe->on_nav_sample(s);
    }
  };

  std::vector<std::uint8_t> uyvy;
  cv::Mat img;
  std::vector<double> t_front, t_bottom;
  int tracked = 0, weak = 0, lost = 0, reinit = 0, frames = 0, first_init = -1, kfs = 0, valid_flow = 0;
  double t_init = -1.0;
  vision::VisionMeasurement ms[64];
  for (const FrameRef& fr : order) {
    const VoFrame& f = fr.bottom ? in.bottom_frames[fr.index] : in.front_frames[fr.index];
    const double tc = f.t_capture - t0;
    if (fr.bottom && !f.depth.empty()) {
      double range;
      if (sonar_range(f.depth, &range) && nav_i > 0) {
        // Tilt-compensated: the camera looks along the body's -z.
        const vision::NavSample& s = in.nav[nav_i - 1];
        const Eigen::Vector3f down = s.q_world_body.toRotationMatrix() * Eigen::Vector3f(0, 0, -1);
        const double h = (range + sonar_noise(rng)) * std::max(0.5f, -down.z());
        const double cam_z = s.p_world.z() - 0.03 * std::max(0.5f, -down.z());
        ground_z = cam_z - h;
      }
    }
    push_nav_until(f.t_image + 0.006);
    img = cv::imread(f.image, in.color ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
    if (img.empty()) return sp::cli::bad_input("vo", "cannot read image '" + f.image + "'");
    const auto w0 = std::chrono::steady_clock::now();
    if (in.color) {
      // As the drone's camera delivers it: UYVY (BT.601 limited range), the firmware takes Y.
      uyvy.resize(sp::sim::render::uyvy_size(img.cols, img.rows));
      if (!sp::sim::render::bgr_to_uyvy(img, uyvy.data(), uyvy.size(), img.cols * 2))
        return sp::cli::bad_input("vo", "image '" + f.image + "' has an odd width");
      sp::hal::CameraFrame cf;
      cf.t_capture_us = sp::from_seconds(tc);
      cf.width = img.cols;
      cf.height = img.rows;
      cf.stride_bytes = img.cols * 2;
      cf.uyvy = uyvy.data();
      cf.seq = static_cast<std::uint32_t>(fr.index);
      if (calls.is_open()) calls.uyvy(!fr.bottom, cf);
      if (fr.bottom) {
        pipe->on_bottom_frame(cf);
      } else {
        pipe->on_front_frame(cf);
      }
    } else {
      if (!img.isContinuous()) img = img.clone();
      const vision::ImageView v{img.data, img.cols, img.rows, static_cast<int>(img.step)};
      if (calls.is_open()) calls.gray(!fr.bottom, v, sp::from_seconds(tc), static_cast<std::uint32_t>(fr.index));
      if (fr.bottom) {
        pipe->on_bottom_gray(v, sp::from_seconds(tc));
      } else {
        pipe->on_front_gray(v, sp::from_seconds(tc));
      }
    }
    const double ms_used = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    (fr.bottom ? t_bottom : t_front).push_back(ms_used);
    if (calls.is_open()) calls.poll(sp::from_seconds(tc));
    const int n = pipe->poll(sp::from_seconds(tc), ms, 64);
    (void)n;
    if (fr.bottom) {
      const vision::FlowVelocity& v = pipe->last_flow();
      if (fout && v.status != vision::FlowStatus::kFirstFrame)
        std::fprintf(fout, "%.6f,%.5f,%.5f,%.5f,%s,%.4f,%d\n", sp::to_seconds(v.t_us) + t0, v.v_heading.x(),
                     v.v_heading.y(), v.sigma_m_s, vision::to_string(v.status), v.height_m, v.inliers);
      valid_flow += v.valid() ? 1 : 0;
      continue;
    }
    const sp::vision::slam::SlamFrameResult& r = pipe->last_front();
    ++frames;
    if (r.initialised_now && first_init < 0) {
      first_init = frames - 1;
      t_init = sp::to_seconds(r.t_us) + t0;
    }
    if (r.keyframe) ++kfs;
    if (frout) {
      // The navigation's yaw at this frame, so that a loss can be placed in the manoeuvre.
      double yaw_deg = NAN;
      if (nav_i > 0) {
        const Eigen::Matrix3f R = in.nav[nav_i - 1].q_world_body.toRotationMatrix();
        yaw_deg = std::atan2(R(1, 0), R(0, 0)) * 180.0 / M_PI;
      }
      std::fprintf(frout, "%.6f,%s,%d,%d,%d,%.3f,%d,%u,%.1f\n", sp::to_seconds(r.t_us) + t0, vision::slam::to_string(r.state),
                   r.tracks, r.map_tracks, r.inliers, r.rms_px, r.keyframe ? 1 : 0, r.map_epoch, yaw_deg);
    }
    if (first_init >= 0) {
      if (r.state == vision::slam::TrackingState::kTracking) ++tracked;
      if (r.state == vision::slam::TrackingState::kWeak) ++weak;
      if (r.state == vision::slam::TrackingState::kLost) ++lost;
      if (r.state == vision::slam::TrackingState::kInitialising) ++reinit;
    }
    if (!r.pose_valid) continue;
    const Eigen::Quaternionf q(r.T_map_cam.R);
    const double t = sp::to_seconds(r.t_us) + t0;
    const Eigen::Vector3f c = r.T_map_cam.t;
    char line[160];
    vision::format_tum_line(t, r, line, sizeof line);
    std::fputs(line, out);
    if (mout) {
      const Eigen::Vector3f cw = pipe->map_to_world(c);
      std::fprintf(mout, "%.6f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n", t, cw.x(), cw.y(), cw.z(), q.x(), q.y(), q.z(), q.w());
    }
    if (frames % 100 == 0)
      std::fprintf(stderr, "vo: %d frames, state %s, %d tracks, %d inliers, scale %.3f\n", frames,
                   vision::slam::to_string(r.state), r.tracks, r.inliers, pipe->scale());
  }
  pipe->slam().wait_for_mapping();
  if (calls.is_open() && !calls.close()) return sp::cli::bad_input("vo", "writing '" + calls_path + "' failed");
  std::fclose(out);
  if (mout) std::fclose(mout);
  if (fout) std::fclose(fout);
  if (frout) std::fclose(frout);

  int map_kf = 0, map_pts = 0;
  pipe->slam().map_size(&map_kf, &map_pts);
  const auto& st = pipe->slam().stats();
  nlohmann::json rep;
  rep["format"] = format;
  rep["sequence"] = seq_dir;
  rep["front_frames"] = frames;
  rep["bottom_frames"] = static_cast<int>(t_bottom.size());
  rep["flow_valid"] = valid_flow;
  rep["initialised"] = first_init >= 0;
  rep["init_frame"] = first_init;
  rep["t_init"] = t_init;
  rep["t_first_frame"] = t0;
  rep["frames_tracking"] = tracked;
  rep["frames_weak"] = weak;
  rep["frames_lost"] = lost;
  rep["frames_reinitialising"] = reinit;  // after the first initialisation: no pose either
  rep["frames_without_pose"] = lost + reinit;
  rep["reinits_in_map"] = st.reinits_in_map;
  rep["keyframes"] = kfs;
  rep["map_keyframes"] = map_kf;
  rep["map_points"] = map_pts;
  rep["relocalisations"] = st.relocalisations;
  rep["map_resets"] = st.map_resets;
  rep["initialisations"] = st.initialisations;
  rep["scale"] = pipe->scale();
  rep["scale_sigma"] = pipe->scale_sigma();
  rep["scale_updates"] = pipe->stats().scale_updates;
  rep["memory_bytes"] = vision::VisionPipeline::memory_bytes();
  rep["wall"] = {{"front_ms_median", median(t_front)},
                 {"front_ms_max", t_front.empty() ? 0.0 : *std::max_element(t_front.begin(), t_front.end())},
                 {"bottom_ms_median", median(t_bottom)}};
  const std::string text = rep.dump(2) + "\n";
  if (report_path.empty()) {
    std::fputs(text.c_str(), stdout);
  } else {
    std::ofstream r(report_path);
    r << text;
    if (!r) return sp::cli::bad_input("vo", "cannot write '" + report_path + "'");
  }
  return sp::cli::kExitOk;
}
