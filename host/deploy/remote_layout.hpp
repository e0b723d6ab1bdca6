#pragma once
// Where stairpilot lives on the drone, and the small shell scripts the deploy tool puts there.
//
//   /data/video/stairpilot/           (FTP: /stairpilot; /data/video is what FTP serves)
//     stairpilot-fw                   the stripped static ARM binary
//     stairpilot.conf                 the config given with --config (optional)
//     navboard-calibration.json       the IMU calibration given with --navboard-calibration (optional)
//     start.sh                        starts stairpilot-fw in the background, logs to logs/
//     stairpilot-boot.sh              the boot hook's script (--autostart)
//     logs/console.log                stairpilot-fw's stdout/stderr (flight logs go to logs/ too)
//     run/*.pid                       pids of the running firmware and boot hook
//     .incoming/                      uploads land here until their checksums are verified
//   /data/stairpilot/                 (not reachable over FTP)
//     mavlink.key                     the MAVLink signing key, mode 0600
//     backup/check_update.sh(.md5)    byte-exact copy of the stock boot script and its MD5
//
// Every path is prefixed by the remote root (default "/", the drone's own root). Tests point
// it at a folder laid out like the drone's.
#include <cstdint>
#include <string>

namespace sp::deploy {

// The comment that marks our line in /bin/check_update.sh (idempotence and removal).
inline constexpr const char* kHookMarker = "stairpilot-autostart";

struct RemoteLayout {
  explicit RemoteLayout(const std::string& remote_root = "/");

  std::string root;  // "" for "/", otherwise without a trailing slash
  std::string data_video, dir, incoming, bin, config, calibration, start, boot_hook, logs, console_log, run, fw_pid,
      boot_pid, noautostart;
  std::string key_dir, key, backup_dir, backup, backup_md5;
  std::string boot_script, boot_script_new, respawner;
  std::string ftp_dir, ftp_incoming;  // the same folders as the FTP server names them
};

// Single-quotes a word for sh: abc -> 'abc', it's -> 'it'\''s'.
std::string shell_quote(const std::string& s);

// The firmware's command line: `fw_args` with {key}, {config}, {calibration}, {port}, {dir}, {logs} replaced by
// (quoted) drone paths and the MAVLink port. Unknown placeholders are left as they are.
std::string expand_fw_args(const std::string& fw_args, const RemoteLayout& l, std::uint16_t port);

// start.sh: records its pid (kept by exec), ignores SIGHUP so that the end of the telnet session
// does not stop the firmware, rotates console.log beyond 1 MiB and execs the firmware.
// `launcher` (tests only) prefixes the command, e.g. "qemu-arm -cpu cortex-a8".
std::string start_script(const RemoteLayout& l, const std::string& launcher, const std::string& fw_command_args);

// The boot hook: unless noautostart exists, waits `delay_s` (the stock script has started inetd
// and program.elf by then), stops Parrot's program, runs start.sh in the foreground and, when the
// firmware ends for any reason, starts Parrot's respawner again.
std::string boot_hook_script(const RemoteLayout& l, int delay_s);

// The one line appended to /bin/check_update.sh. It does nothing if our files are gone.
std::string boot_hook_line(const RemoteLayout& l);

// A command that prints the pids of the live (not zombie) processes that BusyBox's pidof finds
// under the space-separated `names`, exiting 0 if there is one and 1 otherwise. pidof alone also
// lists zombies: a program.elf killed with its respawner stays one until init reaps it, which
// once made --restore believe Parrot's program was running and not start it.
std::string live_pids_command(const std::string& names);

}  // namespace sp::deploy
