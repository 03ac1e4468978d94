# Cortex-M7 instruction counts of the calibration (QEMU -icount shift=7); long.
starcal_firmware_exe(bench_calib_icount SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_calib_icount.c
  INCLUDES ${PROJECT_SOURCE_DIR}/tests/calib)
starcal_firmware_add_test(bench_calib_icount TARGET bench_calib_icount ICOUNT TIMEOUT 3000
  LABELS "calib;bench;long")
