# Firmware images of the acfn tests. test_acfn_calib runs ~ten calibrations of 225 frames
# under QEMU (minutes on a shared host): long. test_acfn stays in the default set.
if(SC_FW_TEST STREQUAL "fw_test_acfn_calib")
  set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 3600 LABELS "unit;acfn;firmware;long")
endif()
