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
