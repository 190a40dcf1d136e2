# The wire: MAVLink 2 to the autopilot (framing, messages, signing with
# OpenSSL's SHA-256, the links, the clock mapping, the PX4 offboard client);
# later Cyclone DDS.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
fpr_add_library(comms
  SOURCES src/clock_mapping.cc src/link.cc src/mavlink_frame.cc src/mavlink_messages.cc src/mavlink_signing.cc
          src/px4_client.cc
  PUBLIC_DEPS fpr::common Eigen3::Eigen
  PRIVATE_DEPS OpenSSL::Crypto)
