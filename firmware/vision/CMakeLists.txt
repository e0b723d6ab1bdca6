# Onboard image kernels: portable C++ everywhere, NEON twins on ARM (selected by __ARM_NEON).
sp_firmware_library(sp_vision
  SOURCES convert.cpp pyramid.cpp fast.cpp corner_score.cpp klt.cpp brief.cpp
  DEPS sp_common)

# Motion from the cameras (issue 6, sections 2-4; docs/slam.md): camera model, navigation history,
# bottom-camera optical-flow velocity; the front-camera SLAM (slam/); the fusion pipeline.
find_package(Threads REQUIRED)
sp_firmware_library(sp_vision_motion
  SOURCES camera_model.cpp nav_history.cpp optical_flow.cpp
  DEPS sp_vision)
add_subdirectory(slam)
# The fusion front-end the flight stack calls (vision_pipeline.hpp): camera frames in, EKF
# measurements (capture-timed) and host keyframes out.
sp_firmware_library(sp_vision_pipeline
  SOURCES vision_pipeline.cpp
  DEPS sp_slam sp_vision_motion sp_estimation sp_link)

# Recording and replay of the calls into a pipeline (pipeline_calls.hpp): `stairpilot vo
# --record-calls` and `vo_replay`, which checks the ARM build against x86 on the same input.
sp_firmware_library(sp_vision_pipeline_calls
  SOURCES pipeline_calls.cpp
  DEPS sp_vision_pipeline)
