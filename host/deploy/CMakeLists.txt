# sp_deploy: FTP and telnet clients, MD5, the drone's file layout and the deployment steps;
# the `stairpilot deploy` subcommand. Host only (POSIX sockets).
if(TARGET sp_deploy)
  return()
endif()
if(NOT TARGET sp_host_link)
  add_subdirectory(${CMAKE_SOURCE_DIR}/host/link ${CMAKE_BINARY_DIR}/host/link)
endif()
sp_host_library(sp_deploy
  SOURCES net.cpp md5.cpp telnet_shell.cpp ftp_client.cpp local_tools.cpp remote_layout.cpp deploy.cpp
  DEPS sp_host_link sp_sensors nlohmann_json::nlohmann_json)

sp_command(NAME deploy FUNCTION sp_cmd_deploy
  SUMMARY "put stairpilot-fw on the drone over FTP/telnet, start it, check its signed heartbeat; --restore"
  SOURCES deploy_command.cpp
  DEPS sp_deploy)
# The source tree, to build the drone preset from (overridable with $STAIRPILOT_SOURCE).
target_compile_definitions(sp_cmd_deploy PRIVATE SP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
