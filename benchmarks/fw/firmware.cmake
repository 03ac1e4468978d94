# The whole on-board pipeline as a Cortex-M image (included by tests/firmware in cross
# builds): fw_e2e.elf links the library, the default catalogue (the host-built blob,
# -DSTARCAL_CATALOG_BLOB) and paper_sample frames compiled in as C arrays, runs under
# QEMU -icount shift=7 and must print the same result as the host build of the same
# source (fw_e2e_host, benchmarks/fw/host.cmake) to 1e-9 relative (compare_fw_e2e.py).
if(STARCAL_CATALOG_BLOB)
  include(${CMAKE_CURRENT_LIST_DIR}/fw_e2e_data.cmake)
  set(SC_FW_E2E_DATA_C ${CMAKE_CURRENT_BINARY_DIR}/fw_e2e/fw_e2e_dataset.c)
  sc_fw_e2e_dataset(${SC_FW_E2E_DATA_C})
  starcal_firmware_exe(fw_e2e SOURCES ${CMAKE_CURRENT_LIST_DIR}/fw_e2e.c ${SC_FW_E2E_DATA_C}
    DEFINES SC_FW_E2E_FIRMWARE INCLUDES ${CMAKE_CURRENT_LIST_DIR})
  set_target_properties(fw_e2e PROPERTIES C_EXTENSIONS OFF)
  starcal_lib_warnings(fw_e2e)
  starcal_fw_embed_file(fw_e2e ${STARCAL_CATALOG_BLOB} starcal_default_catalog_blob)

  set(STARCAL_FW_E2E_HOST_EXE ${PROJECT_SOURCE_DIR}/build/host-release/bin/fw_e2e_host
      CACHE FILEPATH "fw_e2e_host built by a host build of the same sources")
  math(EXPR SC_FW_E2E_TIMEOUT "240 * ${STARCAL_FW_TIMEOUT_SCALE}")
  # On the M4F only, compare_fw_e2e.py --board m4f allows doubles within 1e-9 relative
  # (its soft-double subtraction, see tests/golden/golden_softdouble.c).
  set(SC_FW_E2E_BOARD_ARGS "")
  if(STARCAL_QEMU_MACHINE STREQUAL "mps2-an386")
    set(SC_FW_E2E_BOARD_ARGS --board m4f)
  endif()
  add_test(NAME fw_e2e_host_equal
    COMMAND ${STARCAL_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/compare_fw_e2e.py
            --timeout ${SC_FW_E2E_TIMEOUT} ${SC_FW_E2E_BOARD_ARGS}
            --host ${STARCAL_FW_E2E_HOST_EXE}
            --firmware ${STARCAL_TIMEOUT} ${SC_FW_E2E_TIMEOUT} ${STARCAL_QEMU} ${STARCAL_QEMU_ARGS}
                       -icount shift=7 -kernel $<TARGET_FILE:fw_e2e>)
  set_tests_properties(fw_e2e_host_equal PROPERTIES TIMEOUT ${SC_FW_E2E_TIMEOUT}
    PASS_REGULAR_EXPRESSION "fw_e2e: host and firmware agree"
    FAIL_REGULAR_EXPRESSION "${STARCAL_FW_FAIL_REGEX}"
    LABELS "firmware;e2e;qemu;sensor")
  if(STARCAL_QEMU_MACHINE STREQUAL "mps2-an386")
    # Cortex-M4F: double precision in software, several times the M7's ~40 s.
    set_tests_properties(fw_e2e_host_equal PROPERTIES LABELS "firmware;e2e;qemu;sensor;long")
  endif()
endif()
