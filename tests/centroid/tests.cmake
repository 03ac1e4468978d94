starcal_unit_test(test_centroid SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_centroid.c
  LABELS "centroid;firmware")
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
starcal_host_test(test_centroid_stats SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_centroid_stats.cpp
  LIBS opencv_core opencv_imgproc LABELS "centroid;opencv")
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
include(${PROJECT_SOURCE_DIR}/benchmarks/centroid/bench.cmake)
starcal_host_test(test_centroid_crb SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_centroid_crb.cpp
  LIBS opencv_core opencv_imgproc Eigen3::Eigen LABELS "centroid;opencv")
