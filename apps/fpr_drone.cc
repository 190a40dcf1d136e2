// fpr-drone: the program that flies on each quadrotor's companion computer.
// One onboard::DroneNode (the estimator and the agent that fpr-sim runs)
// against the three boundaries of the real drone, on the monotonic clock:
//   the camera   V4L2, GStreamer (the Pi camera), sensor_msgs/Image on DDS,
//                or a recorded sequence replayed in real time (20 Hz);
//   the autopilot PX4 over MAVLink 2 (comms::Px4Client on a comms::Link):
//                attitude and gyro in (250 Hz), setpoints out (50 Hz);
//   the network  the peers' zeta and the operator over DDS (comms::DdsTransport).
// The flight is onboard::FlightSupervisor's state machine: it arms only on
// the operator's command with every drone ready, and never in --dry-run.
// Ctrl-C lands first when flying, then disarms and exits. Every flight
// writes a log (docs/flight.md): a sequence dataset (fpr-replay reads it),
// the setpoints sent, the transitions with their reasons, and the inputs in
// the order they were used.
#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "drone_setup.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/comms/dds.h"
#include "fpr/comms/dds_security.h"
#include "fpr/comms/link.h"
#include "fpr/comms/px4_client.h"
#include "fpr/control/drone_agent.h"
#include "fpr/control/network_faults.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/clock.h"
#include "fpr/io/csv.h"
#include "fpr/io/drone_config.h"
#include "fpr/io/extrinsics.h"
#include "fpr/io/image_source.h"
#include "fpr/io/output.h"
#include "fpr/io/sequence.h"
#include "fpr/model/robot_description.h"
#include "fpr/onboard/drone_node.h"
#include "fpr/onboard/flight_supervisor.h"
#include "lockstep_clock.h"
#include "security_files.h"
#include "signals.h"

namespace {

using namespace fpr;
namespace fs = std::filesystem;

using io::MonotonicNs;
using io::UnixMinusMonotonicNs;

// A camera frame, stamped at mid-exposure on the monotonic clock.
struct Frame {
  TimeNs t_exposure_ns = 0;
  TimeNs t_arrival_ns = 0;
  cv::Mat gray;
  long index = 0;
};

class Camera {
 public:
  virtual ~Camera() = default;
  // The newest frame since the last call (older ones are counted as skipped).
  virtual bool Take(Frame& frame) = 0;
  virtual std::string Describe() const = 0;
  // Frames refused: not the camera file's size (the wrong camera file), an
  // encoding other than mono8/rgb8/bgr8, or unreadable. Never used.
  virtual long bad_frames() const = 0;
  // Readable when a frame waits (for poll(2)); -1: poll the camera instead.
  virtual int wake_fd() const { return -1; }
  virtual double cpu_s() const { return 0; }  // of its own thread, if it has one
  long skipped() const { return skipped_; }

 protected:
  std::atomic<long> skipped_{0};
};

// A blocking source read on its own thread: its newest frame waits in a
// mailbox for the control loop, which never waits for the camera.
class ThreadedCamera final : public Camera {
 public:
  // `stamp` turns the source's stamp into mid-exposure on the monotonic
  // clock; `pace` (optional) sleeps until the frame is due (a replay).
  ThreadedCamera(std::unique_ptr<io::ImageSource> source, std::function<TimeNs(TimeNs)> stamp,
                 std::function<void(TimeNs)> pace, cv::Size size)
      : source_(std::move(source)), stamp_(std::move(stamp)), pace_(std::move(pace)), size_(size) {
    what_ = source_->Describe();
    if (::pipe2(wake_, O_NONBLOCK | O_CLOEXEC) != 0) throw ConfigError("pipe2 for the camera thread failed");
    thread_ = std::thread([this] { Loop(); });
  }
  ~ThreadedCamera() override {
    stop_ = true;
    thread_.join();
    ::close(wake_[0]);
    ::close(wake_[1]);
  }
  int wake_fd() const override { return wake_[0]; }
  bool Take(Frame& frame) override {
    char drain[64];
    while (::read(wake_[0], drain, sizeof drain) > 0) {
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (!latest_) return false;
    frame = std::move(*latest_);
    latest_.reset();
    return true;
  }
  std::string Describe() const override { return what_; }
  long bad_frames() const override { return bad_; }
  // CPU seconds of the camera thread so far (reading, decoding, converting).
  double cpu_s() const override { return cpu_s_.load(); }

 private:
  void Loop() {
    io::StampedImage image;
    long index = 0;
    while (!stop_) {
      rusage u{};
      ::getrusage(RUSAGE_THREAD, &u);
      cpu_s_ = static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
               1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
      if (!source_->Next(image)) {
        return;
      }
      if (!image.error.empty() || image.gray.size() != size_) {
        ++bad_;  // a frame of the wrong size is the wrong camera file: never used
        continue;
      }
      const TimeNs t = stamp_(image.t_ns);
      if (pace_) pace_(t);
      if (stop_) return;
      Frame f{t, MonotonicNs(), image.gray.clone(), index++};
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (latest_) ++skipped_;
        latest_ = std::move(f);
      }
      const char one = 1;
      [[maybe_unused]] const ssize_t w = ::write(wake_[1], &one, 1);  // the control loop wakes
    }
  }
  std::unique_ptr<io::ImageSource> source_;
  std::function<TimeNs(TimeNs)> stamp_;
  std::function<void(TimeNs)> pace_;
  cv::Size size_;
  std::string what_;
  std::thread thread_;
  std::mutex mutex_;
  std::optional<Frame> latest_;
  std::atomic<bool> stop_{false};
  std::atomic<long> bad_{0};
  int wake_[2] = {-1, -1};
  std::atomic<double> cpu_s_{0};
};

// sensor_msgs/Image on DDS, polled (the reader never blocks). Reliable in
// lockstep (fpr-sitl waits for the frame to arrive before its next tick).
class DdsCamera final : public Camera {
 public:
  DdsCamera(comms::DdsParticipant& p, const std::string& prefix, TimeNs unix_minus_monotonic_ns, cv::Size size,
            bool reliable)
      : sub_(p, prefix, unix_minus_monotonic_ns, reliable), size_(size) {}
  bool Take(Frame& frame) override {
    if (!sub_.TakeNewest(buffer_)) return false;
    const cv::Size got(static_cast<int>(buffer_.width), static_cast<int>(buffer_.height));
    if (got != size_) {
      ++bad_;
      return false;
    }
    const int type = buffer_.encoding == "mono8" ? CV_8UC1 : CV_8UC3;
    const cv::Mat wrapped(got, type, buffer_.data.data(), buffer_.step);
    if (buffer_.encoding == "mono8") {
      wrapped.copyTo(frame.gray);
    } else if (buffer_.encoding == "rgb8" || buffer_.encoding == "bgr8") {
      cv::cvtColor(wrapped, frame.gray, buffer_.encoding == "rgb8" ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
    } else {
      ++bad_;
      return false;
    }
    frame.t_exposure_ns = buffer_.t_ns;
    frame.t_arrival_ns = MonotonicNs();
    frame.index = index_++;
    skipped_ = sub_.skipped();
    return true;
  }
  std::string Describe() const override { return "DDS " + sub_.topic(); }
  long bad_frames() const override { return bad_ + sub_.malformed(); }

 private:
  comms::DdsImageSubscriber sub_;
  comms::ImageFrame buffer_;
  cv::Size size_;
  long index_ = 0;
  long bad_ = 0;
};

// `replay_start` (for a sequence): the instant the replay starts, 0 until
// the main loop sets it (when the autopilot is first heard, so that a
// stand-in autopilot replaying the same recording's IMU runs in step).
std::unique_ptr<Camera> OpenCamera(const io::DroneConfig& c, const vision::CameraModel& model,
                                   comms::DdsParticipant& participant, TimeNs unix_minus_monotonic_ns,
                                   std::shared_ptr<std::atomic<TimeNs>> replay_start, bool lockstep) {
  const cv::Size size(model.width, model.height);
  const TimeNs latency = NsFromSeconds(c.camera_latency_s);
  using Kind = io::DroneConfig::CameraKind;
  switch (c.camera_kind) {
    case Kind::kDds:
      return std::make_unique<DdsCamera>(participant, c.camera_location, unix_minus_monotonic_ns, size, lockstep);
    case Kind::kV4l2:
      // The driver's buffer stamps are CLOCK_MONOTONIC, the program's clock.
      return std::make_unique<ThreadedCamera>(
          io::OpenV4l2Source(c.camera_location, model.width, model.height, c.camera_rate_hz),
          [latency](TimeNs t) { return t - latency; }, nullptr, size);
    case Kind::kGstreamer:
      return std::make_unique<ThreadedCamera>(
          io::OpenGStreamerSource(c.camera_location), [latency](TimeNs t) { return t - latency; }, nullptr, size);
    case Kind::kSequence: {
      // A recording replayed in real time from the program's start: each
      // frame delivered its recorded latency after its (re-based) exposure.
      auto dataset = std::make_shared<io::SequenceDataset>(io::SequenceDataset::Open(c.camera_location));
      if (dataset->camera().width != model.width || dataset->camera().height != model.height) {
        throw ConfigError(c.source + ": camera.source '" + c.camera_location + "' has " +
                          std::to_string(dataset->camera().width) + "x" + std::to_string(dataset->camera().height) +
                          " frames, camera.calibration is " + std::to_string(model.width) + "x" +
                          std::to_string(model.height));
      }
      if (dataset->frames().empty()) throw ConfigError(c.camera_location + ": the sequence has no frames");
      const TimeNs first = dataset->frames().front().t_ns;
      const TimeNs delivery = NsFromSeconds(std::max(dataset->meta().camera_latency_s, c.camera_latency_s));
      return std::make_unique<ThreadedCamera>(
          io::OpenSequenceSource(*dataset),
          [replay_start, first](TimeNs t) {
            // (-1: the program stops before the autopilot was heard.)
            while (replay_start->load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
            return replay_start->load() + (t - first);
          },
          [delivery](TimeNs t_exposure) {
            const TimeNs due = t_exposure + delivery;
            const TimeNs now = MonotonicNs();
            if (due > now) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now));
          },
          size);
    }
  }
  throw InvariantError("unknown camera kind");
}

// The DDS transport seen through: when the operator last spoke, and the
// zeta received (for the flight log).
class WatchedTransport final : public control::Transport {
 public:
  explicit WatchedTransport(control::Transport& inner) : inner_(inner) {}
  void Publish(TimeNs t, const control::InformationVector& zeta) override {
    // Before its first relative pose the agent's leg angle is that of no
    // pose (-180 deg): the peers would drop it as implausible
    // (comms::DdsValidation), so it is not sent; the peers see this drone
    // silent until it sees the marker.
    if (!validation.LegAnglePlausible(zeta.theta)) {
      ++withheld;
      return;
    }
    if (!not_in_control) {
      inner_.Publish(t, zeta);
      return;
    }
    // Its agent's commands are not flown (restarted, or disarmed, beside a
    // robot in the air): its zeta says so, and the peers' agents take it
    // as a peer's failsafe (eq. 28's flag) rather than a drone holding its
    // part. Found in SITL: a restarted drone's fresh zeta hid its
    // autopilot's own failsafe descent from the others.
    control::InformationVector z = zeta;
    z.failsafe = true;
    ++flagged;
    inner_.Publish(t, z);
  }
  void PublishOperator(TimeNs t, const control::OperatorCommand& c) override { inner_.PublishOperator(t, c); }
  void DeliverUntil(TimeNs t, const std::function<void(int, const control::InformationVector&)>& zeta,
                    const std::function<void(int, const control::OperatorCommand&)>& command) override {
    inner_.DeliverUntil(
        t,
        [&](int to, const control::InformationVector& z) {
          if (on_zeta) on_zeta(z);
          zeta(to, z);
        },
        [&](int to, const control::OperatorCommand& c) {
          last_operator_ns = t;  // the step's time (the program's clock, or /clock in lockstep)
          has_operator = true;
          if (on_reference) on_reference(c);
          command(to, c);
        });
  }
  std::function<void(const control::InformationVector&)> on_zeta;
  std::function<void(const control::OperatorCommand&)> on_reference;
  bool has_operator = false;
  TimeNs last_operator_ns = 0;
  bool not_in_control = false;
  long flagged = 0;
  long withheld = 0;
  comms::DdsValidation validation;  // what the peers accept

 private:
  control::Transport& inner_;
};

// The flight log: the sequence layout (images every k-th frame), and
// setpoints.csv, transitions.csv, events.csv (every input to the node in
// the order used: gyro, frame, zeta, reference, step, land; docs/flight.md),
// references.csv (the operator's references the events point to),
// summary.json last. With every frame's image logged, the flight can be
// run again through an in-process DroneNode, step for step.
class FlightLog {
 public:
  FlightLog(const std::string& dir, const io::DroneConfig& c, const vision::CameraModel& camera,
            const io::Extrinsics& extrinsics, const model::RobotDescription& robot, const vision::MarkerSpec& marker)
      : dir_(dir),
        sequence_(dir, Meta(c, marker), camera, extrinsics),
        setpoints_(dir + "/setpoints.csv", {"t_ns", "state", "agent", "qw", "qx", "qy", "qz", "thrust", "fx_e", "fy_e",
                                            "fz_e", "mx_e", "my_e", "mz_e"}),
        transitions_(dir + "/transitions.csv", {"t_ns", "from", "to", "reason"}),
        events_(dir + "/events.csv", {"kind", "t_ns", "a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k"}),
        references_(dir + "/references.csv", ReferenceHeader(robot.num_legs())),
        every_(c.log_images_every) {
    sequence_.CopyRobotFile(robot.source);
    // Space held back for the end: a full disk (the images fill it) frees
    // this so that the CSVs and summary.json still fit.
    reserve_ = dir + "/.fpr-drone-reserve";
    const std::string zeros(kReserveBytes, '\0');
    try {
      io::WriteFileAtomically(reserve_, zeros);
    } catch (const ConfigError&) {
      reserve_.clear();  // no room even for that: the log degrades from the start
    }
  }
  // A full disk or a write error never ends the flight (issue 29): the log
  // degrades, images first, and says so. Each writer that failed is left
  // alone from then on; failures() counts them, state() says what is lost.
  long failures() const { return failures_; }
  const std::string& state() const { return state_; }
  void Gyro(TimeNs t, const Eigen::Vector3d& w) { Event("gyro", t, {w.x(), w.y(), w.z()}); }
  void Imu(const io::ImuSample& s) {
    if (s.t_ns > last_imu_) Guard(sequence_ok_, "imu.csv", [&] { sequence_.AddImu(s); });
    last_imu_ = std::max(last_imu_, s.t_ns);
  }
  // The frame's index, delivery delay, marker found, image logged, and the
  // filter's outcome (estimation::MeasurementOutcome; -1: no measurement).
  void FrameUsed(const Frame& f, const onboard::FrameResult& r) {
    bool logged = false;
    if (every_ > 0 && f.index % every_ == 0 && f.t_exposure_ns > last_frame_) {
      try {
        sequence_.AddFrame(f.t_exposure_ns, f.gray);
        last_frame_ = f.t_exposure_ns;
        logged = true;
      } catch (const ConfigError& e) {
        every_ = 0;  // images first: they are what fills a disk
        Degrade("images stopped", e.what());
      }
    }
    Event("frame", f.t_exposure_ns,
          {static_cast<double>(f.index), static_cast<double>(f.t_arrival_ns - f.t_exposure_ns) * 1e-9,
           r.marker ? 1.0 : 0.0, logged ? 1.0 : 0.0, r.measured ? static_cast<double>(r.outcome) : -1.0});
  }
  void Zeta(const control::InformationVector& z) {
    Event("zeta", z.t_ns,
          {static_cast<double>(z.drone), z.theta, z.v_WB_H.x(), z.v_WB_H.y(), z.v_WB_H.z(), z.q_HB.x(), z.q_HB.y(),
           z.q_HB.z(), z.q_HB.w(), z.thrust_n, z.failsafe ? 1.0 : 0.0});
  }
  void Reference(const control::OperatorCommand& c) {
    std::vector<std::string> row = {std::to_string(c.t_ns)};
    for (const Eigen::VectorXd* v : {&c.reference.q_d, &c.reference.nu_d, &c.reference.nudot_d, &c.reference.tau_e_d}) {
      for (Eigen::Index k = 0; k < v->size(); ++k) row.push_back(io::CsvWriter::Num((*v)(k)));
    }
    Guard(references_ok_, "references.csv", [&] { references_.Row(row); });
    Event("reference", c.t_ns, {static_cast<double>(references_rows_++)});
  }
  void Land(TimeNs t) { Event("land", t, {}); }
  void Step(TimeNs t, const onboard::AutopilotState& a) {
    Event("step", t, {a.rpy_O.x(), a.rpy_O.y(), a.rpy_O.z(), a.v_WB_B.x(), a.v_WB_B.y(), a.v_WB_B.z()});
  }
  void Setpoint(TimeNs t, onboard::FlightState s, bool agent, const Eigen::Quaterniond& q, double thrust,
                const Eigen::VectorXd& wrench) {
    row_ = {std::to_string(t),         onboard::ToString(s),      agent ? "1" : "0",
            io::CsvWriter::Num(q.w()), io::CsvWriter::Num(q.x()), io::CsvWriter::Num(q.y()),
            io::CsvWriter::Num(q.z()), io::CsvWriter::Num(thrust)};
    for (Eigen::Index k = 0; k < 6; ++k) row_.push_back(io::CsvWriter::Num(k < wrench.size() ? wrench(k) : 0.0));
    Guard(setpoints_ok_, "setpoints.csv", [&] { setpoints_.Row(row_); });
  }
  void Transition(TimeNs t, onboard::FlightState from, onboard::FlightState to, std::string reason) {
    for (char& ch : reason) {
      if (ch == ',' || ch == '\n') ch = ';';
    }
    Guard(transitions_ok_, "transitions.csv", [&] {
      transitions_.Row({std::to_string(t), onboard::ToString(from), onboard::ToString(to), reason});
    });
  }
  // Completes what can be completed; summary.json last, after the reserve
  // is given back. Returns whether the summary was written.
  bool Finish(nlohmann::json summary) {
    FreeReserve();
    Guard(sequence_ok_, "meta.yaml", [&] { sequence_.Finish(); });
    Guard(setpoints_ok_, "setpoints.csv", [&] { setpoints_.Close(); });
    Guard(transitions_ok_, "transitions.csv", [&] { transitions_.Close(); });
    Guard(events_ok_, "events.csv", [&] { events_.Close(); });
    Guard(references_ok_, "references.csv", [&] { references_.Close(); });
    summary["log"] = {{"failures", failures_}, {"state", state_.empty() ? "complete" : state_}};
    try {
      io::WriteFileAtomically(dir_ + "/summary.json", summary.dump(2) + "\n");
      return true;
    } catch (const ConfigError& e) {
      Degrade("summary.json not written", e.what());
      return false;
    }
  }

 private:
  static constexpr std::size_t kReserveBytes = 4u << 20;
  void FreeReserve() {
    if (!reserve_.empty()) ::unlink(reserve_.c_str());
    reserve_.clear();
  }
  void Degrade(const std::string& what, const std::string& why) {
    ++failures_;
    FreeReserve();
    if (state_.find(what) == std::string::npos) state_ += (state_.empty() ? "" : "; ") + what;
    std::fprintf(stderr, "fpr-drone: the log degrades (%s): %s\n", what.c_str(), why.c_str());
  }
  template <typename F>
  void Guard(bool& ok, const char* file, F&& write) {
    if (!ok) return;
    try {
      write();
    } catch (const ConfigError& e) {
      ok = false;
      Degrade(std::string(file) + " stopped", e.what());
    }
  }
  static std::vector<std::string> ReferenceHeader(int n) {
    std::vector<std::string> h = {"t_ns"};
    const auto add = [&](const char* name, int size) {
      for (int k = 0; k < size; ++k) h.push_back(std::string(name) + std::to_string(k));
    };
    add("q_d", 7 + n), add("nu_d", 6 + n), add("nudot_d", 6 + n), add("tau_e_d", 6 + n);
    return h;
  }
  static io::SequenceMeta Meta(const io::DroneConfig& c, const vision::MarkerSpec& marker) {
    io::SequenceMeta m;
    m.marker = marker;
    m.camera_rate_hz = c.log_images_every > 0 ? c.camera_rate_hz / c.log_images_every : c.camera_rate_hz;
    m.imu_rate_hz = c.attitude_rate_hz;
    m.camera_latency_s = c.camera_latency_s;
    m.leg = c.drone;
    m.description = "fpr-drone flight log of drone " + std::to_string(c.drone) + " (" + c.source + ")";
    return m;
  }
  void Event(const char* kind, TimeNs t, std::initializer_list<double> values) {
    std::vector<std::string> row = {kind, std::to_string(t)};
    for (double v : values) row.push_back(io::CsvWriter::Num(v));
    row.resize(13);
    Guard(events_ok_, "events.csv", [&] { events_.Row(row); });
  }
  std::string dir_;
  io::SequenceWriter sequence_;
  io::CsvWriter setpoints_, transitions_, events_, references_;
  std::vector<std::string> row_;  // reused: one setpoint row at 50 Hz
  long references_rows_ = 0;
  int every_;
  TimeNs last_imu_ = 0, last_frame_ = 0;
  std::string reserve_, state_;
  long failures_ = 0;
  bool sequence_ok_ = true, setpoints_ok_ = true, transitions_ok_ = true, events_ok_ = true, references_ok_ = true;
};

std::string DefaultLogDir(int drone) {
  const std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return "fpr-flight-drone" + std::to_string(drone) + "-" + stamp;
}

struct PeerStatus {
  onboard::FlightState state = onboard::FlightState::kConnecting;
  TimeNs received_ns = 0;
  bool heard = false;
};

// This drone's status for the operator's table and its peers' start.
comms::DroneStatusMessage StatusOf(TimeNs now, int drone, int n, const onboard::FlightSupervisor& supervisor,
                                   const control::DroneAgent& a, const onboard::SupervisorInputs& in) {
  comms::DroneStatusMessage st;
  st.t_ns = now;
  st.drone = drone;
  st.state = static_cast<std::uint8_t>(supervisor.state());
  st.state_name = onboard::ToString(supervisor.state());
  const control::AgentMode& mode = a.mode();
  // On the ground before the start the agent is not flying: its modes
  // (a "failsafe" without vision yet) would mislead the operator.
  const onboard::FlightState fs = supervisor.state();
  const bool grounded = fs == onboard::FlightState::kConnecting || fs == onboard::FlightState::kConnected ||
                        fs == onboard::FlightState::kReady;
  st.agent_mode = grounded               ? "idle"
                  : mode.landed          ? "landed"
                  : mode.landing         ? "landing"
                  : mode.failsafe        ? "failsafe"
                  : mode.holding         ? "holding"
                  : mode.stale_peers > 0 ? "stale-peers"
                  : mode.operator_stale  ? "operator-stale"
                                         : "nominal";
  st.marker_seen = in.marker_tracking;
  st.filter_converged = in.filter_converged;
  for (int j = 0; j < n; ++j) st.peers_fresh |= a.peer_fresh(j) ? (1u << j) : 0u;
  st.autopilot_connected = in.autopilot_connected;
  st.armed = in.armed;
  st.offboard = in.offboard;
  st.ready = onboard::CountsAsReady(supervisor.state());
  st.last_reason = supervisor.reason();
  // A refused action stays in the status for 5 s (the reason moves on at
  // the next step): where the operator looks.
  if (supervisor.last_refusal_ns() >= 0 && now - supervisor.last_refusal_ns() < 5 * kNsPerSecond &&
      supervisor.last_refusal() != st.last_reason) {
    st.last_reason = supervisor.last_refusal() + " | now: " + st.last_reason;
  }
  return st;
}

struct Options {
  std::string config;
  std::string log_dir;
  bool dry_run = false;
  bool force = false;
  double duration_s = 0;  // 0: until Ctrl-C
  bool quiet = false;
  std::string faults;                  // a fpr-faults/1 file: its network faults on what this drone receives
  std::int64_t faults_t0_unix_ns = 0;  // the faults' time zero (0: the program's start)
  bool lockstep = false;               // the time is /clock's; each tick answered (fpr-sitl --lockstep)
};

// The network part of a faults file, for the real sockets (the camera's
// faults are the simulator's: a real camera has its own).
control::NetworkFaults LoadNetworkFaults(const std::string& path, int drones) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys({"format", "network"});
  if (root.GetString("format") != "fpr-faults/1") {
    root.Child("format").Fail("expected 'fpr-faults/1', got '" + root.GetString("format") + "'");
  }
  if (!root.Has("network")) root.Fail("no 'network' faults: fpr-drone applies only those");
  return control::ParseNetworkFaults(root.Child("network"), drones, 1e9);
}

double CpuSeconds(const rusage& u) {
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct LoopCounts {
  long frames = 0, steps = 0, overruns = 0, setpoints = 0;
};

// summary.json: how the flight ended, what it cost, what each link counted.
nlohmann::json SummaryOf(const io::DroneConfig& c, const Options& o, const onboard::FlightSupervisor& supervisor,
                         const LoopCounts& loop, const comms::Px4Client& px4, const comms::Link& link,
                         const comms::DdsTransport& dds, const Camera& cam, double wall_s, double cpu_s) {
  nlohmann::json summary = {
      {"drone", c.drone},
      {"config", c.source},
      {"dry_run", o.dry_run},
      {"final_state", onboard::ToString(supervisor.state())},
      {"final_reason", supervisor.reason()},
      {"wall_s", wall_s},
      {"cpu_s", cpu_s},
      {"cpu_fraction_of_one_core", wall_s > 0 ? cpu_s / wall_s : 0},
      // The camera source's own thread (a sequence's PNG decoding, a
      // driver's frame copies), inside cpu_s.
      {"camera_thread_cpu_s", cam.cpu_s()},
      {"cpu_fraction_without_camera_thread", wall_s > 0 ? (cpu_s - cam.cpu_s()) / wall_s : 0},
      {"frames", loop.frames},
      {"frames_skipped", cam.skipped()},
      {"frames_refused", cam.bad_frames()},
      {"steps", loop.steps},
      {"step_overruns", loop.overruns},
      {"setpoints", loop.setpoints},
      {"autopilot",
       {{"frames_in", px4.counters().frames_in},
        {"frames_out", px4.counters().frames_out},
        {"wrong_system", px4.counters().wrong_system},
        {"attitude_in", px4.counters().attitude_in},
        {"odometry_in", px4.counters().odometry_in},
        {"no_velocity", px4.counters().no_velocity},
        {"link_losses", px4.counters().link_losses},
        {"bad_crc", px4.parser_counters().bad_crc},
        {"garbage_bytes", px4.parser_counters().garbage_bytes},
        {"writes_dropped", link.counters().writes_dropped}}},
      {"dds",
       {{"zeta_out", dds.counters().zeta_out},
        {"zeta_in", dds.counters().zeta_in},
        {"reference_in", dds.counters().reference_in},
        {"actions_in", dds.counters().actions_in},
        {"dropped", dds.counters().dropped},
        // Not XCDR1, refused before Cyclone 0.10 deserializes it (comms/src/dds_xcdr_guard.cc).
        {"refused_encoding", comms::DdsSamplesRefusedForEncoding()},
        {"dropped_by_reason",
         {{"nonfinite", dds.counters().dropped_nonfinite},
          {"sender", dds.counters().dropped_sender},
          {"size", dds.counters().dropped_size},
          {"leg_angle", dds.counters().dropped_leg},
          {"speed", dds.counters().dropped_speed},
          {"stamp", dds.counters().dropped_stamp}}}}},
  };
  if (const comms::SigningCounters* s = px4.signing_counters()) {
    summary["autopilot"]["signature_rejected"] = s->bad_signature + s->unsigned_frames + s->replayed + s->stale;
  }
  return summary;
}

int Run(const Options& o) {
  const io::DroneConfig c = io::LoadDroneConfig(o.config);
  const model::RobotDescription robot = model::LoadRobotDescription(c.robot);
  const int n = robot.num_legs();
  if (c.drone >= n) {
    throw ConfigError(c.source + ": drone " + std::to_string(c.drone) + " is not a leg of '" + c.robot + "' (it has " +
                      std::to_string(n) + ")");
  }
  const model::RobotModel model(robot);
  const vision::CameraModel camera = io::LoadCamera(c.camera_calibration);
  const io::Extrinsics extrinsics = io::LoadExtrinsics(c.extrinsics);
  const estimation::RelativePoseFilterConfig fc = apps::DroneFilterConfig(c, robot);
  const control::DroneAgentConfig agent = apps::DroneAgentConfigOf(c, robot);
  const vision::MarkerSpec marker = apps::MarkerOf(robot);

  const std::string log_dir = o.log_dir.empty() ? DefaultLogDir(c.drone) : o.log_dir;
  // --force replaces a flight log, and only one: checked before anything
  // is deleted (a sequence dataset given as --log lost its meta.yaml, and
  // was then refused).
  if (o.force && IsDirectory(log_dir)) {
    const fs::path d(log_dir);
    const bool ours = PathExists(d / "setpoints.csv") || PathExists(d / "transitions.csv") ||
                      PathExists(d / "events.csv") || PathExists(d / "summary.json");
    const bool dataset = PathExists(d / "meta.yaml") || PathExists(d / "images.csv");
    if (dataset && !ours) {
      throw ConfigError("--log " + log_dir +
                        ": holds a sequence dataset, not a flight log (no setpoints.csv, transitions.csv, events.csv "
                        "or summary.json): --force replaces only a flight log; nothing was deleted");
    }
  }
  io::PrepareRunFolder(log_dir,
                       {"summary.json", "meta.yaml", "setpoints.csv", "transitions.csv", "events.csv", "references.csv",
                        "images.csv", "images.csv.partial", "imu.csv", "imu.csv.partial"},
                       o.force, "--log");
  FlightLog log(log_dir, c, camera, extrinsics, robot, marker);

  if (o.lockstep && c.camera_kind != io::DroneConfig::CameraKind::kDds) {
    throw ConfigError(c.source +
                      ": --lockstep follows a simulator's /clock: camera.source must be a dds: topic (it is '" +
                      c.camera_location + "')");
  }
  const TimeNs unix_minus_monotonic = UnixMinusMonotonicNs();
  const TimeNs wall_start = MonotonicNs();
  // DDS Security: this drone's certificate and permissions from the key
  // set, unless the file says off.
  std::optional<comms::DdsSecurityFiles> security;
  if (!c.security_off) {
    security = apps::SecurityFilesWithWarning(c.security_keys, "drone" + std::to_string(c.drone), "fpr-drone");
  }
  comms::DdsParticipant participant(c.domain, security ? &*security : nullptr);
  // The program's clock: the monotonic clock, or in lockstep the
  // simulator's (then the stamps on DDS are its time too, as ROS 2's
  // use_sim_time has them, and no conversion applies).
  std::optional<apps::LockstepClock> lockstep;
  if (o.lockstep) lockstep.emplace(participant, "drone" + std::to_string(c.drone), apps::Signals::count());
  const TimeNs start = lockstep ? lockstep->First(60.0) : wall_start;
  const auto Now = [&] { return lockstep ? lockstep->now() : MonotonicNs(); };
  const TimeNs dds_offset = lockstep ? 0 : unix_minus_monotonic;
  comms::DdsTransportConfig tc;
  tc.drones = n;
  tc.self = c.drone;
  tc.unix_minus_monotonic_ns = dds_offset;
  tc.lockstep = o.lockstep;
  // What a peer's zeta and the operator's reference must be to be used.
  tc.validation.leg_min_rad = robot.leg_angle_min;
  tc.validation.leg_max_rad = robot.leg_angle_max;
  comms::DdsTransport dds(participant, tc);
  // Network faults (--faults) on what this drone receives: the kernel has
  // no netem, so a test injects them here, on real sockets.
  std::optional<control::FaultyTransport> faulty;
  if (!o.faults.empty()) {
    const TimeNs t0 = o.faults_t0_unix_ns != 0 ? o.faults_t0_unix_ns - dds_offset : start;
    faulty.emplace(dds, LoadNetworkFaults(o.faults, n), t0, 1000 + static_cast<std::uint64_t>(c.drone));
  }
  WatchedTransport transport(faulty ? static_cast<control::Transport&>(*faulty) : dds);
  transport.on_zeta = [&](const control::InformationVector& z) { log.Zeta(z); };
  transport.validation = tc.validation;
  transport.on_reference = [&](const control::OperatorCommand& r) { log.Reference(r); };
  onboard::DroneNode node(
      model, c.drone, agent, transport,
      std::make_unique<onboard::RelativePoseEstimator>(camera, marker, extrinsics.X_BC, extrinsics.X_PM, fc));

  std::unique_ptr<comms::Link> link = comms::OpenLink(c.autopilot_url);
  comms::Px4ClientConfig pc;
  pc.autopilot_sysid = static_cast<std::uint8_t>(c.autopilot_sysid);
  pc.own_sysid = pc.autopilot_sysid;
  pc.attitude_rate_hz = c.attitude_rate_hz;
  pc.heartbeat_timeout_ns = NsFromSeconds(c.autopilot_timeout_s);
  // The signing clock is Unix time (in lockstep: Unix time at the start
  // plus the simulator's).
  pc.unix_minus_monotonic_ns = lockstep ? unix_minus_monotonic + wall_start - start : unix_minus_monotonic;
  if (!c.signing_key.empty()) pc.signing_key = io::LoadSigningKey(c.signing_key);
  comms::Px4Client px4(pc, [&](std::span<const std::uint8_t> bytes) { link->Write(bytes); });

  onboard::SupervisorConfig sc;
  sc.frame_timeout_s = c.frame_timeout_s;
  sc.peer_land_after_s = c.peer_land_after_s;
  sc.operator_land_after_s = c.operator_land_after_s;
  sc.start_timeout_s = c.start_timeout_s;
  sc.dry_run = o.dry_run;
  const auto say = [&](TimeNs t, const std::string& what) {
    if (!o.quiet) std::fprintf(stderr, "[%8.3f] drone %d: %s\n", SecondsFromNs(t - start), c.drone, what.c_str());
  };
  onboard::FlightSupervisor supervisor(
      sc, [&](TimeNs t, onboard::FlightState from, onboard::FlightState to, const std::string& why) {
        log.Transition(t, from, to, why);
        say(t, from == to ? std::string(onboard::ToString(to)) + ": " + why
                          : std::string(onboard::ToString(from)) + " -> " + onboard::ToString(to) + ": " + why);
      });
  px4.on_event([&](TimeNs t, const std::string& e) { say(t, "autopilot: " + e); });

  // The autopilot's attitude: the gyro to the estimator (on the mapped
  // clock only: an arrival-stamped sample would come after later mapped
  // ones), the attitude and velocity kept for the step.
  std::optional<comms::AttitudeSample> attitude;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  px4.on_velocity([&](const comms::VelocitySample& v) { velocity = v.v_WB_B; });
  px4.on_attitude([&](const comms::AttitudeSample& s) {
    attitude = s;
    if (!s.time_mapped) return;
    node.AddGyro(s.t_ns, s.w_B);
    log.Gyro(s.t_ns, s.w_B);
    io::ImuSample imu;
    imu.t_ns = s.t_ns;
    imu.w_WB_B = s.w_B;
    imu.rpy_O = RollPitchYawFromRotation(s.q_OB.toRotationMatrix());
    imu.has_velocity = true;
    imu.v_WB_B = velocity;
    log.Imu(imu);
  });

  auto replay_start = std::make_shared<std::atomic<TimeNs>>(0);
  std::unique_ptr<Camera> cam = OpenCamera(c, camera, participant, dds_offset, replay_start, o.lockstep);
  // Destroyed before `cam`: releases a replay still waiting for its start.
  struct ReleaseReplay {
    std::shared_ptr<std::atomic<TimeNs>> start;
    ~ReleaseReplay() {
      TimeNs zero = 0;
      start->compare_exchange_strong(zero, -1);
    }
  } release_replay{replay_start};
  say(Now(), "drone " + std::to_string(c.drone) + " of " + robot.name + " (" + std::to_string(n) + " legs): camera " +
                 cam->Describe() + ", autopilot " + link->Describe() + ", DDS domain " + std::to_string(c.domain) +
                 (security ? ", DDS Security (" + c.security_keys + ")"
                           : ", DDS SECURITY OFF (anyone on the network can command this robot)") +
                 (pc.signing_key ? ", signed" : ", unsigned") + (o.dry_run ? ", DRY RUN (never arms)" : "") +
                 (o.lockstep ? ", LOCKSTEP on /clock" : "") + "; log " + log_dir);

  std::vector<PeerStatus> peers(static_cast<std::size_t>(n));
  const control::ThrustCurve curve{robot.thrust_max, robot.thrust_model_factor};
  const double idle_thrust = curve.Normalized(robot.thrust_min);
  const TimeNs period = NsFromSeconds(1.0 / c.control_rate_hz);
  TimeNs next_step = start + period, next_status = start, peers_heard = start;
  bool has_frame = false;
  TimeNs last_frame = 0, tracking_since = -1;
  long frames = 0, steps = 0, overruns = 0, setpoints = 0;
  Frame frame;
  std::array<std::uint8_t, 2048> buffer{};
  const TimeNs end = o.duration_s > 0 ? start + NsFromSeconds(o.duration_s) : 0;
  rusage usage_start{};
  ::getrusage(RUSAGE_SELF, &usage_start);
  long flush_timeouts = 0;
  bool first_tick = true;

  // From here a signal lands first (apps/signals.h); before, it ends the
  // start-up at once.
  apps::Signals::LoopRunning();
  while (!supervisor.done()) {
    if (lockstep) {
      // The next tick (the first is the start's, already here); what is
      // stamped from it on waits for the next step.
      if (!first_tick && !lockstep->Next()) {
        say(Now(), apps::Signals::Count() > 1
                       ? "second signal: leaving at once"
                       : "lockstep: no tick of /clock for 30 s: the simulator has gone; leaving");
        break;
      }
      first_tick = false;
      dds.HoldBackFrom(lockstep->now());
    }
    TimeNs now = Now();
    if (apps::Signals::Count() > 0 || (end > 0 && now >= end)) supervisor.RequestShutdown(now);
    if (apps::Signals::Count() > 1) {
      say(now, "second signal: disarming and leaving at once");
      px4.RequestDisarm(now);
      break;
    }
    comms::PumpLink(*link, px4, buffer, Now(), [&](const std::string& line) { say(Now(), line); });
    if (px4.status().heard && replay_start->load() == 0) replay_start->store(MonotonicNs());
    if (cam->Take(frame)) {
      if (lockstep) frame.t_arrival_ns = now;  // arrived by this tick
      const onboard::FrameResult r = node.AddFrame(frame.t_exposure_ns, frame.gray);
      log.FrameUsed(frame, r);
      has_frame = true;
      last_frame = frame.t_arrival_ns;
      ++frames;
    }
    now = Now();
    if (now >= next_step) {
      ++steps;
      next_step += period;
      if (now >= next_step) {  // a whole period late: skip, do not burst
        ++overruns;
        next_step = now + period;
      }
      dds.TakeActions(now, [&](const control::OperatorActionMessage& a) {
        say(now, std::string("operator: ") + control::ToString(a.action));
        supervisor.OnAction(now, a.action);
        transport.last_operator_ns = now;
        transport.has_operator = true;
      });
      dds.TakeStatuses([&](const comms::DroneStatusMessage& s) {
        PeerStatus& p = peers[static_cast<std::size_t>(s.drone)];
        p.state = static_cast<onboard::FlightState>(s.state);
        p.received_ns = now;
        p.heard = true;
      });
      onboard::AutopilotState ap;
      if (attitude) ap.rpy_O = RollPitchYawFromRotation(attitude->q_OB.toRotationMatrix());
      ap.v_WB_B = velocity;
      node.Receive(now);  // the peers' zeta and the reference, logged before the step that uses them
      log.Step(now, ap);
      const control::DroneMeasurement& m = node.Step(now, ap);
      const control::DroneAgent& a = node.agent();
      bool all_fresh = true;
      int ready = onboard::CountsAsReady(supervisor.state()) ? 1 : 0;
      int starting = onboard::IsStarting(supervisor.state()) ? 1 : 0;
      bool peer_airborne = false;
      for (int j = 0; j < n; ++j) {
        if (j == c.drone) continue;
        all_fresh = all_fresh && a.peer_fresh(j);
        const PeerStatus& p = peers[static_cast<std::size_t>(j)];
        const bool fresh = p.heard && SecondsFromNs(now - p.received_ns) < 1.0;
        ready += fresh && onboard::CountsAsReady(p.state) ? 1 : 0;
        starting += fresh && onboard::IsStarting(p.state) ? 1 : 0;
        peer_airborne = peer_airborne || (fresh && onboard::IsAirborne(p.state));
      }
      if (all_fresh) peers_heard = now;
      const estimation::FilterEstimate e = node.estimator().Estimate(now);
      const double sigma_p = std::sqrt(e.covariance.topLeftCorner<3, 3>().trace());
      const double sigma_r = std::sqrt(e.covariance.bottomRightCorner<3, 3>().trace());

      onboard::SupervisorInputs in;
      in.t_ns = now;
      in.autopilot_connected = px4.status().connected && px4.clock().converged();
      in.autopilot_heartbeat = px4.status().connected;
      in.armed = px4.status().armed;
      in.offboard = px4.status().offboard();
      in.autopilot_landed = px4.status().landed();
      in.has_frame = has_frame;
      in.last_frame_ns = last_frame;
      in.marker_tracking = m.relative_pose_tracking && e.status == estimation::FilterStatus::kTracking;
      // Converged: tracked for a second without a break, its uncertainty
      // small enough to fly on.
      if (!in.marker_tracking) tracking_since = -1;
      if (in.marker_tracking && tracking_since < 0) tracking_since = now;
      in.filter_converged =
          in.marker_tracking && SecondsFromNs(now - tracking_since) >= 1.0 && sigma_p < 0.05 && sigma_r < 5 * kDeg;
      in.peers_fresh = all_fresh;
      in.peers_heard_ns = peers_heard;
      in.drones = n;
      in.drones_ready = ready;
      in.drones_starting = starting;
      in.peer_airborne = peer_airborne;
      in.has_operator = transport.has_operator;
      in.last_operator_ns = transport.last_operator_ns;
      in.agent_failsafe = a.mode().failsafe;
      in.agent_landed = a.mode().landed;
      const onboard::SupervisorOutputs out = supervisor.Step(in);
      {
        using onboard::FlightState;
        const FlightState st = supervisor.state();
        transport.not_in_control = peer_airborne && (st == FlightState::kConnecting || st == FlightState::kConnected ||
                                                     st == FlightState::kReady || st == FlightState::kDisarmed);
      }
      if (out.agent_land) {
        node.Land();
        log.Land(now);
      }
      if (out.stream) {
        Eigen::Quaterniond q;
        double thrust;
        if (out.use_agent) {
          q = a.command().q_OB;
          thrust = a.command().thrust;
        } else {
          // Level at idle thrust, the present yaw: harmless until OFFBOARD.
          q = Eigen::AngleAxisd(ap.rpy_O.z(), Eigen::Vector3d::UnitZ());
          thrust = idle_thrust;
        }
        px4.SendSetpoint(now, q, thrust);
        log.Setpoint(now, supervisor.state(), out.use_agent, q, thrust, a.wrench_estimate());
        ++setpoints;
      }
      if (out.request_kill) px4.RequestKill(now);
      if (out.request_disarm) px4.RequestDisarm(now);
      if (out.request_arm) px4.RequestArm(now);
      if (out.request_offboard) px4.RequestOffboard(now);
      if (m.relative_pose_tracking) dds.PublishPose(now, m.X_PB);
      if (now >= next_status) {
        next_status = now + 200'000'000;  // 5 Hz
        comms::DroneStatusMessage st = StatusOf(now, c.drone, n, supervisor, a, in);
        // Where the operator looks: a degraded log is shown in the status.
        if (!log.state().empty()) st.last_reason += " [log: " + log.state() + "]";
        st.peers_rejected = dds.RejectingPeers(now);
        dds.PublishStatus(st);
      }
    }
    px4.Tick(Now());
    if (lockstep) {
      // The tick's work is done: what it wrote reaches its readers, then
      // the answer (the setpoint went before, on the autopilot's socket).
      if (!dds.Flush(1'000'000'000)) ++flush_timeouts;
      lockstep->Answer();
      continue;
    }
    // Sleep until the autopilot speaks, a frame waits or the next step is
    // due (a DDS camera is polled every 2 ms).
    pollfd fds[2] = {{link->fd(), POLLIN, 0}, {cam->wake_fd(), POLLIN, 0}};
    const TimeNs until_step = next_step - MonotonicNs();
    int timeout_ms = static_cast<int>(std::clamp<TimeNs>((until_step + 999'999) / 1'000'000, 0, 20));
    if (cam->wake_fd() < 0) timeout_ms = std::min(timeout_ms, 2);
    ::poll(fds, cam->wake_fd() < 0 ? 1 : 2, timeout_ms);
  }

  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  const double wall_s = SecondsFromNs(MonotonicNs() - wall_start);
  const double cpu_s = CpuSeconds(usage) - CpuSeconds(usage_start);
  nlohmann::json summary =
      SummaryOf(c, o, supervisor, {frames, steps, overruns, setpoints}, px4, *link, dds, *cam, wall_s, cpu_s);
  summary["dds"]["zeta_flagged_not_in_control"] = transport.flagged;
  summary["dds"]["zeta_withheld_no_pose"] = transport.withheld;
  if (lockstep) {
    summary["lockstep"] = {{"ticks_answered", lockstep->ticks_answered()},
                           {"sim_s", SecondsFromNs(lockstep->now() - start)},
                           {"flush_timeouts", flush_timeouts}};
  }
  if (faulty) {
    const control::FaultCounters& faults = faulty->counters();
    summary["dds"]["faults"] = {{"file", o.faults},
                                {"passed", faults.passed},
                                {"lost", faults.lost},
                                {"blacked_out", faults.blacked},
                                {"max_delay_ms", 1e-6 * static_cast<double>(faults.delayed_max_ns)}};
  }
  if (!log.Finish(summary)) {
    // The disk had no room even after the images and the reserve: the
    // summary goes where a lab still sees it.
    std::fprintf(stderr, "fpr-drone: summary (not written to %s): %s\n", log_dir.c_str(), summary.dump().c_str());
  }
  say(Now(), std::string("stopped in ") + onboard::ToString(supervisor.state()) + "; CPU " +
                 std::to_string(static_cast<int>(100 * cpu_s / std::max(wall_s, 1e-9))) + " % of one core");
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "fpr-drone: the flight program of one quadrotor (camera -> relative pose -> agent -> PX4, peers over DDS). "
      "It arms only on the operator's command (fpr-teleop) with every drone ready. docs/flight.md."};
  Options o;
  app.add_option("--config", o.config, "the drone's configuration, data/drones/NAME.yaml (format fpr-drone/1)")
      ->required();
  app.add_flag("--dry-run", o.dry_run, "run everything but never arm (bench tests, props off)");
  app.add_option("--log", o.log_dir, "the flight log folder (default: fpr-flight-droneI-DATE-TIME)");
  app.add_flag("--force", o.force, "replace a previous log in --log");
  app.add_option("--duration", o.duration_s, "stop (landing first) after this many seconds; 0: at Ctrl-C")
      ->check(apps::Number(Range::NonNegative()));
  app.add_flag("--quiet", o.quiet, "print nothing but errors");
  app.add_option("--faults", o.faults,
                 "a faults file (fpr-faults/1) whose network faults (latency, jitter, loss, blackouts, silent "
                 "peers) apply to what this drone receives: tests only");
  app.add_option("--faults-t0", o.faults_t0_unix_ns,
                 "the faults' time zero, Unix ns (with --lockstep: on /clock; default: this program's start)");
  app.add_flag("--lockstep", o.lockstep,
               "take the time from the simulator's /clock and answer each tick on /fpr/lockstep/droneI once its work "
               "is done (fpr-sitl --lockstep); needs a dds: camera");
  FPR_PARSE(app, argc, argv);
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  apps::Signals::Install("fpr-drone");
  try {
    return Run(o);
  } catch (const std::exception& e) {
    return apps::Fail("fpr-drone", e);
  }
}
