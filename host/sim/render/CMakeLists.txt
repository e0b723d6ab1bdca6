# Camera renderer of the simulator (host only: rendering never runs on the drone) and the
# recorded-sequence format (docs/sequence-format.md).
sp_host_library(sp_render
  SOURCES cameras.cpp uyvy.cpp textures.cpp scene.cpp renderer.cpp
  DEPS sp_sim opencv_core opencv_imgproc Threads::Threads)
target_include_directories(sp_render SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The renderer's inner loops are float arithmetic on every pixel; without optimisation a frame
# is several times slower, which makes even debug builds of the simulator miss real time.
target_compile_options(sp_render PRIVATE $<$<CONFIG:Debug>:-O2>)

sp_host_library(sp_sequence
  SOURCES sequence.cpp
  DEPS sp_render opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)

sp_command(NAME render FUNCTION sp::cli::sp_cmd_render
  SUMMARY "render one simulated camera view of a scenario (image, depth, labels)"
  SOURCES render_command.cpp
  DEPS sp_render sp_sequence opencv_imgcodecs)

