starcal_unit_test(test_calib SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib.c LABELS "calib;firmware")
find_package(Ceres QUIET)
if(Ceres_FOUND)
  starcal_host_test(test_calib_ceres SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib_ceres.cpp
    LIBS Ceres::ceres LABELS "calib;ceres")
  target_include_directories(test_calib_ceres PRIVATE ${CMAKE_CURRENT_LIST_DIR}
    ${PROJECT_SOURCE_DIR}/benchmarks/calib)
endif()
# Timing tools, not tests: not built in the sanitizer build (their Ceres compiles cost
# ~110 s of CPU in the test command and ctest runs neither).
if(NOT STARCAL_SANITIZE)
  include(${PROJECT_SOURCE_DIR}/benchmarks/calib/calib_bench.cmake)
endif()
if(TARGET starcal_catalog_default AND TARGET starcal_host AND EXISTS /work/shared/samples/paper_sample)
  starcal_host_test(test_calib_samples SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib_samples.cpp
    LIBS starcal_host starcal_catalog_default LABELS "calib;samples")
endif()
