# Firmware build of the gyro unit test (included by tests/firmware for each test_*.c of
# this module). test_gyro integrates ~250,000 samples (100 s spans on the M4F, whose
# double arithmetic is software: about 25 s of CPU under QEMU, several times that in wall
# time on a loaded host), so its QEMU run and its CTest get 300 s instead of 120 s.
if(SC_FW_SOURCE MATCHES "test_gyro\\.c$")
  set_target_properties(${SC_FW_TARGET} PROPERTIES CROSSCOMPILING_EMULATOR
    "${STARCAL_TIMEOUT};300;${STARCAL_QEMU};${STARCAL_QEMU_ARGS};-kernel")
  set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 300)
endif()
