# The wire: MAVLink 2 to the autopilot (this far: framing); later Cyclone DDS.
fpr_add_library(comms
  SOURCES src/mavlink_frame.cc src/mavlink_messages.cc
  PUBLIC_DEPS fpr::common)
