#pragma once
// stairpilot-fw's loop against the simulator: the HAL "sim" backend. The navboard and motor
// bytes go through pseudo-terminals opened like the drone's ttys; time and everything else come
// over the lockstep socket (firmware/hal/sim/lockstep.hpp).
namespace sp::app {

struct LockstepOptions {
  int control_fd = -1;              // the simulator's end of the lockstep socket
  const char* navboard_tty = nullptr;
  const char* motor_tty = nullptr;
  const char* signing_key_hex = nullptr;  // 64 hex digits, or null: no key
  const char* camera_shm = nullptr;       // the simulator's camera memory file, or null
  const char* log_dir = nullptr;          // record a flight log there (docs/flight-log.md), or null
  const char* vision = nullptr;           // onboard vision sources (parse_vision_sources), or null: off
};

// Runs until the simulator says goodbye. Returns 0, or 1 with a message on stderr.
int run_lockstep(const LockstepOptions& opt);

}  // namespace sp::app
