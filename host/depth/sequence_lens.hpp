#pragma once
// The depth engine's lens from a recorded sequence's camera (docs/sequence-format.md), for the
// tools that feed the engine from a sequence (`stairpilot depth`, bench_depth).
#include "host/depth/camera.hpp"
#include "host/sim/render/cameras.hpp"

namespace sp::depth {

inline Lens lens_of(const sim::render::CameraModel& cam) {
  Lens lens;
  lens.width = cam.width;
  lens.height = cam.height;
  lens.fx = cam.fx;
  lens.fy = cam.fy;
  lens.cx = cam.cx;
  lens.cy = cam.cy;
  lens.k1 = cam.distortion.k1;
  lens.k2 = cam.distortion.k2;
  lens.p1 = cam.distortion.p1;
  lens.p2 = cam.distortion.p2;
  lens.k3 = cam.distortion.k3;
  return lens;
}

}  // namespace sp::depth
