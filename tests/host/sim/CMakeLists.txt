# Simulator tests, one file per concern, in one executable (a test binary per file cost a link
# and a GoogleTest discovery each). The renderer's tests live in render/ with their own list.
sp_test(test_sim
  SOURCES test_scenario.cpp test_world.cpp test_physics.cpp test_sensors.cpp test_wifi.cpp
          test_simulator.cpp
  DEPS sp_sim)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(test_physics.cpp test_world.cpp)
