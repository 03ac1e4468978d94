// ARM semihosting calls used by the Cortex-M port (QEMU -semihosting-config
// enable=on,target=native). Only the two operations the port needs without stdio.
#ifndef SC_SEMIHOST_H
#define SC_SEMIHOST_H

#include <stdint.h>

#define SC_SEMIHOST_SYS_WRITE0 0x04u
#define SC_SEMIHOST_SYS_EXIT 0x18u
// SYS_EXIT reasons (32-bit ARM passes the reason itself in r1): QEMU exits 0 for
// ApplicationExit and 1 for anything else.
#define SC_SEMIHOST_ADP_APPLICATION_EXIT 0x20026u
#define SC_SEMIHOST_ADP_RUNTIME_ERROR 0x20023u

static inline uint32_t sc_semihost_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/** Write a NUL-terminated string to the host's stdout (no stdio, no allocation). */
static inline void sc_semihost_puts(const char *s)
{
    (void)sc_semihost_call(SC_SEMIHOST_SYS_WRITE0, s);
}

/** End the emulation with a failure exit code (QEMU exits 1). */
__attribute__((noreturn)) static inline void sc_semihost_exit_failure(void)
{
    for (;;) {
        (void)sc_semihost_call(SC_SEMIHOST_SYS_EXIT,
                               (const void *)(uintptr_t)SC_SEMIHOST_ADP_RUNTIME_ERROR);
    }
}

#endif
