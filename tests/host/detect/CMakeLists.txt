# Unit tests of host/detect, one file per concern, in one executable.
sp_test(test_detect
  SOURCES test_lines.cpp test_clip.cpp test_ransac2d.cpp test_ladder.cpp test_period.cpp
          test_projection_model.cpp test_curvature.cpp test_geometry3d.cpp test_classifier.cpp
          test_camera.cpp test_pipeline_synthetic.cpp test_debug_output.cpp
  DEPS sp_detect)
# Real development photos (skipped when ../shared/data is absent).
sp_test(test_detect_photos SOURCES test_photos.cpp DEPS sp_detect TIMEOUT 600)
# The command line: exit codes and JSON of `stairpilot detect` (runs the built binary).
sp_test(test_detect_cli SOURCES test_cli.cpp DEPS sp_detect)
add_dependencies(test_detect_cli stairpilot)

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(test_ladder.cpp)
