# Closed-loop flights: simulator + firmware in lockstep (issue 4's experiments). Each test is a
# few simulated minutes at 100-300x real time with the firmware in-process; the pty and ARM
# variants start stairpilot-fw as a process.
sp_test(test_closed_loop
  SOURCES test_basic_flight.cpp test_failsafe_flights.cpp test_delay_experiment.cpp test_lockstep_modes.cpp
  DEPS sp_sim_runner
  LABELS integration
  TIMEOUT 900)

# The same flights on the firmware's own optical flow and SLAM instead of the stand-in (issue 6):
# the cameras are rendered, so ~3-4 min of wall time.
sp_test(test_onboard_vision_flight
  SOURCES test_onboard_vision_flight.cpp
  DEPS sp_sim_runner
  LABELS integration
  TIMEOUT 900)

# Real clients against the simulated drone (issue 7): pymavlink as a ground station with and
# without the signing key. Runs the simulator in real time (~40 s).
add_test(NAME mavlink_real_client_flies_the_simulated_drone
  COMMAND ${SP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/clients/mavlink_flight.py $<TARGET_FILE:stairpilot>
          ${CMAKE_SOURCE_DIR}/scenarios/gcs.yaml ${CMAKE_CURRENT_BINARY_DIR}/mavlink_flight)
set_tests_properties(mavlink_real_client_flies_the_simulated_drone PROPERTIES LABELS "integration;python;realtime" TIMEOUT 180 COST 40)

# The hardware backend through pseudo-terminals (tests/integration/hardware).
add_subdirectory(hardware)

# node-ar-drone (npm ar-drone) against the SDK-compatible server: take off, front(0.2) 2 s, land.
add_test(NAME ardrone_sdk_client_flies_the_simulated_drone
  COMMAND ${SP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/clients/ardrone_sdk_flight.py $<TARGET_FILE:stairpilot>
          ${CMAKE_SOURCE_DIR}/scenarios/gcs.yaml ${CMAKE_CURRENT_BINARY_DIR}/ardrone_sdk_flight)
set_tests_properties(ardrone_sdk_client_flies_the_simulated_drone PROPERTIES LABELS "integration;node;realtime" TIMEOUT 180 COST 40
                     SKIP_RETURN_CODE 77)

# Load on the link: 600 datagrams/s of unsigned, wrongly signed, replayed and garbage MAVLink for
# 60 s while the drone hovers; compared with a quiet run (~2 min, real time).
add_test(NAME mavlink_flood_leaves_the_control_loop_alone
  COMMAND ${SP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/clients/mavlink_flood.py $<TARGET_FILE:stairpilot>
          ${CMAKE_SOURCE_DIR}/scenarios/hover.yaml ${CMAKE_CURRENT_BINARY_DIR}/mavlink_flood)
set_tests_properties(mavlink_flood_leaves_the_control_loop_alone PROPERTIES LABELS "integration;python;realtime" TIMEOUT 300 COST 110)
