# Renderer tests, one file per concern, in one executable.
sp_test(test_render
  SOURCES test_cameras.cpp test_uyvy.cpp test_textures.cpp test_depth.cpp test_labels.cpp
          test_determinism.cpp test_effects.cpp test_sequence.cpp test_scenes.cpp
  DEPS sp_render sp_sequence opencv_calib3d)
# The `stairpilot render` command's own test.
sp_test(test_render_command SOURCES test_command.cpp DEPS sp_cmd_render opencv_imgcodecs)
