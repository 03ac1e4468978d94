# Firmware unit tests (cross builds only): every tests/<module>/test_*.c is built as a
# Cortex-M image with the CMocka shim (sc_cmocka_shim.h, SC_FIRMWARE_TEST) and run under
# QEMU (the toolchain's CMAKE_CROSSCOMPILING_EMULATOR) as CTest `fw_<file name>`, which
# passes only on a `PASS` line with no fault, assertion or failed test.
#
# A module whose test needs more than its .c file adds tests/<module>/firmware.cmake.
# It is included once per test file of the module, after the image target exists, with
#   SC_FW_TARGET     the executable target (add sources, definitions, dependencies)
#   SC_FW_TEST       the CTest name (e.g. set_tests_properties(... TIMEOUT <s>); scale
#                    <s> by STARCAL_FW_TIMEOUT_SCALE like starcal_firmware_add_test does)
#   SC_FW_SOURCE     the test's .c file
#   SC_FW_MODULE     the module directory name
#   STARCAL_QEMU_MACHINE  the board, mps2-an500 (M7) or mps2-an386 (M4F), e.g. to label a
#                    test that is slow with software double `long` on the M4F only
#   STARCAL_CATALOG_BLOB  the host-built catalogue blob passed to the cross configure
#                         (-DSTARCAL_CATALOG_BLOB=<path>), empty if none was given
# and may call starcal_fw_embed_file(<target> <file> <c_symbol>) to compile a binary file
# in as `const uint8_t <c_symbol>[]` plus `const size_t <c_symbol>_len`.
set(STARCAL_CATALOG_BLOB "" CACHE FILEPATH
    "Host-built catalogue blob for firmware tests (scripts/test.sh passes it)")

add_library(sc_cmocka_shim OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/sc_cmocka_shim.c)
target_include_directories(sc_cmocka_shim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
starcal_lib_warnings(sc_cmocka_shim)

# starcal_fw_embed_file(<target> <file> <c_symbol>): compile a binary file into <target>
# as `const uint8_t <c_symbol>[]` and `const size_t <c_symbol>_len`, regenerated when the
# file changes. It uses the catalogue's embedding rule cmake/StarcalEmbedBlob.cmake
# (branch catalog) and exists wherever that file does.
include(StarcalEmbedBlob OPTIONAL RESULT_VARIABLE SC_HAVE_EMBED_BLOB)
if(SC_HAVE_EMBED_BLOB)
  function(starcal_fw_embed_file target file symbol)
    set(out ${CMAKE_CURRENT_BINARY_DIR}/embed/${target}/${symbol}.c)
    starcal_embed_blob(${out} ${file} ${symbol})
    target_sources(${target} PRIVATE ${out})
  endfunction()
endif()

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
  starcal_firmware_add_test(${SC_FW_TEST} TARGET ${SC_FW_TARGET} TIMEOUT 300
    LABELS "unit;${SC_FW_MODULE}")
  if(EXISTS ${mod_dir}/firmware.cmake)
    include(${mod_dir}/firmware.cmake)
  endif()
endforeach()

# The machinery's own failure paths: a failing assertion, a fault and the library's
# invariant hook must each end the run non-zero with their message and no PASS line.
string(REPLACE ";" "|" SC_FW_EMULATOR "${CMAKE_CROSSCOMPILING_EMULATOR}")
foreach(mode_expect IN ITEMS
    "1|assertions|FAILED  \\] fails_int.*FAILED  \\] fails_near.*2 of 3 test"
    "2|fault|SC_FAULT: HardFault"
    "3|port_assert|SC_ASSERT: starcal assertion failed: 1 \\+ 1 == 3")
  string(REPLACE "|" ";" parts "${mode_expect}")
  list(GET parts 0 mode)
  list(GET parts 1 what)
  list(GET parts 2 expect)
  starcal_firmware_exe(fw_selftest_${what}
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/selftest.c $<TARGET_OBJECTS:sc_cmocka_shim>
    DEFINES SC_FIRMWARE_TEST SC_SELFTEST_MODE=${mode}
    INCLUDES ${PROJECT_SOURCE_DIR}/tests/common ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME fw_selftest_${what}
    COMMAND ${CMAKE_COMMAND} "-DCMD=${SC_FW_EMULATOR}|$<TARGET_FILE:fw_selftest_${what}>"
            "-DEXPECT=${expect}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake)
  set_tests_properties(fw_selftest_${what} PROPERTIES TIMEOUT 60
    LABELS "firmware;qemu;port")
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

# Test-command budget (issue #2: the README's test command within 20 minutes on two
# cores). With software double, the M4F identification runs take minutes of QEMU time
# (bench_identify_fw 131 s, fw_test_identify 66 s against 12 s and 6 s on the M7) and
# repeat what the M7 runs check (the same C; the golden test holds M4F numerics to the
# host). They move to the long set on the M4F only: ctest --test-dir build/m4f -L long.
include(StarcalTestLabels)
if(STARCAL_FW_TIMEOUT_SCALE GREATER 1)
  starcal_label_long(bench_identify_fw fw_test_identify)
endif()
