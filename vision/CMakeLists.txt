find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)

find_package(VISP REQUIRED COMPONENTS visp_core visp_vision visp_detection visp_io)

fpr_add_library(vision
  SOURCES src/camera_model.cc src/camera_io.cc src/visp_camera_xml.cc src/marker.cc src/corner_refinement.cc
          src/marker_detector.cc src/marker_pose.cc src/visp_apriltag.cc
  # cv::Mat is the image type of the public API.
  PUBLIC_DEPS fpr::common Eigen3::Eigen opencv_core
  PRIVATE_DEPS ${OpenCV_LIBS} ${VISP_LIBRARIES} apriltag::apriltag apriltag::apriltag-utils)
target_include_directories(fpr_vision SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${VISP_INCLUDE_DIRS})
# ViSP 3.5's headers are not valid C++20 (see src/visp_camera_xml.h): the files
# that include them are compiled as C++17, behind C++17-clean internal headers.
set_source_files_properties(src/visp_camera_xml.cc src/visp_apriltag.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
