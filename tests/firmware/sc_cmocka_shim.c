// Firmware test runner behind sc_cmocka_shim.h.
#include "sc_cmocka_shim.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void sc_firmware_on_exit(int rc);

static jmp_buf g_jump;
static int g_in_test;
static const char *g_current = "?";
static unsigned g_tests_run;
static unsigned g_tests_failed;

void print_message(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    (void)vprintf(fmt, ap);
    va_end(ap);
}

void sc_fw_fail(const char *file, int line, const char *fmt, ...)
{
    (void)printf("[  FAILED  ] %s: %s:%d: ", g_current, file, line);
    va_list ap;
    va_start(ap, fmt);
    (void)vprintf(fmt, ap);
    va_end(ap);
    (void)printf("\n");
    if (g_in_test) {
        longjmp(g_jump, 1);
    }
    // An assertion outside any test (e.g. in main): count it and stop the run.
    ++g_tests_failed;
    sc_firmware_on_exit(1);
    exit(1);
}

const char *sc_fw_lld(long long v, char buf[24])
{
    // newlib-nano's printf has no %lld.
    unsigned long long u = (v < 0) ? 0ull - (unsigned long long)v : (unsigned long long)v;
    size_t n = 23u;
    buf[n] = '\0';
    do {
        buf[--n] = (char)('0' + (char)(u % 10u));
        u /= 10u;
    } while (u != 0u && n > 1u);
    if (v < 0) {
        buf[--n] = '-';
    }
    return &buf[n];
}

void sc_fw_check_memory(const void *a, const void *b, size_t size, const char *a_text,
                        const char *b_text, const char *file, int line)
{
    const unsigned char *pa = a;
    const unsigned char *pb = b;
    if (pa == NULL || pb == NULL) {
        sc_fw_fail(file, line, "assert_memory_equal(%s, %s): NULL pointer", a_text, b_text);
    }
    for (size_t i = 0; i < size; ++i) {
        if (pa[i] != pb[i]) {
            sc_fw_fail(file, line, "%s and %s differ at byte %lu: 0x%02x != 0x%02x", a_text,
                       b_text, (unsigned long)i, pa[i], pb[i]);
        }
    }
}

// Runs one test; a failed assertion longjmps back here. Separate from the loop so no
// local of the caller lives across setjmp.
static int run_one(const struct CMUnitTest *t, void *state_in)
{
    void *volatile state = state_in;
    volatile int ok = 1;
    g_in_test = 1;
    if (setjmp(g_jump) == 0) {
        void *s = state;
        if (t->setup_func != NULL && t->setup_func(&s) != 0) {
            (void)printf("[  FAILED  ] %s: setup failed\n", t->name);
            ok = 0;
        } else {
            t->test_func(&s);
            if (t->teardown_func != NULL && t->teardown_func(&s) != 0) {
                (void)printf("[  FAILED  ] %s: teardown failed\n", t->name);
                ok = 0;
            }
        }
    } else {
        ok = 0;
    }
    g_in_test = 0;
    return ok;
}

int sc_fw_run_group(const char *group_name, const struct CMUnitTest *tests, size_t n,
                    CMFixtureFunction group_setup, CMFixtureFunction group_teardown)
{
    void *group_state = NULL;
    unsigned failed = 0;
    (void)printf("[==========] %s: running %lu test(s)\n", group_name, (unsigned long)n);
    if (group_setup != NULL && group_setup(&group_state) != 0) {
        (void)printf("[  FAILED  ] %s: group setup failed\n", group_name);
        g_tests_failed += (unsigned)n;
        return (int)n;
    }
    for (size_t i = 0; i < n; ++i) {
        const struct CMUnitTest *t = &tests[i];
        void *state = (t->initial_state != NULL) ? t->initial_state : group_state;
        g_current = t->name;
        (void)printf("[ RUN      ] %s\n", t->name);
        ++g_tests_run;
        const int ok = run_one(t, state);
        if (ok) {
            (void)printf("[       OK ] %s\n", t->name);
        } else {
            ++failed;
        }
    }
    if (group_teardown != NULL && group_teardown(&group_state) != 0) {
        (void)printf("[  FAILED  ] %s: group teardown failed\n", group_name);
        ++failed;
    }
    g_current = "?";
    g_tests_failed += failed;
    (void)printf("[==========] %s: %lu test(s), %u failed\n", group_name, (unsigned long)n,
                 failed);
    return (int)failed;
}

// Called by the startup code (port/cortex-m/startup.c) with main's return value.
void sc_firmware_on_exit(int rc)
{
    if (rc == 0 && g_tests_failed == 0u && g_tests_run > 0u) {
        (void)printf("PASS %u tests\n", g_tests_run);
    } else {
        (void)printf("FAIL: main returned %d, %u of %u test(s) failed\n", rc, g_tests_failed,
                     g_tests_run);
    }
    (void)fflush(stdout);
}
