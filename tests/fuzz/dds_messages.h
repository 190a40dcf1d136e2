// The DDS messages the robot's programs read, for the DDS fuzz target and
// its seed maker: what a reader gets from the wire is CDR bytes that
// Cyclone checks (dds_stream_normalize_data: lengths, bounds, booleans,
// nesting) and then turns into a sample (dds_stream_read). Both are
// Cyclone's own receive path, called here without a network.
#pragma once

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fpr_msgs.h"

namespace fpr::fuzz {

struct DdsMessageType {
  const char* name;
  const dds_topic_descriptor_t* desc;
};
// The first input byte picks one (modulo the count).
inline const DdsMessageType kDdsTypes[] = {
    {"zeta", &fpr_msgs_msg_dds__InformationVector__desc},  {"reference", &fpr_msgs_msg_dds__OperatorReference__desc},
    {"command", &fpr_msgs_msg_dds__OperatorCommand__desc}, {"status", &fpr_msgs_msg_dds__DroneStatus__desc},
    {"image", &sensor_msgs_msg_dds__Image__desc},          {"pose", &geometry_msgs_msg_dds__PoseStamped__desc},
    {"clock", &rosgraph_msgs_msg_dds__Clock__desc},
};
inline constexpr std::size_t kDdsTypeCount = sizeof kDdsTypes / sizeof kDdsTypes[0];

// A sample's wire form: the 4-byte encapsulation header (CDR, little
// endian) and the XCDR1 body, as an RTPS DATA submessage carries it.
inline std::vector<std::uint8_t> SerializeCdr(const dds_topic_descriptor_t* desc, const void* sample) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 1);
  dds_stream_write(&os, static_cast<const char*>(sample), desc->m_ops);
  std::vector<std::uint8_t> out = {0x00, 0x01, 0x00, 0x00};
  out.insert(out.end(), os.m_buffer, os.m_buffer + os.m_index);
  dds_ostream_fini(&os);
  return out;
}

}  // namespace fpr::fuzz
