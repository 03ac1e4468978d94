# Cortex-M port for the QEMU mps2-an500 (M7) and mps2-an386 (M4F) boards.
#
# starcal_port        the starcal_port.h hooks (what libstarcal links; a flight project
#                     replaces it with its own).
# starcal_cm_runtime  startup code, vector table, fault handlers, stack high-water mark
#                     (sc_stack.h) and instruction counts (sc_icount.h), as objects so the
#                     vector table is always linked.
# starcal_firmware_exe(<name> SOURCES <files> [LIBS <targets>] [DEFINES <defs>]
#                      [INCLUDES <dirs>] [STACK_SIZE <bytes>])
#     a firmware image <name>.elf linked with libstarcal, the runtime and mps2.ld.
# starcal_firmware_add_test(<test-name> TARGET <exe> [ICOUNT] [TIMEOUT <s>]
#                           [LABELS <labels>] [PASS_REGEX <re>])
#     a CTest entry running the image under QEMU; ICOUNT adds -icount shift=7 (needed by
#     sc_icount.h). The test passes only if the output matches PASS_REGEX (default: a
#     line starting with PASS) and shows no fault, assertion or failed test. TIMEOUT
#     (default 300 s) is for the M7 and is multiplied by STARCAL_FW_TIMEOUT_SCALE (the
#     toolchain file: 1 for the M7, 5 for the M4F with software double).

add_library(starcal_port STATIC starcal_port_cm.c)
target_link_libraries(starcal_port PUBLIC starcal_port_headers)
target_include_directories(starcal_port PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
starcal_lib_warnings(starcal_port)

add_library(starcal_cm_runtime OBJECT startup.c sc_stack.c sc_icount.c)
target_include_directories(starcal_cm_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
starcal_lib_warnings(starcal_cm_runtime)

set(STARCAL_CM_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "port/cortex-m")
set(STARCAL_CM_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2.ld CACHE INTERNAL "mps2.ld")
set(STARCAL_FW_FAIL_REGEX "SC_FAULT|SC_ASSERT|\\[  FAILED  \\]" CACHE INTERNAL
    "Output that fails a firmware test")

function(starcal_firmware_exe name)
  cmake_parse_arguments(ARG "" "STACK_SIZE" "SOURCES;LIBS;DEFINES;INCLUDES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} $<TARGET_OBJECTS:starcal_cm_runtime>)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_include_directories(${name} PRIVATE ${STARCAL_CM_DIR} ${ARG_INCLUDES})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} starcal m)
  target_link_options(${name} PRIVATE -T${STARCAL_CM_LINKER_SCRIPT}
    -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map)
  if(ARG_STACK_SIZE)
    target_link_options(${name} PRIVATE -Wl,--defsym=__stack_size=${ARG_STACK_SIZE})
  endif()
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${STARCAL_CM_LINKER_SCRIPT})
endfunction()

function(starcal_firmware_add_test test_name)
  cmake_parse_arguments(ARG "ICOUNT" "TARGET;TIMEOUT;PASS_REGEX" "LABELS" ${ARGN})
  if(NOT ARG_TARGET)
    message(FATAL_ERROR "starcal_firmware_add_test(${test_name}): TARGET is required")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${STARCAL_FW_TIMEOUT_SCALE}")
  if(NOT ARG_PASS_REGEX)
    set(ARG_PASS_REGEX "(^|\n)PASS")
  endif()
  if(ARG_ICOUNT)
    add_test(NAME ${test_name} COMMAND ${STARCAL_TIMEOUT} ${ARG_TIMEOUT} ${STARCAL_QEMU}
      ${STARCAL_QEMU_ARGS} -icount shift=7 -kernel $<TARGET_FILE:${ARG_TARGET}>)
  else()
    # CMAKE_CROSSCOMPILING_EMULATOR (the toolchain file) runs it under QEMU.
    add_test(NAME ${test_name} COMMAND ${ARG_TARGET})
  endif()
  set_tests_properties(${test_name} PROPERTIES
    PASS_REGULAR_EXPRESSION "${ARG_PASS_REGEX}"
    FAIL_REGULAR_EXPRESSION "${STARCAL_FW_FAIL_REGEX}"
    TIMEOUT ${ARG_TIMEOUT}
    LABELS "firmware;qemu;${ARG_LABELS}")
endfunction()
