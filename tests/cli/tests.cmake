# The calibrate/evaluate CLI end to end on the independent simulator's paper_sample.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME test_calibrate_cli
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_calibrate_cli.py
          $<TARGET_FILE:starcal_cli> ${STARCAL_SAMPLES_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_scratch)
set_tests_properties(test_calibrate_cli PROPERTIES LABELS "cli;integration" TIMEOUT 600)
