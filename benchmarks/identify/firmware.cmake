# Cortex-M instruction counts of lib/identify (QEMU -icount shift=7), on the real onboard
# catalogue: needs the host-built blob (-DSTARCAL_CATALOG_BLOB=<path> at the cross
# configure; see RESULTS.md).
if(STARCAL_CATALOG_BLOB)
  starcal_firmware_exe(bench_identify_fw SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_identify_fw.c)
  starcal_fw_embed_file(bench_identify_fw ${STARCAL_CATALOG_BLOB} sc_catalog_blob)
  starcal_firmware_add_test(bench_identify_fw TARGET bench_identify_fw ICOUNT TIMEOUT 1800
    LABELS "identify;bench")
endif()
