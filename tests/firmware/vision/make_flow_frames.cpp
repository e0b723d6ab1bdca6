// vision_make_flow_frames OUT_DIR: renders the optical-flow tests' frames (flow_scenes.hpp) into
// OUT_DIR, for the build trees whose tests would otherwise render them under qemu or ASan.
#include <cstdio>
#include <cstring>
#include <vector>

#include "firmware/vision/optical_flow.hpp"
#include "flow_scenes.hpp"

using namespace sp::vision;
using namespace sp::vision::testing;

int main(int argc, char** argv) {
  if (argc != 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fprintf(argc == 2 ? stdout : stderr,
                 "usage: vision_make_flow_frames OUT_DIR\n"
                 "Renders the optical-flow tests' frames (tests/firmware/vision/flow_scenes.hpp) into OUT_DIR.\n");
    return argc == 2 ? 0 : 2;
  }
  const FlowConfig cfg;
  const std::vector<double> rays = make_rays(cfg.camera);
  const std::size_t px = static_cast<std::size_t>(cfg.camera.width) * cfg.camera.height;
  for (const FlowScene& s : flow_scenes()) {
    const SyntheticWorld world = flow_world(s.world);
    std::vector<std::uint8_t> frames(px * static_cast<std::size_t>(s.frames));
    for (int k = 0; k < s.frames; ++k) render_flow_frame(s, world, rays, k, frames.data() + px * k);
    const std::string path = flow_frames_path(argv[1], s);
    if (!write_flow_frames(path, s, frames)) {
      std::fprintf(stderr, "vision_make_flow_frames: cannot write %s\n", path.c_str());
      return 1;
    }
    std::printf("vision_make_flow_frames: %s: %d frames\n", path.c_str(), s.frames);
  }
  return 0;
}
