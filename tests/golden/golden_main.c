// Runs every golden battery (tests/golden/golden_*.c, listed by CMake in
// golden_batteries.h) and prints its lines between GOLDEN BEGIN and GOLDEN END <n>.
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "golden.h"

#define SC_GOLDEN_BATTERY(name) void sc_golden_battery_##name(void);
#include "golden_batteries.h"
#undef SC_GOLDEN_BATTERY

static const char *g_battery = "?";
static unsigned long g_lines;

static void put_line(const char *key, const char *value)
{
    (void)printf("%s/%s %s\n", g_battery, key, value);
    ++g_lines;
}

static void put_f64(const char *key, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    // newlib-nano's printf has no %llx: print the bits nibble by nibble.
    static const char digits[] = "0123456789abcdef";
    char hex[17];
    size_t n = 0;
    for (int i = 0; i < 16; ++i) {
        hex[n++] = digits[(bits >> (unsigned)(60 - 4 * i)) & 0xFu];
    }
    hex[n] = '\0';
    put_line(key, hex);
}

void sc_golden_f64(const char *key, double v)
{
    put_f64(key, v);
}

const char *sc_golden_key(char *buf, const char *prefix, unsigned i)
{
    (void)snprintf(buf, 64, "%s.%u", prefix, i);
    return buf;
}

void sc_golden_f64s(const char *key, const double *v, size_t n)
{
    char k[64];
    for (size_t i = 0; i < n; ++i) {
        sc_golden_f64(sc_golden_key(k, key, (unsigned)i), v[i]);
    }
}

void sc_golden_i64(const char *key, long v)
{
    char buf[32];
    (void)snprintf(buf, sizeof buf, "i%ld", v);
    put_line(key, buf);
}

int main(void)
{
    (void)printf("GOLDEN BEGIN\n");
#define SC_GOLDEN_BATTERY(name)                                                           \
    g_battery = #name;                                                                    \
    sc_golden_battery_##name();
#include "golden_batteries.h"
#undef SC_GOLDEN_BATTERY
    (void)printf("GOLDEN END %lu\n", g_lines);
    return 0;
}
