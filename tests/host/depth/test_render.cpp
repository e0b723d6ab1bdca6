// LiveRenderer::render (threads, SIMD, the span-based hole fill, scratch reused between renders)
// against the plain reference implementation in render_reference.hpp, on keyframe clouds
// ray-cast from the synthetic staircase. Tolerance: none. The renderer does the reference's
// float operations in the reference's order, so the depth images, the projected-point count and
// the point cloud must be identical; any difference is a change of what the render computes.
#include <gtest/gtest.h>

#include <random>

#include "host/depth/params.hpp"
#include "tests/host/depth/render_reference.hpp"
#include "tests/host/depth/synthetic_scene.hpp"

namespace sp::depth::test {
namespace {

Eigen::Isometry3d sweep_pose(double i) {
  return look_along_x({0.2 + 0.02 * i, 0.5 - 0.1 * i, 0.75}, 0.05 * std::sin(0.7 * i), 12.0 * M_PI / 180.0);
}

// Eight keyframes along a sideways sweep, ray-cast at 160x90 (cheap), every pixel a point with
// 1 % depth noise (so blocks mix depths and the edge tolerance has work), plus points every
// render must reject: behind the camera, beyond max_z, far outside the field of view.
const CloudList& clouds() {
  static const CloudList c = [] {
    CloudList out;
    const Scene scene = Scene::staircase();
    const Lens lens = test_lens(false).scaled(160, 90);
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.0f, 0.01f);
    for (int k = 0; k < 8; ++k) {
      auto cloud = std::make_shared<KeyframeCloud>();
      cloud->keyframe_id = static_cast<std::uint32_t>(k + 1);
      cloud->T_world_cam = sweep_pose(k);
      const View v = render(scene, lens, cloud->T_world_cam, 0.0, 1);
      for (int y = 0; y < v.depth.rows; ++y)
        for (int x = 0; x < v.depth.cols; ++x) {
          const float z = v.depth.at<float>(y, x) * (1.0f + noise(rng));
          if (!(z > 0.0f)) continue;
          cloud->p_cam.emplace_back(static_cast<float>((x - lens.cx) / lens.fx) * z,
                                    static_cast<float>((y - lens.cy) / lens.fy) * z, z);
          cloud->idepth_var.push_back(1e-4f * static_cast<float>(1 + x % 7));
        }
      for (float z : {-1.0f, 0.05f, 7.0f, 80.0f}) {
        cloud->p_cam.emplace_back(0.1f, 0.1f, z);
        cloud->p_cam.emplace_back(5.0f * z, 0.0f, z);
        cloud->idepth_var.insert(cloud->idepth_var.end(), 2, 1e-3f);
      }
      out.push_back(std::move(cloud));
    }
    return out;
  }();
  return c;
}

void expect_as_reference(LiveRenderer& renderer, const CloudList& cl, const Eigen::Isometry3d& T, const Rectifier& lens,
                         bool want_points) {
  LiveDepth live;
  renderer.render(cl, T, lens, want_points, live);
  const ReferenceRender ref = reference_render(renderer.params(), cl, T, lens);
  ASSERT_EQ(live.depth_m.type(), CV_32F);
  ASSERT_EQ(live.depth_m.size(), ref.depth_m.size());
  int differ = 0;
  double worst = 0.0;
  for (int y = 0; y < ref.depth_m.rows; ++y)
    for (int x = 0; x < ref.depth_m.cols; ++x) {
      const float a = live.depth_m.at<float>(y, x), b = ref.depth_m.at<float>(y, x);
      if (a != b) {
        ++differ;
        worst = std::max(worst, std::abs(static_cast<double>(a) - b));
      }
    }
  EXPECT_EQ(differ, 0) << "largest difference " << worst * 1e3 << " mm";
  EXPECT_EQ(live.points_projected, ref.points_projected);
  const auto sel = nearest_keyframes(cl, T, renderer.params().nearest_keyframes, renderer.params().kf_distance_lookahead);
  ASSERT_EQ(live.keyframe_ids.size(), sel.size());
  for (std::size_t i = 0; i < sel.size(); ++i) EXPECT_EQ(live.keyframe_ids[i], cl[sel[i]]->keyframe_id);
  if (want_points) {
    ASSERT_EQ(live.p_cam.size(), ref.p_cam.size());
    ASSERT_EQ(live.idepth_var.size(), ref.idepth_var.size());
    EXPECT_TRUE(std::equal(live.p_cam.begin(), live.p_cam.end(), ref.p_cam.begin()));
    EXPECT_TRUE(std::equal(live.idepth_var.begin(), live.idepth_var.end(), ref.idepth_var.begin()));
  } else {
    EXPECT_TRUE(live.p_cam.empty());
    EXPECT_TRUE(live.idepth_var.empty());
  }
}

TEST(LiveRender, DefaultsMatchTheReferenceAcrossPosesAndLenses) {
  const Rectifier live_lens(test_lens(true), 0.0);
  const Rectifier small_lens(test_lens(true).scaled(320, 180), 0.0);
  LiveRenderer renderer;  // one renderer throughout: its buffers carry over between renders
  int with_depth = 0;
  for (double i : {3.5, 1.2, 6.0}) {
    SCOPED_TRACE(i);
    expect_as_reference(renderer, clouds(), sweep_pose(i), live_lens, i == 1.2);
    LiveDepth live;
    renderer.render(clouds(), sweep_pose(i), live_lens, false, live);
    with_depth += static_cast<std::size_t>(cv::countNonZero(live.depth_m > 0.0f)) > live.depth_m.total() / 4;
  }
  EXPECT_EQ(with_depth, 3);  // the scene is in view: the comparison is not between empty images
  expect_as_reference(renderer, clouds(), sweep_pose(2.0), small_lens, true);
  expect_as_reference(renderer, clouds(), sweep_pose(2.0), live_lens, false);
}

TEST(LiveRender, OtherParametersMatchTheReference) {
  const Rectifier lens(test_lens(true).scaled(320, 180), 0.0);
  const Eigen::Isometry3d T = sweep_pose(4.3);
  struct Case {
    const char* name;
    RenderParams p;
  };
  std::vector<Case> cases;
  cases.push_back({"thesis baseline", thesis_baseline_params().render});
  RenderParams p;
  p.erode_w = 8;  // even width: not centred spans, OpenCV's erosion
  cases.push_back({"erode 8x6", p});
  p = {};
  p.erode_w = 3;
  p.erode_h = 2;
  cases.push_back({"erode 3x2", p});
  p = {};
  p.erode_w = 0;
  cases.push_back({"no hole fill", p});
  p = {};
  p.upscale = 2;
  cases.push_back({"upscale 2", p});
  p = {};
  p.upscale = 1;
  p.blur_size = 1;
  cases.push_back({"upscale 1, no blur", p});
  p = {};
  p.edge_tol_rel = 0.0f;
  p.nearest_keyframes = 3;
  cases.push_back({"tolerance 0, 3 keyframes", p});
  p = thesis_baseline_params().render;
  p.erode_w = 0;
  cases.push_back({"thesis, no hole fill", p});
  LiveRenderer renderer;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    renderer.set_params(c.p);
    expect_as_reference(renderer, clouds(), T, lens, true);
  }
}

TEST(LiveRender, NothingToProjectGivesAnEmptyImage) {
  const Rectifier lens(test_lens(true).scaled(320, 180), 0.0);
  LiveRenderer renderer;
  LiveDepth live;
  renderer.render(clouds(), sweep_pose(2.0), lens, true, live);  // leaves scratch behind
  renderer.render({}, sweep_pose(2.0), lens, true, live);
  EXPECT_EQ(cv::countNonZero(live.depth_m), 0);
  EXPECT_EQ(live.points_projected, 0u);
  EXPECT_TRUE(live.p_cam.empty());
  // 50 m back: every point is beyond max_z.
  Eigen::Isometry3d away = sweep_pose(2.0);
  away.translation() -= 50.0 * away.linear().col(2);
  expect_as_reference(renderer, clouds(), away, lens, true);
  renderer.render(clouds(), away, lens, false, live);
  EXPECT_EQ(cv::countNonZero(live.depth_m), 0);
}

}  // namespace
}  // namespace sp::depth::test
