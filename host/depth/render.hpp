#pragma once
// The depth image in the live pose (thesis Listings 5.2-5.3): the nearest keyframes' points are
// moved into the live camera (5.2), kept if min_z < z < max_z, projected through the live lens
// (plumb-bob, so the image lines up with the camera's own pixels) at `upscale` times the
// resolution into a min-z buffer (5.3), empty pixels are filled by an erosion with an ellipse,
// the buffer is brought back to the live size with an area average and smoothed with a 5x5
// Gaussian. Values are z along the optical axis in metres, 0 = no value.
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "host/depth/camera.hpp"
#include "host/depth/keyframe.hpp"
#include "host/depth/params.hpp"

namespace sp::depth {

struct LiveDepth {
  cv::Mat depth_m;                     // CV_32F, the live lens's size; z [m], 0 = no value
  std::vector<Eigen::Vector3f> p_cam;  // the aggregated cloud P_sigma in the live camera [m]
  std::vector<float> idepth_var;       // per point [1/m^2]
  std::vector<std::uint32_t> keyframe_ids;  // the keyframes used, nearest first
  std::size_t points_projected = 0;
};

using CloudList = std::vector<std::shared_ptr<const KeyframeCloud>>;

// Indices of the `n` keyframes nearest the live pose by the thesis's distance: between the
// points `lookahead` metres in front of each camera (so orientation counts as well as position).
std::vector<std::size_t> nearest_keyframes(const CloudList& clouds, const Eigen::Isometry3d& T_world_cam, int n,
                                           float lookahead);

// One render at a time per object (it holds scratch buffers); a render itself runs on the
// threads of OpenCV's pool (cv::parallel_for_), see render.cpp for how the work is split.
class LiveRenderer {
 public:
  explicit LiveRenderer(const RenderParams& p = {}) : p_(p) {}
  void set_params(const RenderParams& p) { p_ = p; }
  const RenderParams& params() const { return p_; }
  // `lens` is the live camera; `want_points` also fills out.p_cam / idepth_var.
  void render(const CloudList& clouds, const Eigen::Isometry3d& T_world_cam, const Rectifier& lens, bool want_points,
              LiveDepth& out);

 private:
  // A point that landed in the up-scaled buffer: its cell and z [mm].
  struct Cell {
    std::uint16_t row, col, z;
  };
  // Pieces each step is cut into for the thread pool (render.cpp says why more than two).
  static constexpr int kChunks = 8;
  // One run of the points: the cells it produced, by band of up-scaled rows, and the points it
  // kept.
  struct Stripe {
    std::vector<Cell> cells[kChunks];
    std::vector<Eigen::Vector3f> p_cam;
    std::vector<float> idepth_var;
  };
  // A horizontal span of the hole-fill kernel: kernel row `dy` (relative to the anchor) covers
  // columns anchor-r .. anchor+r.
  struct Span {
    int dy, r;
  };
  void project(const CloudList& clouds, const std::vector<std::size_t>& sel, const Eigen::Isometry3d& T_world_cam,
               const Rectifier& lens, bool want_points, int W, int H);
  void fill_and_average(int band, const std::vector<Span>& spans, int r_max, int W, int H, int w, bool write_full,
                        LiveDepth& out);
  void clear_rows(int Y0, int Y1, int W);  // zbuf_'s rows [Y0, Y1) back to empty

  RenderParams p_;
  Stripe stripes_[kChunks];
  std::vector<Span> spans_;
  bool spans_ok_ = false;              // the kernel is a stack of centred spans (ellipses of odd width)
  int span_r_max_ = 0;
  std::vector<std::uint16_t> ring_[kChunks];  // per band: hole-fill rows (see render.cpp)
  std::vector<std::uint8_t> band_of_row_;     // up-scaled row -> band
  cv::Mat zbuf_;                        // CV_16U up-scaled min-z buffer [mm], kEmpty = nothing; empty between renders
  std::vector<std::uint8_t> row_hit_;   // rows of zbuf_ that hold a value
  cv::Mat full_;                        // the filled buffer, for thesis_exact's OpenCV steps
  cv::Mat eroded_, kernel_, small_, valid_, blur_v_, blur_m_;
  int kernel_w_ = 0, kernel_h_ = 0;
};

}  // namespace sp::depth
