# stairpilot vo: the onboard vision (firmware/vision) over recorded sequences (docs/slam.md).
sp_command(NAME vo FUNCTION vo_command
  SUMMARY "onboard flow + SLAM over a sequence (sim|kitti|euroc): camera trajectory in TUM format"
  SOURCES vo_command.cpp vo_input.cpp
  DEPS sp_vision_pipeline sp_vision_pipeline_calls sp_sequence sp_render opencv_core opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
