# Robustness (issue #10, docs/robustness.md).
# test_robustness: the bad-input matrix through starcal_sensor on paper_sample and the
#   default catalogue; every row checks the status and that the installed model is kept;
#   single-bit flips of the calibration and catalogue blobs.
if(TARGET starcal_catalog_default AND TARGET starcal_host)
  add_executable(test_robustness ${CMAKE_CURRENT_LIST_DIR}/test_robustness.cpp)
  target_link_libraries(test_robustness PRIVATE starcal starcal_host starcal_catalog_default)
  starcal_host_warnings(test_robustness)
  add_test(NAME test_robustness COMMAND test_robustness ${STARCAL_SAMPLES_DIR}/paper_sample)
  set_tests_properties(test_robustness PROPERTIES LABELS "host;robustness" TIMEOUT 300)
endif()

# The CLI's dataset reader on hostile files: exit 2 with a message naming the file.
add_test(NAME test_cli_bad_input
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_cli_bad_input.py
          $<TARGET_FILE:starcal_cli> ${STARCAL_SAMPLES_DIR} ${CMAKE_CURRENT_BINARY_DIR}/robust_cli_scratch)
set_tests_properties(test_cli_bad_input PROPERTIES LABELS "cli;robustness" TIMEOUT 600)

# Determinism: two calibrate runs give bit-identical report.json / sensor_calibrated.json.
add_test(NAME test_determinism
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_determinism.py
          $<TARGET_FILE:starcal_cli> ${STARCAL_SAMPLES_DIR}/paper_sample
          ${CMAKE_CURRENT_BINARY_DIR}/robust_determinism_scratch)
set_tests_properties(test_determinism PROPERTIES LABELS "cli;robustness" TIMEOUT 600)

# One integration run under valgrind memcheck: any error or definite leak fails it.
# (Skipped under ASan builds, where valgrind cannot run.)
find_program(STARCAL_VALGRIND valgrind)
if(STARCAL_VALGRIND AND NOT STARCAL_SANITIZE)
  # Exit 0 or 1 (accepted or not) pass; 99 is a memcheck error, 2 bad input, signals crash.
  add_test(NAME test_valgrind_calibrate
    COMMAND sh -c "\"$0\" --tool=memcheck --error-exitcode=99 --leak-check=full \
--errors-for-leak-kinds=definite \"$1\" calibrate \"$2\" --out \"$3\" \
--no-plots --quiet; rc=$?; echo \"exit $rc\"; [ $rc -eq 0 ] || [ $rc -eq 1 ]"
            ${STARCAL_VALGRIND} $<TARGET_FILE:starcal_cli> ${STARCAL_SAMPLES_DIR}/paper_sample
            ${CMAKE_CURRENT_BINARY_DIR}/robust_valgrind_out)
  set_tests_properties(test_valgrind_calibrate PROPERTIES LABELS "valgrind;robustness"
    TIMEOUT 900)
endif()
