# Host benchmarks and the accuracy-curve tool of lib/centroid (included from
# tests/centroid/tests.cmake; built, not run by CTest). See benchmarks/centroid/RESULTS.md.
add_executable(bench_centroid ${CMAKE_CURRENT_LIST_DIR}/bench_centroid.cpp)
target_link_libraries(bench_centroid PRIVATE starcal opencv_core opencv_imgproc)
starcal_host_warnings(bench_centroid)
add_executable(centroid_accuracy ${CMAKE_CURRENT_LIST_DIR}/centroid_accuracy.cpp)
target_link_libraries(centroid_accuracy PRIVATE starcal opencv_core opencv_imgproc opencv_imgcodecs)
starcal_host_warnings(centroid_accuracy)
