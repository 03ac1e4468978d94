# Firmware run of the identification unit test: lost-in-space solves (and frames without a
# solution, which run the search to its caps) take seconds each under QEMU; this test's
# QEMU run gets 900 s instead of STARCAL_QEMU_TIMEOUT_S.
if(SC_FW_SOURCE MATCHES "test_identify.c$")
  set_target_properties(${SC_FW_TARGET} PROPERTIES CROSSCOMPILING_EMULATOR
    "${STARCAL_TIMEOUT};900;${STARCAL_QEMU};${STARCAL_QEMU_ARGS};-kernel")
  set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 960)
endif()
