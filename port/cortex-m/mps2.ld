/* Memory layout of the QEMU mps2-an500 (Cortex-M7) and mps2-an386 (Cortex-M4F) boards:
 * 4 MiB of code memory at 0x00000000 and 4 MiB of data RAM at 0x20000000 on both.
 * .data is copied from flash and .bss zeroed by the reset handler (startup.c); the heap
 * (newlib's stdio buffers in test firmware only; lib/ never allocates) grows up from
 * `end`; .bss gets its load address in RAM (AT> RAM): placed after .data's load address
 * in flash, its zero fill would reach past the 4 MiB of code memory once .text + .data +
 * .bss exceed 4 MiB, and QEMU then loads nothing (a lockup at reset, PC 0). The stack
 * sits at the top of RAM, __stack_size bytes (default 256 KiB, override with
 * -Wl,--defsym=__stack_size=N), and is painted at reset for the high-water mark. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)

__stack_size = DEFINED(__stack_size) ? __stack_size : 0x40000;
__stack_top = ORIGIN(RAM) + LENGTH(RAM);
__stack_bottom = __stack_top - __stack_size;

SECTIONS
{
    .isr_vector ORIGIN(FLASH) :
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text :
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(8);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > FLASH

    .data : ALIGN(8)
    {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(8);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(8)
    {
        __bss_start = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end = .;
    } > RAM AT> RAM

    end = .;
    _end = .;

    ASSERT(end <= __stack_bottom, "static data and stack do not fit in RAM")
}
