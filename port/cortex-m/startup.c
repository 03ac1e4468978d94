// Startup code, vector table and fault handlers for the QEMU mps2 Cortex-M boards.
//
// Reset order: enable the FPU (CPACR) before any floating-point instruction, paint the
// stack for the high-water mark, copy .data from flash, zero .bss, open the semihosting
// handles (without initialise_monitor_handles nothing prints), then exit(main()).
// Every fault and every unexpected exception ends the run through semihosting SYS_EXIT
// with a failure code, so QEMU exits non-zero instead of hanging.
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sc_semihost.h"
#include "sc_stack.h"

extern int main(void);
extern void initialise_monitor_handles(void);

extern uint32_t __stack_top[];
extern uint32_t __data_start[];
extern uint32_t __data_end[];
extern uint32_t __data_load[];
extern uint32_t __bss_start[];
extern uint32_t __bss_end[];

__attribute__((noreturn)) void Reset_Handler(void);
__attribute__((noreturn)) void sc_reset_c(void);
__attribute__((noreturn)) void sc_fault_report(const uint32_t *frame, uint32_t exc);
void sc_default_handler(void);
void SysTick_Handler(void);

/** Called with main's return value before exit (the firmware test runner prints its
 * PASS line here). Weak: firmware without the runner just exits. */
__attribute__((weak)) void sc_firmware_on_exit(int rc);
__attribute__((weak)) void sc_firmware_on_exit(int rc)
{
    (void)rc;
}

__attribute__((naked, noreturn)) void Reset_Handler(void)
{
    __asm__ volatile(
        // CPACR |= CP10, CP11 full access (0xF << 20); DSB+ISB before the first FP op.
        "ldr r0, =0xE000ED88\n"
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n"
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        // Paint [__stack_bottom, sp) with the high-water pattern (nothing is pushed yet).
        "ldr r0, =__stack_bottom\n"
        "mov r1, sp\n"
        "ldr r2, =%c0\n"
        "1:\n"
        "cmp r0, r1\n"
        "bhs 2f\n"
        "str r2, [r0], #4\n"
        "b 1b\n"
        "2:\n"
        "b sc_reset_c\n"
        :
        : "i"(SC_STACK_PAINT));
}

void sc_reset_c(void)
{
    const size_t n_data = (size_t)((uintptr_t)__data_end - (uintptr_t)__data_start);
    const size_t n_bss = (size_t)((uintptr_t)__bss_end - (uintptr_t)__bss_start);
    (void)memcpy(__data_start, __data_load, n_data);
    (void)memset(__bss_start, 0, n_bss);
    initialise_monitor_handles();
    const int rc = main();
    (void)printf("stack high-water: %lu of %lu bytes\n", (unsigned long)sc_stack_high_water(),
                 (unsigned long)sc_stack_size());
    sc_firmware_on_exit(rc);
    exit(rc);
}

// ---- faults ------------------------------------------------------------------------------

static void put_hex(const char *label, uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    char buf[32];
    size_t n = 0u;
    while (label[n] != '\0' && n < 16u) {
        buf[n] = label[n];
        ++n;
    }
    buf[n++] = '0';
    buf[n++] = 'x';
    for (int s = 28; s >= 0; s -= 4) {
        buf[n++] = digits[(v >> (uint32_t)s) & 0xFu];
    }
    buf[n++] = '\n';
    buf[n] = '\0';
    sc_semihost_puts(buf);
}

// frame: the exception stack frame (r0-r3, r12, lr, pc, xpsr); exc: exception number.
__attribute__((noreturn)) void sc_fault_report(const uint32_t *frame, uint32_t exc)
{
    static const char *const names[] = {"?",        "reset",      "NMI",       "HardFault",
                                        "MemManage", "BusFault",   "UsageFault"};
    const volatile uint32_t *const cfsr = (const volatile uint32_t *)0xE000ED28u;
    const volatile uint32_t *const hfsr = (const volatile uint32_t *)0xE000ED2Cu;
    sc_semihost_puts("SC_FAULT: ");
    sc_semihost_puts(exc < 7u ? names[exc] : "unexpected exception");
    sc_semihost_puts("\n");
    put_hex("  exception ", exc);
    put_hex("  pc        ", frame[6]);
    put_hex("  lr        ", frame[5]);
    put_hex("  CFSR      ", *cfsr);
    put_hex("  HFSR      ", *hfsr);
    sc_semihost_exit_failure();
}

// Entry for every fault and unused vector: pick the stack the frame was pushed on and
// pass the active exception number (IPSR) to sc_fault_report.
__attribute__((naked)) void sc_default_handler(void)
{
    __asm__ volatile("tst lr, #4\n"
                     "ite eq\n"
                     "mrseq r0, msp\n"
                     "mrsne r0, psp\n"
                     "mrs r1, ipsr\n"
                     "b sc_fault_report\n");
}

void NMI_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void HardFault_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void MemManage_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void BusFault_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void UsageFault_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void SVC_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void DebugMon_Handler(void) __attribute__((weak, alias("sc_default_handler")));
void PendSV_Handler(void) __attribute__((weak, alias("sc_default_handler")));

typedef void (*sc_vector_t)(void);

// ARMv7-M vector table: initial SP, then exceptions 1..15, then 32 external interrupts
// (none is enabled; any that fires ends the run as an unexpected exception). SysTick is
// the instruction-count helper's wrap counter (sc_icount.c).
typedef struct {
    uint32_t *initial_sp;
    sc_vector_t exceptions[15];
    sc_vector_t irq[32];
} sc_vector_table_t;

#define SC_X4(h) h, h, h, h
#define SC_X32(h) SC_X4(h), SC_X4(h), SC_X4(h), SC_X4(h), SC_X4(h), SC_X4(h), SC_X4(h), SC_X4(h)

__attribute__((section(".isr_vector"), used)) static const sc_vector_table_t g_vectors = {
    __stack_top,
    {
        Reset_Handler,
        NMI_Handler,
        HardFault_Handler,
        MemManage_Handler,
        BusFault_Handler,
        UsageFault_Handler,
        sc_default_handler,
        sc_default_handler,
        sc_default_handler,
        sc_default_handler,
        SVC_Handler,
        DebugMon_Handler,
        sc_default_handler,
        PendSV_Handler,
        SysTick_Handler,
    },
    {SC_X32(sc_default_handler)},
};
