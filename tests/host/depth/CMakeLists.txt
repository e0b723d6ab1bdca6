# Tests of host/depth, one file per concern. The synthetic scene (a small ray caster independent
# of the simulator's renderer) is shared with the benchmark in tests/bench/depth.
add_library(sp_depth_testscene STATIC synthetic_scene.cpp)
target_include_directories(sp_depth_testscene PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(sp_depth_testscene PRIVATE ${SP_WARNINGS})
target_link_libraries(sp_depth_testscene PUBLIC sp_depth)

foreach(t engine_synthetic bad_input render)
  sp_test(test_depth_${t} SOURCES test_${t}.cpp DEPS sp_depth sp_depth_testscene)
endforeach()
