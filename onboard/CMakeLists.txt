fpr_add_library(onboard
  SOURCES src/relative_pose_estimator.cc src/drone_node.cc src/flight_supervisor.cc
  PUBLIC_DEPS fpr::common fpr::vision fpr::estimation fpr::control Eigen3::Eigen opencv_core)
