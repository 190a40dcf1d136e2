find_package(benchmark REQUIRED)

add_executable(fpr-bench-model model_bench.cc)
target_link_libraries(fpr-bench-model PRIVATE fpr::model fpr::sim benchmark::benchmark)
target_compile_definitions(fpr-bench-model PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-bench-model)

find_package(OpenCV 4 REQUIRED COMPONENTS core aruco)
find_package(VISP REQUIRED COMPONENTS visp_core visp_detection)

add_executable(fpr-bench-vision vision_bench.cc visp_baseline.cc)
target_link_libraries(fpr-bench-vision PRIVATE fpr::vision fpr::synth opencv_aruco apriltag::apriltag
  apriltag::apriltag-utils ${VISP_LIBRARIES} benchmark::benchmark)
target_include_directories(fpr-bench-vision SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
target_compile_definitions(fpr-bench-vision PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FPR_ARUCO_MIP_36H12_YAML="${FPR_ARUCO_MIP_36H12_YAML}")
# ViSP 3.5's headers are not valid C++20 (io/src/visp_camera_xml.h).
set_source_files_properties(visp_baseline.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
fpr_set_warnings(fpr-bench-vision)

add_executable(fpr-bench-estimation estimation_bench.cc)
target_link_libraries(fpr-bench-estimation PRIVATE fpr::estimation benchmark::benchmark)
fpr_set_warnings(fpr-bench-estimation)

add_executable(fpr-bench-control control_bench.cc)
target_link_libraries(fpr-bench-control PRIVATE fpr::control benchmark::benchmark)
target_compile_definitions(fpr-bench-control PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-bench-control)

add_executable(fpr-bench-sim sim_bench.cc)
target_link_libraries(fpr-bench-sim PRIVATE fpr::sim benchmark::benchmark)
target_compile_definitions(fpr-bench-sim PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-bench-sim)

add_executable(fpr-bench-comms comms_bench.cc)
target_link_libraries(fpr-bench-comms PRIVATE fpr::comms benchmark::benchmark)
fpr_set_warnings(fpr-bench-comms)

add_executable(fpr-bench-flight flight_bench.cc)
target_link_libraries(fpr-bench-flight PRIVATE fpr::onboard fpr::comms fpr::synth fpr::io benchmark::benchmark)
target_compile_definitions(fpr-bench-flight PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-bench-flight)

add_executable(fpr-bench-dds dds_bench.cc)
target_link_libraries(fpr-bench-dds PRIVATE fpr::comms fpr::io benchmark::benchmark)
fpr_set_warnings(fpr-bench-dds)
