find_package(benchmark REQUIRED)

add_executable(fpr-bench-model model_bench.cc)
target_link_libraries(fpr-bench-model PRIVATE fpr::model fpr::sim benchmark::benchmark)
target_compile_definitions(fpr-bench-model PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-bench-model)

find_package(OpenCV 4 REQUIRED COMPONENTS core aruco)

add_executable(fpr-bench-vision vision_bench.cc)
target_link_libraries(fpr-bench-vision PRIVATE fpr::vision fpr::sim opencv_aruco apriltag::apriltag
  apriltag::apriltag-utils benchmark::benchmark)
target_compile_definitions(fpr-bench-vision PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fpr_set_warnings(fpr-bench-vision)
