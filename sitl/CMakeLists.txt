# Software in the loop: the simulator as the world of the real flight
# programs (fpr-sitl). The simulated PX4s speak MAVLink 2 with comms' codec;
# the world is sim's.
fpr_add_library(sitl
  SOURCES src/simulated_px4.cc src/sitl_run.cc
  PUBLIC_DEPS fpr::common fpr::comms fpr::control fpr::model fpr::sim fpr::io fpr::vision Eigen3::Eigen)
