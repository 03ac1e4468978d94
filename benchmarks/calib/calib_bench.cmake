# Calibration benchmarks (host, C++, need Ceres). Included from tests/calib/tests.cmake so
# that they build without a benchmarks/CMakeLists.txt; not CTest tests.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  foreach(b bench_calib_speed bench_calib_mc)
    if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/${b}.cpp)
      add_executable(${b} ${CMAKE_CURRENT_LIST_DIR}/${b}.cpp)
      target_include_directories(${b} PRIVATE ${CMAKE_CURRENT_LIST_DIR}
        ${PROJECT_SOURCE_DIR}/tests/calib)
      target_link_libraries(${b} PRIVATE starcal Ceres::ceres)
      target_compile_options(${b} PRIVATE -O2)
    endif()
  endforeach()
endif()
