#pragma once
// A small deterministic ray caster for the flow and SLAM tests: a world of axis-aligned boxes
// (one of them the room, seen from inside) with a procedural texture on every face, rendered
// through the firmware's camera model (plumb-bob distortion included), so the tests know the
// exact pose and depth of every pixel.
//
// Determinism: scalar double arithmetic with +, -, *, / and sqrt only (no libm
// transcendentals; sines and cosines come from det_sincos below), so the x86 and the ARM builds
// render the same bytes and can be compared against each other.
#include <cstdint>
#include <vector>

#include "firmware/vision/camera_model.hpp"

namespace sp::vision::testing {

// sin and cos by range reduction and Taylor series, to ~1e-16, identical on every platform.
void det_sincos(double a, double* s, double* c);

struct Pose {
  double R_wc[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major, camera -> world
  double c[3] = {0, 0, 0};                        // camera centre in the world
};
// Camera pose of a body at (x, y, z) with yaw (about world z), pitch and roll (Z-Y-X), for a
// camera mounted with R_body_cam / p_body_cam.
Pose camera_pose(double x, double y, double z, double yaw, double pitch, double roll, const Mat3f& R_body_cam,
                 const Vec3f& p_body_cam);

struct Box {
  double lo[3], hi[3];
  std::uint32_t seed;
  bool room;  // seen from inside (the walls, floor and ceiling)
};

class SyntheticWorld {
 public:
  void add_room(double x0, double y0, double z0, double x1, double y1, double z1, std::uint32_t seed);
  void add_box(double x0, double y0, double z0, double x1, double y1, double z1, std::uint32_t seed);
  // An office-like room of 8 x 6 x 3 m around the origin with furniture boxes.
  static SyntheticWorld office();
  // A floor with a straight staircase along +x starting at x0 (steps of rise x run), in a room.
  static SyntheticWorld stairs(double x0, int steps, double rise, double run);

  // Texture value 0..255 at a hit point on a face.
  double texture(const double hit[3], int box, int face) const;

  // Renders a gray image. Rays come from the camera's table (make_rays), one per pixel centre.
  void render(const std::vector<double>& rays, const CameraIntrinsics& cam, const Pose& pose, std::uint8_t* out,
              int stride) const;
  // Height of the surface below (x, y): the top of the highest box face under it (0 = floor).
  double ground_height(double x, double y) const;

 private:
  // Every box's lo and hi corners minus o (6 doubles per box).
  void corners_relative_to(const double o[3], std::vector<double>& rel) const;
  // Nearest hit along direction d (|d| arbitrary) from the point `rel` was made for: distance
  // factor t (hit at o + t d), false when nothing is hit.
  bool nearest(const std::vector<double>& rel, const double d[3], double* t, int* box, int* face) const;
  std::vector<Box> boxes_;
};

// Per-pixel undistorted rays (x, y, 1) of a camera, row-major, 3 doubles each.
std::vector<double> make_rays(const CameraIntrinsics& cam);

}  // namespace sp::vision::testing
