# Browser tests (Playwright via npm playwright-core, Debian's chromium): label e2e. They run the
# operator service with the simulated drone in real time (~30 s; label realtime, see
# tests/mission/CMakeLists.txt). A missing browser or npm
# package makes the test SKIP (exit 77), never pass.
find_program(SP_NODE node)
if(NOT SP_NODE)  # (stairpilot itself is defined after tests/: the generator expression resolves later)
  return()
endif()
add_test(NAME e2e_operator_page
  COMMAND ${SP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/operator_page.mjs --stairpilot $<TARGET_FILE:stairpilot>
          --out ${CMAKE_BINARY_DIR}/e2e-artifacts
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(e2e_operator_page PROPERTIES LABELS "e2e;realtime" TIMEOUT 900 SKIP_RETURN_CODE 77 COST 30)
