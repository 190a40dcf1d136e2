find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)

fpr_add_library(calib
  SOURCES src/hand_eye.cc
  PUBLIC_DEPS fpr::common fpr::vision Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres opencv_core opencv_calib3d)
target_include_directories(fpr_calib SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
