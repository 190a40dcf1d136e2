cmake_minimum_required(VERSION 3.25)
project(fpr VERSION 0.1.0 DESCRIPTION "Vision-based decentralized estimation and control of flying parallel robots"
  LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FPR_BUILD_TESTS "Build the unit and integration tests" ON)
option(FPR_BUILD_BENCH "Build the Google Benchmark harnesses" ON)
# Off for a user's build (the release preset, a plain `cmake -B build`): a
# newer or older compiler's new warning must never stop it. The developers'
# presets (dev, check, asan), and so CI, turn it on.
option(FPR_WARNINGS_AS_ERRORS "Treat warnings in project code as errors (the dev, check and asan presets)" OFF)
# The programs (apps/) and SITL's library; the fuzz preset builds only the
# libraries its targets parse with.
option(FPR_BUILD_APPS "Build the programs (fpr-sim, fpr-drone, ...) and the SITL library" ON)
# libFuzzer targets (tests/fuzz): clang only (the fuzz preset).
option(FPR_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(FprHelpers)
include(GNUInstallDirs)

# Binaries land in one folder so the README and tests can name them.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # Relocatable: paths under the source tree are hashed relative to it and
  # the build folder is not hashed, so a second clone (CI's fresh clone, a
  # worktree) hits what the first one compiled; otherwise every clone's
  # absolute paths made each one a cold build.
  set(fpr_ccache ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=true
                 ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${fpr_ccache})
  set(CMAKE_C_COMPILER_LAUNCHER ${fpr_ccache})
endif()

# Dependencies (all Debian 12 packages, installed by scripts/setup).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
# Found once here: apriltag's exported config fails when found again in a
# second directory after ViSP has defined part of it.
find_package(apriltag REQUIRED)

if(FPR_BUILD_TESTS OR FPR_BUILD_FUZZ)
  enable_testing()
endif()
if(FPR_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Modules, in dependency order (README.md, Layout).
add_subdirectory(common)
add_subdirectory(model)
add_subdirectory(vision)
add_subdirectory(io)
add_subdirectory(estimation)
add_subdirectory(control)
add_subdirectory(onboard)
add_subdirectory(comms)
add_subdirectory(calib)
add_subdirectory(synth)
add_subdirectory(sim)
if(FPR_BUILD_APPS)
  add_subdirectory(sitl)
  add_subdirectory(apps)
endif()

if(FPR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(FPR_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(FPR_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installable, exported package: find_package(fpr) then link fpr::model.
include(CMakePackageConfigHelpers)
install(EXPORT fprTargets NAMESPACE fpr:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fpr)
configure_package_config_file(cmake/fprConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/fprConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fpr)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/fprConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/fprConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/fprConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fpr)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fpr)
