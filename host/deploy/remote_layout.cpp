#include "host/deploy/remote_layout.hpp"

namespace sp::deploy {

RemoteLayout::RemoteLayout(const std::string& remote_root) {
  root = remote_root;
  while (!root.empty() && root.back() == '/') root.pop_back();
  data_video = root + "/data/video";
  dir = data_video + "/stairpilot";
  incoming = dir + "/.incoming";
  bin = dir + "/stairpilot-fw";
  config = dir + "/stairpilot.conf";
  calibration = dir + "/navboard-calibration.json";
  start = dir + "/start.sh";
  boot_hook = dir + "/stairpilot-boot.sh";
  logs = dir + "/logs";
  console_log = logs + "/console.log";
  run = dir + "/run";
  fw_pid = run + "/stairpilot-fw.pid";
  boot_pid = run + "/boot.pid";
  noautostart = dir + "/noautostart";
  key_dir = root + "/data/stairpilot";
  key = key_dir + "/mavlink.key";
  backup_dir = key_dir + "/backup";
  backup = backup_dir + "/check_update.sh";
  backup_md5 = backup + ".md5";
  boot_script = root + "/bin/check_update.sh";
  boot_script_new = boot_script + ".stairpilot-new";
  respawner = root + "/bin/program.elf.respawner.sh";
  ftp_dir = "/stairpilot";
  ftp_incoming = ftp_dir + "/.incoming";
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string expand_fw_args(const std::string& fw_args, const RemoteLayout& l, std::uint16_t port) {
  const std::pair<const char*, std::string> subs[] = {
      {"{key}", shell_quote(l.key)}, {"{config}", shell_quote(l.config)},
      {"{calibration}", shell_quote(l.calibration)}, {"{port}", std::to_string(port)},
      {"{dir}", shell_quote(l.dir)}, {"{logs}", shell_quote(l.logs)}};
  std::string out = fw_args;
  for (const auto& [name, value] : subs) {
    for (std::size_t at = out.find(name); at != std::string::npos; at = out.find(name, at + value.size())) {
      out.replace(at, std::string(name).size(), value);
    }
  }
  return out;
}

std::string start_script(const RemoteLayout& l, const std::string& launcher, const std::string& fw_command_args) {
  std::string s;
  s += "#!/bin/sh\n";
  s += "# Starts stairpilot-fw. Written by `stairpilot deploy`; also run by the boot hook.\n";
  s += "D=" + shell_quote(l.dir) + "\n";
  s += "mkdir -p \"$D/logs\" \"$D/run\"\n";
  s += "L=\"$D/logs/console.log\"\n";
  s += "if [ -f \"$L\" ] && [ \"$(wc -c < \"$L\")\" -gt 1048576 ]; then mv \"$L\" \"$L.1\"; fi\n";
  s += "echo $$ > \"$D/run/stairpilot-fw.pid\"\n";
  s += "trap '' HUP\n";
  s += "echo \"== stairpilot-fw starting (pid $$)\" >> \"$L\"\n";
  s += "exec " + (launcher.empty() ? std::string() : launcher + " ") + "\"$D/stairpilot-fw\" " + fw_command_args +
       " < /dev/null >> \"$L\" 2>&1\n";
  return s;
}

std::string boot_hook_script(const RemoteLayout& l, int delay_s) {
  std::string s;
  s += "#!/bin/sh\n";
  s += "# stairpilot boot hook, started by the last line of /bin/check_update.sh (marked " + std::string(kHookMarker) +
       ").\n";
  s += "# Create noautostart next to this file (e.g. over FTP) to boot the stock drone.\n";
  s += "D=" + shell_quote(l.dir) + "\n";
  s += "[ -e \"$D/noautostart\" ] && exit 0\n";
  s += "[ -x \"$D/stairpilot-fw\" ] || exit 0\n";
  s += "mkdir -p \"$D/run\"\n";
  s += "echo $$ > \"$D/run/boot.pid\"\n";
  s += "trap '' HUP\n";
  s += "sleep " + std::to_string(delay_s) + "\n";
  s += "killall -9 program.elf.respawner.sh program.elf > /dev/null 2>&1\n";
  s += "sleep 1\n";
  s += "sh \"$D/start.sh\"\n";
  s += "# stairpilot-fw has ended: give the drone back to Parrot's program.\n";
  s += "rm -f \"$D/run/boot.pid\"\n";
  s += shell_quote(l.respawner) + " < /dev/null > /dev/null 2>&1 &\n";
  return s;
}

std::string boot_hook_line(const RemoteLayout& l) {
  return "[ -x " + shell_quote(l.boot_hook) + " ] && sh " + shell_quote(l.boot_hook) + " < /dev/null > /dev/null 2>&1 & # " +
         kHookMarker + ": remove with stairpilot deploy --restore";
}

std::string live_pids_command(const std::string& names) {
  // /proc/PID/status reads "State:\tZ (zombie)" for a zombie (proc(5)); a process that ended
  // between pidof and the read has no status file and is not live either.
  return "sp_live=; for sp_p in $(pidof " + names +
         "); do if [ -r /proc/$sp_p/status ] && ! grep -q 'Z (zombie)' /proc/$sp_p/status; then sp_live=\"$sp_live $sp_p\"; "
         "fi; done; [ -n \"$sp_live\" ] && echo $sp_live";
}

}  // namespace sp::deploy
