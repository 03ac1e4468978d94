# Cortex-M7 instruction counts of the gyro-noise-aware ACF (QEMU -icount shift=7); long.
starcal_firmware_exe(bench_acfn_icount SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_acfn_icount.c
  INCLUDES ${PROJECT_SOURCE_DIR}/tests/calib)
starcal_firmware_add_test(bench_acfn_icount TARGET bench_acfn_icount ICOUNT TIMEOUT 3000
  LABELS "acfn;bench;long")
