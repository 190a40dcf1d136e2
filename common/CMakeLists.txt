fpr_add_library(common
  SOURCES src/config.cc src/files.cc src/pose.cc src/time.cc
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
