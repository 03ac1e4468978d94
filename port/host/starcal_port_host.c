// Host port: an invariant violation is a bug, so report it and abort.
#include "starcal_port.h"

#include <stdio.h>
#include <stdlib.h>

void starcal_port_assert_fail(const char *file, int line, const char *expr)
{
    (void)fprintf(stderr, "starcal: assertion failed: %s (%s:%d)\n", expr, file, line);
    abort();
}

#ifdef STARCAL_ENABLE_TRACE
void starcal_port_trace(int event, double value)
{
    (void)fprintf(stderr, "starcal trace %d %.17g\n", event, value);
}
#endif
