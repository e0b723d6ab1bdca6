#include "host/sim/runner/firmware_driver.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <pty.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <filesystem>

#include "firmware/app/lockstep_firmware.hpp"
#include "firmware/hal/posix/posix_hal.hpp"

namespace sp::sim {
namespace ls = hal::lockstep;
namespace {

// The firmware's own lockstep step, run in this process: the same LockstepFirmware as
// stairpilot-fw --hal sim, minus the ttys and the socket.
class InProcessDriver final : public FirmwareDriver {
 public:
  explicit InProcessDriver(const FirmwareSpec& spec) {
    if (!spec.signing_key_hex.empty()) key_ok_ = fw_.set_signing_key_hex(spec.signing_key_hex.data(), spec.signing_key_hex.size());
    // The same mapping of the camera memory as stairpilot-fw --sim-shm makes.
    if (!spec.camera_shm.empty()) {
      const int rc = shm_.open(spec.camera_shm.c_str());
      if (rc < 0) error_ = "cannot map camera memory '" + spec.camera_shm + "': " + std::strerror(-rc);
      else fw_.attach_cameras(&shm_);
    }
    if (!spec.vision.empty()) {
      app::OnboardVisionSources v;
      if (!app::parse_vision_sources(spec.vision.c_str(), &v)) error_ = "unknown onboard vision '" + spec.vision + "' (off, flow, slam, flow,slam)";
      else fw_.enable_vision(v);
    }
  }
  bool key_ok() const { return key_ok_; }
  bool ok() const { return error_.empty(); }
  bool step(const TickIn& in, TickOut& out) override {
    fw_.step(in.tick, in.datagrams.data(), in.datagrams.size(), in.navboard, in.tick.navboard_bytes, o_);
    out.motor.assign(o_.motor, o_.motor + o_.motor_len);
    out.done = o_.done;
    out.datagrams.assign(o_.datagrams, o_.datagrams + o_.n_datagrams);
    return true;
  }
  void finish() override {}
  const std::string& error() const override { return error_; }
  const char* kind() const override { return "in-process"; }
  bool vision_counts(VisionCounts* out) const override {
    const app::OnboardVision* v = fw_.vision();
    if (v == nullptr) return false;
    const vision::PipelineStats& ps = v->pipeline().stats();
    out->bottom_frames = ps.bottom_frames;
    out->front_frames = ps.front_frames;
    out->flow_valid = ps.flow_valid;
    out->velocities = v->stats().velocities;
    out->poses = v->stats().poses;
    out->refused = v->stats().refused;
    out->keyframes_sent = fw_.cameras().keyframes_sent();
    out->front_no_nav = ps.front_no_nav;
    out->bottom_no_nav = ps.bottom_no_nav;
    out->map_resets = ps.map_resets;
    out->scale_updates = ps.scale_updates;
    for (int i = 0; i < 6; ++i) out->flow_status[i] = ps.flow_status[i];
    const vision::slam::SlamFrameResult& f = v->pipeline().last_front();
    out->slam_state = vision::slam::to_string(f.state);
    out->slam_tracks = f.tracks;
    out->slam_inliers = f.inliers;
    out->scale = v->pipeline().scale();
    out->scale_sigma = v->pipeline().scale_sigma();
    return true;
  }

 private:
  app::LockstepFirmware fw_;
  app::LockstepOutput o_;
  hal::lockstep::CameraShm shm_;
  bool key_ok_ = true;
  std::string error_;
};

void make_raw(int fd) {
  termios t{};
  if (tcgetattr(fd, &t) == 0) {
    cfmakeraw(&t);
    tcsetattr(fd, TCSANOW, &t);
  }
}

// stairpilot-fw as a child process over two pseudo-terminals and a socket.
class ProcessDriver final : public FirmwareDriver {
 public:
  ProcessDriver(FirmwareKind kind) : kind_(kind) {}
  ~ProcessDriver() override { finish(); }

  bool start(const FirmwareSpec& spec) {
    // Raw mode on both slaves before the child exists, so no byte is ever cooked by a line
    // discipline (the firmware sets raw mode again when it opens them, as on the drone).
    if (openpty(&nav_master_, &nav_slave_, nullptr, nullptr, nullptr) != 0 ||
        openpty(&mot_master_, &mot_slave_, nullptr, nullptr, nullptr) != 0) {
      error_ = std::string("openpty: ") + std::strerror(errno);
      return false;
    }
    make_raw(nav_slave_);
    make_raw(mot_slave_);
    make_raw(nav_master_);
    make_raw(mot_master_);
    const std::string nav_path = ttyname(nav_slave_);
    const std::string mot_path = ttyname(mot_slave_);
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      error_ = std::string("socketpair: ") + std::strerror(errno);
      return false;
    }
    sock_ = sv[0];
    std::vector<std::string> args;
    if (kind_ == FirmwareKind::kArm) {
      args = {spec.qemu, "-cpu", "cortex-a8", spec.binary};
    } else {
      args = {spec.binary};
    }
    for (const char* a : {"--hal", "sim", "--sim-fd", "3", "--navboard"}) args.emplace_back(a);
    args.push_back(nav_path);
    args.emplace_back("--motors");
    args.push_back(mot_path);
    if (!spec.signing_key_file.empty()) {
      args.emplace_back("--signing-key");
      args.push_back(spec.signing_key_file);
    }
    if (!spec.camera_shm.empty()) {
      args.emplace_back("--sim-shm");
      args.push_back(spec.camera_shm);
    }
    if (!spec.vision.empty()) {
      args.emplace_back("--vision");
      args.push_back(spec.vision);
    }
    pid_ = fork();
    if (pid_ < 0) {
      error_ = std::string("fork: ") + std::strerror(errno);
      return false;
    }
    if (pid_ == 0) {
      dup2(sv[1], 3);  // dup2 clears FD_CLOEXEC on the copy
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp(argv[0], argv.data());
      _exit(127);
    }
    ::close(sv[1]);
    // The slaves stay open here too, so that a pty never hangs up between the child's opens.
    return true;
  }

  bool step(const TickIn& in, TickOut& out) override {
    out.motor.clear();
    out.datagrams.clear();
    if (pid_ <= 0) return fail("firmware not running");
    if (in.tick.navboard_bytes > 0 &&
        ls::write_all(nav_master_, in.navboard, in.tick.navboard_bytes) < 0)
      return fail(std::string("navboard pty: ") + std::strerror(errno));
    const std::size_t n = ls::encode_tick(in.tick, in.datagrams.data(), in.datagrams.size(), buf_, sizeof buf_);
    if (n == 0) return fail("tick does not fit a lockstep message");
    if (ls::write_all(sock_, buf_, n) < 0) return fail("firmware closed the lockstep socket");
    const int len = ls::read_message(sock_, buf_, sizeof buf_);
    if (len <= 0) return fail("firmware did not answer (exited?)");
    struct Ctx {
      TickOut* out;
    } ctx{&out};
    if (!ls::decode_done(buf_, static_cast<std::size_t>(len), out.done,
                         [](void* c, const ls::Datagram& d) { static_cast<Ctx*>(c)->out->datagrams.push_back(d); }, &ctx))
      return fail("malformed DONE from the firmware");
    if (out.done.motor_bytes > 0) {
      out.motor.resize(out.done.motor_bytes);
      std::size_t got = 0;
      while (got < out.motor.size()) {
        const ssize_t r = ::read(mot_master_, out.motor.data() + got, out.motor.size() - got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return fail("motor pty read failed");
        got += static_cast<std::size_t>(r);
      }
    }
    return true;
  }

  void finish() override {
    if (pid_ > 0) {
      std::uint8_t bye[16];
      const std::size_t n = ls::encode_bye(bye, sizeof bye);
      ls::write_all(sock_, bye, n);
      int status = 0;
      for (int i = 0; i < 200; ++i) {
        if (waitpid(pid_, &status, WNOHANG) == pid_) {
          pid_ = -1;
          break;
        }
        usleep(10000);
      }
      if (pid_ > 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        pid_ = -1;
      }
    }
    for (int* fd : {&sock_, &nav_master_, &nav_slave_, &mot_master_, &mot_slave_}) {
      if (*fd >= 0) ::close(*fd);
      *fd = -1;
    }
  }
  const std::string& error() const override { return error_; }
  const char* kind() const override { return kind_ == FirmwareKind::kArm ? "arm (qemu)" : "x86"; }

 private:
  bool fail(const std::string& why) {
    error_ = why;
    return false;
  }
  FirmwareKind kind_;
  pid_t pid_ = -1;
  int sock_ = -1, nav_master_ = -1, nav_slave_ = -1, mot_master_ = -1, mot_slave_ = -1;
  std::string error_;
  std::uint8_t buf_[ls::kMaxMessage];
};

}  // namespace

std::string default_firmware_binary(FirmwareKind kind) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  // The host build puts stairpilot in build/host/host/cli and stairpilot-fw in
  // build/host/firmware/app; the ARM one is in build/drone/firmware/app.
  const fs::path build = self.parent_path().parent_path().parent_path();
  if (kind == FirmwareKind::kArm) return (build.parent_path() / "drone/firmware/app/stairpilot-fw").string();
  return (build / "firmware/app/stairpilot-fw").string();
}

std::unique_ptr<FirmwareDriver> make_firmware_driver(const FirmwareSpec& spec_in, std::string& error) {
  if (spec_in.kind == FirmwareKind::kInProcess) {
    auto d = std::make_unique<InProcessDriver>(spec_in);
    if (!d->key_ok()) {
      error = "the signing key is not 64 hex digits";
      return nullptr;
    }
    if (!d->ok()) {
      error = d->error();
      return nullptr;
    }
    return d;
  }
  FirmwareSpec spec = spec_in;
  if (spec.binary.empty()) spec.binary = default_firmware_binary(spec.kind);
  if (access(spec.binary.c_str(), X_OK) != 0) {
    error = "firmware binary '" + spec.binary + "' not found or not executable" +
            (spec.kind == FirmwareKind::kArm ? " (build the drone preset first)" : "");
    return nullptr;
  }
  auto d = std::make_unique<ProcessDriver>(spec.kind);
  if (!d->start(spec)) {
    error = d->error();
    return nullptr;
  }
  return d;
}

}  // namespace sp::sim
