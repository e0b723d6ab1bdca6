#include "host/deploy/deploy.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/sensors/calibration_file.hpp"
#include "host/deploy/ftp_client.hpp"
#include "host/deploy/local_tools.hpp"
#include "host/deploy/md5.hpp"
#include "host/deploy/net.hpp"
#include "host/deploy/remote_layout.hpp"
#include "host/deploy/telnet_shell.hpp"
#include "host/link/mavlink_client.hpp"
#include "host/link/udp.hpp"

namespace sp::deploy {

namespace {

constexpr int kExitOk = 0, kExitFailed = 1, kExitBadInput = 2;

struct Upload {
  std::string name;        // file name in .incoming
  std::string final_path;  // its place on the drone
  std::string data;
  std::string md5;
  const char* mode = "644";
};

bool read_whole(const std::string& path, std::string& out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  std::ostringstream ss;
  ss << f.rdbuf();
  out = ss.str();
  return true;
}

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

std::string last_lines(const std::string& text, int n) {
  std::size_t at = text.size();
  while (at > 0 && text[at - 1] == '\n') --at;
  for (int i = 0; i < n && at != std::string::npos && at > 0; ++i) at = text.rfind('\n', at - 1);
  return at == std::string::npos || at == 0 ? text : text.substr(at + 1);
}

std::string first_line(const std::string& text) {
  std::size_t b = 0;
  while (b < text.size() && (text[b] == '\n' || text[b] == ' ')) ++b;
  const std::size_t e = text.find('\n', b);
  return text.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::int64_t monotonic_us() { return static_cast<std::int64_t>(now_s() * 1e6); }

std::int64_t unix_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// "Available" (KiB) in BusyBox df output for one path. The filesystem name may be on a line of
// its own (long device names), so the numbers are read from the end: ... Available Use% Mount.
bool parse_df_available_kib(const std::string& out, std::uint64_t& kib, std::string& why) {
  std::istringstream in(out);
  std::string header;
  if (!std::getline(in, header) || header.find("Available") == std::string::npos) {
    why = "unexpected df output: '" + first_line(out) + "'";
    return false;
  }
  if (header.find("1K-blocks") == std::string::npos && header.find("1k-blocks") == std::string::npos) {
    why = "df does not count in 1K blocks: '" + header + "'";
    return false;
  }
  std::vector<std::string> words;
  std::string w;
  while (in >> w) words.push_back(w);
  if (words.size() < 5) {
    why = "unexpected df output: '" + out + "'";
    return false;
  }
  const std::string& avail = words[words.size() - 3];
  char* end = nullptr;
  const unsigned long long v = std::strtoull(avail.c_str(), &end, 10);
  if (end == avail.c_str() || *end != '\0') {
    why = "unexpected df output (available = '" + avail + "')";
    return false;
  }
  kib = v;
  return true;
}

class Session {
 public:
  Session(const DeployOptions& o, const std::function<void(const std::string&)>& log)
      : o_(o), l_(o.remote_root), log_(log) {}

  int deploy(std::string& result);
  int restore(std::string& result);

 private:
  // ---- output
  void step(const std::string& what) {
    ++step_;
    log_("[" + std::to_string(step_) + "/" + std::to_string(steps_) + "] " + what + (o_.dry_run ? " (dry run)" : ""));
  }
  void note(const std::string& s) { log_("      " + s); }
  int fail(const std::string& msg) {
    log_("stairpilot deploy: error: " + msg);
    return kExitFailed;
  }
  int bad_input(const std::string& msg) {
    log_("stairpilot deploy: " + msg);
    return kExitBadInput;
  }

  // ---- the drone's shell. In a dry run every command is printed and "succeeds" with no output.
  bool sh(const std::string& cmd, ShellResult& r, double timeout_s = 0) {
    if (o_.dry_run || o_.verbose) note("$ " + cmd);
    if (o_.dry_run) {
      r = ShellResult{0, ""};
      return true;
    }
    if (!shell_.run(cmd, r, timeout_s > 0 ? timeout_s : o_.command_timeout_s, error_)) return false;
    return true;
  }
  // Runs a command that must succeed; otherwise error_ names it and quotes its output.
  bool sh_ok(const std::string& cmd, std::string* out = nullptr, double timeout_s = 0) {
    ShellResult r;
    if (!sh(cmd, r, timeout_s)) return false;
    if (r.exit_code != 0) {
      error_ = "drone command failed (exit " + std::to_string(r.exit_code) + "): " + cmd +
               (r.output.empty() ? "" : "\n        " + trim(r.output));
      return false;
    }
    if (out) *out = r.output;
    return true;
  }
  // A yes/no question to the drone (exit status 0 = yes). `dry_answer` is assumed in a dry run.
  bool query(const std::string& cmd, bool dry_answer, bool& answer) {
    ShellResult r;
    if (!sh(cmd, r)) return false;
    answer = o_.dry_run ? dry_answer : r.exit_code == 0;
    return true;
  }

  bool connect(bool with_ftp);
  int prepare();
  bool build_firmware(std::string& path);
  bool check_space();
  bool upload();
  bool verify();
  void rollback_upload();
  bool install();
  bool stop_ours();
  bool stop_parrot();
  bool start_firmware();
  bool wait_heartbeat();
  void rollback_start();
  bool restart_parrot(bool& running);
  bool install_hook();
  bool restore_boot_script(std::string& what);
  bool remote_md5(const std::string& path, std::string& md5);

  const DeployOptions& o_;
  RemoteLayout l_;
  std::function<void(const std::string&)> log_;
  int step_ = 0, steps_ = 0;
  std::string error_;
  std::uint32_t drone_ip_ = 0;
  TelnetShell shell_;
  FtpClient ftp_;
  std::vector<Upload> uploads_;
  sp::link::SigningKey key_{};
  std::string firmware_path_;
  bool firmware_known_ = true;  // false in a dry run before the firmware is built
  bool created_dir_ = false;
  int fw_pid_ = -1;
  double heartbeat_after_s_ = -1;
  std::string drone_mode_;
};

bool Session::connect(bool with_ftp) {
  if (o_.dry_run) {
    note("telnet " + o_.drone + ":" + std::to_string(o_.telnet_port) + " (BusyBox shell, prompt '# ')");
    if (with_ftp) note("ftp " + o_.drone + ":" + std::to_string(o_.ftp_port) + " (anonymous, binary mode)");
    return true;
  }
  if (!resolve_ipv4(o_.drone, drone_ip_, error_)) return false;
  if (!shell_.open(drone_ip_, o_.telnet_port, o_.connect_timeout_s, o_.connect_timeout_s + 5.0, error_)) {
    error_ = "the drone's telnet shell is unreachable: " + error_;
    return false;
  }
  const std::string banner = first_line(shell_.banner());
  note("telnet " + shell_.peer() + ": shell ready" + (banner.empty() || banner == "#" ? "" : " (" + banner + ")"));
  if (with_ftp) {
    if (!ftp_.open(drone_ip_, o_.ftp_port, o_.connect_timeout_s, error_)) {
      error_ = "the drone's FTP server is unreachable: " + error_;
      return false;
    }
    note("ftp " + o_.drone + ":" + std::to_string(o_.ftp_port) + ": logged in");
  }
  bool has_dir = false;
  if (!query("[ -d " + shell_quote(l_.data_video) + " ]", true, has_dir)) return false;
  if (!has_dir) {
    error_ = "the drone has no " + l_.data_video + " (is it an AR.Drone 2.0? is --remote-root right?)";
    return false;
  }
  return true;
}

bool Session::build_firmware(std::string& path) {
  const std::string src = o_.source_dir;
  const std::string build = o_.build_dir.empty() ? src + "/build/drone" : o_.build_dir;
  path = build + "/firmware/app/stairpilot-fw";
  std::vector<std::vector<std::string>> cmds;
  if (!file_exists(build + "/CMakeCache.txt")) {
    if (o_.build_dir.empty()) {
      cmds.push_back({"cmake", "--preset", "drone"});
    } else {
      cmds.push_back({"cmake", "-S", src, "-B", build, "-G", "Ninja", "--toolchain", src + "/cross/arm-cortexa8-zig.cmake",
                      "-DSP_BUILD_HOST=OFF", "-DCMAKE_BUILD_TYPE=Release"});
    }
  }
  cmds.push_back({"cmake", "--build", build, "--target", "stairpilot-fw"});
  for (const auto& c : cmds) {
    std::string line;
    for (const auto& a : c) line += (line.empty() ? "" : " ") + a;
    note("(in " + src + ") " + line);
    if (o_.dry_run) continue;
    std::string out;
    int rc = 0;
    if (!run_local(c, out, rc, error_, src)) return false;
    if (rc != 0) {
      error_ = "building the drone preset failed (exit " + std::to_string(rc) + "): " + line + "\n" + last_lines(out, 25);
      return false;
    }
  }
  return true;
}

int Session::prepare() {
  // The key first: a deployment without one could never be checked (and the drone would
  // refuse every command).
  if (o_.key_file.empty())
    return bad_input("--key FILE is required: the MAVLink signing key (create one with `stairpilot link-keygen --out FILE`)");
  std::string key_text;
  if (!sp::host::link::load_signing_key_file(o_.key_file, key_, error_)) return bad_input(error_);
  read_whole(o_.key_file, key_text);

  std::string fw = o_.firmware;
  if (fw.empty()) {
    if (o_.source_dir.empty()) return bad_input("no --firmware given and no source tree to build it from");
    if (!build_firmware(fw)) return fail(error_);
  }
  std::string fw_bytes;
  if (!read_whole(fw, fw_bytes)) {
    if (o_.dry_run && o_.firmware.empty()) {
      firmware_known_ = false;
      note("firmware: " + fw + " (not built yet: size and MD5 unknown in a dry run)");
    } else {
      return bad_input("cannot read firmware '" + fw + "'");
    }
  }
  firmware_path_ = fw;
  std::string stripped;
  if (firmware_known_) {
    const std::string why = check_drone_executable(fw, fw_bytes);
    if (!why.empty()) return bad_input(why);
    char tmpl[] = "/tmp/stairpilot-fw-stripped-XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd < 0) return fail("cannot create a temporary file in /tmp");
    ::close(fd);
    std::string out;
    int rc = 0;
    const bool ran = run_local({o_.strip_tool, "-o", tmpl, fw}, out, rc, error_);
    const bool ok = ran && rc == 0 && read_whole(tmpl, stripped);
    std::remove(tmpl);
    if (!ran) return fail(error_ + " (Debian package binutils-arm-linux-gnueabihf)");
    if (!ok) return fail("stripping '" + fw + "' failed: " + trim(out));
    note("firmware: " + fw + ", " + std::to_string(fw_bytes.size()) + " bytes, stripped " +
         std::to_string(stripped.size()) + " bytes, MD5 " + md5_hex(stripped));
  }

  std::string config_bytes;
  if (!o_.config.empty() && !read_whole(o_.config, config_bytes)) return bad_input("cannot read config '" + o_.config + "'");

  // The calibration is checked here with the firmware's own parser, so that a bad file is refused
  // before anything on the drone changes instead of stopping the firmware at its start.
  std::string calibration_bytes;
  if (!o_.navboard_calibration.empty()) {
    if (!read_whole(o_.navboard_calibration, calibration_bytes))
      return bad_input("cannot read the navboard calibration '" + o_.navboard_calibration + "'");
    sp::sensors::NavboardCalibration scratch;
    const sp::sensors::CalibrationFileResult r =
        sp::sensors::parse_navboard_calibration(calibration_bytes.data(), calibration_bytes.size(), scratch);
    if (!r.ok)
      return bad_input("the navboard calibration '" + o_.navboard_calibration + "' is not valid: " +
                       (r.line > 0 ? "line " + std::to_string(r.line) + ": " : std::string()) + r.message);
  }

  std::string args = o_.fw_args.empty() ? (o_.link_only ? kLinkOnlyFwArgs : kFlightFwArgs) : o_.fw_args;
  if (o_.fw_args.empty() && !o_.link_only && !o_.navboard_calibration.empty()) args += " --navboard-calibration {calibration}";
  if (args.find("{config}") != std::string::npos && o_.config.empty())
    return bad_input("the firmware arguments use {config} but no --config was given");
  if (args.find("{calibration}") != std::string::npos && o_.navboard_calibration.empty())
    return bad_input("the firmware arguments use {calibration} but no --navboard-calibration was given");
  const std::string fw_command = expand_fw_args(args, l_, o_.mavlink_port);
  note("firmware command: stairpilot-fw " + fw_command);

  auto add = [&](const std::string& name, const std::string& final_path, std::string data, const char* mode) {
    Upload u;
    u.name = name;
    u.final_path = final_path;
    u.data = std::move(data);
    u.md5 = md5_hex(u.data);
    u.mode = mode;
    uploads_.push_back(std::move(u));
  };
  add("stairpilot-fw", l_.bin, stripped, "755");
  add("start.sh", l_.start, start_script(l_, o_.launcher, fw_command), "755");
  add("stairpilot-boot.sh", l_.boot_hook, boot_hook_script(l_, o_.boot_delay_s), "755");
  if (!o_.config.empty()) add("stairpilot.conf", l_.config, config_bytes, "644");
  if (!o_.navboard_calibration.empty())
    add("navboard-calibration.json", l_.calibration, calibration_bytes, "644");
  add("mavlink.key", l_.key, trim(key_text) + "\n", "600");
  return kExitOk;
}

bool Session::check_space() {
  std::uint64_t need = 0;
  for (const auto& u : uploads_) need += u.data.size();
  const std::uint64_t need_kib = (need + 1023) / 1024 + o_.free_margin_kib;
  std::string out;
  if (!sh_ok("df " + shell_quote(l_.data_video), &out)) return false;
  if (o_.dry_run) {
    note("needs " + std::to_string(need_kib) + " KiB available (upload + " + std::to_string(o_.free_margin_kib) +
         " KiB for logs)");
    return true;
  }
  std::uint64_t avail = 0;
  std::string why;
  if (!parse_df_available_kib(out, avail, why)) {
    error_ = "cannot read the free space on the drone: " + why;
    return false;
  }
  note(l_.data_video + ": " + std::to_string(avail) + " KiB available, " + std::to_string(need_kib) + " KiB needed");
  if (avail < need_kib) {
    error_ = "the drone's disk is full: " + l_.data_video + " has " + std::to_string(avail) + " KiB available, " +
             "the upload needs " + std::to_string(need_kib) + " KiB (" + std::to_string((need + 1023) / 1024) +
             " KiB of files + " + std::to_string(o_.free_margin_kib) +
             " KiB for logs). Delete old photos and videos from the drone over FTP and try again.";
    return false;
  }
  return true;
}

bool Session::upload() {
  bool existed = true;
  if (!query("[ -d " + shell_quote(l_.dir) + " ]", false, existed)) return false;
  created_dir_ = !existed;
  if (!sh_ok("rm -rf " + shell_quote(l_.incoming) + " && mkdir -p " + shell_quote(l_.incoming))) return false;
  for (const auto& u : uploads_) {
    const std::string remote = l_.ftp_incoming + "/" + u.name;
    if (o_.dry_run) {
      note("ftp STOR " + remote + (u.name == "stairpilot-fw" && !firmware_known_
                                       ? std::string(" (size unknown)")
                                       : " (" + std::to_string(u.data.size()) + " bytes)"));
      continue;
    }
    const double t0 = now_s();
    int last_quarter = 0;
    const bool big = u.data.size() > 256 * 1024;
    auto progress = [&](std::size_t done, std::size_t total) {
      if (!big || total == 0) return;
      const int quarter = static_cast<int>(4 * done / total);
      if (quarter > last_quarter && quarter < 4) {
        last_quarter = quarter;
        note(u.name + ": " + std::to_string(25 * quarter) + " %");
      }
    };
    if (!ftp_.store(remote, u.data, error_, progress)) return false;
    const double dt = now_s() - t0;
    char rate[64];
    std::snprintf(rate, sizeof rate, "%.1f s, %.0f KiB/s", dt, dt > 0 ? u.data.size() / 1024.0 / dt : 0.0);
    note("uploaded " + u.name + " (" + std::to_string(u.data.size()) + " bytes, " + rate + ")");
  }
  return true;
}

bool Session::remote_md5(const std::string& path, std::string& md5) {
  std::string out;
  if (!sh_ok("md5sum " + shell_quote(path), &out)) return false;
  std::istringstream in(out);
  in >> md5;
  return true;
}

bool Session::verify() {
  for (const auto& u : uploads_) {
    const std::string path = l_.incoming + "/" + u.name;
    std::string size_out, md5;
    if (!sh_ok("wc -c < " + shell_quote(path), &size_out)) return false;
    if (!remote_md5(path, md5)) return false;
    if (o_.dry_run) continue;
    const std::string size = trim(size_out);
    if (size != std::to_string(u.data.size())) {
      error_ = "size mismatch for " + u.name + " on the drone: " + size + " bytes, expected " + std::to_string(u.data.size());
      return false;
    }
    if (md5 != u.md5) {
      error_ = "checksum mismatch for " + u.name + " on the drone: MD5 " + md5 + ", expected " + u.md5 +
               " (the upload was corrupted)";
      return false;
    }
    note(u.name + ": " + size + " bytes, MD5 " + md5 + " ok");
  }
  return true;
}

void Session::rollback_upload() {
  // Nothing was installed yet: only the staging folder (and the folder itself if we created it).
  std::string saved = error_;
  const std::string target = created_dir_ ? l_.dir : l_.incoming;
  ShellResult r;
  if (shell_.is_open() || o_.dry_run) {
    if (sh("rm -rf " + shell_quote(target), r) && r.exit_code == 0) {
      note("rolled back: removed " + target);
    } else {
      note("rollback failed: could not remove " + target + " (remove it by hand or run --restore)");
    }
  } else {
    note("rollback impossible: the telnet connection is gone; " + target + " may hold partial files (run --restore)");
  }
  error_ = saved;
}

bool Session::stop_ours() {
  // By pid, never by name: under qemu (tests) the firmware's process name is qemu-arm, and other
  // stairpilot-fw processes on a test machine are not ours. The boot hook goes first, as it
  // would restart Parrot's program when the firmware ends.
  std::string out;
  const std::string cmd = "for f in " + shell_quote(l_.boot_pid) + " " + shell_quote(l_.fw_pid) +
                          "; do if [ -f \"$f\" ]; then p=$(cat \"$f\"); "
                          "if grep -q stairpilot \"/proc/$p/cmdline\" 2>/dev/null; then kill -9 \"$p\" && echo \"stopped $p\"; fi; "
                          "rm -f \"$f\"; fi; done; true";
  if (!sh_ok(cmd, &out)) return false;
  if (!trim(out).empty()) note("previous stairpilot processes: " + trim(out));
  return true;
}

bool Session::install() {
  if (!stop_ours()) return false;
  if (!sh_ok("mkdir -p " + shell_quote(l_.dir) + " " + shell_quote(l_.key_dir) + " && chmod 700 " + shell_quote(l_.key_dir)))
    return false;
  // One command per file: the drone's shell takes lines of at most 1024 characters.
  for (const auto& u : uploads_) {
    const std::string from = shell_quote(l_.incoming + "/" + u.name);
    if (!sh_ok("chmod " + std::string(u.mode) + " " + from + " && mv -f " + from + " " + shell_quote(u.final_path))) return false;
  }
  if (!sh_ok("rmdir " + shell_quote(l_.incoming))) return false;
  note("installed in " + l_.dir + " (key in " + l_.key_dir + ")");
  return true;
}

bool Session::stop_parrot() {
  bool running = false;
  if (!query(live_pids_command("program.elf") + " > /dev/null", true, running)) return false;
  note(running ? "program.elf is running: stopping the respawner first, then program.elf"
               : "program.elf is not running");
  for (int attempt = 1; attempt <= 3; ++attempt) {
    ShellResult r;
    if (!sh("killall -9 program.elf.respawner.sh program.elf 2>/dev/null; true", r)) return false;
    // A respawner that survived would start program.elf again within about a second.
    if (!o_.dry_run) sleep_s(o_.respawn_check_s);
    if (!sh(live_pids_command("program.elf.respawner.sh program.elf"), r)) return false;
    if (o_.dry_run || r.exit_code != 0) {
      note("program.elf and its respawner are stopped");
      return true;
    }
    note("still running after attempt " + std::to_string(attempt) + ": pids " + trim(r.output));
  }
  error_ = "cannot stop Parrot's program: program.elf or its respawner keeps running";
  return false;
}

bool Session::start_firmware() {
  if (!sh_ok("rm -f " + shell_quote(l_.fw_pid))) return false;
  ShellResult r;
  if (!sh("sh " + shell_quote(l_.start) + " < /dev/null > /dev/null 2>&1 &", r)) return false;
  if (o_.dry_run) return true;
  std::string pid_text;
  const double deadline = now_s() + 5.0;
  while (now_s() < deadline) {
    if (!sh("cat " + shell_quote(l_.fw_pid) + " 2>/dev/null", r)) return false;
    pid_text = trim(r.output);
    if (r.exit_code == 0 && !pid_text.empty()) break;
    sleep_s(0.2);
  }
  fw_pid_ = std::atoi(pid_text.c_str());
  if (fw_pid_ <= 0) {
    error_ = "start.sh did not start (no pid in " + l_.fw_pid + ")";
    return false;
  }
  sleep_s(1.0);
  bool alive = false;
  if (!query("kill -0 " + std::to_string(fw_pid_) + " 2>/dev/null", true, alive)) return false;
  if (!alive) {
    sh("tail -n 8 " + shell_quote(l_.console_log), r);
    error_ = "stairpilot-fw exited right after starting; the end of " + l_.console_log + ":\n" + trim(r.output);
    return false;
  }
  note("stairpilot-fw is running (pid " + std::to_string(fw_pid_) + "), output in " + l_.console_log);
  return true;
}

bool Session::wait_heartbeat() {
  using sp::host::link::MavlinkClient;
  const std::string where = o_.drone + ":" + std::to_string(o_.mavlink_port);
  if (o_.dry_run) {
    note("udp: send a signed HEARTBEAT to " + where + " every second until a HEARTBEAT signed with the key comes back (" +
         std::to_string(static_cast<int>(o_.heartbeat_timeout_s)) + " s at most)");
    return true;
  }
  sp::host::link::UdpSocket sock;
  if (!sock.open("0.0.0.0", 0, error_)) return false;
  MavlinkClient client;
  client.set_signing_key(key_, unix_us(), monotonic_us());
  const auto peer = sp::host::link::make_peer(drone_ip_, o_.mavlink_port);
  const double t0 = now_s();
  double next_send = t0, next_alive_check = t0 + 3.0;
  std::vector<std::uint8_t> buf(2048);
  while (now_s() - t0 < o_.heartbeat_timeout_s) {
    if (now_s() >= next_send) {
      const auto hb = client.heartbeat(monotonic_us());
      sock.send_to(peer, hb.data(), hb.size());
      next_send += 1.0;
    }
    sp::link::PeerId from = 0;
    const int n = sock.recv_from(buf.data(), buf.size(), from, 100);
    if (n > 0 && sp::host::link::peer_ipv4(from) == drone_ip_) {
      client.handle_datagram(buf.data(), static_cast<std::size_t>(n), monotonic_us());
      if (client.state().last_heartbeat_host_us >= 0) {
        heartbeat_after_s_ = now_s() - t0;
        const auto& st = client.state();
        static const char* kModes[] = {"INIT", "DISARMED", "ARMED", "TAKEOFF", "HOLD", "GOTO", "LAND", "EMERGENCY"};
        const int m = static_cast<int>(st.mode);
        drone_mode_ = !st.known_mode ? "unknown" : (m >= 0 && m < 8) ? kModes[m] : std::to_string(m);
        char msg[160];
        std::snprintf(msg, sizeof msg, "signed heartbeat from %s after %.1f s (mode %s, %s)", where.c_str(),
                      heartbeat_after_s_, drone_mode_.c_str(), st.armed ? "ARMED" : "disarmed");
        note(msg);
        return true;
      }
    }
    if (now_s() >= next_alive_check) {
      next_alive_check += 3.0;
      bool alive = false;
      if (!query("kill -0 " + std::to_string(fw_pid_) + " 2>/dev/null", true, alive)) return false;
      if (!alive) {
        ShellResult r;
        sh("tail -n 8 " + shell_quote(l_.console_log), r);
        error_ = "stairpilot-fw exited before its first heartbeat; the end of " + l_.console_log + ":\n" + trim(r.output);
        return false;
      }
    }
  }
  const auto& c = client.counters();
  std::string why;
  if (c.frames == 0) {
    why = "no MAVLink at all came from " + where + " (is --mavlink-port the firmware's --udp-port? a firewall?)";
  } else if (c.bad_signature > 0) {
    why = std::to_string(c.bad_signature) + " frames were signed with another key than " + o_.key_file;
  } else if (c.unsigned_dropped > 0) {
    why = std::to_string(c.unsigned_dropped) + " frames came unsigned (the firmware has no key?)";
  } else {
    why = std::to_string(c.frames) + " frames came, none of them a heartbeat of system 1";
  }
  error_ = "no signed heartbeat within " + std::to_string(static_cast<int>(o_.heartbeat_timeout_s)) + " s: " + why;
  return false;
}

bool Session::restart_parrot(bool& running) {
  running = false;
  ShellResult pids;
  if (!sh(live_pids_command("program.elf"), pids)) return false;
  running = !o_.dry_run && pids.exit_code == 0;
  if (running) {
    note("program.elf is running (pid " + trim(pids.output) + ")");
    return true;
  }
  bool has = false;
  if (!query("[ -x " + shell_quote(l_.respawner) + " ]", true, has)) return false;
  if (!has) {
    note("no " + l_.respawner + " on the drone: power-cycle it to get Parrot's program back");
    return true;
  }
  // Started by its own path so that its process name stays program.elf.respawner.sh (killall
  // finds it by that name); SIGHUP ignored so that it outlives this telnet session.
  ShellResult r;
  if (!sh("( trap '' HUP; exec " + shell_quote(l_.respawner) + " ) < /dev/null > /dev/null 2>&1 &", r)) return false;
  if (!o_.dry_run) sleep_s(o_.respawn_check_s);
  if (!query(live_pids_command("program.elf") + " > /dev/null", true, running)) return false;
  note(running ? "program.elf is running again" : "program.elf did not come back: power-cycle the drone");
  return true;
}

void Session::rollback_start() {
  const std::string saved = error_;
  bool running = false;
  if (!shell_.is_open() && !o_.dry_run) {
    note("rollback impossible: the telnet connection is gone; power-cycle the drone to get the stock program back");
  } else if (stop_ours() && restart_parrot(running)) {
    note(std::string("rolled back: stairpilot-fw stopped, ") +
         (running ? "Parrot's program restarted" : "power-cycle the drone to get Parrot's program back"));
  } else {
    note("rollback failed (" + error_ + "): power-cycle the drone to get the stock program back");
  }
  error_ = saved;
}

bool Session::install_hook() {
  const std::string B = shell_quote(l_.boot_script), BK = shell_quote(l_.backup), BKM = shell_quote(l_.backup_md5);
  const std::string NEW = shell_quote(l_.boot_script_new);
  bool exists = false;
  if (!query("[ -f " + B + " ]", true, exists)) return false;
  if (!exists) {
    error_ = "the drone has no boot script " + l_.boot_script;
    return false;
  }
  bool installed = false;
  if (!query("grep -q " + std::string(kHookMarker) + " " + B, false, installed)) return false;
  bool have_backup = false;
  if (!query("[ -f " + BK + " ]", false, have_backup)) return false;
  if (installed) {
    note(std::string("the boot hook is already in ") + l_.boot_script + (have_backup ? "" : " (but its backup is missing!)"));
    return true;
  }
  std::string current_md5;
  if (!remote_md5(l_.boot_script, current_md5)) return false;
  if (have_backup) {
    // A backup from an earlier --autostart must still be the script we would change: after a
    // firmware update it would be stale, and restoring it later would be wrong.
    std::string recorded, backup_md5;
    if (!sh_ok("cat " + BKM, &recorded) || !remote_md5(l_.backup, backup_md5)) return false;
    if (!o_.dry_run && (trim(recorded) != backup_md5 || backup_md5 != current_md5)) {
      error_ = "the backup " + l_.backup + " is not the current " + l_.boot_script +
               " (changed since the backup was made?); refusing to change the boot script. Compare them, then move "
               "the backup away to make a new one.";
      return false;
    }
  } else {
    if (!sh_ok("mkdir -p " + shell_quote(l_.backup_dir) + " && cp -p " + B + " " + BK + " && echo " +
               (o_.dry_run ? std::string("<md5>") : current_md5) + " > " + BKM))
      return false;
    std::string copy_md5;
    if (!remote_md5(l_.backup, copy_md5)) return false;
    if (!o_.dry_run && copy_md5 != current_md5) {
      sh_ok("rm -f " + BK + " " + BKM);
      error_ = "the backup copy of " + l_.boot_script + " does not match the original";
      return false;
    }
    note("backup of the stock boot script: " + l_.backup + " (MD5 " + current_md5 + ")");
  }
  // Build the new script next to the old one, check its syntax, then rename it over the old
  // one: the boot script is never half-written, even if the power goes now.
  const std::string add_newline = "{ [ -z \"$(tail -c 1 " + NEW + ")\" ] || echo >> " + NEW + "; }";
  const std::string cmd = "cp -p " + B + " " + NEW + " && " + add_newline + " && echo " + shell_quote(boot_hook_line(l_)) +
                          " >> " + NEW + " && sh -n " + NEW + " && mv -f " + NEW + " " + B;
  if (!sh_ok(cmd)) {
    const std::string saved = error_;
    ShellResult r;
    sh("rm -f " + NEW, r);
    error_ = "installing the boot hook failed; " + l_.boot_script + " is unchanged: " + saved;
    return false;
  }
  bool now_installed = false;
  if (!query("grep -q " + std::string(kHookMarker) + " " + B, true, now_installed)) return false;
  if (!now_installed) {
    error_ = "the boot hook line is not in " + l_.boot_script + " after installing it";
    return false;
  }
  note("boot hook added as the last line of " + l_.boot_script + "; create " + l_.noautostart +
       " (e.g. over FTP) to boot stock once");
  return true;
}

bool Session::restore_boot_script(std::string& what) {
  const std::string B = shell_quote(l_.boot_script), BK = shell_quote(l_.backup), BKM = shell_quote(l_.backup_md5);
  const std::string NEW = shell_quote(l_.boot_script_new);
  bool have_backup = false, hooked = false;
  if (!query("[ -f " + BK + " ]", true, have_backup)) return false;
  if (!query("grep -q " + std::string(kHookMarker) + " " + B + " 2>/dev/null", true, hooked)) return false;
  if (have_backup) {
    std::string recorded, backup_md5, current_md5;
    if (!sh_ok("cat " + BKM, &recorded) || !remote_md5(l_.backup, backup_md5)) return false;
    if (!o_.dry_run && trim(recorded) != backup_md5) {
      error_ = "the backup " + l_.backup + " is damaged (MD5 " + backup_md5 + ", recorded " + trim(recorded) +
               "); left everything as it is";
      return false;
    }
    ShellResult r;
    if (!sh("md5sum " + B + " 2>/dev/null", r)) return false;
    std::istringstream(r.output) >> current_md5;
    if (!o_.dry_run && current_md5 == backup_md5) {
      what = "already stock";
      note(l_.boot_script + " is already the stock script");
      return true;
    }
    if (!sh_ok("cp -p " + BK + " " + NEW + " && mv -f " + NEW + " " + B)) return false;
    std::string restored_md5;
    if (!remote_md5(l_.boot_script, restored_md5)) return false;
    if (!o_.dry_run && restored_md5 != backup_md5) {
      error_ = l_.boot_script + " does not match its backup after restoring it (MD5 " + restored_md5 + ")";
      return false;
    }
    what = "restored from backup";
    note(l_.boot_script + " restored byte for byte from " + l_.backup + " (MD5 " + backup_md5 + ")");
    return true;
  }
  if (hooked) {
    // No backup (deleted by hand?): take our line out; everything else stays as it is.
    if (!sh_ok("cp -p " + B + " " + NEW + " && grep -v " + std::string(kHookMarker) + " " + B + " > " + NEW + " && sh -n " +
               NEW + " && mv -f " + NEW + " " + B))
      return false;
    what = "hook line removed (no backup)";
    note("no backup of " + l_.boot_script + ": removed the hook line only (not a byte-exact restore)");
    return true;
  }
  what = "no hook installed";
  note("no boot hook in " + l_.boot_script);
  return true;
}

int Session::deploy(std::string& result) {
  steps_ = o_.autostart ? 10 : 9;
  step("prepare the firmware, config and key");
  if (const int rc = prepare(); rc != kExitOk) return rc;

  step("connect to the drone");
  if (!connect(true)) return fail(error_);

  step("check the free space on the drone");
  if (!check_space()) return fail(error_);

  step("upload to " + l_.incoming);
  if (!upload()) {
    const std::string e = error_;
    rollback_upload();
    return fail(e);
  }
  ftp_.quit();

  step("verify sizes and MD5 checksums on the drone");
  if (!verify()) {
    const std::string e = error_;
    rollback_upload();
    return fail(e);
  }

  step("install");
  if (!install()) {
    // A previous stairpilot-fw may have been stopped already: give the drone Parrot's program.
    const std::string e = error_;
    rollback_upload();
    rollback_start();
    return fail(e);
  }

  step("stop Parrot's program (respawner first)");
  if (!stop_parrot()) {
    const std::string e = error_;
    rollback_start();
    return fail(e);
  }

  step("start stairpilot-fw");
  if (!start_firmware()) {
    const std::string e = error_;
    rollback_start();
    return fail(e);
  }

  step("wait for the firmware's signed MAVLink heartbeat");
  if (!wait_heartbeat()) {
    const std::string e = error_;
    rollback_start();
    return fail(e);
  }

  if (o_.autostart) {
    step("install the boot hook");
    if (!install_hook()) return fail(error_ + " (stairpilot-fw is running; only the boot hook is missing)");
  }

  nlohmann::json j;
  j["deployed"] = !o_.dry_run;
  j["dry_run"] = o_.dry_run;
  j["drone"] = o_.drone;
  j["firmware"] = firmware_path_;
  if (firmware_known_) {
    j["firmware_bytes"] = uploads_.front().data.size();
    j["firmware_md5"] = uploads_.front().md5;
  }
  j["remote_dir"] = l_.dir;
  j["pid"] = fw_pid_;
  j["heartbeat_after_s"] = heartbeat_after_s_;
  j["autostart"] = o_.autostart;
  result = j.dump();
  log_(o_.dry_run ? "dry run complete: nothing was sent to the drone" : "stairpilot-fw is running on the drone");
  return kExitOk;
}

int Session::restore(std::string& result) {
  steps_ = 5;
  step("connect to the drone");
  if (!connect(false)) return fail(error_);
  step("stop stairpilot-fw and the boot hook");
  if (!stop_ours()) return fail(error_);
  step("restore the boot script");
  std::string boot;
  if (!restore_boot_script(boot)) return fail(error_ + " (nothing was removed)");
  step(o_.keep_logs ? "remove stairpilot's files (keeping logs)" : "remove stairpilot's files");
  const std::string D = shell_quote(l_.dir);
  std::string rm = o_.keep_logs ? "for f in " + D + "/* " + D + "/.incoming; do [ \"$f\" = " + shell_quote(l_.logs) +
                                      " ] || rm -rf \"$f\"; done"
                                : "rm -rf " + D;
  rm += " && rm -rf " + shell_quote(l_.key_dir);
  if (!sh_ok(rm)) return fail(error_);
  note("removed " + l_.dir + (o_.keep_logs ? " (except logs/)" : "") + " and " + l_.key_dir);
  step("restart Parrot's program");
  bool running = false;
  if (!restart_parrot(running)) return fail(error_);
  nlohmann::json j;
  j["restored"] = !o_.dry_run;
  j["dry_run"] = o_.dry_run;
  j["drone"] = o_.drone;
  j["boot_script"] = boot;
  j["program_elf_running"] = running;
  result = j.dump();
  log_(o_.dry_run ? "dry run complete: nothing was sent to the drone"
                  : running ? "the drone is back to stock" : "files removed; power-cycle the drone to finish");
  return kExitOk;
}

}  // namespace

int run(const DeployOptions& options, const std::function<void(const std::string&)>& log, std::string& result) {
  if (options.drone.empty()) {
    log("stairpilot deploy: --drone HOST is required");
    return kExitBadInput;
  }
  if (options.remote_root.empty() || options.remote_root[0] != '/') {
    log("stairpilot deploy: --remote-root must be an absolute path: '" + options.remote_root + "'");
    return kExitBadInput;
  }
  if (options.restore && options.autostart) {
    log("stairpilot deploy: --restore and --autostart exclude each other");
    return kExitBadInput;
  }
  Session s(options, log);
  return options.restore ? s.restore(result) : s.deploy(result);
}

}  // namespace sp::deploy
