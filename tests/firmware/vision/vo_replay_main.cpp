// vo_replay CALLS --out TRAJ: replays a pipeline call log (`stairpilot vo --record-calls`,
// firmware/vision/pipeline_calls.hpp) into this build's vision pipeline and writes the front
// camera's trajectory as `stairpilot vo` does. Built in every tree; the drone's runs under
// qemu-arm, which is how tests/host/tools/vo compares the ARM build with x86 on the same input.
#include <cstdio>
#include <cstring>
#include <string>

#include "firmware/vision/pipeline_calls.hpp"

int main(int argc, char** argv) {
  std::string in, out;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf("usage: vo_replay CALLS --out TRAJ\n"
                  "  replays CALLS (stairpilot vo --record-calls) into this build's vision pipeline and\n"
                  "  writes the tracked front frames' poses to TRAJ (TUM: t x y z qx qy qz qw, map frame)\n");
      return 0;
    }
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out = argv[++i];
    } else if (in.empty() && argv[i][0] != '-') {
      in = argv[i];
    } else {
      std::fprintf(stderr, "vo_replay: unknown or incomplete argument '%s' (try --help)\n", argv[i]);
      return 2;
    }
  }
  if (in.empty() || out.empty()) {
    std::fprintf(stderr, "vo_replay: needs CALLS and --out TRAJ (try --help)\n");
    return 2;
  }
  sp::vision::PipelineReplay r;
  std::string error;
  if (!sp::vision::replay_pipeline_calls(in, r, error)) {
    std::fprintf(stderr, "vo_replay: %s\n", error.c_str());
    return 1;
  }
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "vo_replay: cannot write '%s'\n", out.c_str());
    return 1;
  }
  int tracked = 0;
  char line[160];
  for (const sp::vision::ReplayedFront& fr : r.front) {
    if (!fr.r.pose_valid) continue;
    sp::vision::format_tum_line(fr.t, fr.r, line, sizeof line);
    std::fputs(line, f);
    ++tracked;
  }
  if (std::fclose(f) != 0) {
    std::fprintf(stderr, "vo_replay: writing '%s' failed\n", out.c_str());
    return 1;
  }
  std::printf("vo_replay: %d navigation samples, %d frames, %d polls; %d of %zu front frames tracked\n", r.navs,
              r.frames, r.polls, tracked, r.front.size());
  return 0;
}
