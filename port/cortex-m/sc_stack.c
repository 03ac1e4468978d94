// Stack painting high-water mark (see sc_stack.h).
#include "sc_stack.h"

#include <stddef.h>

extern uint32_t __stack_bottom[];
extern uint32_t __stack_top[];

uint32_t sc_stack_size(void)
{
    return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)__stack_bottom);
}

uint32_t sc_stack_high_water(void)
{
    const uint32_t n_words = sc_stack_size() / 4u;
    const volatile uint32_t *w = __stack_bottom;
    uint32_t i = 0u;
    while (i < n_words && w[i] == SC_STACK_PAINT) {
        ++i;
    }
    return (n_words - i) * 4u;
}

uint32_t sc_stack_repaint(void)
{
    uint32_t here = 0u;
    // The address of a local is the current depth to within this frame; leave 64 bytes
    // below it untouched for the remainder of this function.
    const uintptr_t sp = (uintptr_t)&here;
    volatile uint32_t *w = __stack_bottom;
    const uintptr_t stop = sp - 64u;
    for (size_t i = 0u; (uintptr_t)&w[i] < stop; ++i) {
        w[i] = SC_STACK_PAINT;
    }
    here = (uint32_t)((uintptr_t)__stack_top - sp);
    return here;
}
