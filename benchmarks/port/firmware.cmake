# Firmware benchmarks of the port (included by tests/firmware/CMakeLists.txt in cross
# builds): the instruction-count helper's calibration, run with -icount shift=7.
starcal_firmware_exe(bench_icount SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_icount.c)
starcal_firmware_add_test(bench_icount TARGET bench_icount ICOUNT TIMEOUT 60
  LABELS "port;bench")
# Instruction counts of the lib kernels (numbers in benchmarks/port/RESULTS.md).
starcal_firmware_exe(bench_kernels SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_kernels.c)
starcal_firmware_add_test(bench_kernels TARGET bench_kernels ICOUNT TIMEOUT 60
  LABELS "port;bench")
