# Firmware images of the acfn tests. test_acfn_calib runs ~ten calibrations of 225 frames:
# 19 s under QEMU on the M7 (default set: issue #11 asks its unit tests to pass as
# firmware on mps2-an500); minutes with the M4F's software double: long there.
if(SC_FW_TEST STREQUAL "fw_test_acfn_calib")
  if(STARCAL_QEMU_MACHINE STREQUAL "mps2-an500")
    set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 600)
  else()
    set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 3600 LABELS "unit;acfn;firmware;long")
  endif()
endif()
