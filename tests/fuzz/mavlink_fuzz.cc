// The autopilot link's receive path as fpr-drone runs it: Px4Client takes
// the bytes a link read, in any pieces (MavlinkParser, the signature check
// when signing is on, each message's decoding and its use: heartbeat,
// acks, timesync, attitude, IMU, odometry), and its Tick runs between
// pieces. The first byte chooses:
//   bit 0: signing on (the client holds a key);
//   bit 1: frames built by the harness (CRC, and with signing a valid
//          signature, made right) so the mutations reach the message
//          decoders, not only the CRC check; else the bytes as they come.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "fpr/comms/mavlink_frame.h"
#include "fpr/comms/mavlink_messages.h"
#include "fpr/comms/mavlink_signing.h"
#include "fpr/comms/px4_client.h"
#include "fuzz_support.h"

namespace {

using namespace fpr;
using namespace fpr::comms;

constexpr SigningKey kKey = {1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16,
                             17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32};
constexpr TimeNs kUnixMinusMonotonic = 1'700'000'000'000'000'000;
constexpr std::uint32_t kIds[] = {0, 31, 76, 77, 82, 105, 111, 256, 331};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const std::uint8_t mode = in.ConsumeIntegral<std::uint8_t>();
  const bool signing = (mode & 1) != 0, structured = (mode & 2) != 0;
  Px4ClientConfig config;
  if (signing) config.signing_key = kKey;
  config.unix_minus_monotonic_ns = kUnixMinusMonotonic;
  long sent = 0;
  Px4Client client(config, [&](std::span<const std::uint8_t> bytes) { sent += static_cast<long>(bytes.size()); });
  TimeNs now = 1'000'000'000;
  std::array<std::uint8_t, kMavlinkMaxFrame> frame{};
  std::uint64_t stamp = SigningTimestamp(now + kUnixMinusMonotonic);
  while (in.remaining_bytes() > 0) {
    now += in.ConsumeIntegralInRange<TimeNs>(0, 200'000'000);
    if (structured) {
      const std::uint32_t id = kIds[in.ConsumeIntegralInRange<std::size_t>(0, std::size(kIds) - 1)];
      const MessageInfo* info = FindMessage(id);
      MavlinkFrame header;
      header.sysid = in.ConsumeBool() ? config.autopilot_sysid : in.ConsumeIntegral<std::uint8_t>();
      header.compid = in.ConsumeBool() ? config.autopilot_compid : in.ConsumeIntegral<std::uint8_t>();
      header.seq = in.ConsumeIntegral<std::uint8_t>();
      header.msgid = id;
      const std::vector<std::uint8_t> payload =
          in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, info->max_length));
      std::size_t n = 0;
      if (signing && in.ConsumeBool()) {
        // A timestamp that may go back (a replay) or run ahead.
        stamp = static_cast<std::uint64_t>(static_cast<std::int64_t>(stamp) +
                                           in.ConsumeIntegralInRange<std::int64_t>(-100, 10'000));
        n = EncodeSignedFrame(header, payload, kKey, in.ConsumeIntegral<std::uint8_t>(), stamp, frame);
      } else {
        n = EncodeFrame(header, payload, frame);
      }
      client.HandleBytes(std::span<const std::uint8_t>(frame.data(), n), now);
    } else {
      const std::vector<std::uint8_t> piece =
          in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 2 * kMavlinkMaxFrame));
      client.HandleBytes(piece, now);
    }
    client.Tick(now);
  }
  // Whatever came in, what reaches the estimator is finite and a rotation
  // (a CRC-valid frame can carry NaN, Inf or a zero quaternion).
  if (const auto& a = client.last_attitude()) {
    fuzz::Require(a->q_OB.coeffs().allFinite() && std::abs(a->q_OB.norm() - 1.0) < 1e-9, "attitude: a unit quaternion");
    fuzz::Require(a->w_B.allFinite(), "attitude: a finite rate");
  }
  if (const auto& m = client.last_imu()) fuzz::Require(m->w_B.allFinite() && m->a_B.allFinite(), "IMU: finite");
  if (const auto& v = client.last_velocity()) fuzz::Require(v->v_WB_B.allFinite(), "velocity: finite");
  (void)sent;
  return 0;
}
