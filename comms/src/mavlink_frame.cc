#include "fpr/comms/mavlink_frame.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace fpr::comms {

namespace {

// message_definitions v1.0 (minimal.xml, common.xml): id, CRC_EXTRA, base
// length, length with extensions. The CRC_EXTRA values are checked in the
// tests against the XML definitions.
constexpr MessageInfo kMessages[] = {
    {0, 50, 9, 9, "HEARTBEAT"},
    {1, 124, 31, 43, "SYS_STATUS"},
    {30, 39, 28, 28, "ATTITUDE"},
    {31, 246, 32, 48, "ATTITUDE_QUATERNION"},
    {76, 152, 33, 33, "COMMAND_LONG"},
    {77, 143, 3, 10, "COMMAND_ACK"},
    {82, 49, 39, 51, "SET_ATTITUDE_TARGET"},
    {83, 22, 37, 37, "ATTITUDE_TARGET"},
    {105, 93, 62, 63, "HIGHRES_IMU"},
    {111, 34, 16, 18, "TIMESYNC"},
    {245, 130, 2, 2, "EXTENDED_SYS_STATE"},
    {256, 71, 42, 42, "SETUP_SIGNING"},
    {331, 91, 230, 233, "ODOMETRY"},
};

}  // namespace

std::uint16_t CrcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

std::uint16_t Crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes) crc = CrcAccumulate(b, crc);
  return crc;
}

const MessageInfo* FindMessage(std::uint32_t id) {
  for (const MessageInfo& m : kMessages) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::size_t EncodeFrame(const MavlinkFrame& f, std::span<const std::uint8_t> payload,
                        std::span<std::uint8_t, kMavlinkMaxFrame> out) {
  const MessageInfo* info = FindMessage(f.msgid);
  if (info == nullptr) throw std::invalid_argument("MAVLink: no message with id " + std::to_string(f.msgid));
  if (payload.size() > info->max_length) {
    throw std::invalid_argument(std::string("MAVLink ") + info->name + ": payload of " +
                                std::to_string(payload.size()) + " bytes, at most " + std::to_string(info->max_length));
  }
  // Trailing zeros are not sent; the first byte always is.
  std::size_t len = payload.size();
  while (len > 1 && payload[len - 1] == 0) --len;
  out[0] = kMavlink2Magic;
  out[1] = static_cast<std::uint8_t>(len);
  out[2] = f.incompat_flags;
  out[3] = f.compat_flags;
  out[4] = f.seq;
  out[5] = f.sysid;
  out[6] = f.compid;
  out[7] = static_cast<std::uint8_t>(f.msgid & 0xFF);
  out[8] = static_cast<std::uint8_t>((f.msgid >> 8) & 0xFF);
  out[9] = static_cast<std::uint8_t>((f.msgid >> 16) & 0xFF);
  std::copy_n(payload.begin(), len, out.begin() + kMavlinkHeaderBytes);
  std::uint16_t crc = Crc16(std::span<const std::uint8_t>(out.data() + 1, kMavlinkHeaderBytes - 1 + len));
  crc = CrcAccumulate(info->crc_extra, crc);
  out[kMavlinkHeaderBytes + len] = static_cast<std::uint8_t>(crc & 0xFF);
  out[kMavlinkHeaderBytes + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  return kMavlinkHeaderBytes + len + 2;
}

void MavlinkParser::Feed(std::span<const std::uint8_t> bytes) {
  while (!bytes.empty()) {
    const std::size_t n = std::min(bytes.size(), buffer_.size() - size_);
    std::copy_n(bytes.begin(), n, buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
    size_ += n;
    bytes = bytes.subspan(n);
    while (TakeFrame()) {
    }
  }
}

void MavlinkParser::EndOfDatagram() {
  counters_.garbage_bytes += static_cast<long>(size_);
  size_ = 0;
}

void MavlinkParser::Drop(std::size_t n) {
  std::memmove(buffer_.data(), buffer_.data() + n, size_ - n);
  size_ -= n;
}

bool MavlinkParser::TakeFrame() {
  if (size_ == 0) return false;
  if (buffer_[0] != kMavlink2Magic) {
    ++counters_.garbage_bytes;
    Drop(1);
    return true;
  }
  if (size_ < kMavlinkHeaderBytes) return false;
  const std::uint8_t len = buffer_[1];
  const std::uint8_t incompat = buffer_[2];
  if ((incompat & ~kIncompatSigned) != 0) {
    ++counters_.incompatible;
    Drop(1);
    return true;
  }
  const bool is_signed = (incompat & kIncompatSigned) != 0;
  const std::size_t total = kMavlinkHeaderBytes + len + 2 + (is_signed ? kMavlinkSignatureBytes : 0);
  if (size_ < total) return false;
  const std::uint32_t msgid = static_cast<std::uint32_t>(buffer_[7]) | (static_cast<std::uint32_t>(buffer_[8]) << 8) |
                              (static_cast<std::uint32_t>(buffer_[9]) << 16);
  const MessageInfo* info = FindMessage(msgid);
  if (info == nullptr) {
    // Its CRC cannot be checked without its CRC_EXTRA: skipped whole, as
    // an autopilot's many other messages should be.
    ++counters_.unknown_id;
    Drop(total);
    return true;
  }
  if (len > info->max_length) {
    ++counters_.bad_length;
    Drop(1);
    return true;
  }
  std::uint16_t crc = Crc16(std::span<const std::uint8_t>(buffer_.data() + 1, kMavlinkHeaderBytes - 1 + len));
  crc = CrcAccumulate(info->crc_extra, crc);
  const std::uint16_t got =
      static_cast<std::uint16_t>(buffer_[kMavlinkHeaderBytes + len] | (buffer_[kMavlinkHeaderBytes + len + 1] << 8));
  if (crc != got) {
    ++counters_.bad_crc;
    Drop(1);
    return true;
  }
  MavlinkFrame& f = frame_;
  f.incompat_flags = incompat;
  f.compat_flags = buffer_[3];
  f.seq = buffer_[4];
  f.sysid = buffer_[5];
  f.compid = buffer_[6];
  f.msgid = msgid;
  f.length = len;
  f.payload.fill(0);  // a truncated payload is zero-filled
  std::copy_n(buffer_.begin() + kMavlinkHeaderBytes, len, f.payload.begin());
  f.wire_length = kMavlinkHeaderBytes + len + 2;
  std::copy_n(buffer_.begin(), f.wire_length, f.wire.begin());
  f.signature.fill(0);
  if (is_signed)
    std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(f.wire_length), kMavlinkSignatureBytes,
                f.signature.begin());
  ++counters_.frames;
  Drop(total);
  on_frame_(f);
  return true;
}

}  // namespace fpr::comms
