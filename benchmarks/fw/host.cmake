# Host build of the end-to-end program (the reference the firmware image must equal; see
# firmware.cmake and RESULTS.md). Same source and generated dataset as fw_e2e.elf.
find_program(STARCAL_PYTHON3 python3 REQUIRED)
if(TARGET starcal_catalog_default_blob)
  include(${CMAKE_CURRENT_LIST_DIR}/fw_e2e_data.cmake)
  set(SC_FW_E2E_DATA_C ${CMAKE_CURRENT_BINARY_DIR}/fw_e2e/fw_e2e_dataset.c)
  sc_fw_e2e_dataset(${SC_FW_E2E_DATA_C})
  add_executable(fw_e2e_host ${CMAKE_CURRENT_LIST_DIR}/fw_e2e.c ${SC_FW_E2E_DATA_C})
  target_include_directories(fw_e2e_host PRIVATE ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(fw_e2e_host PRIVATE starcal starcal_catalog_default_blob m)
  set_target_properties(fw_e2e_host PROPERTIES C_EXTENSIONS OFF
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  starcal_lib_warnings(fw_e2e_host)
  # Accepted, and every parameter within 4 sigma of the independent simulator's truth.
  add_test(NAME fw_e2e_host
    COMMAND ${STARCAL_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/check_fw_e2e_truth.py
            --truth ${SC_FW_E2E_DATASET}/truth.json -- $<TARGET_FILE:fw_e2e_host>)
  set_tests_properties(fw_e2e_host PROPERTIES PASS_REGULAR_EXPRESSION "fw_e2e truth: PASS"
    TIMEOUT 60 LABELS "e2e;sensor")
endif()
# The host/firmware comparison itself: it must fail on a changed integer, a value beyond
# its tolerance or a missing key, and pass within tolerance.
add_test(NAME fw_e2e_compare_selftest
  COMMAND ${STARCAL_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/compare_fw_e2e.py --selftest)
set_tests_properties(fw_e2e_compare_selftest PROPERTIES
  PASS_REGULAR_EXPRESSION "selftest: PASS" TIMEOUT 30 LABELS "e2e")
