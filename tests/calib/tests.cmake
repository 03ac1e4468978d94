starcal_unit_test(test_calib SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib.c LABELS "calib;firmware")
find_package(Ceres QUIET)
if(Ceres_FOUND)
  starcal_host_test(test_calib_ceres SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib_ceres.cpp
    LIBS Ceres::ceres LABELS "calib;ceres")
  target_include_directories(test_calib_ceres PRIVATE ${CMAKE_CURRENT_LIST_DIR}
    ${PROJECT_SOURCE_DIR}/benchmarks/calib)
endif()
include(${PROJECT_SOURCE_DIR}/benchmarks/calib/calib_bench.cmake)
