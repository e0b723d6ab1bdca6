sp_test(test_calibrate
  SOURCES test_ellipsoid_fit.cpp test_imu_calibration.cpp test_camera_calibration.cpp test_calibrate_command.cpp
  DEPS sp_calibrate sp_cmd_calibrate sp_sequence sp_log opencv_imgcodecs nlohmann_json::nlohmann_json)
