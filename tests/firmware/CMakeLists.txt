# Firmware unit tests (cross builds only): every tests/<module>/test_*.c is built as a
# Cortex-M image with the CMocka shim (sc_cmocka_shim.h, SC_FIRMWARE_TEST) and run under
# QEMU (the toolchain's CMAKE_CROSSCOMPILING_EMULATOR) as CTest `fw_<file name>`, which
# passes only on a `PASS` line with no fault, assertion or failed test.
#
# A module whose test needs more than its .c file adds tests/<module>/firmware.cmake.
# It is included once per test file of the module, after the image target exists, with
#   SC_FW_TARGET     the executable target (add sources, definitions, dependencies)
#   SC_FW_TEST       the CTest name (e.g. to set_tests_properties a longer TIMEOUT)
#   SC_FW_SOURCE     the test's .c file
#   SC_FW_MODULE     the module directory name
#   STARCAL_CATALOG_BLOB  the host-built catalogue blob passed to the cross configure
#                         (-DSTARCAL_CATALOG_BLOB=<path>), empty if none was given
# and may call starcal_fw_embed_file(<target> <file> <c_symbol>) to compile a binary file
# in as `const unsigned char <c_symbol>[]` plus `const size_t <c_symbol>_size`.
set(STARCAL_CATALOG_BLOB "" CACHE FILEPATH
    "Host-built catalogue blob for firmware tests (scripts/test.sh passes it)")

add_library(sc_cmocka_shim OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/sc_cmocka_shim.c)
target_include_directories(sc_cmocka_shim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
starcal_lib_warnings(sc_cmocka_shim)

# starcal_fw_embed_file(<target> <file> <c_symbol>): generate <c_symbol>.c from a binary
# file at build time (regenerated when the file changes) and add it to <target>.
function(starcal_fw_embed_file target file symbol)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embed/${symbol}.c)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${file} -DOUT=${out} -DSYMBOL=${symbol}
            -P ${PROJECT_SOURCE_DIR}/cmake/StarcalEmbed.cmake
    DEPENDS ${file} ${PROJECT_SOURCE_DIR}/cmake/StarcalEmbed.cmake
    COMMENT "Embedding ${file} as ${symbol}[]" VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()

file(GLOB SC_FW_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*/test_*.c)
list(SORT SC_FW_SOURCES)
foreach(SC_FW_SOURCE IN LISTS SC_FW_SOURCES)
  get_filename_component(stem ${SC_FW_SOURCE} NAME_WE)
  get_filename_component(mod_dir ${SC_FW_SOURCE} DIRECTORY)
  get_filename_component(SC_FW_MODULE ${mod_dir} NAME)
  set(SC_FW_TARGET fw_${stem})
  set(SC_FW_TEST fw_${stem})
  starcal_firmware_exe(${SC_FW_TARGET}
    SOURCES ${SC_FW_SOURCE} $<TARGET_OBJECTS:sc_cmocka_shim>
    DEFINES SC_FIRMWARE_TEST
    INCLUDES ${PROJECT_SOURCE_DIR}/tests/common ${CMAKE_CURRENT_SOURCE_DIR}
             ${PROJECT_SOURCE_DIR}/lib/src)
  starcal_firmware_add_test(${SC_FW_TEST} TARGET ${SC_FW_TARGET} TIMEOUT 120
    LABELS "unit;${SC_FW_MODULE}")
  if(EXISTS ${mod_dir}/firmware.cmake)
    include(${mod_dir}/firmware.cmake)
  endif()
endforeach()

# Bit-identity of host and firmware results (tests/golden).
include(${PROJECT_SOURCE_DIR}/tests/golden/firmware_golden.cmake)

# Firmware benchmarks: benchmarks/<module>/firmware.cmake fragments, each calling
# starcal_firmware_exe() and starcal_firmware_add_test(... ICOUNT) (port/cortex-m).
file(GLOB SC_FW_BENCH_FRAGMENTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/benchmarks/*/firmware.cmake)
list(SORT SC_FW_BENCH_FRAGMENTS)
foreach(frag IN LISTS SC_FW_BENCH_FRAGMENTS)
  include(${frag})
endforeach()
