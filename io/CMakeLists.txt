# Files and devices: CSV, camera files (camera_info YAML, ViSP XML),
# extrinsics, sequence datasets, image sources.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json 3 REQUIRED)
find_package(VISP REQUIRED COMPONENTS visp_core)

fpr_add_library(io
  SOURCES src/csv.cc src/camera_io.cc src/visp_camera_xml.cc src/extrinsics.cc src/sequence.cc src/image_source.cc
          src/process.cc src/output.cc src/drone_config.cc src/metrics_json.cc
  PUBLIC_DEPS fpr::common fpr::vision opencv_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio ${VISP_LIBRARIES})
target_include_directories(fpr_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${VISP_INCLUDE_DIRS})
# ViSP 3.5's headers are not valid C++20 (see src/visp_camera_xml.h): the file
# that includes them is compiled as C++17, behind a C++17-clean internal header.
set_source_files_properties(src/visp_camera_xml.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
