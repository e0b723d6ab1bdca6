// bench_depth [--sequence DIR] [--first N] [--count N] [--every K] [--renders N] [--repeat R] [--threads N]
//             [--check K]
//
// Times the live depth render (LiveRenderer::render, thesis Listings 5.2-5.3) and, with a
// sequence, DepthEngine::add_frame; prints medians and p90s and the point counts behind them.
//
// --sequence DIR  a recorded sequence (stairpilot sim --record): its frames and poses are fed to
//                 a DepthEngine as `stairpilot depth` does, and every K-th accepted frame
//                 (--every, default 3) is rendered in its pose from the clouds published so far,
//                 so the keyframe clouds are exactly those of a real run. --first/--count select
//                 frames (default: all).
// without         a synthetic staircase (tests/host/depth): 20 keyframe clouds ray-cast at the
//                 engine's 320x180 work size, every pixel a point (an upper bound: real keyframes
//                 have holes where there is no texture), rendered into the 640x360 distorted lens
//                 from --renders poses (default 60) along the sweep between them.
// --repeat R      also render each pose R times more and keep the fastest (printed as "best of
//                 R"): on a shared machine the least disturbed of R tries is the closest to what
//                 an idle machine would take (default 0 = off).
// --threads N     OpenCV's thread count (cv::setNumThreads; default: OpenCV's, 2 here), which
//                 the render's pieces run on.
// --check K       also compare every K-th render with the plain reference implementation
//                 (tests/host/depth/render_reference.hpp) and print how far they are apart
//                 (default 10; 0 = off).
//
// Benchmarks print figures; they never assert a time.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "host/depth/engine.hpp"
#include "host/depth/sequence_lens.hpp"
#include "host/sim/render/sequence.hpp"
#include "tests/host/depth/depth_test_util.hpp"
#include "tests/host/depth/render_reference.hpp"

using namespace sp::depth;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// CPU time of the whole process [ms] (all threads): on a shared machine wall time depends on the
// other load, CPU time much less so; both are printed.
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

struct Figures {
  std::vector<double> ms_render, ms_best, cpu_render, ms_render_points, points_in, points_projected, clouds_used;
  int checked = 0, check_failures = 0;
  double worst_share = 0.0, worst_mm = 0.0;
};

// Renders once without and once with the point cloud (the command wants the image only, the
// service both) and optionally compares with the reference.
int g_repeat = 0;

void measure(LiveRenderer& renderer, const CloudList& clouds, const Eigen::Isometry3d& T, const Rectifier& lens,
             bool check, Figures& f) {
  LiveDepth live;
  const double c0 = cpu_ms();
  auto t0 = Clock::now();
  renderer.render(clouds, T, lens, false, live);
  f.ms_render.push_back(ms_since(t0));
  f.cpu_render.push_back(cpu_ms() - c0);
  if (g_repeat > 0) {
    double best = f.ms_render.back();
    for (int r = 0; r < g_repeat; ++r) {
      LiveDepth again;
      t0 = Clock::now();
      renderer.render(clouds, T, lens, false, again);
      best = std::min(best, ms_since(t0));
    }
    f.ms_best.push_back(best);
  }
  LiveDepth live_p;
  t0 = Clock::now();
  renderer.render(clouds, T, lens, true, live_p);
  f.ms_render_points.push_back(ms_since(t0));
  double in = 0;
  for (std::size_t k : nearest_keyframes(clouds, T, renderer.params().nearest_keyframes,
                                         renderer.params().kf_distance_lookahead))
    in += static_cast<double>(clouds[k]->p_cam.size());
  f.points_in.push_back(in);
  f.points_projected.push_back(static_cast<double>(live.points_projected));
  f.clouds_used.push_back(static_cast<double>(live.keyframe_ids.size()));
  if (!check) return;
  const test::ReferenceRender ref = test::reference_render(renderer.params(), clouds, T, lens);
  int differ = 0;
  double worst = 0.0;
  for (int y = 0; y < ref.depth_m.rows; ++y)
    for (int x = 0; x < ref.depth_m.cols; ++x) {
      const double d = std::abs(static_cast<double>(live.depth_m.at<float>(y, x)) - ref.depth_m.at<float>(y, x));
      if (d > 0) ++differ;
      worst = std::max(worst, d);
    }
  const double share = static_cast<double>(differ) / static_cast<double>(ref.depth_m.total());
  ++f.checked;
  f.check_failures += live.points_projected != ref.points_projected || live_p.p_cam.size() != ref.p_cam.size() ||
                      !std::equal(live_p.p_cam.begin(), live_p.p_cam.end(), ref.p_cam.begin());
  f.worst_share = std::max(f.worst_share, share);
  f.worst_mm = std::max(f.worst_mm, worst * 1e3);
}

void print(const Figures& f) {
  std::printf("OpenCV threads %d\n", cv::getNumThreads());
  std::printf("renders %zu: clouds used median %.0f, points in them median %.0f (p90 %.0f), projected median %.0f\n",
              f.ms_render.size(), quantile(f.clouds_used, 0.5), quantile(f.points_in, 0.5), quantile(f.points_in, 0.9),
              quantile(f.points_projected, 0.5));
  std::printf("render (image only)  median %.2f ms  p90 %.2f ms  min %.2f ms  (CPU time, both threads: median %.2f ms)\n",
              quantile(f.ms_render, 0.5), quantile(f.ms_render, 0.9), quantile(f.ms_render, 0.0),
              quantile(f.cpu_render, 0.5));
  if (!f.ms_best.empty())
    std::printf("render (image only), best of %d per pose: median %.2f ms  p90 %.2f ms\n", g_repeat + 1,
                quantile(f.ms_best, 0.5), quantile(f.ms_best, 0.9));
  std::printf("render (+ points)    median %.2f ms  p90 %.2f ms\n", quantile(f.ms_render_points, 0.5),
              quantile(f.ms_render_points, 0.9));
  if (f.checked)
    std::printf("reference check on %d renders: point/cloud mismatches %d, worst share of differing pixels %.5f %%, "
                "worst difference %.3f mm\n",
                f.checked, f.check_failures, 100.0 * f.worst_share, f.worst_mm);
}

int run_sequence(const std::string& dir, long first, long count, int every, int check_every) {
  sp::sim::render::SequenceReader seq;
  std::string error;
  if (!seq.open(dir, error)) {
    std::fprintf(stderr, "bench_depth: %s\n", error.c_str());
    return 2;
  }
  const auto& cam = seq.front();
  const Lens lens = lens_of(cam);
  const DepthParams params;
  DepthEngine engine(params);
  LiveRenderer renderer(params.render);
  const Rectifier rect(lens, params.camera.rectify_alpha);

  const auto& frames = seq.frames();
  const std::size_t begin = std::min<std::size_t>(frames.size(), static_cast<std::size_t>(first));
  const std::size_t end = count < 0 ? frames.size() : std::min(frames.size(), begin + static_cast<std::size_t>(count));
  std::vector<double> ms_add, ms_add_accepted;
  Figures f;
  int accepted = 0;
  for (std::size_t i = begin; i < end; ++i) {
    FrameInput in;
    in.t = frames[i].t;
    in.lens = lens;
    in.T_world_cam = frames[i].T_world_cam;
    if (!seq.load_image(frames[i], false, in.image, true, error)) in.image.release();
    const auto t0 = Clock::now();
    const FrameReport rep = engine.add_frame(in);
    const double ms = ms_since(t0);
    ms_add.push_back(ms);
    if (is_rejection(rep.status)) continue;
    ms_add_accepted.push_back(ms);
    if (accepted++ % every) continue;
    const CloudList clouds = engine.clouds();
    if (clouds.empty()) continue;
    measure(renderer, clouds, rep.T_world_cam_used, rect, check_every > 0 && f.ms_render.size() % check_every == 0, f);
  }
  std::printf("sequence %s: frames %zu..%zu, %lu keyframes published at the end, %zu points in them\n", dir.c_str(),
              begin, end, static_cast<unsigned long>(engine.stats().keyframes),
              engine.stats().published_points);
  std::printf("add_frame  median %.2f ms  p90 %.2f ms (%zu frames); accepted frames median %.2f ms\n",
              quantile(ms_add, 0.5), quantile(ms_add, 0.9), ms_add.size(), quantile(ms_add_accepted, 0.5));
  print(f);
  return 0;
}

int run_synthetic(int renders, int check_every) {
  using namespace sp::depth::test;
  const Scene scene = Scene::staircase();
  const Lens live_lens = test_lens(true);
  // Keyframes as the engine stores them: a rectified pinhole at the work size.
  const Lens kf_lens = test_lens(false).scaled(320, 180);
  constexpr int kKeyframes = 20;
  auto pose = [](double i) {
    // The depth tests' sweep (depth_test_util.hpp), stretched so that keyframes lie ~12 cm apart
    // as the engine's 12 %-of-depth rule spaces them at ~1.7 m.
    const double y = 0.6 - 0.12 * i, x = 0.2 + 0.02 * i;
    return test::look_along_x({x, y, 0.75}, 0.05 * std::sin(0.7 * i), 12.0 * M_PI / 180.0);
  };
  const auto t_setup = Clock::now();
  CloudList clouds;
  for (int k = 0; k < kKeyframes; ++k) {
    auto c = std::make_shared<KeyframeCloud>();
    c->keyframe_id = static_cast<std::uint32_t>(k + 1);
    c->T_world_cam = pose(k);
    const View v = render(scene, kf_lens, c->T_world_cam, 0.0, static_cast<std::uint32_t>(k + 1));
    for (int y = 0; y < v.depth.rows; ++y)
      for (int x = 0; x < v.depth.cols; ++x) {
        const float z = v.depth.at<float>(y, x);
        if (!(z > 0.0f)) continue;
        c->p_cam.emplace_back(static_cast<float>((x - kf_lens.cx) / kf_lens.fx) * z,
                              static_cast<float>((y - kf_lens.cy) / kf_lens.fy) * z, z);
        c->idepth_var.push_back(1e-4f);
      }
    clouds.push_back(std::move(c));
  }
  std::printf("synthetic: %d keyframe clouds of %zu points each (320x180, every pixel), built in %.1f s\n", kKeyframes,
              clouds.front()->p_cam.size(), ms_since(t_setup) * 1e-3);
  const RenderParams params;
  LiveRenderer renderer(params);
  const Rectifier rect(live_lens, DepthParams{}.camera.rectify_alpha);
  Figures f;
  for (int i = 0; i < renders; ++i)
    measure(renderer, clouds, pose(2.0 + (kKeyframes - 5.0) * i / std::max(1, renders - 1)), rect,
            check_every > 0 && i % check_every == 0, f);
  print(f);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sequence;
  long first = 0, count = -1;
  int every = 3, renders = 60, check_every = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--sequence" && has) sequence = argv[++i];
    else if (a == "--first" && has) first = std::atol(argv[++i]);
    else if (a == "--count" && has) count = std::atol(argv[++i]);
    else if (a == "--every" && has) every = std::max(1, std::atoi(argv[++i]));
    else if (a == "--renders" && has) renders = std::max(1, std::atoi(argv[++i]));
    else if (a == "--check" && has) check_every = std::max(0, std::atoi(argv[++i]));
    else if (a == "--repeat" && has) g_repeat = std::max(0, std::atoi(argv[++i]));
    else if (a == "--threads" && has) cv::setNumThreads(std::max(1, std::atoi(argv[++i])));
    else {
      std::fprintf(stderr,
                   "usage: bench_depth [--sequence DIR] [--first N] [--count N] [--every K] [--renders N] [--repeat R] "
                   "[--threads N] "
                   "[--check K]\n");
      return 2;
    }
  }
  return sequence.empty() ? run_synthetic(renders, check_every) : run_sequence(sequence, first, count, every, check_every);
}
