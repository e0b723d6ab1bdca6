// `stairpilot deploy`: see deploy.hpp and README.md in this folder.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "host/common/cli_support.hpp"
#include "host/deploy/deploy.hpp"

#ifndef SP_SOURCE_DIR
#define SP_SOURCE_DIR ""
#endif

int sp_cmd_deploy(int argc, char** argv) {
  CLI::App app{
      "Put stairpilot-fw on an AR.Drone 2.0 over its FTP and telnet servers, start it and wait for its signed MAVLink "
      "heartbeat; or put the drone back to stock (--restore). Steps: build the drone preset (unless --firmware), "
      "strip, check free space, upload, verify size and MD5, install, stop Parrot's program (respawner first), "
      "start stairpilot-fw, wait for the heartbeat, [install the boot hook]. A failed step is rolled back.",
      "deploy"};
  sp::deploy::DeployOptions o;
  const char* src_env = std::getenv("STAIRPILOT_SOURCE");
  o.source_dir = src_env ? src_env : SP_SOURCE_DIR;
  app.add_option("--drone", o.drone, "drone address (its Wi-Fi access point makes it 192.168.1.1)")->required();
  app.add_option("--ftp-port", o.ftp_port, "FTP port (21)");
  app.add_option("--telnet-port", o.telnet_port, "telnet port (23)");
  app.add_option("--mavlink-port", o.mavlink_port, "UDP port stairpilot-fw listens on for MAVLink (14555)");
  app.add_option("--key", o.key_file, "MAVLink signing key file, 64 hex digits (stairpilot link-keygen --out FILE)");
  app.add_option("--firmware", o.firmware, "ARM stairpilot-fw to deploy (default: build the drone preset)");
  app.add_option("--build-dir", o.build_dir, "drone build folder (default: <source>/build/drone)");
  app.add_option("--config", o.config, "file to upload as /data/video/stairpilot/stairpilot.conf");
  app.add_option("--navboard-calibration", o.navboard_calibration,
                 "`stairpilot calibrate imu` file: checked, uploaded and given to the firmware "
                 "(--navboard-calibration {calibration}, added to the default flight arguments)");
  app.add_flag("--autostart", o.autostart, "also start stairpilot-fw at boot (reversible hook in /bin/check_update.sh)");
  app.add_flag("--restore", o.restore, "put the drone back to stock: boot script, files, Parrot's program");
  app.add_flag("--keep-logs", o.keep_logs, "with --restore: keep /data/video/stairpilot/logs");
  app.add_flag("--dry-run", o.dry_run, "print every step and drone command, touch nothing");
  app.add_flag("--verbose", o.verbose, "print the drone commands while running them");
  app.add_flag("--link-only", o.link_only,
               "start the firmware with --link-only (MAVLink only, nothing flies): a first check of a deployment");
  app.add_option("--fw-args", o.fw_args,
                 "firmware arguments; {key} {config} {calibration} {port} {dir} {logs} are replaced (default: '" +
                     std::string(sp::deploy::kFlightFwArgs) + "', with --link-only '" + sp::deploy::kLinkOnlyFwArgs + "')");
  app.add_option("--heartbeat-timeout", o.heartbeat_timeout_s, "seconds to wait for the signed heartbeat (30)");
  app.add_option("--command-timeout", o.command_timeout_s, "seconds one drone command may take (30)");
  app.add_option("--connect-timeout", o.connect_timeout_s, "seconds to wait for a connection (5)");
  app.add_option("--respawn-check", o.respawn_check_s,
                 "seconds Parrot's program must stay stopped before it counts as stopped (2)");
  app.add_option("--boot-delay", o.boot_delay_s, "boot hook: seconds to wait before taking over from program.elf (5)");
  app.add_option("--remote-root", o.remote_root, "tests: folder on the drone that stands for its root (/)");
  app.add_option("--launcher", o.launcher, "tests: command that runs the ARM binary on a non-ARM fake drone, "
                                           "e.g. 'qemu-arm -cpu cortex-a8'");
  app.add_option("--strip", o.strip_tool, "strip tool (arm-linux-gnueabihf-strip)");
  const int rc = sp::cli::parse(app, argc, argv);
  if (rc >= 0) return rc;
  std::string result;
  const int code = sp::deploy::run(
      o, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); }, result);
  if (!result.empty()) std::printf("%s\n", result.c_str());
  std::fflush(stdout);
  return code;
}
