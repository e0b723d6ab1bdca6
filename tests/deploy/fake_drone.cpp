#include "tests/deploy/fake_drone.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "host/deploy/local_tools.hpp"
#include "host/deploy/md5.hpp"
#include "host/deploy/remote_layout.hpp"

#ifndef SP_PYTHON_EXE
#define SP_PYTHON_EXE "python3"
#endif
#ifndef SP_FAKE_FTPD
#define SP_FAKE_FTPD "tests/deploy/fake_ftpd.py"
#endif

extern char** environ;

namespace sp::test {

namespace fs = std::filesystem;
using sp::deploy::shell_quote;

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool write_text(const std::string& path, const std::string& text, int mode) {
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f) return false;
    f << text;
    if (!f) return false;
  }
  return ::chmod(path.c_str(), static_cast<mode_t>(mode)) == 0;
}

std::string file_md5(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return {};
  return sp::deploy::md5_hex(read_text(path));
}

namespace {

bool tool_ok(const std::vector<std::string>& argv, const std::string& must_contain = {}) {
  std::string out, err;
  int rc = 0;
  if (!sp::deploy::run_local(argv, out, rc, err)) return false;
  return must_contain.empty() ? rc == 0 : out.find(must_contain) != std::string::npos;
}

std::uint16_t free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sa.sin_port = 0;
  socklen_t len = sizeof sa;
  std::uint16_t port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len) == 0)
    port = ntohs(sa.sin_port);
  ::close(fd);
  return port;
}

bool port_accepts(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sa.sin_port = htons(port);
  const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  ::close(fd);
  return ok;
}

std::vector<std::string> split_nul(const std::string& s) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (b < s.size()) {
    const std::size_t e = s.find('\0', b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

std::string base_name(const std::string& p) {
  const std::size_t s = p.rfind('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

}  // namespace

std::string FakeDrone::missing_tools() {
  std::string missing;
  if (!tool_ok({"busybox", "--list"}, "telnetd"))
    missing += "BusyBox with telnetd (Debian package busybox-static, scripts/setup installs it); ";
  if (!tool_ok({SP_PYTHON_EXE, "-c", "import pyftpdlib"}))
    missing += std::string("pyftpdlib for ") + SP_PYTHON_EXE + " (scripts/requirements.txt); ";
  if (!tool_ok({"qemu-arm", "--version"})) missing += "qemu-arm (Debian package qemu-user); ";
  return missing;
}

pid_t FakeDrone::spawn(const std::vector<std::string>& argv, const std::string& log_path) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  setpgid(0, 0);
  const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  const int null_fd = ::open("/dev/null", O_RDONLY);
  if (null_fd >= 0) dup2(null_fd, 0);
  if (log >= 0) {
    dup2(log, 1);
    dup2(log, 2);
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execvp(args[0], args.data());
  _exit(127);
}

bool FakeDrone::start(std::string& error, bool start_parrot) {
  char tmpl[] = "/tmp/sp-fake-drone-XXXXXX";
  if (!mkdtemp(tmpl)) {
    error = "mkdtemp failed";
    return false;
  }
  base_ = tmpl;
  root_ = base_ + "/root";
  fake_ = base_ + "/fake";
  id_ = base_name(base_);
  for (const char* d : {"/bin", "/data/video", "/tmp", "/update"}) fs::create_directories(root_ + d);
  fs::create_directories(fake_);

  // The drone's files. The boot script deliberately has no final newline: the hook must cope,
  // and the restore must still be byte for byte.
  const std::string R = shell_quote(root_);
  bool ok = write_text(root_ + "/bin/check_update.sh",
                       "#!/bin/sh\n"
                       "# Fake AR.Drone 2.0 boot script (tests/deploy). The real one checks for a firmware update,\n"
                       "# starts inetd (telnetd, ftpd) and then Parrot's program with its respawner.\n"
                       "echo \"Start Drone software...\"\n" +
                           R + "/bin/program.elf.respawner.sh > /dev/null 2>&1 &",
                       0755);
  ok = ok && write_text(root_ + "/bin/program.elf",
                        "#!/bin/sh\n# Fake Parrot flight program: idles forever.\nwhile true; do sleep 1; done\n", 0755);
  ok = ok && write_text(root_ + "/bin/program.elf.respawner.sh",
                        "#!/bin/sh\n# Fake respawner: starts program.elf again whenever it ends, like Parrot's.\n"
                        "while true; do\n  " + R + "/bin/program.elf\n  sleep 1\ndone\n",
                        0755);
  ok = ok && write_text(root_ + "/data/config.ini", "[general]\nnum_version_soft = 2.4.8\nssid_single_player = ardrone2_fake\n");
  ok = ok && write_text(root_ + "/data/video/version.txt", "2.4.8\n");
  ok = ok && write_text(root_ + "/data/video/photo_20150101_000000.jpg", std::string("\xff\xd8\xff\xe0 fake jpeg", 14));

  // The telnet session: a BusyBox ash, interactive, prompt "# ", in the fake drone's
  // environment. `df` is a function so that tests can fake a full disk.
  const std::string F = shell_quote(fake_);
  ok = ok && write_text(fake_ + "/env.sh",
                        "PS1='# '\n"
                        "df() {\n"
                        "  if [ -f " + F + "/df_available_kib ]; then\n"
                        "    a=$(cat " + F + "/df_available_kib)\n"
                        "    echo 'Filesystem           1K-blocks      Used Available Use% Mounted on'\n"
                        "    echo \"ubi1:data                92160     $((92160 - a))      $a  99% /data\"\n"
                        "  else\n"
                        "    command df \"$@\"\n"
                        "  fi\n"
                        "}\n");
  ok = ok && write_text(fake_ + "/login.sh",
                        "#!/bin/sh\n"
                        "export SP_FAKE_DRONE=" + id_ + "\n"
                        "export ENV=" + F + "/env.sh\n"
                        "export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin\n"
                        "export HOME=" + R + "\n"
                        "cd " + R + "\n"
                        "exec busybox sh -i\n",
                        0755);
  if (!ok) {
    error = "cannot write the fake drone's files under " + base_;
    return false;
  }

  telnet_port_ = free_tcp_port();
  ftp_port_ = free_tcp_port();
  telnetd_ = spawn({"busybox", "telnetd", "-F", "-b", "127.0.0.1:" + std::to_string(telnet_port_), "-l", fake_ + "/login.sh"},
                   fake_ + "/telnetd.log");
  ftpd_ = spawn({SP_PYTHON_EXE, SP_FAKE_FTPD, "--root", root_ + "/data/video", "--port", std::to_string(ftp_port_),
                 "--corrupt-flag", fake_ + "/corrupt_uploads"},
                fake_ + "/ftpd.log");
  bool up = false;
  for (int i = 0; i < 100 && !up; ++i) {
    up = port_accepts(telnet_port_) && port_accepts(ftp_port_);
    if (!up) sleep_ms(50);
  }
  if (!up) {
    error = "the fake drone's daemons did not come up: telnetd log '" + read_text(fake_ + "/telnetd.log") +
            "', ftpd log '" + read_text(fake_ + "/ftpd.log") + "'";
    return false;
  }
  if (start_parrot) {
    // As the boot script would: the respawner, which starts program.elf.
    if (!boot(error)) return false;
    for (int i = 0; i < 100 && pids_named("program.elf").empty(); ++i) sleep_ms(50);
    if (pids_named("program.elf").empty() || pids_named("program.elf.respawner.sh").empty()) {
      error = "the fake program.elf did not start";
      return false;
    }
  }
  return true;
}

bool FakeDrone::boot(std::string& error) {
  kill_programs();
  // Double fork: the boot script's processes are orphans, like a daemon's, and nobody here has
  // to reap them.
  const pid_t pid = fork();
  if (pid < 0) {
    error = "fork failed";
    return false;
  }
  if (pid == 0) {
    if (fork() != 0) _exit(0);
    setsid();
    std::vector<std::string> env_s;
    for (char** e = environ; *e; ++e) {
      if (std::strncmp(*e, "PATH=", 5) != 0 && std::strncmp(*e, "SP_FAKE_DRONE=", 14) != 0) env_s.push_back(*e);
    }
    env_s.push_back("SP_FAKE_DRONE=" + id_);
    env_s.push_back("PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin");
    std::vector<char*> env;
    for (auto& s : env_s) env.push_back(s.data());
    env.push_back(nullptr);
    const int null_fd = ::open("/dev/null", O_RDWR);
    dup2(null_fd, 0);
    dup2(null_fd, 1);
    dup2(null_fd, 2);
    const std::string script = root_ + "/bin/check_update.sh";
    char* argv[] = {const_cast<char*>(script.c_str()), nullptr};
    execve(argv[0], argv, env.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return true;
}

std::vector<pid_t> FakeDrone::processes() const {
  std::vector<pid_t> out;
  if (id_.empty()) return out;
  const std::string marker = "SP_FAKE_DRONE=" + id_;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (dirent* e = readdir(d)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0') continue;
    const std::string base = std::string("/proc/") + e->d_name;
    const std::string stat = read_text(base + "/stat");
    const std::size_t paren = stat.rfind(')');
    if (paren == std::string::npos || paren + 2 >= stat.size() || stat[paren + 2] == 'Z') continue;
    for (const auto& var : split_nul(read_text(base + "/environ"))) {
      if (var == marker) {
        out.push_back(static_cast<pid_t>(pid));
        break;
      }
    }
  }
  closedir(d);
  return out;
}

std::vector<pid_t> FakeDrone::pids_named(const std::string& name) const {
  // BusyBox's rule (libbb/find_pid_by_name.c): the process name matches (it is cut to 15
  // characters; for a cut name, the script name in argv[1] must match in full), or the base
  // name of argv[0] does.
  std::vector<pid_t> out;
  for (pid_t pid : processes()) {
    const std::string base = "/proc/" + std::to_string(pid);
    std::string comm = read_text(base + "/comm");
    if (!comm.empty() && comm.back() == '\n') comm.pop_back();
    const auto argv = split_nul(read_text(base + "/cmdline"));
    bool match = false;
    if (comm == name.substr(0, 15)) {
      match = comm.size() < 15 ? comm == name : (argv.size() > 1 && base_name(argv[1]) == name);
    }
    if (!argv.empty() && base_name(argv[0]) == name) match = true;
    if (match) out.push_back(pid);
  }
  return out;
}

std::string FakeDrone::describe_processes() const {
  std::string out;
  for (pid_t pid : processes()) {
    const std::string base = "/proc/" + std::to_string(pid);
    const std::string stat = read_text(base + "/stat");
    const std::size_t paren = stat.rfind(')');
    // After the name: state, ppid, pgrp (proc(5)).
    std::string fields = paren == std::string::npos ? "?" : stat.substr(paren + 2);
    int n = 0;
    std::size_t cut = 0;
    for (; cut < fields.size() && n < 3; ++cut)
      if (fields[cut] == ' ') ++n;
    fields = fields.substr(0, cut);
    std::string args;
    for (const auto& a : split_nul(read_text(base + "/cmdline"))) args += (args.empty() ? "" : " ") + a;
    out += "  " + std::to_string(pid) + " " + fields + ": " + args + "\n";
  }
  return out.empty() ? "  (no processes)\n" : out;
}

std::vector<pid_t> FakeDrone::qemu_running(const std::string& path) const {
  std::vector<pid_t> out;
  for (pid_t pid : processes()) {
    const auto argv = split_nul(read_text("/proc/" + std::to_string(pid) + "/cmdline"));
    if (argv.empty() || base_name(argv[0]) != "qemu-arm") continue;
    for (const auto& a : argv)
      if (a == path) out.push_back(pid);
  }
  return out;
}

std::map<std::string, std::string> FakeDrone::tree() const {
  std::map<std::string, std::string> out;
  for (auto it = fs::recursive_directory_iterator(root_); it != fs::recursive_directory_iterator(); ++it) {
    const std::string path = it->path().string();
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) continue;
    char mode[16];
    std::snprintf(mode, sizeof mode, "%o", st.st_mode & 07777);
    std::string d;
    if (S_ISDIR(st.st_mode)) d = std::string("dir ") + mode;
    else if (S_ISLNK(st.st_mode)) d = "link -> " + fs::read_symlink(it->path()).string();
    else d = std::string("file ") + mode + " " + std::to_string(st.st_size) + " " + file_md5(path);
    out[path.substr(root_.size())] = d;
  }
  return out;
}

void FakeDrone::set_df_available_kib(long kib) {
  const std::string f = fake_ + "/df_available_kib";
  if (kib < 0) std::remove(f.c_str());
  else write_text(f, std::to_string(kib) + "\n");
}

void FakeDrone::set_corrupt_uploads(bool on) {
  const std::string f = fake_ + "/corrupt_uploads";
  if (on) write_text(f, "1\n");
  else std::remove(f.c_str());
}

void FakeDrone::kill_programs() {
  for (int i = 0; i < 40; ++i) {
    const auto pids = processes();
    if (pids.empty()) return;
    for (pid_t p : pids) ::kill(p, SIGKILL);
    sleep_ms(50);
  }
}

void FakeDrone::stop_all() {
  kill_programs();
  for (pid_t* d : {&telnetd_, &ftpd_}) {
    if (*d > 0) {
      ::kill(-*d, SIGKILL);  // its own process group (spawn)
      ::kill(*d, SIGKILL);
      int status = 0;
      waitpid(*d, &status, 0);
      *d = -1;
    }
  }
  kill_programs();  // sessions that were still closing
  if (!base_.empty() && std::getenv("SP_KEEP_FAKE_DRONE") == nullptr) {
    std::error_code ec;
    fs::remove_all(base_, ec);
  }
}

FakeDrone::~FakeDrone() { stop_all(); }

}  // namespace sp::test
