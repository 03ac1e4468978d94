// Cortex-M port of starcal_port.h for the QEMU mps2 boards: an invariant violation
// prints through semihosting (no stdio, no allocation) and ends the run with a failure
// exit code. A flight port would log the location and reset instead.
#include "starcal_port.h"

#include <stddef.h>

#include "sc_semihost.h"

static void put_int(int v)
{
    char buf[12];
    size_t n = sizeof buf;
    buf[--n] = '\0';
    unsigned u = (v < 0) ? 0u - (unsigned)v : (unsigned)v;
    do {
        buf[--n] = (char)('0' + (char)(u % 10u));
        u /= 10u;
    } while (u != 0u && n > 1u);
    if (v < 0 && n > 0u) {
        buf[--n] = '-';
    }
    sc_semihost_puts(&buf[n]);
}

void starcal_port_assert_fail(const char *file, int line, const char *expr)
{
    sc_semihost_puts("SC_ASSERT: starcal assertion failed: ");
    sc_semihost_puts(expr != NULL ? expr : "?");
    sc_semihost_puts(" (");
    sc_semihost_puts(file != NULL ? file : "?");
    sc_semihost_puts(":");
    put_int(line);
    sc_semihost_puts(")\n");
    sc_semihost_exit_failure();
}

#ifdef STARCAL_ENABLE_TRACE
void starcal_port_trace(int event, double value)
{
    // The value is not printed: formatting a double without stdio is not worth it here;
    // the event id names the trace point.
    (void)value;
    sc_semihost_puts("starcal trace ");
    put_int(event);
    sc_semihost_puts("\n");
}
#endif
