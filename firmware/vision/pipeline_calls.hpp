#pragma once
// A recording of every call a tool makes into a VisionPipeline (the configuration it was made
// with, navigation samples, frames, polls), and its replay into a fresh pipeline. `stairpilot vo
// --record-calls FILE` writes one; `vo_replay FILE` replays it on any build, the drone's under
// qemu-arm included, which is how the ARM build is checked against x86 on the same input
// (tests/host/tools/test_vo_arm.cpp) without an image decoder on the ARM side.
//
// File: "SPVOCAL1", then little-endian records, each a one-byte type:
//   config (once, first): t0 [f64, the first frame's absolute time, added back to output times],
//     front camera (w, h i32; fx fy cx cy k1 k2 p1 p2 k3 f32), R_body_cam (9 f32, row-major),
//     p_body_cam (3 f32), slam.max_tracks i32, image_delay_s f32, enable_flow u8,
//     bottom camera (as the front one)
//   nav: t_us i64, q_world_body (w x y z f32), p_world, v_world (3 f32 each), height_agl,
//     ground_z, height_sigma, pos_sigma (f32), valid u8
//   frame: camera u8 (0 front, 1 bottom), pixels u8 (0 gray, 1 UYVY), t_capture_us i64, seq u32,
//     width, height i32, then the rows without padding (gray: w bytes, UYVY: 2w bytes per row)
//   poll: now i64
//   end
// Host tooling, not the flight path: it allocates and uses stdio.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "firmware/vision/vision_pipeline.hpp"

namespace sp::vision {

class PipelineCallWriter {
 public:
  ~PipelineCallWriter() { close(); }
  // False with `error` when the file cannot be created.
  bool open(const std::string& path, const PipelineConfig& cfg, double t0, std::string& error);
  void nav(const NavSample& s);
  void gray(bool front, ImageView img, TimeUs t_capture_us, std::uint32_t seq);
  void uyvy(bool front, const hal::CameraFrame& f);
  void poll(TimeUs now);
  // Writes the end record; false if any write failed.
  bool close();
  bool is_open() const { return f_ != nullptr; }

 private:
  void put(const void* p, std::size_t n);
  std::FILE* f_ = nullptr;
  bool ok_ = true;
};

// What a replay gives per front frame (the SLAM's result), plus the pipeline at the end.
struct ReplayedFront {
  double t = 0.0;  // absolute time [s] (t0 added back)
  slam::SlamFrameResult r;
};

struct PipelineReplay {
  double t0 = 0.0;
  std::vector<ReplayedFront> front;
  int navs = 0, frames = 0, polls = 0;
};

// Replays `path` into a new synchronous pipeline. False with `error` naming what is wrong with
// the file (not one, truncated, a bad record).
bool replay_pipeline_calls(const std::string& path, PipelineReplay& out, std::string& error);

// The trajectory line `stairpilot vo` writes for a tracked front frame (TUM: t x y z qx qy qz qw,
// camera centre in the map frame), so the replay's file compares with vo's byte for byte when
// the numbers agree.
void format_tum_line(double t, const slam::SlamFrameResult& r, char* out, std::size_t cap);

}  // namespace sp::vision
