// The autopilot link's cost per setpoint (target: SET_ATTITUDE_TARGET encode
// + decode <= 1 us), with the CRC alone as the baseline in the same run, and
// the signing layer's SHA-256 on top.
#include <benchmark/benchmark.h>

#include "fpr/comms/mavlink_messages.h"
#include "fpr/comms/mavlink_signing.h"

namespace {

using namespace fpr::comms;

SetAttitudeTarget Setpoint() {
  SetAttitudeTarget s;
  s.time_boot_ms = 123456, s.q = {0.98f, 0.05f, -0.04f, 0.19f}, s.thrust = 0.52f, s.type_mask = 7;
  s.target_system = 1, s.target_component = 1;
  return s;
}

void BM_Crc16OfASetpointFrame(benchmark::State& state) {
  std::array<std::uint8_t, 49> bytes{};
  for (std::size_t k = 0; k < bytes.size(); ++k) bytes[k] = static_cast<std::uint8_t>(k * 37);
  for (auto _ : state) benchmark::DoNotOptimize(Crc16(bytes));
}
BENCHMARK(BM_Crc16OfASetpointFrame);

void BM_SetAttitudeTargetEncodeDecode(benchmark::State& state) {
  SetAttitudeTarget s = Setpoint();
  MavlinkFrame header;
  header.sysid = 255, header.compid = 190;
  std::array<std::uint8_t, kMavlinkMaxFrame> out{};
  SetAttitudeTarget back;
  MavlinkParser parser([&](const MavlinkFrame& f) { back = SetAttitudeTarget::Unpack(f); });
  for (auto _ : state) {
    ++header.seq;
    s.time_boot_ms += 20;
    const std::size_t n = EncodeMessage(s, header, out);
    parser.Feed(std::span<const std::uint8_t>(out.data(), n));
    benchmark::DoNotOptimize(back.thrust);
  }
}
BENCHMARK(BM_SetAttitudeTargetEncodeDecode);

void BM_SetAttitudeTargetSignedEncodeVerify(benchmark::State& state) {
  SetAttitudeTarget s = Setpoint();
  SigningKey key{};
  key.fill(7);
  SignatureVerifier verifier(key);
  MavlinkFrame header;
  header.sysid = 255, header.compid = 190;
  std::array<std::uint8_t, SetAttitudeTarget::kLength> payload{};
  std::array<std::uint8_t, kMavlinkMaxFrame> out{};
  std::uint64_t t = 1'000'000'000;
  SignatureCheck last = SignatureCheck::kUnsigned;
  MavlinkParser parser([&](const MavlinkFrame& f) { last = verifier.Check(f, t); });
  header.msgid = SetAttitudeTarget::kId;
  for (auto _ : state) {
    ++header.seq;
    s.Pack(payload.data());
    const std::size_t n = EncodeSignedFrame(header, payload, key, 1, ++t, out);
    parser.Feed(std::span<const std::uint8_t>(out.data(), n));
    benchmark::DoNotOptimize(last);
  }
  if (last != SignatureCheck::kAccepted) state.SkipWithError("the signed frame was not accepted");
}
BENCHMARK(BM_SetAttitudeTargetSignedEncodeVerify);

}  // namespace

BENCHMARK_MAIN();
