# Host half of the bit-identity check: golden_host prints every battery result as exact
# bits; the build writes them to <build>/golden/golden_host.txt (the file the cross
# builds compare their QEMU output with, see firmware_golden.cmake), and CTest checks that
# a fresh run reproduces the file bit for bit.
include(${CMAKE_CURRENT_LIST_DIR}/golden_sources.cmake)
add_executable(golden_host ${SC_GOLDEN_SOURCES})
target_include_directories(golden_host PRIVATE ${SC_GOLDEN_INCLUDES} ${CMOCKA_INCLUDE_DIRS})
target_link_libraries(golden_host PRIVATE starcal m)
set(STARCAL_GOLDEN_OUTPUT ${SC_GOLDEN_GEN_DIR}/golden_host.txt)
add_custom_command(OUTPUT ${STARCAL_GOLDEN_OUTPUT}
  COMMAND ${STARCAL_PYTHON3} ${SC_GOLDEN_COMPARE} --write ${STARCAL_GOLDEN_OUTPUT}
          -- $<TARGET_FILE:golden_host>
  DEPENDS golden_host ${SC_GOLDEN_COMPARE}
  COMMENT "Writing the host golden output ${STARCAL_GOLDEN_OUTPUT}" VERBATIM)
add_custom_target(golden_host_output ALL DEPENDS ${STARCAL_GOLDEN_OUTPUT})
add_test(NAME golden_host_reproducible
  COMMAND ${STARCAL_PYTHON3} ${SC_GOLDEN_COMPARE} --expected ${STARCAL_GOLDEN_OUTPUT}
          -- $<TARGET_FILE:golden_host>)
set_tests_properties(golden_host_reproducible PROPERTIES LABELS "golden;math;camera" TIMEOUT 60)
