# Firmware benchmark of lib/centroid (included by tests/firmware/CMakeLists.txt in cross
# builds): instructions per pixel under QEMU -icount shift=7.
starcal_firmware_exe(bench_centroid_fw SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_centroid_fw.c)
starcal_firmware_add_test(bench_centroid_fw TARGET bench_centroid_fw ICOUNT TIMEOUT 300
  LABELS "centroid;bench")
