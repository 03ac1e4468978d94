# cmake -DCMD="<emulator|args|...|firmware.elf>" -DEXPECT=<regex> -P expect_failure.cmake
# Passes when the firmware exits non-zero, its output matches EXPECT and it never prints a
# PASS line: the firmware machinery's failure paths work (tests/firmware/selftest.c).
string(REPLACE "|" ";" cmd "${CMD}")
execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
message("${all}")
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a failing exit code, got 0")
endif()
if(NOT all MATCHES "${EXPECT}")
  message(FATAL_ERROR "output does not match '${EXPECT}'")
endif()
if(all MATCHES "(^|\n)PASS")
  message(FATAL_ERROR "a failing firmware printed a PASS line")
endif()
message("expected failure seen (exit code ${rc})")
