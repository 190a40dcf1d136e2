find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)

fpr_add_library(calib
  SOURCES src/hand_eye.cc src/intrinsics.cc
  # cv::Mat is in the public API (the coverage map).
  PUBLIC_DEPS fpr::common fpr::vision Eigen3::Eigen opencv_core
  PRIVATE_DEPS Ceres::ceres opencv_imgproc opencv_calib3d)
target_include_directories(fpr_calib SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
