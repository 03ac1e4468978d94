// Self-tests of the firmware test machinery: each build (SC_SELFTEST_MODE) must FAIL in
// a specific, visible way, and tests/firmware/expect_failure.cmake checks that it does
// (non-zero exit, the expected message, no PASS line). Without them a runner or fault
// handler that silently passes everything would go unnoticed.
#include <stdint.h>

#include "sc_test.h"
#include "starcal_port.h"

#define SC_SELFTEST_ASSERTIONS 1 // two failing tests among three
#define SC_SELFTEST_FAULT 2      // a bus fault (store to unmapped memory)
#define SC_SELFTEST_PORT_ASSERT 3 // the library's invariant hook

static void passes(void **state)
{
    (void)state;
    assert_int_equal(2 + 2, 4);
}

static void fails_int(void **state)
{
    (void)state;
    assert_int_equal(2 + 2, 5);
}

static void fails_near(void **state)
{
    (void)state;
    SC_ASSERT_NEAR(1.0, 1.5, 0.1);
}

int main(void)
{
#if SC_SELFTEST_MODE == SC_SELFTEST_ASSERTIONS
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(passes),
        cmocka_unit_test(fails_int),
        cmocka_unit_test(fails_near),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
#elif SC_SELFTEST_MODE == SC_SELFTEST_FAULT
    volatile uint32_t *unmapped = (volatile uint32_t *)0x70000000u;
    *unmapped = 1u;
    print_message("store to unmapped memory did not fault\n");
    return 0;
#elif SC_SELFTEST_MODE == SC_SELFTEST_PORT_ASSERT
    STARCAL_ASSERT(1 + 1 == 3);
    print_message("STARCAL_ASSERT returned\n");
    return 0;
#else
#error "SC_SELFTEST_MODE must be 1, 2 or 3"
#endif
}
