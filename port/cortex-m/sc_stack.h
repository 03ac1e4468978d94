/**
 * @file sc_stack.h
 * @brief Measured stack high-water mark of Cortex-M firmware (port/cortex-m).
 *
 * The reset handler paints the whole stack region (`__stack_bottom` .. `__stack_top`
 * of mps2.ld) with SC_STACK_PAINT before anything runs; the high-water mark is the
 * depth of the deepest word that no longer holds the paint. Every firmware image built
 * with starcal_firmware_exe() prints it after main returns ("stack high-water: N bytes").
 */
#ifndef SC_STACK_H
#define SC_STACK_H

#include <stdint.h>

/** The word the reset handler paints the stack with. */
#define SC_STACK_PAINT 0xC5AC5AC5u

/** @brief Deepest stack use since reset [bytes], from the top of the stack region. */
uint32_t sc_stack_high_water(void);

/** @brief Size of the stack region [bytes] (mps2.ld __stack_size). */
uint32_t sc_stack_size(void);

/**
 * @brief Re-paint the unused part of the stack (below the current stack pointer) so the
 * next sc_stack_high_water() measures only what runs after this call, e.g. one library
 * entry point. Returns the current depth [bytes], to subtract from the later reading.
 */
uint32_t sc_stack_repaint(void);

#endif
