# Cortex-M7 with the double-precision FPU, run under QEMU as the mps2-an500 board.
# Usage: cmake --preset m7   (or -DCMAKE_TOOLCHAIN_FILE=cmake/arm-cortex-m7.cmake)
set(STARCAL_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(STARCAL_QEMU_MACHINE mps2-an500)
# Firmware test timeouts are multiplied by this (the M7 is the reference).
set(STARCAL_FW_TIMEOUT_SCALE 1)
include(${CMAKE_CURRENT_LIST_DIR}/arm-cortex-m-common.cmake)
