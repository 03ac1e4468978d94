starcal_unit_test(test_gyro SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_gyro.c LABELS "gyro;firmware")

# Host test of propagation on datasets (the independent simulator's paper_sample in
# ${STARCAL_SAMPLES_DIR}, set by tests/CMakeLists.txt, and synthetic ones) and of the
# `starcal propagate` CLI.
if(TARGET starcal_cli AND EXISTS "${STARCAL_SAMPLES_DIR}/paper_sample/gyro.csv")
  add_executable(test_propagate ${CMAKE_CURRENT_LIST_DIR}/test_propagate.cpp)
  target_include_directories(test_propagate PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  target_link_libraries(test_propagate PRIVATE starcal starcal_host Eigen3::Eigen)
  starcal_host_warnings(test_propagate)
  add_test(NAME test_propagate COMMAND test_propagate $<TARGET_FILE:starcal_cli>
    ${STARCAL_SAMPLES_DIR} ${CMAKE_CURRENT_BINARY_DIR}/propagate_scratch)
  set_tests_properties(test_propagate PROPERTIES LABELS "host;gyro" TIMEOUT 120)
endif()
