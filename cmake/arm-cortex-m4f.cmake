# Cortex-M4F (single-precision FPU: double is software), run under QEMU as mps2-an386.
# Usage: cmake --preset m4f  (or -DCMAKE_TOOLCHAIN_FILE=cmake/arm-cortex-m4f.cmake)
set(STARCAL_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(STARCAL_QEMU_MACHINE mps2-an386)
# Firmware test timeouts are multiplied by this: software double makes double-heavy
# tests 5-10x slower than on the M7 (fw_test_gyro: 9 s M7, 63 s M4F of CPU).
set(STARCAL_FW_TIMEOUT_SCALE 5)
include(${CMAKE_CURRENT_LIST_DIR}/arm-cortex-m-common.cmake)
