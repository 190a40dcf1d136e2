# The wire: MAVLink 2 to the autopilot (framing, messages, signing with
# OpenSSL's SHA-256, the links, the clock mapping, the PX4 offboard client)
# and the robot's network on Cyclone DDS (C API; the types compiled from
# idl/fpr_msgs.idl by idlc at build time).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(CycloneDDS 0.10 REQUIRED)
idlc_generate(TARGET fpr_comms_msgs FILES idl/fpr_msgs.idl WARNINGS no-implicit-extensibility)
fpr_add_library(comms
  SOURCES src/clock_mapping.cc src/dds.cc src/link.cc src/mavlink_frame.cc src/mavlink_messages.cc
          src/mavlink_signing.cc src/px4_client.cc
  PUBLIC_DEPS fpr::common fpr::control Eigen3::Eigen
  PRIVATE_DEPS OpenSSL::Crypto CycloneDDS::ddsc)
# The generated C sources go into fpr_comms itself (the interface target that
# idlc_generate makes is not exportable); their header stays private.
get_target_property(fpr_comms_msgs_sources fpr_comms_msgs INTERFACE_SOURCES)
target_sources(fpr_comms PRIVATE ${fpr_comms_msgs_sources})
target_include_directories(fpr_comms PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(fpr_comms fpr_comms_msgs_generate)
