// Golden battery probing the targets' double arithmetic itself: 1 - x for x in
// [2^-33, 2^-32) (exponent difference 33, result renormalised by one bit). On the
// Cortex-M4F under QEMU 7.2 (software double: libgcc __aeabi_dsub of arm-none-eabi-gcc
// 12.2.1) this subtraction was measured not correctly rounded for 23 of 40 random x
// (1 ulp), while 1 + x, 1.5 +- x and 1 - x at every other exponent 1..60 were right. It
// is the cause of the M4F gyro residue (q_exp's series 1 - a^2/2 with a^2 ~ 2^-33);
// compare_golden.py lists these keys in KNOWN_M4F_1ULP. Host and M7 (hardware double)
// must be bit-identical.
#include "golden.h"
#include "sc_test.h"

void sc_golden_battery_softdouble(void);

// volatile: the compiler must not fold the subtractions at build time.
static volatile double g_x[3] = {0x1.21f7203c963b7p-33, 0x1.5p-33, 0x1.0000000000001p-33};

void sc_golden_battery_softdouble(void)
{
    char key[64];
    for (unsigned i = 0; i < 3u; ++i) {
        sc_golden_f64(sc_golden_key(key, "one_minus_2m33", i), 1.0 - g_x[i]);
    }
}
