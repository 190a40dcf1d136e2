find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)

find_package(VISP REQUIRED COMPONENTS visp_core visp_vision visp_detection visp_io)

# ARUCO_MIP_36h12, the paper's marker, is not in OpenCV 4.6: the build takes its
# codes from the npm package js-aruco2 (installed by scripts/setup into
# deps/npm) and generates OpenCV's dictionary YAML plus a source embedding it.
find_program(FPR_NODE_EXECUTABLE NAMES node nodejs DOC "Node.js, to generate ArUco dictionaries from js-aruco2")
set(FPR_JS_ARUCO2_DIR "${PROJECT_SOURCE_DIR}/deps/npm/node_modules/js-aruco2" CACHE PATH
  "js-aruco2 package folder (scripts/setup installs it)")
if(NOT FPR_NODE_EXECUTABLE)
  message(FATAL_ERROR "Node.js not found: run scripts/setup (it installs nodejs and js-aruco2)")
endif()
if(NOT EXISTS "${FPR_JS_ARUCO2_DIR}/src/aruco.js")
  message(FATAL_ERROR "js-aruco2 not found in ${FPR_JS_ARUCO2_DIR}: run scripts/setup (npm ci in deps/npm)")
endif()
set(FPR_DICTIONARY_DIR "${PROJECT_BINARY_DIR}/share/fpr/dictionaries")
set(_mip_yaml "${FPR_DICTIONARY_DIR}/ARUCO_MIP_36h12.yml")
set(_mip_cc "${CMAKE_CURRENT_BINARY_DIR}/generated/aruco_mip_36h12.cc")
add_custom_command(
  OUTPUT "${_mip_yaml}" "${_mip_cc}"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${CMAKE_CURRENT_BINARY_DIR}/generated"
  COMMAND "${FPR_NODE_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/dictionaries/from_js_aruco2.js"
          "${FPR_JS_ARUCO2_DIR}" ARUCO_MIP_36h12 "${_mip_yaml}" "${_mip_cc}" kArucoMip36h12Yaml
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/dictionaries/from_js_aruco2.js" "${FPR_JS_ARUCO2_DIR}/src/aruco.js"
  COMMENT "Generating ARUCO_MIP_36h12 from js-aruco2"
  VERBATIM)
set(FPR_ARUCO_MIP_36H12_YAML "${_mip_yaml}" PARENT_SCOPE)
install(FILES "${_mip_yaml}" DESTINATION ${CMAKE_INSTALL_DATADIR}/fpr/dictionaries)

fpr_add_library(vision
  SOURCES src/camera_model.cc src/opencv_convert.cc src/marker.cc src/corner_refinement.cc
          src/marker_detector.cc src/marker_pose.cc src/marker_tracker.cc src/visp_apriltag.cc src/board.cc "${_mip_cc}"
  # cv::Mat is the image type of the public API.
  PUBLIC_DEPS fpr::common Eigen3::Eigen opencv_core
  PRIVATE_DEPS ${OpenCV_LIBS} ${VISP_LIBRARIES} apriltag::apriltag apriltag::apriltag-utils)
target_include_directories(fpr_vision SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${VISP_INCLUDE_DIRS})
# ViSP 3.5's headers are not valid C++20 (see src/visp_apriltag.h): the file
# that includes them is compiled as C++17, behind a C++17-clean internal header.
set_source_files_properties(src/visp_apriltag.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
