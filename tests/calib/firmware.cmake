# Firmware image of the calibration unit test: it includes calib_sim.h from this folder.
target_include_directories(${SC_FW_TARGET} PRIVATE ${PROJECT_SOURCE_DIR}/tests/calib)
# Fourteen calibrations under QEMU take minutes on a shared host: long.
set_tests_properties(${SC_FW_TEST} PROPERTIES TIMEOUT 3600 LABELS "unit;calib;firmware;long")
