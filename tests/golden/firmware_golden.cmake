# Cross half of the bit-identity check (included by tests/firmware/CMakeLists.txt): the
# golden program as firmware under QEMU must print exactly the host's lines. The host
# file comes from a host build (scripts/test.sh builds host-release first and passes
# -DSTARCAL_GOLDEN_HOST_OUTPUT); the test fails, never skips, when it is missing.
include(${CMAKE_CURRENT_LIST_DIR}/golden_sources.cmake)
set(STARCAL_GOLDEN_HOST_OUTPUT ${PROJECT_SOURCE_DIR}/build/host-release/golden/golden_host.txt
    CACHE FILEPATH "golden_host.txt written by a host build of the same sources")
starcal_firmware_exe(fw_golden SOURCES ${SC_GOLDEN_SOURCES}
  DEFINES SC_FIRMWARE_TEST
  INCLUDES ${SC_GOLDEN_INCLUDES} ${PROJECT_SOURCE_DIR}/tests/firmware)
# On the M4F only, compare_golden.py --board m4f tolerates its KNOWN_M4F_1ULP list.
set(SC_GOLDEN_BOARD_ARGS "")
if(STARCAL_QEMU_MACHINE STREQUAL "mps2-an386")
  set(SC_GOLDEN_BOARD_ARGS --board m4f)
endif()
add_test(NAME golden_bit_identical
  COMMAND ${STARCAL_PYTHON3} ${SC_GOLDEN_COMPARE} --expected ${STARCAL_GOLDEN_HOST_OUTPUT}
          ${SC_GOLDEN_BOARD_ARGS} -- ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:fw_golden>)
set_tests_properties(golden_bit_identical PROPERTIES
  LABELS "golden;firmware;qemu;math;camera" TIMEOUT 120)
