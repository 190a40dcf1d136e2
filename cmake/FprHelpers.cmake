# Helpers shared by every module's CMakeLists.txt.

# Warning flags for project code. Dependency headers come in as SYSTEM so their
# warnings never fail our build.
function(fpr_set_warnings target)
  # C++ only: the C that idlc generates is not ours to fix.
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow
    -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual>)
  if(FPR_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
  endif()
endfunction()

# fpr_add_library(<name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Builds library fpr_<name>, aliased fpr::<name>, with headers in <name>/include/fpr/<name>/.
function(fpr_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(fpr_${name} ${ARG_SOURCES})
  add_library(fpr::${name} ALIAS fpr_${name})
  set_target_properties(fpr_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME fpr_${name})
  target_include_directories(fpr_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(fpr_${name} PUBLIC cxx_std_20)
  target_link_libraries(fpr_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  fpr_set_warnings(fpr_${name})
  install(TARGETS fpr_${name} EXPORT fprTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# fpr_add_test(<name> SOURCES ... DEPS ... [LABELS ...] [TIMEOUT s] [RUN_SERIAL])
# One GoogleTest executable; each TEST becomes a ctest case. FPR_SOURCE_DIR points tests at data/.
# RUN_SERIAL: ctest runs its cases alone (real-time flights whose timing a
# second test on the two cores would disturb).
function(fpr_add_test name)
  cmake_parse_arguments(ARG "RUN_SERIAL" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE FPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FPR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  fpr_set_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # (An empty LABELS value would vanish from the property list and shift
  # the pairs after it: each property is added only when set.)
  set(properties TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    list(APPEND properties LABELS "${ARG_LABELS}")
  endif()
  if(ARG_RUN_SERIAL)
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()
