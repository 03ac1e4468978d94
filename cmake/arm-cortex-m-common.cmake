# Shared part of the Cortex-M toolchain files (arm-cortex-m7.cmake, arm-cortex-m4f.cmake).
# The including file sets STARCAL_CPU_FLAGS (compiler CPU/FPU flags),
# STARCAL_QEMU_MACHINE (the QEMU board that runs the firmware tests) and
# STARCAL_FW_TIMEOUT_SCALE (factor on firmware test timeouts) first.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

find_program(CMAKE_C_COMPILER arm-none-eabi-gcc REQUIRED)
find_program(CMAKE_AR arm-none-eabi-ar REQUIRED)
find_program(CMAKE_RANLIB arm-none-eabi-ranlib REQUIRED)
find_program(STARCAL_ARM_SIZE arm-none-eabi-size REQUIRED)
find_program(STARCAL_ARM_NM arm-none-eabi-nm REQUIRED)
# No executable can run on the build host, so compiler checks build a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# -ffp-contract=off: no fused multiply-add, so results are bit-identical to the host
# (strict C11 implies it; stated so that a GNU-mode consumer gets it too).
# -fno-math-errno: sqrt becomes the FPU instruction instead of a libm call.
set(CMAKE_C_FLAGS_INIT
    "${STARCAL_CPU_FLAGS} -ffp-contract=off -fno-math-errno -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "${STARCAL_CPU_FLAGS}")
# Firmware images link newlib-nano with semihosting (rdimon) and their own startup code
# (port/cortex-m); -u _printf_float or %g prints nothing.
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "${STARCAL_CPU_FLAGS} --specs=nano.specs --specs=rdimon.specs -nostartfiles -u _printf_float -Wl,--gc-sections")

if(NOT CMAKE_BUILD_TYPE)
  # Without a build type there is no -O at all.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type")
endif()

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Every add_test(NAME .. COMMAND <firmware.elf>) runs under QEMU; `timeout` stops a hung
# guest even if the fault handler never runs (CTest's TIMEOUT is the second guard).
find_program(STARCAL_QEMU qemu-system-arm REQUIRED)
find_program(STARCAL_TIMEOUT timeout REQUIRED)
# A last guard against a hung guest; each CTest entry has its own (scaled) TIMEOUT below it.
math(EXPR STARCAL_QEMU_TIMEOUT_S "600 * ${STARCAL_FW_TIMEOUT_SCALE}")
set(STARCAL_QEMU_ARGS -M ${STARCAL_QEMU_MACHINE} -nographic -monitor none
    -semihosting-config enable=on,target=native)
set(CMAKE_CROSSCOMPILING_EMULATOR
    ${STARCAL_TIMEOUT} ${STARCAL_QEMU_TIMEOUT_S} ${STARCAL_QEMU} ${STARCAL_QEMU_ARGS} -kernel)
