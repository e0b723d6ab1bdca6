// `stairpilot sim`: one simulated flight with the firmware in lockstep; writes a JSON report.
#include <cctype>
#include <cstdio>
#include <fstream>
#include <string>

#include "host/common/cli_support.hpp"
#include "host/sim/runner/runner.hpp"

int sp_cmd_sim(int argc, char** argv) {
  using namespace sp;
  CLI::App app{"Fly one simulated mission: quadrotor physics and sensors in lockstep with the firmware.\n"
               "The report (JSON) has hover/path errors, step response, mode transitions, failsafes,\n"
               "and a `wall` object with everything that depends on the host's speed.",
               "sim"};
  std::string scenario, report_path, record_dir, firmware = "x86", firmware_bin;
  std::uint64_t seed = 0;
  double duration = 0;
  bool realtime = false, quiet = false, no_vision = false;
  std::string onboard_vision;
  app.add_option("--scenario", scenario, "scenario file (scenarios/*.yaml)")->required();
  auto* seed_opt = app.add_option("--seed", seed, "random seed (default: the scenario's)");
  app.add_option("--duration", duration, "simulated seconds (default: the scenario's)");
  app.add_flag("--realtime", realtime, "run at wall-clock speed (for watching); default: as fast as possible");
  app.add_option("--report", report_path, "write the JSON report here (default: stdout)");
  app.add_option("--record", record_dir, "write truth, estimates and the firmware's record (CSV) into this folder; with --cameras also the images, depth and labels (docs/sequence-format.md)");
  bool cameras = false;
  app.add_flag("--cameras", cameras, "render the front (640x360, 30 Hz) and bottom (320x240, 60 Hz) cameras");
  app.add_option("--firmware", firmware, "in-process | x86 (stairpilot-fw over ptys) | arm (under qemu-arm)")
      ->check(CLI::IsMember({"in-process", "x86", "arm"}));
  app.add_option("--firmware-binary", firmware_bin, "path of stairpilot-fw (default: next to this build)");
  app.add_flag("--no-stand-in-vision", no_vision, "do not feed degraded-truth velocity/pose to the EKF");
  app.add_option("--onboard-vision", onboard_vision,
                 "run the firmware's own vision on the rendered cameras (implies --cameras): flow (bottom-camera "
                 "velocity), slam (front-camera pose) or flow,slam; it replaces the stand-in's velocity / pose")
      ->check(CLI::IsMember({"off", "flow", "slam", "flow,slam", "slam,flow"}));
  std::string control = "onboard";
  double wifi_delay = -1, wifi_jitter = -1;
  std::vector<std::string> schedule;
  app.add_option("--control", control, "where the position controller runs: onboard | host (the thesis's architecture, across the simulated Wi-Fi)")
      ->check(CLI::IsMember({"onboard", "host"}));
  bool host_no_predict = false;
  app.add_flag("--host-no-predict", host_no_predict, "--control host: use estimates as they arrive, without extrapolating by their age");
  app.add_option("--wifi-delay-ms", wifi_delay, "override the scenario's one-way Wi-Fi delay");
  app.add_option("--wifi-jitter-ms", wifi_jitter, "override the scenario's Wi-Fi jitter");
  app.add_option("--schedule", schedule, "T:X,Y,Z setpoint schedule replacing the mission (repeatable; experiments)")
      ->allow_extra_args(false);
  std::string mavlink, key_file, frame_stream;
  int mavlink_port = 0;
  app.add_option("--mavlink", mavlink, "udp:HOST:PORT: send the drone's MAVLink there (e.g. udp:127.0.0.1:14550) and answer whoever talks to us");
  app.add_option("--mavlink-port", mavlink_port, "local UDP port the simulated drone listens on (default: any free port, printed)");
  app.add_option("--frame-stream", frame_stream, "udp:HOST:PORT: send the drone's perception frame stream there (needs --cameras)");
  app.add_option("--signing-key", key_file, "MAVLink signing key file (64 hex digits; stairpilot link-keygen makes one)");
  bool sdk_server = false;
  int sdk_at_port = 5556, sdk_navdata_port = 5554;
  app.add_flag("--sdk-server", sdk_server, "also answer Parrot's SDK protocol (AT on UDP 5556, navdata on 5554): UNAUTHENTICATED, anyone can fly the drone");
  app.add_option("--sdk-at-port", sdk_at_port, "UDP port for AT commands with --sdk-server (default 5556)");
  app.add_option("--sdk-navdata-port", sdk_navdata_port, "UDP port for navdata with --sdk-server (default 5554)");
  std::vector<std::string> params;
  app.add_option("--param", params, "NAME=VALUE: set a firmware parameter before the mission (repeatable)")
      ->allow_extra_args(false);
  app.add_flag("--quiet", quiet, "no progress on stderr");
  if (const int rc = cli::parse(app, argc, argv); rc >= 0) return rc;

  sim::RunOptions opt;
  std::string err;
  if (!sim::load_scenario(scenario, opt.scenario, err)) return cli::bad_input("sim", err);
  opt.seed = seed;
  opt.seed_given = seed_opt->count() > 0;
  opt.duration_s = duration;
  opt.realtime = realtime;
  opt.record_dir = record_dir;
  opt.cameras = cameras;
  opt.params = params;
  opt.host_predict = !host_no_predict;
  opt.mavlink_url = mavlink;
  opt.frame_stream_url = frame_stream;
  opt.sdk_server = sdk_server;
  opt.sdk_at_port = static_cast<std::uint16_t>(sdk_at_port);
  opt.sdk_navdata_port = static_cast<std::uint16_t>(sdk_navdata_port);
  opt.mavlink_bind_port = static_cast<std::uint16_t>(mavlink_port);
  // With a real ground station its own messages keep the link alive, not the simulated one.
  opt.ground_station = mavlink.empty();
  if (!key_file.empty()) {
    std::string text;
    if (!cli::read_file(key_file, text, err)) return cli::bad_input("sim", err);
    std::string hex;
    for (char c : text)
      if (!std::isspace(static_cast<unsigned char>(c))) hex += c;
    if (hex.size() != 64 || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
      return cli::bad_input("sim", "signing key '" + key_file + "' is not 64 hex digits");
    opt.firmware.signing_key_file = key_file;
    opt.firmware.signing_key_hex = hex;
  }
  opt.placement = control == "host" ? sim::ControlPlacement::kHost : sim::ControlPlacement::kOnboard;
  if (wifi_delay >= 0 || wifi_jitter >= 0) {
    opt.override_wifi = true;
    opt.wifi = opt.scenario.wifi;
    if (wifi_delay >= 0) opt.wifi.delay_ms = wifi_delay;
    if (wifi_jitter >= 0) opt.wifi.jitter_ms = wifi_jitter;
  }
  for (const auto& item : schedule) {
    sim::ScheduledTarget st;
    double x, y, z;
    if (std::sscanf(item.c_str(), "%lf:%lf,%lf,%lf", &st.t, &x, &y, &z) != 4)
      return cli::bad_input("sim", "--schedule '" + item + "' is not T:X,Y,Z");
    st.p_world = Eigen::Vector3d(x, y, z);
    opt.schedule.push_back(st);
  }
  if (opt.placement == sim::ControlPlacement::kHost && opt.schedule.empty())
    return cli::bad_input("sim", "--control host needs a --schedule of setpoints");
  opt.vision.enabled = !no_vision;
  opt.firmware.kind = firmware == "in-process" ? sim::FirmwareKind::kInProcess
                      : firmware == "arm"      ? sim::FirmwareKind::kArm
                                               : sim::FirmwareKind::kX86;
  opt.firmware.binary = firmware_bin;
  if (!onboard_vision.empty() && onboard_vision != "off") {
    opt.firmware.vision = onboard_vision;
    opt.cameras = true;
  }
  if (!quiet) {
    opt.progress = [](double t, double d) {
      std::fprintf(stderr, "\rsim: %6.1f / %.0f s", t, d);
      std::fflush(stderr);
    };
  }
  const sim::RunResult r = sim::run_simulation(opt);
  if (!quiet) std::fprintf(stderr, "\n");
  if (!r.ok) {
    std::fprintf(stderr, "stairpilot sim: %s\n", r.error.c_str());
    return cli::kExitFailure;
  }
  const std::string text = r.report.dump(2);
  if (report_path.empty()) {
    std::printf("%s\n", text.c_str());
  } else {
    std::ofstream f(report_path);
    if (!f) return cli::bad_input("sim", "cannot write report '" + report_path + "'");
    f << text << "\n";
  }
  return r.report.value("crashed", false) ? cli::kExitFailure : cli::kExitOk;
}
