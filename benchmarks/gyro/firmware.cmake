# Cortex-M instruction counts of lib/gyro and lib/window (included by tests/firmware in
# cross builds), run under QEMU -icount shift=7.
starcal_firmware_exe(bench_gyro_fw SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_gyro_fw.c)
starcal_firmware_add_test(bench_gyro_fw TARGET bench_gyro_fw ICOUNT TIMEOUT 120
  LABELS "gyro;bench")
