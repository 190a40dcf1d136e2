fpr_add_library(estimation
  SOURCES src/relative_pose_measurement.cc src/relative_pose_filter.cc src/reconstruction.cc src/consistency.cc
  PUBLIC_DEPS fpr::common fpr::model Eigen3::Eigen)
