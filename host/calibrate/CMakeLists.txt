# Bench calibration (docs/calibration.md): the IMU/magnetometer procedure over raw navboard
# packets, camera intrinsics from chessboard views (OpenCV), the simulated sessions the tests
# and the `simulate-*` subcommands use, and the `stairpilot calibrate` command.
sp_host_library(sp_calibrate
  SOURCES imu_calibration.cpp ellipsoid_fit.cpp synthetic_imu.cpp camera_calibration.cpp
  DEPS sp_sensors sp_sim sp_render opencv_core opencv_imgproc opencv_calib3d)
target_include_directories(sp_calibrate SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

sp_command(NAME calibrate FUNCTION sp::cli::calibrate_command
  SUMMARY "bench calibration: IMU + magnetometer from navboard bytes, camera intrinsics from chessboard images"
  SOURCES calibrate_command.cpp camera_command.cpp
  DEPS sp_calibrate sp_sequence sp_log opencv_imgcodecs nlohmann_json::nlohmann_json)

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(camera_command.cpp camera_calibration.cpp)
