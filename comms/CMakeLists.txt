# The wire: MAVLink 2 to the autopilot (this far: framing, messages,
# signing with OpenSSL's SHA-256); later Cyclone DDS.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
fpr_add_library(comms
  SOURCES src/mavlink_frame.cc src/mavlink_messages.cc src/mavlink_signing.cc
  PUBLIC_DEPS fpr::common
  PRIVATE_DEPS OpenSSL::Crypto)
