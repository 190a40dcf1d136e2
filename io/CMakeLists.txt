# Files and devices: CSV, extrinsics, sequence datasets, image sources.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json 3 REQUIRED)

fpr_add_library(io
  SOURCES src/csv.cc src/extrinsics.cc src/sequence.cc src/image_source.cc
  PUBLIC_DEPS fpr::common fpr::vision opencv_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio)
target_include_directories(fpr_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
