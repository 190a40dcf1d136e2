# Synthetic camera data: the marker renderer, marker and flight image
# sequences, calibration views. No physics: vision and calibration tests and
# the vision benchmark link this without MuJoCo.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)

fpr_add_library(synth
  SOURCES src/marker_renderer.cc src/marker_sequence.cc src/flight_sequence.cc src/calibration_data.cc
  PUBLIC_DEPS fpr::model fpr::vision fpr::io opencv_core
  PRIVATE_DEPS opencv_imgproc)
target_include_directories(fpr_synth SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The renderer integrates every pixel of every frame; unoptimized it makes the
# image tests of a Debug build take minutes, so it is optimized in every build
# type (sanitizers still apply).
set_source_files_properties(src/marker_renderer.cc PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")
