# The calibrate/evaluate CLI end to end on the independent simulator's paper_sample.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME test_calibrate_cli
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_calibrate_cli.py
          $<TARGET_FILE:starcal_cli> ${STARCAL_SAMPLES_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_scratch)
set_tests_properties(test_calibrate_cli PROPERTIES LABELS "cli;integration" TIMEOUT 600)

# Apparent-direction corrections (CONVENTIONS §5: ground site refraction, velocity.csv)
# applied by calibrate, on noise-free simulated data, with controls that strip them.
add_test(NAME test_apparent_cli
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_apparent_cli.py
          $<TARGET_FILE:starcal_cli> ${PROJECT_SOURCE_DIR}/tests/sim/data
          ${CMAKE_CURRENT_BINARY_DIR}/apparent_scratch)
set_tests_properties(test_apparent_cli PROPERTIES LABELS "cli;integration" TIMEOUT 600)
