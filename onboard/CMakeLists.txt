fpr_add_library(onboard
  SOURCES src/relative_pose_estimator.cc
  PUBLIC_DEPS fpr::common fpr::vision fpr::estimation Eigen3::Eigen opencv_core)
