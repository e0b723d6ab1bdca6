cmake_minimum_required(VERSION 3.25)
project(stairpilot VERSION 0.1.0 LANGUAGES C CXX)

# What this build tree produces. The presets set these; see CMakePresets.json.
#   SP_BUILD_HOST  host tools (stairpilot CLI, simulator, depth, detection, service); needs OpenCV etc.
#   SP_BUILD_FW    the stairpilot-fw executable and the firmware libraries
#   SP_FUZZ        libFuzzer targets in tests/fuzz (clang only)
#   SP_FIRMWARE_UNIT_TESTS  the tests under tests/firmware/ (off: only the HOST_ONLY ones; see sp_test)
option(SP_BUILD_HOST "Build the host tools (needs OpenCV, Ceres, ...)" ON)
option(SP_BUILD_FW "Build the firmware executable" ON)
option(SP_FUZZ "Build the libFuzzer targets" OFF)
option(SP_FIRMWARE_UNIT_TESTS "Build and register the firmware unit tests" ON)
option(SP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

include(cmake/Stairpilot.cmake)
include(CTest)

# Real recordings live outside the repository (../shared/data); tests skip when it is absent.
if(DEFINED ENV{STAIRPILOT_DATA})
  set(SP_DATA_DIR_DEFAULT "$ENV{STAIRPILOT_DATA}")
else()
  get_filename_component(SP_DATA_DIR_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
endif()
set(SP_DATA_DIR "${SP_DATA_DIR_DEFAULT}" CACHE PATH "Folder of real recordings (../shared/data)")
get_filename_component(SP_TOOLS_DIR "${SP_DATA_DIR}/../tools" ABSOLUTE)

# Eigen is header-only: only its own include folder is used, also when cross-compiling.
find_path(SP_EIGEN_INCLUDE Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)
add_library(sp_eigen INTERFACE)
target_include_directories(sp_eigen SYSTEM INTERFACE ${SP_EIGEN_INCLUDE})
target_compile_definitions(sp_eigen INTERFACE EIGEN_MPL2_ONLY EIGEN_NO_IO_IN_RT=1)

# GoogleTest from Debian's source package, built by this project for each target.
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
set(gtest_force_shared_crt ON CACHE BOOL "" FORCE)
add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/_googletest EXCLUDE_FROM_ALL SYSTEM)
include(GoogleTest)

if(SP_BUILD_HOST)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d objdetect videoio)
  find_package(Ceres REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json REQUIRED)
  find_package(CLI11 CONFIG QUIET)
  find_package(benchmark QUIET)
  find_package(Threads REQUIRED)
endif()

# Firmware: built for every target. Order follows the dependency direction
# common <- sensors <- estimation <- control <- app, common <- vision, common <- link.
foreach(dir common hal sensors estimation vision control link log app)
  if(EXISTS ${CMAKE_SOURCE_DIR}/firmware/${dir}/CMakeLists.txt)
    add_subdirectory(firmware/${dir})
  endif()
endforeach()

if(SP_BUILD_HOST)
  foreach(dir common link tools sim calibrate depth detect guidance service replay deploy)
    if(EXISTS ${CMAKE_SOURCE_DIR}/host/${dir}/CMakeLists.txt)
      add_subdirectory(host/${dir})
    endif()
  endforeach()
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

if(SP_BUILD_HOST)
  # Last: it collects the subcommands every module registered with sp_command().
  add_subdirectory(host/cli)
endif()
