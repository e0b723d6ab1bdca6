# stairpilot vo's call log and its replay on this build and on the drone build (pipeline_calls.hpp).
# Each test records a 7 s simulated flight with both cameras first (~20-30 s).
sp_test(test_vo_replay SOURCES test_vo_replay.cpp DEPS sp_cmd_vo sp_vision_pipeline_calls sp_sim_runner TIMEOUT 600)
target_compile_definitions(test_vo_replay PRIVATE SP_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
