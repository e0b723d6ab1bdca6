# Firmware vision kernels: portable vs NEON agreement, first-principles references, real frames.
# Real frames reach these tests (which also run on ARM, without OpenCV) as PGM files that the host
# program vision_make_fixtures writes into ${CMAKE_BINARY_DIR}/vision-fixtures at build time.
sp_test(test_vision
  SOURCES test_convert.cpp test_pyramid.cpp test_fast.cpp test_corner_score.cpp test_klt.cpp test_brief.cpp
          test_real_agreement.cpp
  DEPS sp_vision)

if(SP_BUILD_HOST)
  # The generator and the OpenCV comparisons build as ordinary targets of this tree.
  add_subdirectory(${CMAKE_SOURCE_DIR}/tests/host/vision ${CMAKE_BINARY_DIR}/tests/host/vision-from-firmware)
else()
  # Cross or sanitizer tree: build the generator with the machine's compiler and OpenCV, if any.
  find_program(SP_HOST_CXX NAMES c++ g++ clang++ NO_CMAKE_FIND_ROOT_PATH)
  find_path(SP_HOST_OPENCV_DIR OpenCVConfig.cmake
    PATHS /usr/lib/x86_64-linux-gnu/cmake/opencv4 /usr/lib/aarch64-linux-gnu/cmake/opencv4 /usr/lib/cmake/opencv4
          /usr/local/lib/cmake/opencv4
    NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH)
  if(SP_HOST_CXX AND SP_HOST_OPENCV_DIR)
    include(ExternalProject)
    ExternalProject_Add(vision_fixtures_generator
      SOURCE_DIR ${CMAKE_SOURCE_DIR}/tests/host/vision/fixtures
      BINARY_DIR ${CMAKE_BINARY_DIR}/vision-fixtures-generator
      CMAKE_ARGS -DCMAKE_CXX_COMPILER=${SP_HOST_CXX} -DCMAKE_BUILD_TYPE=Release -DOpenCV_DIR=${SP_HOST_OPENCV_DIR}
      CMAKE_CACHE_ARGS -DCMAKE_TOOLCHAIN_FILE:FILEPATH=
      BUILD_ALWAYS ON  # its own ninja decides what is out of date
      INSTALL_COMMAND ""
      BUILD_BYPRODUCTS ${CMAKE_BINARY_DIR}/vision-fixtures-generator/vision_make_fixtures
                      ${CMAKE_BINARY_DIR}/vision-fixtures-generator/vision_make_flow_frames
      EXCLUDE_FROM_ALL ON)
    set(_fixtures ${CMAKE_BINARY_DIR}/vision-fixtures)
    add_custom_command(OUTPUT ${_fixtures}/stamp
      COMMAND ${CMAKE_BINARY_DIR}/vision-fixtures-generator/vision_make_fixtures ${SP_DATA_DIR} ${_fixtures}
      COMMAND ${CMAKE_COMMAND} -E touch ${_fixtures}/stamp
      DEPENDS vision_fixtures_generator ${CMAKE_BINARY_DIR}/vision-fixtures-generator/vision_make_fixtures
      COMMENT "Converting real frames to PGM fixtures for the vision tests (host program)")
    # The optical-flow tests' frames (flow_scenes.hpp), rendered by the same code on this machine.
    add_custom_command(OUTPUT ${_fixtures}/flow-stamp
      COMMAND ${CMAKE_COMMAND} -E make_directory ${_fixtures}
      COMMAND ${CMAKE_BINARY_DIR}/vision-fixtures-generator/vision_make_flow_frames ${_fixtures}
      COMMAND ${CMAKE_COMMAND} -E touch ${_fixtures}/flow-stamp
      DEPENDS vision_fixtures_generator ${CMAKE_BINARY_DIR}/vision-fixtures-generator/vision_make_flow_frames
      COMMENT "Rendering the optical-flow tests' frames (host program)")
    add_custom_target(vision_fixtures ALL DEPENDS ${_fixtures}/stamp ${_fixtures}/flow-stamp)
  else()
    message(STATUS "vision: no host C++ compiler with OpenCV; the real-frame vision tests will skip")
  endif()
endif()
if(TARGET vision_fixtures)
  add_dependencies(test_vision vision_fixtures)
endif()

# Flow, SLAM and the vision pipeline (issue 6, sections 2-4). Synthetic scenes with exact truth
# (synthetic_world.hpp: a deterministic ray caster, identical bytes on x86 and ARM).
add_library(sp_vision_synthetic STATIC synthetic_world.cpp flow_scenes.cpp)
target_include_directories(sp_vision_synthetic PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(sp_vision_synthetic PRIVATE ${SP_WARNINGS})
if(SP_SANITIZE)
  # The ray caster makes the tests' images and is not under test; instrumented it was 3/4 of
  # the SLAM flights' time under ASan. Everything it feeds is still instrumented.
  set_source_files_properties(synthetic_world.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=address,undefined")
endif()
target_link_libraries(sp_vision_synthetic PUBLIC sp_vision_motion)
sp_test(test_vision_motion
  SOURCES test_camera_model.cpp test_nav_history.cpp test_optical_flow.cpp
  DEPS sp_vision_motion sp_vision_synthetic)
if(TARGET vision_fixtures)
  # Its flow tests read the frames the host rendered (flow_scenes.hpp) instead of rendering
  # them under qemu or ASan.
  add_dependencies(test_vision_motion vision_fixtures)
endif()
target_sources(sp_vision_synthetic PRIVATE slam_scenario.cpp)
target_link_libraries(sp_vision_synthetic PUBLIC sp_slam)
# The SLAM flights render ~300 synthetic frames each; under qemu-arm that is ~25x slower than
# x86 (about 20 minutes for the three), so they run on x86 and under ASan, not in the drone preset.
if(NOT SP_TARGET_ARM)
  sp_test(test_slam
    SOURCES test_slam_flight.cpp
    DEPS sp_slam sp_vision_synthetic TIMEOUT 900)
endif()

# vo_replay (pipeline_calls.hpp): built in every tree; tests/host/tools/vo runs the drone
# tree's under qemu-arm against `stairpilot vo` on x86.
add_executable(vo_replay vo_replay_main.cpp)
target_include_directories(vo_replay PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_options(vo_replay PRIVATE ${SP_WARNINGS} ${SP_FIRMWARE_FLAGS})
target_link_libraries(vo_replay PRIVATE sp_vision_pipeline_calls)
