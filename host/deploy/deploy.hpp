#pragma once
// `stairpilot deploy`: puts stairpilot-fw on an AR.Drone 2.0 over its stock FTP and telnet
// servers, starts it, and proves it runs by waiting for its signed MAVLink heartbeat; or puts
// the drone back to stock (--restore). Steps and failure handling: README.md in this folder.
#include <cstdint>
#include <functional>
#include <string>

namespace sp::deploy {

struct DeployOptions {
  std::string drone;                 // host name or IPv4 address (the drone is 192.168.1.1)
  std::uint16_t ftp_port = 21;       // BusyBox ftpd, anonymous, serves /data/video
  std::uint16_t telnet_port = 23;    // BusyBox telnetd, root shell without login
  std::uint16_t mavlink_port = 14555;  // UDP port stairpilot-fw listens on (its --udp-port default)
  bool autostart = false;            // also install the boot hook
  bool restore = false;              // put the drone back to stock instead of deploying
  bool dry_run = false;              // print every step and command, touch nothing
  bool verbose = false;              // print the drone commands while running them
  bool keep_logs = false;            // --restore: keep /data/video/stairpilot/logs
  bool link_only = false;            // start the firmware as --link-only (nothing flies)
  std::string key_file;              // MAVLink signing key (64 hex digits)
  std::string firmware;              // ARM stairpilot-fw; empty: build the drone preset
  std::string config;                // optional file uploaded as stairpilot.conf
  std::string navboard_calibration;  // optional `stairpilot calibrate imu` file, checked, uploaded, given to the firmware
  std::string fw_args;               // firmware arguments; empty: the default for the mode
  std::string remote_root = "/";     // tests: a folder laid out like the drone's root
  std::string launcher;              // tests: prefix for the firmware command (qemu-arm ...)
  std::string source_dir;            // the stairpilot source tree (to build the drone preset)
  std::string build_dir;             // the drone build folder; empty: <source_dir>/build/drone
  std::string strip_tool = "arm-linux-gnueabihf-strip";
  double connect_timeout_s = 5.0;    // TCP connect and first prompt
  double command_timeout_s = 30.0;   // one drone command
  double heartbeat_timeout_s = 30.0; // from the start of the firmware to its signed heartbeat
  double respawn_check_s = 2.0;      // how long Parrot's program must stay dead (respawner period ~1 s)
  int boot_delay_s = 5;              // boot hook: wait for the stock boot script to finish
  std::uint64_t free_margin_kib = 2048;  // space left free after the upload (logs need room)
};

// Default firmware arguments ({key} etc. are expanded by expand_fw_args()).
inline constexpr const char* kFlightFwArgs = "--hal ardrone2 --udp-port {port} --signing-key {key}";
inline constexpr const char* kLinkOnlyFwArgs = "--link-only --udp-port {port} --signing-key {key}";

// Progress lines go to `log` (stderr in the command), the one-line JSON result to `result`.
// Returns the command's exit code: 0 done, 1 a step failed (after rolling back), 2 bad input.
int run(const DeployOptions& options, const std::function<void(const std::string&)>& log, std::string& result);

}  // namespace sp::deploy
