fpr_add_library(estimation
  SOURCES src/relative_pose_measurement.cc src/relative_pose_filter.cc
  PUBLIC_DEPS fpr::common Eigen3::Eigen)
