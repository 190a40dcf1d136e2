// Writes the seeds of the two wire targets (kept in tests/fuzz/; run again
// when a message changes):
//   OUT/dds/<type>.cdr: one well-formed sample of each message type the
//     programs read, serialized by Cyclone (dds_stream_write) as a writer
//     puts it on the wire, after the target's type byte;
//   OUT/mavlink/*.bin: what PX4 sends the companion (heartbeat, attitude,
//     timesync, odometry, an ack), unsigned and signed with the target's
//     key, after the target's mode byte.
//   fpr_fuzz_make_seeds OUT
#include <cstdio>
#include <fstream>
#include <string>

#include "dds_messages.h"
#include "fpr/comms/mavlink_messages.h"
#include "fpr/comms/mavlink_signing.h"

namespace {

void WriteFile(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
}

void Write(const std::string& dir, std::size_t type, int self, const void* sample) {
  std::vector<std::uint8_t> bytes = fpr::fuzz::SerializeCdr(fpr::fuzz::kDdsTypes[type].desc, sample);
  bytes.insert(bytes.begin(),
               static_cast<std::uint8_t>(type + fpr::fuzz::kDdsTypeCount * static_cast<std::size_t>(self + 1)));
  WriteFile(dir + "/" + fpr::fuzz::kDdsTypes[type].name + ".cdr", bytes);
}

// The mavlink target's key (mavlink_fuzz.cc).
constexpr fpr::comms::SigningKey kKey = {1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16,
                                         17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32};

void WriteMavlink(const std::string& dir, bool sign) {
  using namespace fpr::comms;
  namespace comms = fpr::comms;
  FrameWriter px4(1, 1, sign ? std::optional<SigningKey>(kKey) : std::nullopt);
  const std::int64_t unix_ns = 1'700'000'001'000'000'000;  // the target's clock, 1 s in
  std::vector<std::uint8_t> out = {static_cast<std::uint8_t>(sign ? 1 : 0)};
  const auto add = [&](auto m) {
    const auto bytes = px4.Encode(m, unix_ns);
    out.insert(out.end(), bytes.begin(), bytes.end());
  };
  comms::Heartbeat hb;  // (ddsi has a Heartbeat too)
  hb.type = 2;
  hb.autopilot = 12;
  hb.base_mode = 0x80 | 0x01;
  hb.custom_mode = 6u << 16;
  add(hb);
  AttitudeQuaternion a;
  a.time_boot_ms = 1000;
  a.q = {0.99f, 0.1f, 0.0f, 0.0f};
  a.rollspeed = 0.1f;
  add(a);
  Timesync ts;
  ts.tc1 = 1'000'000'000;
  ts.ts1 = 900'000'000;
  ts.target_system = 1;
  ts.target_component = 191;
  add(ts);
  Odometry o;
  o.time_usec = 1'000'000;
  o.frame_id = Odometry::kFrameLocalNed;
  o.child_frame_id = Odometry::kFrameBodyFrd;
  o.vx = 0.5f;
  add(o);
  CommandAck ack;
  ack.command = 400;
  ack.result = 0;
  add(ack);
  add(hb);
  WriteFile(dir + (sign ? "/px4-signed.bin" : "/px4.bin"), out);
}

char* Text(const char* s) { return const_cast<char*>(s); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT (the folder of the seed folders)\n", argv[0]);
    return 2;
  }
  WriteMavlink(std::string(argv[1]) + "/mavlink", false);
  WriteMavlink(std::string(argv[1]) + "/mavlink", true);
  const std::string dir = std::string(argv[1]) + "/dds";
  const builtin_interfaces_msg_dds__Time_ now = {1000, 0};  // the target's receiver clock: 1000 s
  fpr_msgs_msg_dds__InformationVector_ z{};
  z.header.stamp = now;
  z.header.frame_id = Text("H");
  z.drone = 1;
  z.theta = 0.8;
  z.v_wb_h[0] = 0.1;
  z.q_hb[3] = 1.0;
  z.thrust_n = 12.0;
  Write(dir, 0, 0, &z);
  double q[10] = {0, 0, 1.5, 1, 0, 0, 0, 0.8, 0.8, 0.8}, v[9] = {0.1, 0, 0, 0, 0, 0, 0, 0, 0};
  fpr_msgs_msg_dds__OperatorReference_ r{};
  r.header.stamp = now;
  r.header.frame_id = Text("H");
  r.q_d = {10, 10, q, false};
  r.nu_d = {9, 9, v, false};
  r.nudot_d = {9, 9, v, false};
  r.tau_e_d = {9, 9, v, false};
  Write(dir, 1, 0, &r);
  fpr_msgs_msg_dds__OperatorCommand_ c{};
  c.header.stamp = now;
  c.header.frame_id = Text("");
  c.seq = 7;
  c.drone = -1;
  c.command = 1;
  Write(dir, 2, 0, &c);
  fpr_msgs_msg_dds__DroneStatus_ st{};
  st.header.stamp = now;
  st.header.frame_id = Text("");
  st.drone = 1;
  st.state_name = Text("flying");
  st.agent_mode = Text("nominal");
  st.last_reason = Text("");
  Write(dir, 3, -1, &st);
  std::uint8_t pixels[16] = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150};
  sensor_msgs_msg_dds__Image_ im{};
  im.header.stamp = now;
  im.header.frame_id = Text("C");
  im.height = 4;
  im.width = 4;
  im.step = 4;
  im.encoding = Text("mono8");
  im.data = {16, 16, pixels, false};
  Write(dir, 4, 0, &im);
  geometry_msgs_msg_dds__PoseStamped_ p{};
  p.header.stamp = now;
  p.header.frame_id = Text("P");
  p.pose.position.z = -0.5;
  p.pose.orientation.w = 1.0;
  Write(dir, 5, 0, &p);
  rosgraph_msgs_msg_dds__Clock_ k{};
  k.clock = now;
  Write(dir, 6, 0, &k);
  return 0;
}
