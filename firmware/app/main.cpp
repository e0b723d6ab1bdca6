// stairpilot-fw: the onboard program. This file only parses the command line and hands over to
// the loop of the chosen HAL backend; see README.md in this folder.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/app/run_ardrone2.hpp"
#include "firmware/app/run_link_only.hpp"
#include "firmware/app/run_lockstep.hpp"
#include "firmware/common/version.hpp"

namespace {

void print_help() {
  std::printf(
      "usage: stairpilot-fw [--version] [--help]\n"
      "       stairpilot-fw --hal ardrone2 [options]   (options: stairpilot-fw --hal ardrone2 --help)\n"
      "       stairpilot-fw --hal sim --sim-fd FD --navboard TTY --motors TTY [--signing-key FILE]\n"
      "       stairpilot-fw --link-only [--udp-port N] [--peer HOST[:PORT]] [--signing-key FILE] [--seconds S]\n"
      "\n"
      "The stairpilot onboard program for the Parrot AR.Drone 2.0: state estimation,\n"
      "control and feature SLAM in one static binary.\n"
      "\n"
      "  --hal ardrone2     fly the real drone (navboard, motors, battery, cameras; docs/flying.md);\n"
      "                     every argument after it belongs to the ardrone2 backend\n"
      "  --hal sim          run in lockstep with `stairpilot sim` (which starts it this way):\n"
      "    --sim-fd FD      the simulator's lockstep socket\n"
      "    --navboard TTY   the pseudo-terminal standing in for /dev/ttyO1\n"
      "    --motors TTY     the pseudo-terminal standing in for /dev/ttyO0\n"
      "    --sim-shm FILE   the simulator's camera memory (front and bottom frames)\n"
      "    --vision LIST    onboard vision on those frames: off (default), flow, slam or flow,slam\n"
      "                     (flow velocity / SLAM pose into the EKF; docs/slam.md)\n"
      "    --log DIR        record a flight log in DIR (docs/flight-log.md); without it the\n"
      "                     environment variable STAIRPILOT_FW_LOG names DIR, so a simulator\n"
      "                     that starts this program can turn recording on\n"
      "  --link-only        only the MAVLink endpoint on UDP (deployment check, link tests):\n"
      "    --udp-port N     port to listen on (default 14555)\n"
      "    --peer HOST[:P]  also send telemetry there from the start (default port 14550)\n"
      "    --seconds S      stop after S seconds (default: run until killed)\n"
      "  --signing-key FILE the 32-byte MAVLink signing key as 64 hex digits (docs/link.md)\n"
      "  --version          print the version and the build target, then exit\n"
      "  --help             this text\n");
}

// Reads the key file into `out` (64 hex digits, surrounding whitespace ignored).
bool read_key_file(const char* path, char (&out)[65]) {
  std::FILE* f = std::fopen(path, "r");
  if (!f) {
    std::fprintf(stderr, "stairpilot-fw: cannot open signing key '%s'\n", path);
    return false;
  }
  char buf[256] = {};
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const char c = buf[i];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    if (j >= 64) {
      j = 65;
      break;
    }
    out[j++] = c;
  }
  if (j != 64) {
    std::fprintf(stderr, "stairpilot-fw: signing key '%s' is not 64 hex digits\n", path);
    return false;
  }
  out[64] = '\0';
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // The hardware backend parses its own options: hand it everything after `--hal ardrone2`,
  // with "ardrone2" as its argv[0].
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--hal") == 0 && std::strcmp(argv[i + 1], "ardrone2") == 0) {
      if (i != 1) {
        std::fprintf(stderr, "stairpilot-fw: put --hal ardrone2 first; its options follow it\n");
        return 2;
      }
      return sp::app::run_ardrone2_cli(argc - 2, argv + 2);
    }
  }
  const char* hal = nullptr;
  bool link_only = false;
  sp::app::LockstepOptions lock;
  sp::app::LinkOnlyOptions lo;
  static char key_hex[65];
  const char* key_path = nullptr;
  static char peer_host[64];
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const bool has_value = i + 1 < argc;
    if (std::strcmp(a, "--version") == 0) {
      std::printf("stairpilot-fw %s %s\n", sp::version_string(), sp::build_target());
      return 0;
    }
    if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) {
      print_help();
      return 0;
    }
    if (std::strcmp(a, "--hal") == 0 && has_value) {
      hal = argv[++i];
    } else if (std::strcmp(a, "--sim-fd") == 0 && has_value) {
      lock.control_fd = std::atoi(argv[++i]);
    } else if (std::strcmp(a, "--navboard") == 0 && has_value) {
      lock.navboard_tty = argv[++i];
    } else if (std::strcmp(a, "--motors") == 0 && has_value) {
      lock.motor_tty = argv[++i];
    } else if (std::strcmp(a, "--sim-shm") == 0 && has_value) {
      lock.camera_shm = argv[++i];
    } else if (std::strcmp(a, "--log") == 0 && has_value) {
      lock.log_dir = argv[++i];
    } else if (std::strcmp(a, "--vision") == 0 && has_value) {
      lock.vision = argv[++i];
    } else if (std::strcmp(a, "--signing-key") == 0 && has_value) {
      key_path = argv[++i];
    } else if (std::strcmp(a, "--link-only") == 0) {
      link_only = true;
    } else if (std::strcmp(a, "--udp-port") == 0 && has_value) {
      lo.udp_port = static_cast<std::uint16_t>(std::atoi(argv[++i]));
    } else if (std::strcmp(a, "--peer") == 0 && has_value) {
      std::snprintf(peer_host, sizeof peer_host, "%s", argv[++i]);
      if (char* colon = std::strchr(peer_host, ':')) {
        *colon = '\0';
        lo.peer_port = static_cast<std::uint16_t>(std::atoi(colon + 1));
      }
      lo.peer_host = peer_host;
    } else if (std::strcmp(a, "--seconds") == 0 && has_value) {
      lo.run_seconds = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr, "stairpilot-fw: unknown or incomplete argument '%s' (try --help)\n", a);
      return 2;
    }
  }
  if (key_path != nullptr) {
    if (!read_key_file(key_path, key_hex)) return 2;
    lock.signing_key_hex = key_hex;
    lo.signing_key_hex = key_hex;
  }
  if (link_only) return sp::app::run_link_only(lo);
  if (hal == nullptr) {
    print_help();
    return 0;
  }
  if (std::strcmp(hal, "sim") == 0) {
    if (lock.control_fd < 0 || lock.navboard_tty == nullptr || lock.motor_tty == nullptr) {
      std::fprintf(stderr, "stairpilot-fw: --hal sim needs --sim-fd, --navboard and --motors\n");
      return 2;
    }
    if (lock.log_dir == nullptr) {
      const char* env = std::getenv("STAIRPILOT_FW_LOG");
      if (env != nullptr && env[0] != '\0') lock.log_dir = env;
    }
    return sp::app::run_lockstep(lock);
  }
  std::fprintf(stderr, "stairpilot-fw: unknown HAL '%s' (known: sim, ardrone2)\n", hal);
  return 2;
}
