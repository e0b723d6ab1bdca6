// The firmware as a process: stairpilot-fw over two pseudo-terminals (its navboard decoder reads
// the pty as it would /dev/ttyO1) gives the same report as the in-process flight stack, bit for
// bit apart from `wall`; the ARM build under qemu-arm agrees within float tolerance.
#include <unistd.h>

#include "tests/integration/flight_helpers.hpp"

namespace sp::sim {
using namespace testing;

TEST(LockstepModes, X86ProcessOverPtysMatchesInProcess) {
  const std::string fw = std::string(SP_BINARY_DIR) + "/firmware/app/stairpilot-fw";
  if (access(fw.c_str(), X_OK) != 0) GTEST_SKIP() << fw << " is not built";
  RunOptions a = options_for("square.yaml", FirmwareKind::kInProcess);
  a.duration_s = 25;
  RunOptions b = a;
  b.firmware.kind = FirmwareKind::kX86;
  b.firmware.binary = fw;
  auto ra = fly(a), rb = fly(b);
  EXPECT_GT(rb["navboard"]["packets_decoded"].get<int>(), 4000);
  for (auto* r : {&ra, &rb}) {
    r->erase("wall");
    r->erase("firmware");
  }
  EXPECT_EQ(ra.dump(), rb.dump());
}

// "ArmBuild" in the name: scripts/test runs this only once the drone build is complete.
TEST(LockstepModes, ArmBuildUnderQemuFliesTheSameMission) {
  const std::string fw = std::string(SP_BINARY_DIR) + "/../drone/firmware/app/stairpilot-fw";
  if (access(fw.c_str(), X_OK) != 0) GTEST_SKIP() << fw << " is not built (drone preset)";
  RunOptions a = options_for("hover.yaml", FirmwareKind::kInProcess);
  a.duration_s = 20;
  RunOptions b = a;
  b.firmware.kind = FirmwareKind::kArm;
  b.firmware.binary = fw;
  const auto ra = fly(a), rb = fly(b);
  EXPECT_EQ(ra["mode_transitions"].size(), rb["mode_transitions"].size());
  EXPECT_NEAR(ra["hover_rmse_m"].get<double>(), rb["hover_rmse_m"].get<double>(), 0.005);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(ra["final_position"][i].get<double>(), rb["final_position"][i].get<double>(), 0.05);
}

}  // namespace sp::sim
