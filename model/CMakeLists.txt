fpr_add_library(model
  SOURCES src/robot_description.cc src/robot_model.cc src/statics.cc
  PUBLIC_DEPS fpr::common Eigen3::Eigen)
