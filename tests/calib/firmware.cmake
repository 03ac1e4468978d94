# Firmware image of the calibration unit test: it includes calib_sim.h from this folder.
target_include_directories(${SC_FW_TARGET} PRIVATE ${PROJECT_SOURCE_DIR}/tests/calib)
# Fourteen calibrations: 28 s under QEMU on the M7 (default set: issue #8 asks the
# calibration unit tests to pass as firmware on mps2-an500); with software double on the
# M4F they take minutes: long there.
if(STARCAL_QEMU_MACHINE STREQUAL "mps2-an500")
  set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 600)
else()
  set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 3600 LABELS "unit;calib;firmware;long")
endif()
