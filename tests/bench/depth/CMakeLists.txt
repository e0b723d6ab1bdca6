# Host-only: the dense depth engine never runs on the drone. The synthetic scene comes from the
# depth tests (tests/host/depth), the recorded-sequence reader from the simulator.
if(TARGET sp_depth AND TARGET sp_depth_testscene AND TARGET sp_sequence)
  sp_bench(bench_depth SOURCES bench_depth.cpp DEPS sp_depth sp_depth_testscene sp_sequence)
endif()
