// `stairpilot depth --sequence DIR [--poses traj.txt] --out DIR`: dense metric depth for every
// frame of a recorded sequence (docs/depth.md). Writes OUT/<the sequence's depth file name> (16-bit
// PNG, millimetres of z, 0 = no value), optionally 32-bit float TIFFs beside them, OUT/frames.csv
// (one row per frame: status, coverage, timing) and OUT/summary.json. Progress on stderr.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include "host/common/cli_support.hpp"
#include "host/depth/engine.hpp"
#include "host/depth/inputs.hpp"
#include "host/depth/sequence_lens.hpp"
#include "host/sim/render/sequence.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

double r3(double x) { return std::round(x * 1000.0) / 1000.0; }

}  // namespace

int sp_cmd_depth(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  CLI::App app{"Dense metric depth from a recorded sequence (docs/depth.md)", "depth"};
  std::string seq_dir, out_dir, poses_path, poses_frame = "camera", method = "ours";
  double max_z = -1.0, pose_tol = 0.002, pose_gap = 0.1;
  bool no_refine = false, floats = false, quiet = false;
  int first = 0, count = -1, work_width = -1;
  app.add_option("--sequence", seq_dir, "recorded sequence folder (docs/sequence-format.md)")->required();
  app.add_option("--out", out_dir, "output folder (created; existing depth files are overwritten)")->required();
  app.add_option("--poses", poses_path,
                 "TUM trajectory 't x y z qx qy qz qw' to use instead of the sequence's poses (e.g. stairpilot vo)");
  app.add_option("--poses-frame", poses_frame, "what --poses holds: camera (T_world_cam) or body (T_world_body)")
      ->check(CLI::IsMember({"camera", "body"}));
  app.add_option("--pose-tolerance", pose_tol, "[s] a trajectory sample this close to a frame's time is its pose");
  app.add_option("--pose-max-gap", pose_gap, "[s] interpolate between trajectory samples at most this far apart");
  app.add_option("--method", method, "ours (default) or thesis (the thesis's baseline: semi-dense points, projection, erosion)")
      ->check(CLI::IsMember({"ours", "thesis"}));
  app.add_option("--max-z", max_z, "[m] far limit of the live render (default: ours 5, thesis 2)");
  app.add_option("--work-width", work_width, "[px] matching resolution (default 320)");
  app.add_flag("--no-refine", no_refine, "no Ceres pose refinement");
  app.add_flag("--float", floats, "also write 32-bit float TIFF depth (metres) beside each PNG");
  app.add_option("--first", first, "first frame index to process");
  app.add_option("--count", count, "number of frames to process (default: all)");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  if (const int rc = sp::cli::parse(app, argc, argv); rc >= 0) return rc;

  sp::sim::render::SequenceReader seq;
  std::string error;
  if (!seq.open(seq_dir, error)) return sp::cli::bad_input("depth", error);
  std::vector<sp::depth::StampedPose> traj;
  if (!poses_path.empty() && !sp::depth::load_tum_trajectory(poses_path, traj, error))
    return sp::cli::bad_input("depth", error);
  if (first < 0) return sp::cli::bad_input("depth", "--first must be >= 0");

  sp::depth::DepthParams params = method == "thesis" ? sp::depth::thesis_baseline_params() : sp::depth::DepthParams{};
  if (max_z > 0) params.render.max_z = static_cast<float>(max_z);
  if (no_refine) params.refine.enabled = false;
  if (work_width > 0) params.camera.work_width = work_width;
  sp::depth::DepthEngine engine(params);

  const auto& cam = seq.front();
  const sp::depth::Lens lens = sp::depth::lens_of(cam);
  const Eigen::Isometry3d T_body_cam = seq.T_body_front();

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return sp::cli::bad_input("depth", "cannot create '" + out_dir + "': " + ec.message());
  std::ofstream csv(out_dir + "/frames.csv");
  if (!csv) return sp::cli::bad_input("depth", "cannot write '" + out_dir + "/frames.csv'");
  csv << "index,t,depth,status,keyframe,coverage,ms_add,ms_render,ms_prepare,ms_track,ms_stereo,ms_keyframe,tested,fused,"
         "initialised,checked,checked_ok,detail\n";

  const auto& frames = seq.frames();
  const std::size_t begin = std::min<std::size_t>(frames.size(), static_cast<std::size_t>(first));
  const std::size_t end = count < 0 ? frames.size() : std::min(frames.size(), begin + static_cast<std::size_t>(count));
  std::vector<double> ms_add, ms_add_updates, ms_render, coverage;
  std::uint64_t status_counts[10] = {};
  int image_errors = 0, pose_missing = 0;
  const auto wall0 = Clock::now();
  cv::Mat last_depth;
  bool have_last_depth = false;
  for (std::size_t i = begin; i < end; ++i) {
    const auto& fr = frames[i];
    sp::depth::FrameInput in;
    in.t = fr.t;
    in.lens = lens;
    if (!seq.load_image(fr, false, in.image, true, error)) {
      ++image_errors;
      if (!quiet) std::fprintf(stderr, "depth: frame %zu: %s (skipped)\n", i, error.c_str());
      in.image.release();
    }
    if (traj.empty()) {
      in.T_world_cam = fr.T_world_cam;
    } else {
      Eigen::Isometry3d T;
      if (sp::depth::pose_at(traj, fr.t, pose_tol, pose_gap, T))
        in.T_world_cam = poses_frame == "body" ? Eigen::Isometry3d(T * T_body_cam) : T;
      else
        ++pose_missing;
    }
    const sp::depth::FrameReport rep = engine.add_frame(in);
    ++status_counts[static_cast<int>(rep.status)];
    ms_add.push_back(rep.ms_total);
    if (!sp::depth::is_rejection(rep.status)) ms_add_updates.push_back(rep.ms_total);

    // Output in the frame's pose. A rejected frame gets no depth ("unknown"), except a
    // duplicate, which repeats the previous frame's depth (same time, same pose).
    cv::Mat depth = cv::Mat::zeros(lens.height, lens.width, CV_32F);
    double ms_r = 0.0;
    if (rep.status == sp::depth::FrameStatus::kDuplicate && have_last_depth) {
      depth = last_depth.clone();
    } else if (!sp::depth::is_rejection(rep.status)) {
      sp::depth::LiveDepth live;
      const auto t0 = Clock::now();
      if (engine.render(rep.T_world_cam_used, lens, live, false)) depth = live.depth_m;
      ms_r = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      ms_render.push_back(ms_r);
    }
    last_depth = depth;
    have_last_depth = true;
    const double cov = static_cast<double>(cv::countNonZero(depth > 0.0f)) / static_cast<double>(depth.total());
    coverage.push_back(cov);

    const std::string rel = !fr.depth.empty() ? fr.depth : "depth/" + fs::path(fr.image).filename().string();
    const fs::path png = fs::path(out_dir) / rel;
    fs::create_directories(png.parent_path(), ec);
    if (!cv::imwrite(png.string(), sp::sim::render::depth_to_mm16(depth)))
      return sp::cli::bad_input("depth", "cannot write '" + png.string() + "'");
    if (floats) {
      fs::path tif = png;
      tif.replace_extension(".tiff");
      cv::imwrite(tif.string(), depth);
    }
    std::string detail = rep.detail;
    std::replace(detail.begin(), detail.end(), ',', ';');
    csv << i << ',' << std::fixed << fr.t << ',' << rel << ',' << sp::depth::to_string(rep.status) << ','
        << rep.keyframe_id << ',' << r3(cov) << ',' << r3(rep.ms_total) << ',' << r3(ms_r) << ',' << r3(rep.ms_prepare)
        << ',' << r3(rep.ms_track) << ',' << r3(rep.ms_stereo) << ',' << r3(rep.ms_keyframe) << ','
        << rep.stereo.tested << ',' << rep.stereo.fused << ',' << rep.stereo.initialised << ',' << rep.stereo.checked
        << ',' << rep.stereo.checked_ok << ',' << detail << '\n';
    if (!quiet && ((i - begin) % 30 == 0 || i + 1 == end)) {
      std::fprintf(stderr, "depth: frame %zu/%zu  %s  coverage %.2f  add %.1f ms  render %.1f ms  keyframes %zu\n",
                   i + 1, end, sp::depth::to_string(rep.status), cov, rep.ms_total, ms_r, engine.stats().keyframes);
    }
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();

  const auto st = engine.stats();
  nlohmann::ordered_json j;
  j["sequence"] = seq_dir;
  j["scenario"] = seq.scenario_name();
  j["method"] = method;
  j["poses"] = poses_path.empty() ? "sequence" : poses_path;
  if (!poses_path.empty()) j["poses_frame"] = poses_frame;
  j["frames"] = end - begin;
  nlohmann::ordered_json sc = nlohmann::ordered_json::object();
  for (int s = 0; s < 10; ++s) sc[sp::depth::to_string(static_cast<sp::depth::FrameStatus>(s))] = status_counts[s];
  j["status"] = sc;
  j["image_errors"] = image_errors;
  j["pose_missing"] = pose_missing;
  j["coverage"] = {{"mean", r3(coverage.empty() ? 0.0 : std::accumulate(coverage.begin(), coverage.end(), 0.0) / coverage.size())},
                   {"median", r3(median(coverage))}};
  j["timing_ms"] = {{"add_frame_median", r3(median(ms_add))},
                    {"add_frame_p90", r3(percentile(ms_add, 0.9))},
                    {"add_frame_accepted_median", r3(median(ms_add_updates))},
                    {"render_median", r3(median(ms_render))},
                    {"render_p90", r3(percentile(ms_render, 0.9))},
                    {"wall_s", r3(wall_s)}};
  j["keyframes"] = st.keyframes;
  j["memory_mb"] = r3(static_cast<double>(st.memory_bytes) / 1e6);
  j["params"] = {{"work_width", params.camera.work_width},
                 {"rectify_alpha", params.camera.rectify_alpha},
                 {"refine", params.refine.enabled},
                 {"nearest_keyframes", params.render.nearest_keyframes},
                 {"min_z", params.render.min_z},
                 {"max_z", params.render.max_z},
                 {"upscale", params.render.upscale},
                 {"erode", {params.render.erode_w, params.render.erode_h}},
                 {"thesis_exact_render", params.render.thesis_exact},
                 {"thesis_point_filter", params.regularize.thesis_filter}};
  std::ofstream(out_dir + "/summary.json") << j.dump(2) << '\n';
  if (!quiet)
    std::fprintf(stderr, "depth: %zu frames in %.1f s, mean coverage %.2f, add_frame median %.1f ms, render median %.1f ms\n",
                 end - begin, wall_s, j["coverage"]["mean"].get<double>(), median(ms_add), median(ms_render));
  return sp::cli::kExitOk;
}
