# The flight stack (no I/O) is a library so that the simulator can also run it in-process and
# the tests can drive it tick by tick; stairpilot-fw adds the HAL backends and the loops.
sp_firmware_library(sp_flight_stack
  SOURCES flight_stack.cpp link_bridge.cpp lockstep_firmware.cpp camera_pipeline.cpp onboard_vision.cpp
          sdk_server.cpp flight_recorder.cpp
  DEPS sp_log sp_sensors sp_estimation sp_control sp_link sp_vision_pipeline sp_hal_sim sp_hal_posix sp_common)

# The AR.Drone 2.0 loops (--hal ardrone2): the hardware backends under the flight stack.
sp_firmware_library(sp_app_ardrone2
  SOURCES run_ardrone2.cpp board_ardrone2.cpp
  DEPS sp_flight_stack sp_hal_ardrone2 sp_hal_linux sp_hal_posix sp_common)

if(SP_BUILD_FW)
  add_executable(stairpilot-fw main.cpp run_lockstep.cpp run_link_only.cpp)
  target_include_directories(stairpilot-fw PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_options(stairpilot-fw PRIVATE ${SP_WARNINGS} ${SP_FIRMWARE_FLAGS})
  target_link_libraries(stairpilot-fw PRIVATE sp_app_ardrone2 sp_flight_stack sp_hal_sim sp_hal_posix sp_common)
endif()
