if(SP_BUILD_FW)
  # The release artefact itself: a static ARM EABI5 executable for Cortex-A8 + NEON that starts
  # under qemu-arm -cpu cortex-a8 (drone preset); on x86 it only checks that it runs.
  add_test(NAME firmware_binary_is_what_the_drone_runs
    COMMAND ${CMAKE_SOURCE_DIR}/tests/firmware/app/check_binary.sh $<TARGET_FILE:stairpilot-fw>
            $<IF:$<BOOL:${SP_TARGET_ARM}>,arm,native>)
  set_tests_properties(firmware_binary_is_what_the_drone_runs PROPERTIES LABELS "binary")
endif()

sp_test(test_flight_stack SOURCES test_flight_stack.cpp test_sdk_server.cpp test_onboard_vision.cpp DEPS sp_flight_stack)
# Its own binary: it replaces the global operator new. ASan supplies its own allocator, so the
# count is only meaningful (and the test only built) without sanitizers.
if(NOT SP_SANITIZE)
  sp_test(test_no_allocation SOURCES test_no_allocation.cpp DEPS sp_flight_stack)
endif()
