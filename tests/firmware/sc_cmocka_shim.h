// Minimal firmware runner for the CMocka subset of tests/common/sc_test.h, used when
// SC_FIRMWARE_TEST is defined (Cortex-M under QEMU, no CMocka, no heap in the runner).
// Exactly: cmocka_unit_test, cmocka_run_group_tests, assert_true, assert_false,
// assert_int_equal, assert_int_not_equal, assert_null, assert_non_null,
// assert_memory_equal, fail_msg, print_message.
// A failed assertion prints "[  FAILED  ] <test>: <file>:<line>: <what>" and abandons
// the test (longjmp back to the runner) as CMocka does. When main returns 0 after every
// group passed, the runtime prints the line "PASS <n> tests" that CTest requires.
#ifndef SC_CMOCKA_SHIM_H
#define SC_CMOCKA_SHIM_H

#include <stddef.h>
#include <stdint.h>

typedef void (*CMUnitTestFunction)(void **state);
typedef int (*CMFixtureFunction)(void **state);

struct CMUnitTest {
    const char *name;
    CMUnitTestFunction test_func;
    CMFixtureFunction setup_func;
    CMFixtureFunction teardown_func;
    void *initial_state;
};

#define cmocka_unit_test(f) {#f, f, NULL, NULL, NULL}

#define cmocka_run_group_tests(group, group_setup, group_teardown)                        \
    sc_fw_run_group(#group, (group), sizeof(group) / sizeof((group)[0]), (group_setup),   \
                    (group_teardown))

int sc_fw_run_group(const char *group_name, const struct CMUnitTest *tests, size_t n,
                    CMFixtureFunction group_setup, CMFixtureFunction group_teardown);

__attribute__((noreturn, format(printf, 3, 4))) void sc_fw_fail(const char *file, int line,
                                                                 const char *fmt, ...);
__attribute__((format(printf, 1, 2))) void print_message(const char *fmt, ...);
const char *sc_fw_lld(long long v, char buf[24]);
void sc_fw_check_memory(const void *a, const void *b, size_t size, const char *a_text,
                        const char *b_text, const char *file, int line);

#define assert_true(c)                                                                    \
    ((c) ? (void)0 : sc_fw_fail(__FILE__, __LINE__, "%s is false", #c))
#define assert_false(c)                                                                   \
    (!(c) ? (void)0 : sc_fw_fail(__FILE__, __LINE__, "%s is true", #c))
#define assert_int_equal(a, b)                                                            \
    do {                                                                                  \
        const long long sc_ia_ = (long long)(a);                                          \
        const long long sc_ib_ = (long long)(b);                                          \
        if (sc_ia_ != sc_ib_) {                                                           \
            char sc_ba_[24];                                                              \
            char sc_bb_[24];                                                              \
            sc_fw_fail(__FILE__, __LINE__, "%s = %s != %s = %s", #a,                      \
                       sc_fw_lld(sc_ia_, sc_ba_), #b, sc_fw_lld(sc_ib_, sc_bb_));         \
        }                                                                                 \
    } while (0)
#define assert_int_not_equal(a, b)                                                        \
    do {                                                                                  \
        const long long sc_ia_ = (long long)(a);                                          \
        const long long sc_ib_ = (long long)(b);                                          \
        if (sc_ia_ == sc_ib_) {                                                           \
            char sc_ba_[24];                                                              \
            sc_fw_fail(__FILE__, __LINE__, "%s == %s = %s", #a, #b,                       \
                       sc_fw_lld(sc_ia_, sc_ba_));                                        \
        }                                                                                 \
    } while (0)
#define assert_null(p)                                                                    \
    ((const void *)(p) == NULL ? (void)0                                                  \
                               : sc_fw_fail(__FILE__, __LINE__, "%s is not NULL", #p))
#define assert_non_null(p)                                                                \
    ((const void *)(p) != NULL ? (void)0 : sc_fw_fail(__FILE__, __LINE__, "%s is NULL", #p))
#define assert_memory_equal(a, b, size)                                                   \
    sc_fw_check_memory((a), (b), (size), #a, #b, __FILE__, __LINE__)
#define fail_msg(...) sc_fw_fail(__FILE__, __LINE__, __VA_ARGS__)

#endif
