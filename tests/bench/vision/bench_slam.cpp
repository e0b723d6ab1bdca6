// bench_slam OP N: the cost of the motion-vision stages of issue 6 on synthetic flights.
// On ARM, scripts/icount-cost costs one operation in instructions: (count(N) - count(0)) / N.
//
// Every run renders the same fixed set of frames (kMaxN + warm-up, whatever N is) before any
// processing, so the ray-caster's cost is identical in the N and 0 runs and cancels; the warm-up
// frames (SLAM initialisation, the flow's first frame) are also processed in both runs. Only the
// N measured frames differ between the two runs.
//
// With SP_BENCH_FRAMES=FILE the frames are read from FILE when it exists, and otherwise rendered
// and written there. Under qemu the rendering is most of a run's time, so
// `scripts/icount-cost --frames-cache FILE` renders them once in a first run and the two counted
// runs both read them (the same work in both, so it still cancels).
//
// Operations (N <= kMaxN):
//   flow_floor   one bottom frame 320x240 through OpticalFlow, 1 m/s over a floor, 60 Hz, 1 m high
//   flow_stairs  the same along a staircase (0.17 m rise, 0.28 m treads), 1.9 m above the floor
//   track        one front frame 640x360 tracked (KLT + pose) against the map made at
//                initialisation, keyframes disabled: the per-frame tracking cost
//   kf3          three front frames, the third always a keyframe (insertion, triangulation, local
//                BA, culling run inline, Mode::kSynchronous): cost(kf3) - 3 cost(track) is the
//                keyframe's cost
//   flight       one front frame with the default keyframe policy (keyframes as the flight needs
//                them); prints how many keyframes the N frames made
//   memory       prints the storage of the SLAM, the optical flow and the pipeline (no count)
// Each SLAM operation prints its tracking statistics on stderr so the figures can be checked to
// come from frames that were really tracked.
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "firmware/vision/optical_flow.hpp"
#include "firmware/vision/slam/slam.hpp"
#include "firmware/vision/vision_pipeline.hpp"
#include "tests/firmware/vision/slam_scenario.hpp"
#include "tests/firmware/vision/synthetic_world.hpp"

using namespace sp;
using namespace sp::vision;
namespace vt = sp::vision::testing;

namespace {

volatile std::uint64_t g_sink = 0;

// Largest N an operation accepts (frames are pre-rendered for it in every run).
constexpr int kMaxN = 12;

struct Frame {
  std::vector<std::uint8_t> px;
  NavSample nav;
};

// --- The frames cache (SP_BENCH_FRAMES) -------------------------------------------------------

constexpr char kCacheMagic[8] = {'S', 'P', 'F', 'R', 'M', 'S', '0', '1'};

// The header names what the frames are of, so that a cache from another operation or size is
// refused instead of silently measured.
struct CacheHeader {
  char magic[8];
  char what[16];
  std::int32_t count, width, height;
};

bool write_frames(const char* path, const CacheHeader& h, const std::vector<Frame>& frames) {
  FILE* f = std::fopen(path, "wb");
  if (!f) return false;
  bool ok = std::fwrite(&h, sizeof h, 1, f) == 1;
  for (const Frame& fr : frames) {
    const NavSample& n = fr.nav;
    const float nav[16] = {n.q_world_body.w(), n.q_world_body.x(), n.q_world_body.y(), n.q_world_body.z(),
                           n.p_world.x(),      n.p_world.y(),      n.p_world.z(),      n.v_world.x(),
                           n.v_world.y(),      n.v_world.z(),      n.height_agl,       n.ground_z,
                           n.height_sigma,     n.pos_sigma,        n.valid ? 1.0f : 0.0f, 0.0f};
    const std::int64_t t = n.t_us;
    ok = ok && std::fwrite(&t, sizeof t, 1, f) == 1 && std::fwrite(nav, sizeof nav, 1, f) == 1 &&
         std::fwrite(fr.px.data(), 1, fr.px.size(), f) == fr.px.size();
  }
  return std::fclose(f) == 0 && ok;
}

bool read_frames(const char* path, const CacheHeader& want, std::vector<Frame>& frames) {
  FILE* f = std::fopen(path, "rb");
  if (!f) return false;
  CacheHeader h{};
  bool ok = std::fread(&h, sizeof h, 1, f) == 1 && std::memcmp(&h, &want, sizeof h) == 0;
  if (!ok) std::fprintf(stderr, "bench_slam: %s holds other frames than '%s' (delete it)\n", path, want.what);
  frames.assign(static_cast<std::size_t>(want.count), Frame{});
  for (Frame& fr : frames) {
    if (!ok) break;
    std::int64_t t = 0;
    float nav[16];
    fr.px.resize(static_cast<std::size_t>(want.width) * want.height);
    ok = std::fread(&t, sizeof t, 1, f) == 1 && std::fread(nav, sizeof nav, 1, f) == 1 &&
         std::fread(fr.px.data(), 1, fr.px.size(), f) == fr.px.size();
    NavSample& n = fr.nav;
    n.t_us = t;
    n.q_world_body = Quatf(nav[0], nav[1], nav[2], nav[3]);
    n.p_world = Vec3f(nav[4], nav[5], nav[6]);
    n.v_world = Vec3f(nav[7], nav[8], nav[9]);
    n.height_agl = nav[10];
    n.ground_z = nav[11];
    n.height_sigma = nav[12];
    n.pos_sigma = nav[13];
    n.valid = nav[14] != 0.0f;
  }
  std::fclose(f);
  if (!ok) std::fprintf(stderr, "bench_slam: cannot read the frames cache %s\n", path);
  return ok;
}

// The frames of `what` (count frames of width x height): from the cache when SP_BENCH_FRAMES
// names one that exists, otherwise from `render` (and written to the cache when one is named).
// Empty on a bad cache.
template <typename Render>
std::vector<Frame> frames_for(const char* what, int count, int width, int height, Render render) {
  CacheHeader h{};
  std::memcpy(h.magic, kCacheMagic, sizeof h.magic);
  std::strncpy(h.what, what, sizeof h.what - 1);
  h.count = count;
  h.width = width;
  h.height = height;
  const char* path = std::getenv("SP_BENCH_FRAMES");
  std::vector<Frame> frames;
  if (path && *path) {
    if (FILE* f = std::fopen(path, "rb")) {
      std::fclose(f);
      if (!read_frames(path, h, frames)) frames.clear();
      return frames;
    }
  }
  frames = render();
  if (path && *path && !write_frames(path, h, frames)) {
    std::fprintf(stderr, "bench_slam: cannot write the frames cache %s\n", path);
    frames.clear();
  }
  return frames;
}

// --- Bottom camera -------------------------------------------------------------------------

// Bottom frames at 60 Hz of a body moving at (vx, 0) at height z, starting at x0; tilt rocks
// by +-0.05 rad like a hovering drone.
std::vector<Frame> render_bottom(const vt::SyntheticWorld& world, const FlowConfig& cfg, double x0, double z,
                                 double vx, int count) {
  const CameraIntrinsics& cam = cfg.camera;
  const std::vector<double> rays = vt::make_rays(cam);
  std::vector<Frame> frames(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double t = k / 60.0;
    const double x = x0 + vx * t, y = 0.0;
    double s, c;
    vt::det_sincos(2.0 * 3.14159265358979 * 0.7 * t, &s, &c);
    const double pitch = 0.05 * s, roll = 0.035 * c, yaw = 0.0;
    const vt::Pose P = vt::camera_pose(x, y, z, yaw, pitch, roll, cfg.R_body_cam, cfg.p_body_cam);
    Frame& f = frames[static_cast<std::size_t>(k)];
    f.px.resize(static_cast<std::size_t>(cam.width) * cam.height);
    world.render(rays, cam, P, f.px.data(), cam.width);
    f.nav.t_us = from_seconds(t);
    f.nav.q_world_body =
        quat_from_euler<float>(static_cast<float>(roll), static_cast<float>(pitch), static_cast<float>(yaw));
    f.nav.p_world = Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    f.nav.v_world = Vec3f(static_cast<float>(vx), 0.0f, 0.0f);
    f.nav.ground_z = static_cast<float>(world.ground_height(x, y));
    f.nav.height_agl = f.nav.p_world.z() - f.nav.ground_z;
    f.nav.valid = true;
  }
  return frames;
}

int run_flow(const char* what, const vt::SyntheticWorld& world, double x0, double z, int n) {
  const FlowConfig cfg;
  const std::vector<Frame> frames = frames_for(what, kMaxN + 1, cfg.camera.width,
                                               cfg.camera.height,
                                               [&] { return render_bottom(world, cfg, x0, z, 1.0, kMaxN + 1); });
  if (frames.empty()) return 1;
  auto flow = std::make_unique<OpticalFlow>(cfg);
  const CameraIntrinsics& cam = cfg.camera;
  auto process = [&](int k) {
    const Frame& f = frames[static_cast<std::size_t>(k)];
    return flow->process_gray(ImageView{f.px.data(), cam.width, cam.height, cam.width}, f.nav.t_us, f.nav);
  };
  g_sink += static_cast<std::uint64_t>(process(0).tracked);  // first frame: detection only, both runs
  int valid = 0, tracked = 0;
  for (int k = 1; k <= n; ++k) {
    const FlowVelocity v = process(k);
    valid += v.valid() ? 1 : 0;
    tracked += v.tracked;
  }
  if (n > 0)
    std::fprintf(stderr, "bench_slam flow: %d frames, %d valid velocities, %.1f tracks per frame\n", n, valid,
                 static_cast<double>(tracked) / n);
  return 0;
}

// --- Front camera --------------------------------------------------------------------------

// The front flight: 0.3 s hold, then 0.5 m/s to the left (the initialisation's parallax), then
// forward-left, in the office room, 30 Hz (slam_scenario.hpp's trajectory model).
constexpr int kWarmupFrames = 30;  // initialisation happens at frame 19, 0.33 s into the motion

std::vector<Frame> render_front(const slam::SlamConfig& cfg, int count) {
  const vt::SyntheticWorld world = vt::SyntheticWorld::office();
  const std::vector<vt::Segment> segs = {{0.3, 0, 0, 0, 0}, {1.5, 0, 0.5, 0, 0}, {3.0, 0.3, 0.3, 0, 0.3}};
  vt::BodyState start;
  start.x = -1.0;
  start.z = 1.0;
  const CameraIntrinsics& cam = cfg.camera;
  const std::vector<double> rays = vt::make_rays(cam);
  std::vector<Frame> frames(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double t = k / 30.0;
    const vt::BodyState b = vt::body_at(segs, start, t, 0.02);
    const vt::Pose P = vt::camera_pose(b.x, b.y, b.z, b.yaw, b.pitch, b.roll, cfg.R_body_cam, cfg.p_body_cam);
    Frame& f = frames[static_cast<std::size_t>(k)];
    f.px.resize(static_cast<std::size_t>(cam.width) * cam.height);
    world.render(rays, cam, P, f.px.data(), cam.width);
    f.nav.t_us = from_seconds(t);
    f.nav.q_world_body =
        quat_from_euler<float>(static_cast<float>(b.roll), static_cast<float>(b.pitch), static_cast<float>(b.yaw));
    f.nav.p_world = Vec3f(static_cast<float>(b.x), static_cast<float>(b.y), static_cast<float>(b.z));
    f.nav.v_world = Vec3f(static_cast<float>(b.vx), static_cast<float>(b.vy), static_cast<float>(b.vz));
    f.nav.height_agl = static_cast<float>(b.z);
    f.nav.valid = true;
  }
  return frames;
}

// frames_per_op: front frames per operation. Keyframe policy: "none" (after initialisation),
// "every3" (every third frame), "default".
int run_slam(const std::string& policy, int frames_per_op, int n) {
  slam::SlamConfig cfg;
  if (policy == "none") {
    cfg.kf_min_frames = INT_MAX;  // the gate every keyframe decision passes first
  } else if (policy == "every3") {
    // The gate counts the frame being decided on as well: 4 gives a keyframe every third frame.
    cfg.kf_min_frames = 4;
    cfg.kf_min_inliers = INT_MAX;  // always "too few": a keyframe as soon as the gate allows
  }
  const int measured = n * frames_per_op;
  const int count = kWarmupFrames + kMaxN * frames_per_op;
  const std::vector<Frame> frames = frames_for(frames_per_op == 1 ? "front" : "front_x3", count, cfg.camera.width,
                                               cfg.camera.height, [&] { return render_front(cfg, count); });
  if (frames.empty()) return 1;
  auto slam = std::make_unique<slam::Slam>(cfg, slam::Slam::Mode::kSynchronous);
  const CameraIntrinsics& cam = cfg.camera;
  auto process = [&](int k) {
    const Frame& f = frames[static_cast<std::size_t>(k)];
    return slam->process_gray(ImageView{f.px.data(), cam.width, cam.height, cam.width}, f.nav.t_us, &f.nav);
  };
  slam::SlamFrameResult r;
  int k_init = -1;
  for (int k = 0; k < kWarmupFrames; ++k) {
    r = process(k);
    if (r.initialised_now) k_init = k;
  }
  if (n > 0) std::fprintf(stderr, "bench_slam: initialised at warm-up frame %d of %d\n", k_init, kWarmupFrames);
  if (r.state != slam::TrackingState::kTracking) {
    std::fprintf(stderr, "bench_slam: not tracking after the %d warm-up frames (state %s)\n", kWarmupFrames,
                 slam::to_string(r.state));
    return 1;
  }
  // Keyframes made during the warm-up (initialisation's two, and any the policy asked for) are
  // in both runs; only those of the measured frames count.
  const std::uint32_t kf0 = slam->stats().keyframes;
  int tracking = 0, inliers = 0, map_tracks = 0, tracks = 0;
  for (int k = kWarmupFrames; k < kWarmupFrames + measured; ++k) {
    r = process(k);
    tracking += r.state == slam::TrackingState::kTracking ? 1 : 0;
    inliers += r.inliers;
    map_tracks += r.map_tracks;
    tracks += r.tracks;
  }
  g_sink += static_cast<std::uint64_t>(r.inliers);
  if (measured > 0) {
    int kfs = 0, pts = 0;
    slam->map_size(&kfs, &pts);
    const slam::SlamStats& st = slam->stats();
    std::fprintf(stderr,
                 "bench_slam %s: %d frames (%d in kTracking), %u keyframes made in them; per frame %.0f tracks, %.0f "
                 "with a map point, %.0f inliers; map %d keyframes %d points; last BA %d iterations\n",
                 policy.c_str(), measured, tracking, st.keyframes - kf0, static_cast<double>(tracks) / measured,
                 static_cast<double>(map_tracks) / measured, static_cast<double>(inliers) / measured, kfs, pts,
                 st.last_ba.iterations);
    // kf3's figure means "one keyframe per operation" only if the policy really made one each.
    if (policy == "every3" && st.keyframes - kf0 != static_cast<std::uint32_t>(n)) {
      std::fprintf(stderr, "bench_slam kf3: %u keyframes in %d operations, expected one each\n", st.keyframes - kf0,
                   n);
      return 1;
    }
    if (policy == "none" && st.keyframes != kf0) {
      std::fprintf(stderr, "bench_slam track: keyframes were made although disabled\n");
      return 1;
    }
  }
  return 0;
}

int print_memory() {
  std::printf("Slam::memory_bytes            %zu (%.2f MB)\n", slam::Slam::memory_bytes(),
              slam::Slam::memory_bytes() / 1048576.0);
  std::printf("sizeof(OpticalFlow)           %zu (%.2f MB)\n", sizeof(OpticalFlow), sizeof(OpticalFlow) / 1048576.0);
  std::printf("VisionPipeline::memory_bytes  %zu (%.2f MB; holds the Slam and the OpticalFlow)\n",
              VisionPipeline::memory_bytes(), VisionPipeline::memory_bytes() / 1048576.0);
  return 0;
}

void usage(FILE* f) {
  std::fprintf(f,
               "usage: bench_slam OP N\n"
               "  OP: flow_floor | flow_stairs | track | kf3 | flight | memory (N optional)\n"
               "  N: operations to run, 0..%d (0: the same set-up and warm-up, no operation)\n"
               "  Cost of one operation = (instructions(N) - instructions(0)) / N (scripts/icount-cost).\n",
               kMaxN);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return 0;
  }
  if (argc == 2 && std::strcmp(argv[1], "memory") == 0) return print_memory();
  if (argc != 3) {
    usage(stderr);
    return 2;
  }
  const std::string op = argv[1];
  char* end = nullptr;
  const long n = std::strtol(argv[2], &end, 10);
  if (end == argv[2] || *end != '\0' || n < 0 || n > kMaxN) {
    std::fprintf(stderr, "bench_slam: N must be an integer in 0..%d, got '%s'\n", kMaxN, argv[2]);
    return 2;
  }
  const int ni = static_cast<int>(n);
  if (op == "flow_floor") {
    vt::SyntheticWorld w;
    w.add_room(-20, -10, 0, 40, 10, 4, 5);
    return run_flow("flow_floor", w, 0.0, 1.0, ni);
  }
  if (op == "flow_stairs") return run_flow("flow_stairs", vt::SyntheticWorld::stairs(1.0, 8, 0.17, 0.28), 0.0, 1.9, ni);
  if (op == "track") return run_slam("none", 1, ni);
  if (op == "kf3") return run_slam("every3", 3, ni);
  if (op == "flight") return run_slam("default", 1, ni);
  if (op == "memory") return print_memory();
  std::fprintf(stderr, "bench_slam: unknown operation '%s'\n", op.c_str());
  usage(stderr);
  return 2;
}
