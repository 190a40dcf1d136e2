find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(fpr-model fpr_model.cc)
target_link_libraries(fpr-model PRIVATE fpr::model fpr::vision CLI11::CLI11 nlohmann_json::nlohmann_json)
fpr_set_warnings(fpr-model)
install(TARGETS fpr-model RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-detect fpr_detect.cc)
target_link_libraries(fpr-detect PRIVATE fpr::vision fpr::io CLI11::CLI11 nlohmann_json::nlohmann_json)
fpr_set_warnings(fpr-detect)
install(TARGETS fpr-detect RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-synth-sequence fpr_synth_sequence.cc)
target_link_libraries(fpr-synth-sequence PRIVATE fpr::synth CLI11::CLI11)
fpr_set_warnings(fpr-synth-sequence)
install(TARGETS fpr-synth-sequence RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-replay fpr_replay.cc)
target_link_libraries(fpr-replay PRIVATE fpr::onboard fpr::io fpr::estimation CLI11::CLI11 nlohmann_json::nlohmann_json)
fpr_set_warnings(fpr-replay)
install(TARGETS fpr-replay RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-sim fpr_sim.cc)
target_link_libraries(fpr-sim PRIVATE fpr::sim fpr::io CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(fpr-sim PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-sim)
install(TARGETS fpr-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-study fpr_study.cc)
target_link_libraries(fpr-study PRIVATE fpr::sim fpr::io CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(fpr-study PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-study)
install(TARGETS fpr-study RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/fpr_plot_study.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fpr/scripts)

add_executable(fpr-report fpr_report.cc)
target_link_libraries(fpr-report PRIVATE fpr::common fpr::io CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(fpr-report PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-report)
install(TARGETS fpr-report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/fpr_plot_run.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fpr/scripts)
# What both plotting scripts import from their own folder.
install(FILES ${PROJECT_SOURCE_DIR}/scripts/fpr_plot_common.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fpr/scripts)

# The live window is ViSP's X11 display; ViSP 3.5's headers are not C++20, so
# live_display.cc is built as C++17 behind a plain header.
find_package(VISP REQUIRED COMPONENTS visp_core visp_gui)
find_package(X11 REQUIRED)
find_package(glog REQUIRED)
add_executable(fpr-calibrate fpr_calibrate.cc live_display.cc)
target_link_libraries(fpr-calibrate PRIVATE fpr::calib fpr::synth fpr::io CLI11::CLI11 opencv_imgcodecs glog::glog
  ${VISP_LIBRARIES} X11::X11)
target_include_directories(fpr-calibrate SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
set_source_files_properties(live_display.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
target_compile_definitions(fpr-calibrate PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-calibrate)
install(TARGETS fpr-calibrate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-drone fpr_drone.cc)
target_link_libraries(fpr-drone PRIVATE fpr::onboard fpr::comms fpr::io fpr::model CLI11::CLI11
  nlohmann_json::nlohmann_json opencv_imgproc)
fpr_set_warnings(fpr-drone)
install(TARGETS fpr-drone RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-teleop fpr_teleop.cc)
target_link_libraries(fpr-teleop PRIVATE fpr::comms fpr::control fpr::model fpr::io CLI11::CLI11)
fpr_set_warnings(fpr-teleop)
install(TARGETS fpr-teleop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-sitl fpr_sitl.cc)
target_link_libraries(fpr-sitl PRIVATE fpr::sitl fpr::comms fpr::io CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp)
target_compile_definitions(fpr-sitl PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-sitl)
# It starts its siblings: built with it.
add_dependencies(fpr-sitl fpr-drone fpr-teleop)
install(TARGETS fpr-sitl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(fpr-keys fpr_keys.cc)
target_link_libraries(fpr-keys PRIVATE fpr::comms fpr::io CLI11::CLI11)
fpr_set_warnings(fpr-keys)
install(TARGETS fpr-keys RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
