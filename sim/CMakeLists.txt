# Debian's mujoco target lists /usr/include/libqhull_r in its include path, so
# libqhull-dev must be installed for the generate step (DEPS.md).
find_package(mujoco 2.2 REQUIRED)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)

fpr_add_library(sim
  SOURCES src/mjcf.cc src/flight_world.cc src/px4_vehicle.cc src/simulation.cc src/scenario.cc src/message_bus.cc src/mujoco_model.cc src/marker_renderer.cc src/marker_sequence.cc src/flight_sequence.cc src/calibration_data.cc
  PUBLIC_DEPS fpr::model fpr::control fpr::onboard fpr::vision fpr::io mujoco::mujoco opencv_core
  PRIVATE_DEPS opencv_imgproc)
target_include_directories(fpr_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# The renderer integrates every pixel of every frame; unoptimized it makes the
# image tests of a Debug build take minutes, so it is optimized in every build
# type (sanitizers still apply).
set_source_files_properties(src/marker_renderer.cc PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")
