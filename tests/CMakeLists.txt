# Tests, one file per public header where it has code to test, grouped by
# module in dependency order (README.md, Layout). Each TEST is a ctest case.

add_library(fpr_test_support STATIC support/random_robot.cc support/command.cc)
target_link_libraries(fpr_test_support PUBLIC fpr::model GTest::gtest)
target_compile_definitions(fpr_test_support PUBLIC FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FPR_BINARY_DIR="${PROJECT_BINARY_DIR}")
fpr_set_warnings(fpr_test_support)
add_library(fpr_test_vision_support STATIC support/marker_scenes.cc)
target_link_libraries(fpr_test_vision_support PUBLIC fpr_test_support fpr::vision fpr::io)
fpr_set_warnings(fpr_test_vision_support)

find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d videoio)

# ---- common
fpr_add_test(common_pose_test SOURCES common/pose_test.cc DEPS fpr::common)
fpr_add_test(common_config_test SOURCES common/config_test.cc DEPS fpr::common)
fpr_add_test(common_time_test SOURCES common/time_test.cc DEPS fpr::common)
fpr_add_test(common_error_test SOURCES common/error_test.cc DEPS fpr::common)

# ---- model (eq. 1-8)
# The model and common sources compiled again with EIGEN_RUNTIME_NO_MALLOC (and
# assertions on in every build type), so that any Eigen heap allocation inside
# them aborts while the test forbids allocation.
get_target_property(_common_sources fpr_common SOURCES)
get_target_property(_model_sources fpr_model SOURCES)
list(TRANSFORM _common_sources PREPEND "${PROJECT_SOURCE_DIR}/common/")
list(TRANSFORM _model_sources PREPEND "${PROJECT_SOURCE_DIR}/model/")
fpr_add_test(model_robot_description_test SOURCES model/robot_description_test.cc DEPS fpr_test_support)
fpr_add_test(model_robot_model_test SOURCES model/robot_model_test.cc DEPS fpr_test_support)
fpr_add_test(model_no_allocation_test
  SOURCES model/no_allocation_test.cc support/random_robot.cc ${_common_sources} ${_model_sources}
  DEPS Eigen3::Eigen yaml-cpp)
target_include_directories(model_no_allocation_test PRIVATE
  ${PROJECT_SOURCE_DIR}/common/include ${PROJECT_SOURCE_DIR}/model/include)
target_compile_definitions(model_no_allocation_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(model_no_allocation_test PRIVATE -UNDEBUG)

# ---- vision
fpr_add_test(vision_camera_model_test SOURCES vision/camera_model_test.cc DEPS fpr::vision fpr::io ${OpenCV_LIBS})
target_include_directories(vision_camera_model_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
fpr_add_test(vision_opencv_convert_test SOURCES vision/opencv_convert_test.cc DEPS fpr::vision fpr_test_vision_support ${OpenCV_LIBS})
target_include_directories(vision_opencv_convert_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
fpr_add_test(vision_marker_detector_test SOURCES vision/marker_detector_test.cc
  DEPS fpr::synth fpr_test_vision_support opencv_imgcodecs)
# ARUCO_MIP_36h12 against js-aruco2's own detector (run with Node.js).
fpr_add_test(vision_aruco_mip_test SOURCES vision/aruco_mip_test.cc
  DEPS fpr::synth fpr_test_vision_support opencv_imgcodecs nlohmann_json::nlohmann_json)
target_compile_definitions(vision_aruco_mip_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_JS_ARUCO2_DIR="${FPR_JS_ARUCO2_DIR}" FPR_ARUCO_MIP_36H12_YAML="${FPR_ARUCO_MIP_36H12_YAML}")
fpr_add_test(vision_marker_pose_test SOURCES vision/marker_pose_test.cc DEPS fpr::synth fpr::vision)
fpr_add_test(vision_real_images_test SOURCES vision/real_images_test.cc DEPS fpr::vision opencv_imgcodecs)
fpr_add_test(vision_occlusion_test SOURCES vision/occlusion_test.cc DEPS fpr::synth fpr_test_vision_support)
fpr_add_test(vision_family_sweep_test SOURCES vision/family_sweep_test.cc DEPS fpr::synth fpr_test_vision_support)
fpr_add_test(vision_board_test SOURCES vision/board_test.cc DEPS fpr::vision fpr::synth)
fpr_add_test(vision_marker_test SOURCES vision/marker_test.cc DEPS fpr::vision)
fpr_add_test(vision_corner_refinement_test SOURCES vision/corner_refinement_test.cc DEPS fpr::synth fpr_test_vision_support)
fpr_add_test(vision_marker_tracker_test SOURCES vision/marker_tracker_test.cc DEPS fpr::synth fpr_test_vision_support)

# ---- io
fpr_add_test(io_process_test SOURCES io/process_test.cc DEPS fpr::io fpr_test_support)
fpr_add_test(io_metrics_json_test SOURCES io/metrics_json_test.cc DEPS fpr::io)
fpr_add_test(io_drone_config_test SOURCES io/drone_config_test.cc DEPS fpr::io fpr::synth fpr_test_support)
fpr_add_test(io_camera_io_test SOURCES io/camera_io_test.cc DEPS fpr::io fpr_test_vision_support)
fpr_add_test(io_csv_test SOURCES io/csv_test.cc DEPS fpr::io fpr_test_vision_support opencv_imgcodecs opencv_videoio)
fpr_add_test(io_extrinsics_test SOURCES io/extrinsics_test.cc DEPS fpr::io fpr_test_vision_support opencv_imgcodecs opencv_videoio)
fpr_add_test(io_sequence_test SOURCES io/sequence_test.cc DEPS fpr::io fpr_test_vision_support opencv_imgcodecs opencv_videoio)
fpr_add_test(io_image_source_test SOURCES io/image_source_test.cc DEPS fpr::io fpr_test_vision_support opencv_imgcodecs opencv_videoio)

# ---- estimation (eq. 14-26)
fpr_add_test(estimation_relative_pose_measurement_test SOURCES estimation/relative_pose_measurement_test.cc DEPS fpr::estimation)
fpr_add_test(estimation_relative_pose_filter_test SOURCES estimation/relative_pose_filter_test.cc DEPS fpr::estimation)
fpr_add_test(estimation_consistency_test SOURCES estimation/consistency_test.cc DEPS fpr::estimation)
fpr_add_test(estimation_reconstruction_test SOURCES estimation/reconstruction_test.cc DEPS fpr::estimation fpr_test_support)

# ---- control (eq. 9-12, 27-30)
get_target_property(_control_sources fpr_control SOURCES)
list(TRANSFORM _control_sources PREPEND "${PROJECT_SOURCE_DIR}/control/")
get_target_property(_estimation_sources fpr_estimation SOURCES)
list(TRANSFORM _estimation_sources PREPEND "${PROJECT_SOURCE_DIR}/estimation/")
fpr_add_test(control_interaction_vs_mujoco_test SOURCES control/interaction_vs_mujoco_test.cc
  DEPS fpr::control fpr::sim fpr_test_support)
fpr_add_test(control_impedance_controller_test SOURCES control/impedance_controller_test.cc DEPS fpr::control fpr_test_support)
fpr_add_test(control_thrust_command_test SOURCES control/thrust_command_test.cc DEPS fpr::control fpr_test_support)
fpr_add_test(control_network_faults_test SOURCES control/network_faults_test.cc DEPS fpr::control fpr_test_support)
fpr_add_test(control_centralized_controller_test SOURCES control/centralized_controller_test.cc DEPS fpr::control)
fpr_add_test(control_drone_agent_test SOURCES control/drone_agent_test.cc DEPS fpr::control fpr_test_support)
fpr_add_test(control_wrench_observer_test SOURCES control/wrench_observer_test.cc DEPS fpr::control fpr_test_support)
fpr_add_test(control_teleop_reference_test SOURCES control/teleop_reference_test.cc DEPS fpr::control fpr_test_support)
fpr_add_test(control_no_allocation_test
  SOURCES control/no_allocation_test.cc support/random_robot.cc ${_common_sources} ${_model_sources}
    ${_estimation_sources} ${_control_sources}
  DEPS Eigen3::Eigen yaml-cpp)
target_include_directories(control_no_allocation_test PRIVATE
  ${PROJECT_SOURCE_DIR}/common/include ${PROJECT_SOURCE_DIR}/model/include
  ${PROJECT_SOURCE_DIR}/estimation/include ${PROJECT_SOURCE_DIR}/control/include)
target_compile_definitions(control_no_allocation_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(control_no_allocation_test PRIVATE -UNDEBUG)

# ---- comms
fpr_add_test(comms_mavlink_frame_test SOURCES comms/mavlink_frame_test.cc DEPS fpr::comms fpr::io)
target_compile_definitions(comms_mavlink_frame_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_NPM_MODULES="${PROJECT_SOURCE_DIR}/deps/npm/node_modules")
fpr_add_test(comms_mavlink_messages_test SOURCES comms/mavlink_messages_test.cc DEPS fpr::comms fpr::io)
target_compile_definitions(comms_mavlink_messages_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_NPM_MODULES="${PROJECT_SOURCE_DIR}/deps/npm/node_modules")
fpr_add_test(comms_mavlink_signing_test SOURCES comms/mavlink_signing_test.cc DEPS fpr::comms fpr::io)
target_compile_definitions(comms_mavlink_signing_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_NPM_MODULES="${PROJECT_SOURCE_DIR}/deps/npm/node_modules")
fpr_add_test(comms_link_test SOURCES comms/link_test.cc DEPS fpr::comms)
fpr_add_test(comms_clock_mapping_test SOURCES comms/clock_mapping_test.cc DEPS fpr::comms)
fpr_add_test(comms_px4_client_test SOURCES comms/px4_client_test.cc DEPS fpr::comms)
# The DDS tests' other process (drone 1), and the tests that start it.
add_executable(fpr_test_dds_peer comms/dds_peer.cc)
target_link_libraries(fpr_test_dds_peer PRIVATE fpr::comms fpr::io)
fpr_set_warnings(fpr_test_dds_peer)
find_package(CycloneDDS 0.10 REQUIRED)
fpr_add_test(comms_dds_test SOURCES comms/dds_test.cc DEPS fpr::comms fpr::io CycloneDDS::ddsc fpr_test_support)
target_compile_definitions(comms_dds_test PRIVATE FPR_DDS_PEER="$<TARGET_FILE:fpr_test_dds_peer>")
add_dependencies(comms_dds_test fpr_test_dds_peer)
# A plain Cyclone writer of drone 1's zeta in XCDR1 or XCDR2 (the XCDR2 guard's test).
add_executable(fpr_test_dds_raw_writer comms/dds_raw_writer.cc)
target_link_libraries(fpr_test_dds_raw_writer PRIVATE fpr::comms fpr::io CycloneDDS::ddsc)
target_include_directories(fpr_test_dds_raw_writer PRIVATE ${PROJECT_SOURCE_DIR}/comms/src ${PROJECT_BINARY_DIR}/comms)
fpr_set_warnings(fpr_test_dds_raw_writer)
target_compile_definitions(comms_dds_test PRIVATE FPR_DDS_RAW_WRITER="$<TARGET_FILE:fpr_test_dds_raw_writer>")
add_dependencies(comms_dds_test fpr_test_dds_raw_writer)
add_executable(fpr_test_dds_intruder comms/dds_intruder.cc)
target_link_libraries(fpr_test_dds_intruder PRIVATE fpr::comms fpr::io)
fpr_set_warnings(fpr_test_dds_intruder)
fpr_add_test(comms_dds_security_test SOURCES comms/dds_security_test.cc DEPS fpr::comms fpr::io fpr_test_support)
target_compile_definitions(comms_dds_security_test PRIVATE FPR_DDS_INTRUDER="$<TARGET_FILE:fpr_test_dds_intruder>")
add_dependencies(comms_dds_security_test fpr_test_dds_intruder)
fpr_add_test(comms_px4_offboard_test SOURCES comms/px4_offboard_test.cc DEPS fpr::comms fpr::io
  nlohmann_json::nlohmann_json)
target_compile_definitions(comms_px4_offboard_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_NPM_MODULES="${PROJECT_SOURCE_DIR}/deps/npm/node_modules")
add_dependencies(comms_px4_offboard_test fpr-keys)

# ---- onboard
fpr_add_test(onboard_relative_pose_estimator_test SOURCES onboard/relative_pose_estimator_test.cc
  DEPS fpr::onboard fpr::synth fpr_test_vision_support)
fpr_add_test(onboard_drone_node_test SOURCES onboard/drone_node_test.cc
  DEPS fpr::onboard fpr::synth fpr_test_vision_support)
fpr_add_test(onboard_flight_supervisor_test SOURCES onboard/flight_supervisor_test.cc DEPS fpr::onboard)

# ---- calib
# Label prebuilt-ceres: the binary links Debian's static libceres.a, whose
# Eigen instantiations were compiled without ASan; under ASan Eigen switches
# to its own aligned allocator (Memory.h: not with __SANITIZE_ADDRESS__), and
# the linker mixes the two, so the asan test preset (which excludes this
# label) would report a heap overflow in any Eigen free of such a binary. The
# other builds use one allocator throughout.
# ViSP's vpHandEyeCalibration and calibration are the independent references
# (C++17 files: its headers are not C++20). Found here, after the targets
# above: ViSP's config sets CMAKE_CXX_STANDARD to 17 for targets created later.
find_package(VISP REQUIRED COMPONENTS visp_core visp_vision)
fpr_add_test(calib_hand_eye_test SOURCES calib/hand_eye_test.cc calib/visp_hand_eye.cc
  DEPS fpr::calib fpr::synth ${VISP_LIBRARIES} opencv_calib3d LABELS prebuilt-ceres)
target_include_directories(calib_hand_eye_test SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
set_source_files_properties(calib/visp_hand_eye.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
fpr_add_test(calib_intrinsics_test SOURCES calib/intrinsics_test.cc calib/visp_calibration.cc
  DEPS fpr::calib fpr::synth ${VISP_LIBRARIES})
target_include_directories(calib_intrinsics_test SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
set_source_files_properties(calib/visp_calibration.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")

# ---- synth
fpr_add_test(synth_marker_renderer_test SOURCES synth/marker_renderer_test.cc DEPS fpr::synth)
fpr_add_test(synth_marker_sequence_test SOURCES synth/marker_sequence_test.cc
  DEPS fpr::synth fpr_test_vision_support opencv_imgcodecs)
fpr_add_test(synth_flight_sequence_test SOURCES synth/flight_sequence_test.cc
  DEPS fpr::synth fpr_test_vision_support opencv_imgcodecs)

# ---- sim (MuJoCo)
fpr_add_test(sim_dynamics_vs_mujoco_test SOURCES sim/dynamics_vs_mujoco_test.cc DEPS fpr::sim fpr_test_support)
fpr_add_test(sim_statics_vs_mujoco_test SOURCES sim/statics_vs_mujoco_test.cc DEPS fpr::sim fpr_test_support)
fpr_add_test(sim_closed_loop_test SOURCES sim/closed_loop_test.cc DEPS fpr::sim fpr_test_support)
fpr_add_test(sim_flight_world_test SOURCES sim/flight_world_test.cc DEPS fpr::sim fpr_test_support)
fpr_add_test(sim_message_bus_test SOURCES sim/message_bus_test.cc DEPS fpr::sim)
fpr_add_test(sim_scenario_test SOURCES sim/scenario_test.cc DEPS fpr::sim fpr_test_support)
fpr_add_test(sim_scenario_run_test SOURCES sim/scenario_run_test.cc DEPS fpr::sim fpr_test_support)
fpr_add_test(sim_realism_test SOURCES sim/realism_test.cc DEPS fpr::sim fpr_test_support)

# ---- apps: the commands as a user runs them
fpr_add_test(apps_fpr_model_cli_test SOURCES apps/fpr_model_cli_test.cc
  DEPS fpr_test_support nlohmann_json::nlohmann_json)
add_dependencies(apps_fpr_model_cli_test fpr-model)
fpr_add_test(apps_fpr_keys_cli_test SOURCES apps/fpr_keys_cli_test.cc DEPS fpr_test_support)
add_dependencies(apps_fpr_keys_cli_test fpr-keys)
fpr_add_test(apps_fpr_detect_cli_test SOURCES apps/fpr_detect_cli_test.cc
  DEPS fpr_test_support fpr::synth fpr::vision opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(apps_fpr_detect_cli_test fpr-detect fpr-synth-sequence)
target_compile_definitions(apps_fpr_detect_cli_test PRIVATE FPR_ARUCO_MIP_36H12_YAML="${FPR_ARUCO_MIP_36H12_YAML}")
fpr_add_test(apps_fpr_replay_cli_test SOURCES apps/fpr_replay_cli_test.cc DEPS fpr_test_support nlohmann_json::nlohmann_json)
add_dependencies(apps_fpr_replay_cli_test fpr-replay fpr-synth-sequence)
fpr_add_test(apps_fpr_sim_cli_test SOURCES apps/fpr_sim_cli_test.cc DEPS fpr_test_support nlohmann_json::nlohmann_json)
add_dependencies(apps_fpr_sim_cli_test fpr-sim)
fpr_add_test(apps_fpr_study_cli_test SOURCES apps/fpr_study_cli_test.cc DEPS fpr_test_support fpr::io)
add_dependencies(apps_fpr_study_cli_test fpr-study fpr-sim)
fpr_add_test(apps_fpr_sim_experiments_test SOURCES apps/fpr_sim_experiments_test.cc DEPS fpr_test_support nlohmann_json::nlohmann_json)
add_dependencies(apps_fpr_sim_experiments_test fpr-sim)
fpr_add_test(apps_fpr_report_cli_test SOURCES apps/fpr_report_cli_test.cc DEPS fpr_test_support nlohmann_json::nlohmann_json)
add_dependencies(apps_fpr_report_cli_test fpr-sim fpr-report)
# Hostile input, one suite per class of defect (the programs by argument vector).
fpr_add_test(apps_fpr_drone_test SOURCES apps/fpr_drone_test.cc
  DEPS fpr::onboard fpr::comms fpr::io fpr_test_support nlohmann_json::nlohmann_json TIMEOUT 400)
target_include_directories(apps_fpr_drone_test PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_compile_definitions(apps_fpr_drone_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_NPM_MODULES="${PROJECT_SOURCE_DIR}/deps/npm/node_modules")
add_dependencies(apps_fpr_drone_test fpr-drone fpr-teleop fpr-synth-sequence)
fpr_add_test(apps_fpr_teleop_test SOURCES apps/fpr_teleop_test.cc DEPS fpr::comms fpr::io fpr_test_support)
add_dependencies(apps_fpr_teleop_test fpr-teleop)
fpr_add_test(apps_hostile_input_test SOURCES apps/hostile_input_test.cc
  DEPS fpr_test_support fpr::io fpr::comms nlohmann_json::nlohmann_json)
target_compile_definitions(apps_hostile_input_test PRIVATE FPR_NODE_EXECUTABLE="${FPR_NODE_EXECUTABLE}"
  FPR_NPM_MODULES="${PROJECT_SOURCE_DIR}/deps/npm/node_modules")
add_dependencies(apps_hostile_input_test fpr-sim fpr-report fpr-replay fpr-synth-sequence fpr-calibrate fpr-model fpr-detect fpr-keys fpr-sitl fpr-drone fpr-teleop fpr-study)
fpr_add_test(apps_fpr_calibrate_cli_test SOURCES apps/fpr_calibrate_cli_test.cc
  DEPS fpr_test_support fpr::io fpr::vision opencv_imgcodecs opencv_imgproc opencv_videoio LABELS prebuilt-ceres)
add_dependencies(apps_fpr_calibrate_cli_test fpr-calibrate)

# ---- package: find_package(fpr) from a separate project against an installed copy
add_test(NAME package_find_package_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/check_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          "${CMAKE_CXX_FLAGS}" "${CMAKE_EXE_LINKER_FLAGS}")
set_tests_properties(package_find_package_consumer PROPERTIES TIMEOUT 300 LABELS package)

# ---- scripts
# The README's two commands and .ci/run say the same thing (and CI builds every preset the README names).
add_test(NAME scripts_readme_commands_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/readme_commands_test.sh
  ${PROJECT_SOURCE_DIR})
# The plotting script's angle unwrapping (Debian's python3, which has matplotlib).
add_test(NAME scripts_fpr_plot_run_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/fpr_plot_run_test.py)
# Both plotting scripts on bad input and on a full disk: one line naming the file and key, exit 2.
add_test(NAME scripts_fpr_plot_errors_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/fpr_plot_errors_test.py)

# ---- sitl
fpr_add_test(sitl_simulated_px4_test SOURCES sitl/simulated_px4_test.cc DEPS fpr::sitl)
fpr_add_test(sitl_run_test SOURCES sitl/sitl_run_test.cc DEPS fpr::sitl fpr_test_support)
fpr_add_test(apps_fpr_sitl_test SOURCES apps/fpr_sitl_test.cc
  DEPS fpr::comms fpr::io fpr_test_support nlohmann_json::nlohmann_json TIMEOUT 400 RUN_SERIAL)
add_dependencies(apps_fpr_sitl_test fpr-sitl fpr-drone fpr-teleop)
