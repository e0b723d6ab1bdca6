#pragma once
// The optical-flow tests' flights of the bottom camera (test_optical_flow.cpp), over a floor and
// along a staircase, and their frames.
//
// Under qemu-arm, rendering these frames was most of the drone ctest's time (the ray caster's
// double arithmetic is emulated). So the host fixture generator (make_flow_frames.cpp, built
// with the machine's own compiler by tests/host/vision/fixtures) renders them with this same
// code at build time, and the ARM and host-asan tests read them from the build tree. The
// renderer gives identical bytes on x86 and ARM (synthetic_world.hpp); the test
// FlowFrames.PrerenderedFramesAreTheBytesThisBuildRenders checks that on every run, and a tree
// without the files renders the frames itself.
#include <cstdint>
#include <string>
#include <vector>

#include "synthetic_world.hpp"

namespace sp::vision::testing {

// A body trajectory: position, velocity and attitude at time t.
struct FlowMotion {
  double x0 = 0, y0 = 0, z = 1.0;
  double vx = 0, vy = 0;  // world velocity [m/s]
  double yaw_rate = 0;    // [rad/s]
  double tilt_amp = 0;    // roll/pitch oscillation amplitude [rad]
  double tilt_hz = 0.7;
  void at(double t, double* p, double* yaw, double* pitch, double* roll) const;
};

enum class FlowWorld { kFloor, kStairs };

struct FlowScene {
  const char* name;
  FlowWorld world;
  FlowMotion motion;
  int frames;  // at kFlowFrameRateHz from t = 0
};

constexpr double kFlowFrameRateHz = 60.0;

// Every flight the tests fly, by name ("hover", "floor_yaw_tilt", "stairs", "floor_1ms").
const std::vector<FlowScene>& flow_scenes();
const FlowScene& flow_scene(const std::string& name);  // aborts on an unknown name
SyntheticWorld flow_world(FlowWorld w);

// Frame k of a scene (the bottom camera's size, row-major gray), rendered here.
void render_flow_frame(const FlowScene& s, const SyntheticWorld& world, const std::vector<double>& rays, int k,
                       std::uint8_t* out);

// The frames file of a scene in a directory, and its reading and writing. The header holds the
// scene's name, size and a fingerprint of its parameters, so a file from other parameters is
// refused (with the reason in *why) rather than silently used.
std::string flow_frames_path(const std::string& dir, const FlowScene& s);
bool write_flow_frames(const std::string& path, const FlowScene& s, const std::vector<std::uint8_t>& frames);
bool read_flow_frames(const std::string& path, const FlowScene& s, std::vector<std::uint8_t>& frames,
                      std::string* why);

}  // namespace sp::vision::testing
