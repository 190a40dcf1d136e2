# A downstream project: finds the installed fpr package and links fpr::model.
cmake_minimum_required(VERSION 3.25)
project(fpr_consumer LANGUAGES C CXX)
find_package(fpr 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE fpr::model)
