# The synthetic navboard capture: generator library (shared with the host inspect tests) and
# the program that rewrites fixtures/navboard-synthetic.bin.
add_library(sp_navboard_fixture STATIC navboard_fixture.cpp)
target_include_directories(sp_navboard_fixture PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(sp_navboard_fixture PRIVATE ${SP_WARNINGS})
target_link_libraries(sp_navboard_fixture PUBLIC sp_sensors)

add_executable(make_navboard_fixture make_navboard_fixture.cpp)
target_compile_options(make_navboard_fixture PRIVATE ${SP_WARNINGS})
target_link_libraries(make_navboard_fixture PRIVATE sp_navboard_fixture)

sp_test(test_sensors
  SOURCES test_bmp180.cpp test_navboard_packet.cpp test_navboard_stream.cpp test_navboard_convert.cpp
          test_motorboard.cpp test_navdata.cpp test_at_commands.cpp test_pave.cpp test_calibration_file.cpp
  DEPS sp_sensors sp_navboard_fixture)

# File-local names here clash with a neighbour's in a unity batch (see sp_no_unity).
sp_no_unity(test_pave.cpp)
