#pragma once
// A fake AR.Drone 2.0 on the loopback, made of real daemons:
//   - BusyBox telnetd (Debian's busybox-static) giving a BusyBox ash root shell, no login,
//     prompt "# ", like the drone's port 23;
//   - pyftpdlib, anonymous and writable, serving ROOT/data/video like the drone's port 21
//     (Debian's BusyBox has no ftpd applet, see fake_ftpd.py);
//   - a folder ROOT laid out like the drone's root: bin/check_update.sh (the boot script),
//     bin/program.elf and bin/program.elf.respawner.sh (shell-script stand-ins that run as
//     processes; the respawner restarts program.elf whenever it ends), data/video, data/config.ini.
// Deploy commands run on this machine, so the deploy tool is given --remote-root ROOT. The shell
// cannot run ARM binaries (no binfmt_misc here), so deployments are made with
// --launcher "qemu-arm -cpu cortex-a8", which start.sh puts in front of the firmware.
//
// Every process of the fake drone carries SP_FAKE_DRONE=<id> in its environment; the destructor
// ends exactly those (by pid), then the daemons.
#include <sys/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace sp::test {

class FakeDrone {
 public:
  // Empty when busybox telnetd, the Python with pyftpdlib and qemu-arm are all there; otherwise
  // what is missing (the caller skips).
  static std::string missing_tools();

  FakeDrone() = default;
  ~FakeDrone();
  FakeDrone(const FakeDrone&) = delete;
  FakeDrone& operator=(const FakeDrone&) = delete;

  // Lays out the tree, starts the daemons and (with start_parrot) the respawner, as the boot
  // script would. Returns false with `error` on failure.
  bool start(std::string& error, bool start_parrot = true);

  const std::string& root() const { return root_; }
  std::uint16_t telnet_port() const { return telnet_port_; }
  std::uint16_t ftp_port() const { return ftp_port_; }

  // Live (non-zombie) processes of this fake drone whose name is `name`, the way BusyBox's
  // pidof/killall match it (process name, or the script name for a script).
  std::vector<pid_t> pids_named(const std::string& name) const;
  // Processes of this fake drone running `qemu-arm ... <path>`.
  std::vector<pid_t> qemu_running(const std::string& path) const;
  // Every live process of this fake drone.
  std::vector<pid_t> processes() const;
  // One line per live process ("pid ppid pgid state: argv"), for failure messages.
  std::string describe_processes() const;

  // Path -> "type mode size md5" for everything under ROOT (mtimes excluded).
  std::map<std::string, std::string> tree() const;

  // Makes `df` on the fake drone report `kib` KiB available (a shell function, because BusyBox
  // ash runs its own df applet before anything on PATH); negative: the real df again.
  void set_df_available_kib(long kib);
  // While on, the FTP server flips one byte of every file it stores.
  void set_corrupt_uploads(bool on);
  // Simulates a boot: runs ROOT/bin/check_update.sh in the fake drone's environment, after
  // ending every fake-drone process except the daemons.
  bool boot(std::string& error);
  // Ends every fake-drone process except the daemons (a power cut, as far as processes go).
  void kill_programs();

 private:
  pid_t spawn(const std::vector<std::string>& argv, const std::string& log_path);
  void stop_all();

  std::string base_, root_, fake_, id_;
  std::uint16_t telnet_port_ = 0, ftp_port_ = 0;
  pid_t telnetd_ = -1, ftpd_ = -1;
};

// The MD5 a file would have, read from disk (empty if unreadable).
std::string file_md5(const std::string& path);
std::string read_text(const std::string& path);
bool write_text(const std::string& path, const std::string& text, int mode = 0644);

}  // namespace sp::test
