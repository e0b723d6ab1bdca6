# Project-wide helpers. Every target of ours goes through one of these so that warnings,
# sanitizers and test registration are the same everywhere.

set(SP_WARNINGS -Wall -Wextra -Werror -Wno-psabi)
if(CMAKE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # A unity file #includes the sources, so GCC takes their test fixtures and file-local types
  # for types in a header's anonymous namespace (an ODR hazard) and warns; here it is none.
  list(APPEND SP_WARNINGS -Wno-subobject-linkage)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # The allocation-counting tests replace the global operator new/delete with a malloc/free
  # pair; GCC 12 sees the inlined pair through gtest's `new TestClass` and calls it mismatched.
  list(APPEND SP_WARNINGS -Wno-mismatched-new-delete)
endif()

# Targets that run in the flight loop are compiled without exceptions: a throw there would be
# control flow the loop's timing analysis cannot see. Host code links them normally.
set(SP_FIRMWARE_FLAGS -fno-exceptions)

if(SP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# SP_FUZZ: the fuzzers' coverage instrumentation goes on the firmware libraries only (what the
# fuzzers link: sp_firmware_library below); -fsanitize=fuzzer adds the driver. On the tests and
# their helpers it measured nothing and cost time: a comparison callback on every branch, which
# made up much of the host-asan ctest's time in the SLAM flights' ray caster.

# sp_no_unity(FILE...)
# The presets build in unity mode (CMAKE_UNITY_BUILD): a target's sources are compiled in
# batches, so Eigen's and GoogleTest's templates are instantiated once per batch instead of once
# per file. That more than halves a fresh build on two cores. A file whose file-local names
# (anonymous-namespace helpers, test fixtures) clash with a neighbour's is compiled on its own.
function(sp_no_unity)
  set_source_files_properties(${ARGN} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endfunction()

if(CMAKE_CROSSCOMPILING)
  set(SP_TARGET_ARM ON)
else()
  set(SP_TARGET_ARM OFF)
endif()

# sp_firmware_library(NAME SOURCES... [DEPS ...])
# A library that runs on the drone: C++17 + Eigen + the standard library, no exceptions.
function(sp_firmware_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SP_WARNINGS} ${SP_FIRMWARE_FLAGS})
  if(SP_FUZZ)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  target_link_libraries(${name} PUBLIC sp_eigen ${A_DEPS})
endfunction()

# sp_host_library(NAME SOURCES... [DEPS ...])
function(sp_host_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SP_WARNINGS})
  target_link_libraries(${name} PUBLIC sp_eigen ${A_DEPS})
endfunction()

# sp_test(NAME SOURCES... [DEPS ...] [LABELS ...] [TIMEOUT s] [COST s])
# A GoogleTest executable. On the drone preset it runs under qemu-arm through
# CMAKE_CROSSCOMPILING_EMULATOR. Tests find real recordings through SP_DATA_DIR and the source
# tree through SP_SOURCE_DIR; both are compile-time paths overridable with the environment
# variables STAIRPILOT_DATA and STAIRPILOT_SOURCE. COST (roughly its slowest test's seconds)
# makes `ctest -j` start these tests first on a fresh tree, which has no timing history yet;
# a long test started last would run on one core while the other waits.
#
# HOST_ONLY marks a firmware test that no other preset has (it needs a host library such as
# libcamera): it is kept when SP_FIRMWARE_UNIT_TESTS is off. With that option off, the other
# tests under tests/firmware/ are still defined but neither built by default nor registered:
# scripts/test turns it off for the host preset, because host-asan runs the same tests on x86
# (with sanitizers) and the drone preset on ARM.
#
# SP_TEST_OPTIMIZATION, when set, is the optimisation flag of the test executables' own source
# files; the libraries they test, and every benchmark, keep the build type's flags. The host
# preset sets -O1: its test files are about a third of the host build's compile time, and they
# compile 17-38 % faster at -O1 than at -O2 (measured on three of them), while the code they
# test is compiled exactly as the product is.
set(SP_TEST_OPTIMIZATION "" CACHE STRING "optimisation flag for test sources only (e.g. -O1); empty: the build type's")
function(sp_test name)
  cmake_parse_arguments(A "HOST_ONLY" "TIMEOUT;COST" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SP_WARNINGS} ${SP_TEST_OPTIMIZATION})
  target_compile_definitions(${name} PRIVATE
    SP_DATA_DIR="${SP_DATA_DIR}" SP_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SP_BINARY_DIR="${CMAKE_BINARY_DIR}")
  target_link_libraries(${name} PRIVATE ${A_DEPS} sp_test_support gtest)
  if(NOT SP_FIRMWARE_UNIT_TESTS AND NOT A_HOST_ONLY AND CMAKE_CURRENT_SOURCE_DIR MATCHES "^${CMAKE_SOURCE_DIR}/tests/firmware/")
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
    return()
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  if(NOT A_COST)
    set(A_COST 0)
  endif()
  set(labels ${A_LABELS})
  if(SP_TARGET_ARM)
    list(APPEND labels arm)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    DISCOVERY_TIMEOUT 120
    PROPERTIES TIMEOUT ${A_TIMEOUT} LABELS "${labels}" COST ${A_COST})
endfunction()

# sp_command(NAME name FUNCTION fn SUMMARY "one line" SOURCES ... [DEPS ...])
# Registers a subcommand of the host `stairpilot` executable. The function has the signature
# `int fn(int argc, char** argv)`, where argv[0] is the subcommand's name; give FUNCTION with its
# namespace when it has one (sp::cli::foo). host/cli generates
# the dispatch table from these registrations, so modules add commands without touching it.
function(sp_command)
  cmake_parse_arguments(A "" "NAME;FUNCTION;SUMMARY" "SOURCES;DEPS" ${ARGN})
  set(lib sp_cmd_${A_NAME})
  string(REPLACE "-" "_" lib ${lib})
  add_library(${lib} STATIC ${A_SOURCES})
  target_include_directories(${lib} PUBLIC ${CMAKE_SOURCE_DIR})
  target_compile_options(${lib} PRIVATE ${SP_WARNINGS})
  target_link_libraries(${lib} PUBLIC sp_eigen sp_cli_support ${A_DEPS})
  # The registry is a "|"-separated record and the summary becomes a C++ string literal.
  string(REPLACE "|" "/" summary "${A_SUMMARY}")
  string(REPLACE "\"" "'" summary "${summary}")
  string(REPLACE ";" "," summary "${summary}")
  set_property(GLOBAL APPEND PROPERTY SP_COMMANDS "${A_NAME}|${A_FUNCTION}|${summary}|${lib}")
endfunction()

# sp_fuzzer(NAME SOURCES... [DEPS ...] [CORPUS dir...])
# A libFuzzer target; only built when SP_FUZZ is on (host-asan preset, clang).
function(sp_fuzzer name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT SP_FUZZ)
    return()
  endif()
  add_executable(${name} ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SP_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  set_property(GLOBAL APPEND PROPERTY SP_FUZZERS ${name})
endfunction()

# sp_bench(NAME SOURCES... [DEPS ...])
# A benchmark program. On ARM it is run under arm-icount by scripts/bench; it takes an
# iteration count so that the per-operation instruction cost is (count(N) - count(0)) / N.
function(sp_bench name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SP_WARNINGS})
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  set_property(GLOBAL APPEND PROPERTY SP_BENCHES ${name})
endfunction()

# sp_icount_budget(NAME test BENCH target OP name N count BUDGET instructions [COST s] [FRAMES_CACHE])
# On the drone preset: a test that costs one operation of a benchmark program in ARM
# instructions with arm-icount, (count(N) - count(0)) / N, prints the figure and fails when it is
# above the budget. Instruction counts are deterministic, so this is a repeatable check, unlike
# a wall-clock limit. On other presets it does nothing. FRAMES_CACHE: the benchmark renders its
# input frames once, in an uncounted first run, instead of in both counted runs
# (scripts/icount-cost --frames-cache).
function(sp_icount_budget)
  cmake_parse_arguments(A "FRAMES_CACHE" "NAME;BENCH;OP;N;BUDGET;COST" "" ${ARGN})
  if(NOT SP_TARGET_ARM)
    return()
  endif()
  set(icount "${SP_TOOLS_DIR}/arm-icount/arm-icount")
  set(cache_args)
  if(A_FRAMES_CACHE)
    set(cache_args --frames-cache ${CMAKE_CURRENT_BINARY_DIR}/${A_NAME}.frames)
  endif()
  add_test(NAME ${A_NAME}
    COMMAND ${CMAKE_SOURCE_DIR}/scripts/icount-cost --icount ${icount} --budget ${A_BUDGET} ${cache_args}
            $<TARGET_FILE:${A_BENCH}> ${A_OP} ${A_N})
  if(NOT A_COST)
    set(A_COST 0)
  endif()
  set_tests_properties(${A_NAME} PROPERTIES LABELS "icount;arm" TIMEOUT 600 COST ${A_COST})
  if(NOT EXISTS ${icount})
    set_tests_properties(${A_NAME} PROPERTIES DISABLED TRUE)
  endif()
endfunction()
