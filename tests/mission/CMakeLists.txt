# Mission success (issue 10): a subset within CI time (one stair variant and one no-stairs scene,
# flown at the same time in real time, ~1 minute). Label realtime: scripts/test runs those tests
# together, apart from the CPU-bound ones, because they mostly wait on the clock. The full table (10 stair variants + the no-stairs scenes) is
#   tests/mission/mission_table.py --stairpilot build/<dir>/host/cli/stairpilot --set full
find_package(Python3 COMPONENTS Interpreter QUIET)
if(NOT Python3_FOUND)
  return()
endif()
add_test(NAME mission_subset
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mission_table.py --stairpilot $<TARGET_FILE:stairpilot>
          --set subset --jobs 2 --check --out ${CMAKE_BINARY_DIR}/mission-subset.json
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(mission_subset PROPERTIES LABELS "mission;integration;realtime" TIMEOUT 1200 COST 100)
