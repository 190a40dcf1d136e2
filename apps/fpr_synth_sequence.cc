// fpr-synth-sequence: writes a synthetic marker sequence dataset (docs/formats.md) from the synthetic camera: smooth
// random relative motion, sensor noise, motion blur, ground truth. For trying fpr-detect --sequence, and for tests and
// studies without hardware.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <string>

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/csv.h"
#include "fpr/synth/flight_sequence.h"
#include "fpr/synth/marker_sequence.h"

int main(int argc, char** argv) {
  CLI::App app{"Render a synthetic marker sequence (images, ground truth, camera, extrinsics) into a new folder.",
               "fpr-synth-sequence"};
  fpr::synth::MarkerSequenceOptions o;
  std::string out, camera_file, flight, robot_file;
  double duration = 30.0;
  int leg = 0;
  double false_fraction = -1, missing_fraction = -1;
  app.add_option("--out", out, "new folder for the sequence (must not already hold one)")->required();
  app.add_option("--camera", camera_file, "camera_info .yaml or ViSP .xml (e.g. data/cameras/rpi-v2-640x480.yaml)")
      ->required();
  app.add_option("--marker", o.marker.family, "marker family (with --flight: the robot file's unless given)")
      ->capture_default_str();
  app.add_option("--dictionary", o.marker.dictionary_file, "ArUco dictionary file (readDictionary YAML)");
  app.add_option("--id", o.marker.id, "marker id")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  // A printed marker: 1 mm to 10 m (1e-9 m rendered nothing and exited 0).
  app.add_option("--size", o.marker.size, "side of the black square, metres (0.001 to 10)")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Closed(0.001, 10.0)));
  app.add_option("--frames", o.frames, "number of frames")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Closed(1, 1000000)));
  app.add_option("--rate", o.rate_hz, "frame rate, Hz (0.01 to 10000)")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Closed(0.01, 10000)));
  app.add_option("--exposure", o.exposure_s, "exposure time (motion blur), s")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  app.add_option("--seed", o.seed, "random seed (same seed, same sequence)")->capture_default_str();
  app.add_option("--min-distance", o.min_distance_m, "nearest marker distance, m")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--max-distance", o.max_distance_m, "farthest marker distance, m")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--max-tilt", o.max_tilt_deg, "largest tilt of the marker away from the camera, degrees")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Closed(0.0, 85.0)));
  app.add_option("--speed", o.speed, "scales every motion frequency")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--noise", o.render.noise_sigma, "sensor noise sigma, grey levels")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  app.add_option("--flight", flight,
                 "a flight of one quadrotor instead (with imu.csv and robot.yaml): paper-like, fast, low-light, "
                 "dropouts");
  app.add_option("--robot", robot_file, "robot file for --flight (e.g. data/robots/ls2n-fpr.yaml)");
  app.add_option("--leg", leg, "the quadrotor's leg for --flight")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  app.add_option("--duration", duration, "flight duration for --flight, s")
      ->capture_default_str()
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--false-fraction", false_fraction, "for --flight: fraction of frames with the marker at a wrong pose")
      ->check(fpr::apps::Number(fpr::Range::Closed(0.0, 1.0)));
  app.add_option("--missing-fraction", missing_fraction, "for --flight: fraction of frames with the marker hidden")
      ->check(fpr::apps::Number(fpr::Range::Closed(0.0, 1.0)));
  bool allow_long = false;
  app.add_flag("--allow-long", allow_long, "a --flight longer than an hour (its images run to gigabytes)");
  FPR_PARSE(app, argc, argv);
  // An option the chosen kind of sequence would ignore is refused, not
  // dropped: the user meant something by it.
  const auto refuse_given = [&](std::initializer_list<const char*> options, const std::string& why) {
    for (const char* opt : options) {
      if (app.count(opt) > 0) throw fpr::ConfigError(std::string(opt) + " " + why);
    }
  };
  if (!flight.empty()) {
    try {
      refuse_given(
          {"--frames", "--rate", "--exposure", "--min-distance", "--max-distance", "--max-tilt", "--speed", "--noise"},
          "does nothing with --flight (the preset sets the motion, the camera and the noise)");
      if (robot_file.empty()) throw fpr::ConfigError("--flight needs --robot FILE");
      constexpr double kHour = 3600;
      if (duration > kHour && !allow_long) {
        throw fpr::ConfigError("--duration " + fpr::io::CsvWriter::Num(duration) +
                               " s: over an hour of images (about " +
                               fpr::io::CsvWriter::Num(std::round(duration * 20 * 1.8e-4 * 10) / 10) +
                               " GB at 20 Hz); --allow-long writes it anyway");
      }
      fpr::synth::FlightSequenceOptions f = fpr::synth::FlightSequenceOptions::Preset(flight);
      // The robot file's marker, unless the command line names one.
      if (app.count("--marker") || app.count("--dictionary") || app.count("--id") || app.count("--size")) {
        f.marker = o.marker;
      }
      f.leg = leg;
      f.duration_s = duration;
      f.seed = o.seed;
      if (false_fraction >= 0) f.false_fraction = false_fraction;
      if (missing_fraction >= 0) f.missing_fraction = missing_fraction;
      const fpr::synth::FlightSequenceSummary s =
          fpr::synth::WriteFlightSequence(fpr::io::LoadCamera(camera_file), robot_file, f, out);
      std::printf(
          "fpr-synth-sequence: %s flight of %.1f s in %s: %d frames (marker in view %d, hidden %d, false %d), "
          "%d IMU samples\n",
          flight.c_str(), duration, out.c_str(), s.frames, s.in_view, s.hidden, s.false_pose, s.imu_samples);
    } catch (const std::exception& e) {
      return fpr::apps::Fail("fpr-synth-sequence", e);
    }
    return 0;
  }
  try {
    refuse_given({"--duration", "--robot", "--leg", "--false-fraction", "--missing-fraction", "--allow-long"},
                 "is for --flight sequences only");
    if (o.min_distance_m > o.max_distance_m) {
      throw fpr::ConfigError("--min-distance " + std::to_string(o.min_distance_m) + " is above --max-distance " +
                             std::to_string(o.max_distance_m));
    }
    const fpr::vision::CameraModel camera = fpr::io::LoadCamera(camera_file);
    const int in_view = fpr::synth::WriteMarkerSequence(camera, o, out);
    std::printf("fpr-synth-sequence: %d frames of %s id %d in %s (marker wholly in view in %d)\n", o.frames,
                o.marker.family.c_str(), o.marker.id, out.c_str(), in_view);
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-synth-sequence", e);
  }
  return 0;
}
