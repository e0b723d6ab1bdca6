// stairpilot calibrate: the bench calibrations (docs/calibration.md).
//   calibrate imu --navboard FILE --out FILE         IMU + magnetometer from raw navboard bytes
//   calibrate imu --flight-log FILE --out FILE       the same bytes, from a flight log's NAVBOARD_BYTES
//   calibrate simulate-imu --out FILE                a simulated bench session to try it on
//   calibrate camera --images DIR --board 7x5 --square 0.1075 --out FILE
//   calibrate simulate-camera --out DIR              chessboard views of a known camera
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/log/reader.hpp"
#include "firmware/log/ticks.hpp"
#include "firmware/sensors/calibration_file.hpp"
#include "firmware/sensors/navboard.hpp"
#include "host/calibrate/calibrate_command.hpp"
#include "host/calibrate/camera_calibration.hpp"
#include "host/calibrate/imu_calibration.hpp"
#include "host/calibrate/synthetic_imu.hpp"
#include "host/common/cli_support.hpp"

namespace sp::cli {
namespace {

using Json = nlohmann::ordered_json;
namespace cal = sp::calibrate;

const char* const kCmd = "calibrate";

Json vec3(const Eigen::Vector3d& v) { return Json::array({v[0], v[1], v[2]}); }
Json vec3f(const float v[3]) { return Json::array({v[0], v[1], v[2]}); }

Json part_json(const cal::PartResult& p) {
  Json j;
  j["ok"] = p.ok;
  if (!p.reason.empty()) j["reason"] = p.reason;
  return j;
}

// What the procedure measured: kept in the file under "report" and printed with --json.
Json imu_report(const cal::ImuCalibrationResult& r) {
  Json j;
  j["packets"] = r.packets;
  j["seq_gaps"] = r.seq_gaps;
  j["duration_s"] = r.duration_s;
  j["still_s"] = r.still_s;
  Json faces = Json::object();
  for (int f = 0; f < cal::kFaceCount; ++f) faces[cal::face_key(f)] = r.face_seconds[static_cast<std::size_t>(f)];
  j["face_seconds"] = faces;
  Json missing = Json::array();
  for (int f : r.missing_faces) missing.push_back(cal::face_key(f));
  j["missing_faces"] = missing;
  j["gyro"] = part_json(r.gyro);
  j["gyro"]["bias_spread_lsb"] = r.gyro_bias_spread_lsb;
  j["accel"] = part_json(r.accel);
  j["accel"]["residual_rms"] = r.accel_residual_rms;
  j["accel"]["residual_rms_before"] = r.accel_residual_rms_before;
  j["mag"] = part_json(r.mag);
  j["mag"]["directions"] = r.mag_directions;
  j["mag"]["samples"] = r.mag_samples;
  j["mag"]["samples_used"] = r.mag_samples_used;
  j["mag"]["residual_rms"] = r.mag_residual_rms;
  j["mag"]["dip_mean_deg"] = r.dip_mean_deg;
  j["mag"]["dip_spread_deg"] = r.dip_spread_deg;
  Json still = Json::array();
  for (const auto& p : r.still) {
    still.push_back({{"t0_s", p.t0_s},
                     {"t1_s", p.t1_s},
                     {"face", cal::face_key(p.face)},
                     {"tilt_deg", p.tilt_deg},
                     {"accel_lsb", vec3(p.accel_lsb)},
                     {"gyro_lsb", vec3(p.gyro_lsb)},
                     {"temperature_c", p.temperature_c}});
  }
  j["still_periods"] = still;
  return j;
}

bool write_text(const std::string& path, const std::string& text, std::string& error) {
  std::ofstream f(path, std::ios::binary);
  if (!f) {
    error = "cannot write '" + path + "'";
    return false;
  }
  f << text;
  f.close();
  if (!f) {
    error = "writing '" + path + "' failed";
    return false;
  }
  return true;
}

// The navboard's bytes as the firmware read them, in order: the NAVBOARD_BYTES records of a flight
// log (docs/flight-log.md), e.g. of `stairpilot-fw --hal ardrone2 --no-motors --log DIR` on the
// bench. A torn or corrupt tail ends the bytes there (a note says so); the packets before it are
// whole, and the decoder resynchronises over the cut.
bool navboard_bytes_from_flight_log(const std::string& path, std::string& out, std::string& error, std::string& note) {
  std::vector<std::uint8_t> file;
  char err[512];
  if (!flightlog::read_whole_file(path.c_str(), file, err, sizeof err)) {
    error = err;
    return false;
  }
  flightlog::LoggedRun run;
  std::string why;
  if (!flightlog::parse_ticks(file.data(), file.size(), run, why)) {
    error = "'" + path + "' is not a flight log: " + why;
    return false;
  }
  for (const flightlog::LoggedTick& t : run.ticks) out.append(t.navboard.begin(), t.navboard.end());
  if (out.empty()) {
    error = "no NAVBOARD_BYTES record in '" + path + "' (a log of the simulator's lockstep or one written with "
            "--no-log has none; record the bench session with stairpilot-fw --hal ardrone2 --no-motors --log DIR)";
    return false;
  }
  if (run.stop != flightlog::StopReason::kEnd)
    note = "'" + path + "' ends early (" + flightlog::stop_reason_name(run.stop) + " after " +
           std::to_string(run.valid_bytes) + " of " + std::to_string(run.total_bytes) +
           " bytes): calibrating from the navboard bytes before that point";
  return true;
}

int imu_command(const std::string& navboard_path, const std::string& flight_log_path, const std::string& out_path,
                const std::string& base_path, const cal::ImuCalibrationOptions& opt, bool partial, bool json,
                bool quiet) {
  sensors::NavboardCalibration base;
  if (!base_path.empty()) {
    const sensors::CalibrationFileResult r = sensors::load_navboard_calibration(base_path.c_str(), base);
    if (!r.ok) return bad_input(kCmd, std::string("--base: ") + r.message);
  }
  if (navboard_path.empty() == flight_log_path.empty())
    return bad_input(kCmd, "give the recording as either --navboard FILE or --flight-log FILE (exactly one)");
  const std::string source = navboard_path.empty() ? "--flight-log" : "--navboard";
  const std::string& source_path = navboard_path.empty() ? flight_log_path : navboard_path;
  std::string data, error, note;
  if (!navboard_path.empty() && !read_file(navboard_path, data, error)) return bad_input(kCmd, "--navboard: " + error);
  if (!flight_log_path.empty() && !navboard_bytes_from_flight_log(flight_log_path, data, error, note))
    return bad_input(kCmd, "--flight-log: " + error);
  if (!note.empty()) std::fprintf(stderr, "%s: note: %s\n", kCmd, note.c_str());
  cal::ImuCalibrator calibrator(opt, base);
  sensors::NavboardDecoder dec;
  dec.feed_all(reinterpret_cast<const std::uint8_t*>(data.data()), data.size(), [&](const sensors::NavboardRaw& raw) {
    calibrator.add(raw);
    for (const auto& p : calibrator.take_progress())
      if (!quiet) std::fprintf(stderr, "[%7.1f s] %s\n", p.t_s, p.text.c_str());
  });
  if (dec.packets() == 0)
    return bad_input(kCmd, source + ": no navboard packet (3A 00 ... with a good checksum) in '" + source_path + "'");
  const cal::ImuCalibrationResult r = calibrator.finish();
  const Json report = imu_report(r);

  const bool all_ok = r.gyro.ok && r.accel.ok && r.mag.ok;
  std::uint32_t sections = 0;
  if (r.gyro.ok) sections |= sensors::kCalGyro;
  if (r.accel.ok) sections |= sensors::kCalAccel;
  if (r.mag.ok) sections |= sensors::kCalMag;
  const bool write = all_ok || (partial && sections != 0);
  if (write) {
    const std::string report_text = report.dump();
    std::vector<char> buf(sensors::kMaxCalibrationFileBytes + report_text.size());
    const std::size_t n = sensors::format_navboard_calibration(r.calibration, sections, report_text.c_str(), buf.data(), buf.size());
    if (n == 0) return bad_input(kCmd, "internal: the calibration file did not fit its buffer");
    if (!write_text(out_path, std::string(buf.data(), n), error)) return bad_input(kCmd, "--out: " + error);
  }

  if (json) {
    Json j;
    j["ok"] = all_ok;
    j["written"] = write ? out_path : "";
    j["report"] = report;
    j["calibration"] = {{"gyro_bias_lsb", vec3f(r.calibration.gyro_bias_lsb)},
                        {"accel_neutral_lsb", vec3f(r.calibration.accel_neutral_lsb)},
                        {"accel_scale_m_s2_per_lsb", vec3f(r.calibration.accel_scale_m_s2_per_lsb)},
                        {"mag_offset_lsb", vec3f(r.calibration.mag_offset_lsb)}};
    std::puts(j.dump().c_str());
  } else {
    std::printf("%llu packets over %.1f s (%llu missing by seq), %.1f s still\n",
                static_cast<unsigned long long>(r.packets), r.duration_s, static_cast<unsigned long long>(r.seq_gaps),
                r.still_s);
    auto line = [](const char* name, const cal::PartResult& p) {
      std::printf("  %-13s %s%s%s\n", name, p.ok ? "ok" : "FAILED", p.reason.empty() ? "" : ": ", p.reason.c_str());
    };
    line("gyro bias", r.gyro);
    if (r.gyro.ok)
      std::printf("                bias [LSB] %.2f %.2f %.2f (spread %.2f)\n", r.calibration.gyro_bias_lsb[0],
                  r.calibration.gyro_bias_lsb[1], r.calibration.gyro_bias_lsb[2], r.gyro_bias_spread_lsb);
    line("accelerometer", r.accel);
    if (r.accel.ok)
      std::printf("                neutral [LSB] %.2f %.2f %.2f, scale [mm/s^2/LSB] %.4f %.4f %.4f, |f|/g rms %.3f%% "
                  "(before %.3f%%)\n",
                  r.calibration.accel_neutral_lsb[0], r.calibration.accel_neutral_lsb[1], r.calibration.accel_neutral_lsb[2],
                  1e3 * r.calibration.accel_scale_m_s2_per_lsb[0], 1e3 * r.calibration.accel_scale_m_s2_per_lsb[1],
                  1e3 * r.calibration.accel_scale_m_s2_per_lsb[2], 100.0 * r.accel_residual_rms,
                  100.0 * r.accel_residual_rms_before);
    line("magnetometer", r.mag);
    if (r.mag.ok)
      std::printf("                offset [LSB] %.1f %.1f %.1f, %d/26 directions, |B| rms %.2f%%, dip %.1f deg (spread %.1f)\n",
                  r.calibration.mag_offset_lsb[0], r.calibration.mag_offset_lsb[1], r.calibration.mag_offset_lsb[2],
                  r.mag_directions, 100.0 * r.mag_residual_rms, r.dip_mean_deg, r.dip_spread_deg);
    if (write)
      std::printf("wrote %s%s\n", out_path.c_str(), all_ok ? "" : " (only the parts that succeeded: --partial)");
    else
      std::printf("nothing written: %s\n", sections == 0 ? "no part succeeded" : "a part failed (--partial writes the others)");
  }
  return all_ok ? kExitOk : kExitFailure;
}

int simulate_imu_command(const std::string& out_path, std::uint64_t seed, const std::string& skip_face, double tremor,
                         bool flat, double tumble_s, const std::string& truth_path) {
  cal::BenchScript script;
  if (!skip_face.empty()) {
    const int f = cal::face_from_key(skip_face);
    if (f < 0)
      return bad_input(kCmd, "--skip-face: unknown face '" + skip_face +
                                 "' (nose-up, nose-down, left-up, right-up, level, upside-down)");
    std::vector<int> faces;
    for (int x : script.faces)
      if (x != f) faces.push_back(x);
    script.faces = faces;
  }
  if (!(tremor >= 0.0) || tremor > 2.0) return bad_input(kCmd, "--tremor: must be in [0, 2] rad/s");
  if (!(tumble_s >= 0.0) || tumble_s > 3600.0) return bad_input(kCmd, "--tumble-s: must be in [0, 3600] s");
  script.tremor_rad_s = tremor;
  script.tumble_yaw_only = flat;
  script.tumble_s = tumble_s;
  cal::BenchTruth truth;
  const sensors::NavboardCalibration board = cal::perturbed_board();
  const std::vector<std::uint8_t> bytes = cal::simulate_bench(script, board, cal::bench_noise(), seed, &truth);
  std::string error;
  if (!write_text(out_path, std::string(bytes.begin(), bytes.end()), error)) return bad_input(kCmd, "--out: " + error);
  if (!truth_path.empty()) {
    std::vector<char> buf(sensors::kMaxCalibrationFileBytes);
    const std::size_t n = sensors::format_navboard_calibration(
        truth.expected, sensors::kCalGyro | sensors::kCalAccel | sensors::kCalMag,
        "{\"what\": \"the simulated board's true constants (biases folded in)\"}", buf.data(), buf.size());
    if (n == 0 || !write_text(truth_path, std::string(buf.data(), n), error)) return bad_input(kCmd, "--truth: " + error);
  }
  std::printf("wrote %s: %zu packets (%.1f s at 200 Hz)%s%s\n", out_path.c_str(), truth.packets,
              static_cast<double>(truth.packets) / 200.0, truth_path.empty() ? "" : ", true constants in ",
              truth_path.c_str());
  return kExitOk;
}

}  // namespace

int calibrate_command(int argc, char** argv) {
  CLI::App app{"Bench calibrations: IMU and magnetometer from raw navboard bytes, camera intrinsics from "
               "chessboard images (docs/calibration.md)",
               kCmd};
  app.require_subcommand(1);

  // --- imu ---
  std::string navboard_path, flight_log_path, out_path, base_path;
  cal::ImuCalibrationOptions opt;
  bool partial = false, json = false, quiet = false;
  auto* imu = app.add_subcommand(
      "imu",
      "Calibrate the gyro bias, the accelerometer neutral and scale (six still faces) and the magnetometer "
      "hard/soft iron (a slow rotation through every orientation) from a recording of the navboard's raw bytes. "
      "Writes the navboard calibration file (JSON) that stairpilot-fw reads. Exit 1 when a part failed (its "
      "reason is printed); the file is then not written unless --partial.");
  auto* nav_opt = imu->add_option(
      "--navboard", navboard_path,
      "raw navboard byte stream (60-byte packets as read from /dev/ttyO1, or `calibrate simulate-imu`)");
  imu->add_option("--flight-log", flight_log_path,
                  "or a flight log holding them (NAVBOARD_BYTES records: stairpilot-fw --hal ardrone2 --no-motors "
                  "--log DIR on the bench)")
      ->excludes(nav_opt);
  imu->add_option("--out", out_path, "calibration file to write (e.g. navboard-calibration.json)")->required();
  imu->add_option("--base", base_path,
                  "calibration file to start from (axis maps, scales not measured here); default: built-in defaults");
  imu->add_option("--field-ut", opt.field_ut, "local |B| [uT] the magnetometer is scaled to (only the direction is used)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 100.0));
  imu->add_option("--gravity", opt.gravity_m_s2, "local g [m/s^2]")->capture_default_str()->check(CLI::Range(9.7, 9.9));
  imu->add_option("--min-still-s", opt.min_still_s, "shortest still period used [s]")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 60.0));
  imu->add_flag("--partial", partial, "write the parts that succeeded even when another failed");
  imu->add_flag("--json", json, "one JSON object on stdout (the report and the result)");
  imu->add_flag("--quiet", quiet, "no guidance lines on stderr");

  // --- simulate-imu ---
  std::string sim_out, skip_face, truth_path;
  std::uint64_t seed = 1;
  double tremor = 0.0, tumble_s = 60.0;
  bool flat = false;
  auto* sim = app.add_subcommand(
      "simulate-imu",
      "Write the navboard bytes of a simulated bench session (six faces, then a slow tumble) of a board whose "
      "constants are off from the defaults, to try `calibrate imu` without a drone.");
  sim->add_option("--out", sim_out, "raw navboard file to write")->required();
  sim->add_option("--seed", seed, "noise seed")->capture_default_str();
  sim->add_option("--skip-face", skip_face, "leave out one face (nose-up, nose-down, left-up, right-up, level, upside-down)");
  sim->add_option("--tremor", tremor, "hand tremor during the still periods [rad/s] (0: on a bench)")->capture_default_str();
  sim->add_flag("--flat", flat, "the final rotation only turns the drone flat (poor magnetometer coverage)");
  sim->add_option("--tumble-s", tumble_s, "length of the final slow rotation [s]")->capture_default_str();
  sim->add_option("--truth", truth_path, "also write the board's true constants as a calibration file");

  // --- camera ---
  CameraCalibrationArgs cam;
  auto* camera = app.add_subcommand(
      "camera",
      "Calibrate a camera's intrinsics (pinhole + plumb-bob distortion) from chessboard images with OpenCV; "
      "prints the RMS reprojection error and the views it rejected and why; writes intrinsics.json "
      "(docs/sequence-format.md), the format the host tools and the sequences use.");
  add_camera_options(*camera, cam);

  // --- simulate-camera ---
  SimulateCameraArgs simcam;
  auto* simcamera = app.add_subcommand(
      "simulate-camera",
      "Render chessboard views through a known camera model (default: the simulator's front camera) to try "
      "`calibrate camera` without a drone; writes PNGs and the true intrinsics.json.");
  add_simulate_camera_options(*simcamera, simcam);

  const int rc = parse(app, argc, argv);
  if (rc >= 0) return rc;
  if (imu->parsed()) return imu_command(navboard_path, flight_log_path, out_path, base_path, opt, partial, json, quiet);
  if (sim->parsed()) return simulate_imu_command(sim_out, seed, skip_face, tremor, flat, tumble_s, truth_path);
  if (camera->parsed()) return run_camera_command(cam);
  if (simcamera->parsed()) return run_simulate_camera_command(simcam);
  return bad_input(kCmd, "no subcommand");
}

}  // namespace sp::cli
