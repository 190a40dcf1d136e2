// What the comms tests share: node-mavlink run as the other end of the link
// (tests/comms/mavlink_peer.js), hex both ways, and one frame parsed.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "fpr/comms/mavlink_frame.h"
#include "fpr/io/process.h"

namespace fpr::comms::test {

// node-mavlink with `args` (a mode of mavlink_peer.js and its inputs); its stdout lines.
inline std::vector<std::string> Peer(std::vector<std::string> args) {
  args.insert(args.begin(),
              {FPR_NODE_EXECUTABLE, std::string(FPR_SOURCE_DIR) + "/tests/comms/mavlink_peer.js", FPR_NPM_MODULES});
  const std::string out = testing::TempDir() + "mavlink_peer_" + std::to_string(::getpid()) + ".out";
  const io::ExitStatus s = io::RunProcess(args, {out, out}, 60.0);
  std::ifstream in(out);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  EXPECT_TRUE(s.Ok()) << s.Describe() << ": " << (lines.empty() ? "" : lines.back());
  return lines;
}

inline std::vector<std::uint8_t> FromHex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t k = 0; k + 1 < hex.size(); k += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(k, 2), nullptr, 16)));
  }
  return out;
}

inline std::string ToHex(std::span<const std::uint8_t> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::uint8_t b : bytes) s += std::string{digits[b >> 4], digits[b & 15]};
  return s;
}

// The one frame `bytes` hold (a failure if not exactly one).
inline MavlinkFrame ParseOne(std::span<const std::uint8_t> bytes) {
  std::vector<MavlinkFrame> frames;
  MavlinkParser parser([&](const MavlinkFrame& f) { frames.push_back(f); });
  parser.Feed(bytes);
  EXPECT_EQ(frames.size(), 1u);
  return frames.empty() ? MavlinkFrame{} : frames[0];
}

}  // namespace fpr::comms::test
