// Unit tests of lib's own elementary functions (lib/src/elem.c): values against an
// independent reference (mpmath at 300 bits, correctly rounded decimal literals),
// identities, special values. Runs on the host and as firmware under QEMU, where the
// same bits must come out (the functions use exactly rounded IEEE operations only).
// The ulp statistics over millions of random arguments are in test_elem_ulp.cpp (host).
#include "sc_test.h"

#include <stdint.h>
#include <string.h>

#include "starcal_math.h"

#define TOL_ULP_REL 2.3e-16   // 1 ulp of the reference: 2^-52 relative, the accuracy goal
#define TOL_IDENTITY 4.5e-16  // identities of two or three 1-ulp results (order 1)
#define N_RANDOM 5000

enum sc_fn {
    SC_F_SIN,
    SC_F_COS,
    SC_F_TAN,
    SC_F_ATAN,
    SC_F_ATAN2,
    SC_F_ASIN,
    SC_F_ACOS,
    SC_F_HYPOT,
    SC_F_EXP,
    SC_F_LOG,
    SC_F_LOG10,
    SC_F_LOG1P,
    SC_F_ERF,
};

typedef struct {
    enum sc_fn fn;
    double x;
    double y;
    double want;
} sc_ref_t;

static const sc_ref_t k_ref[] = {
    {SC_F_SIN, 0.5, 0.0, 0.479425538604203},
    {SC_F_COS, 0.5, 0.0, 0.8775825618903728},
    {SC_F_TAN, 0.5, 0.0, 0.5463024898437905},
    {SC_F_SIN, 1.0, 0.0, 0.8414709848078965},
    {SC_F_COS, 1.0, 0.0, 0.5403023058681398},
    {SC_F_TAN, 1.0, 0.0, 1.5574077246549023},
    {SC_F_SIN, 2.0, 0.0, 0.9092974268256817},
    {SC_F_COS, 2.0, 0.0, -0.4161468365471424},
    {SC_F_TAN, 2.0, 0.0, -2.185039863261519},
    {SC_F_SIN, 3.0, 0.0, 0.1411200080598672},
    {SC_F_COS, 3.0, 0.0, -0.9899924966004454},
    {SC_F_TAN, 3.0, 0.0, -0.1425465430742778},
    {SC_F_SIN, 1e-05, 0.0, 9.999999999833334e-06},
    {SC_F_COS, 1e-05, 0.0, 0.99999999995},
    {SC_F_TAN, 1e-05, 0.0, 1.0000000000333334e-05},
    {SC_F_SIN, 0.785, 0.0, 0.706825181105366},
    {SC_F_COS, 0.785, 0.0, 0.7073882691671998},
    {SC_F_TAN, 0.785, 0.0, 0.9992039901050427},
    {SC_F_SIN, 0.7854, 0.0, 0.7071080798594735},
    {SC_F_COS, 0.7854, 0.0, 0.7071054825112363},
    {SC_F_TAN, 0.7854, 0.0, 1.0000036732118496},
    {SC_F_SIN, 2.356, 0.0, 0.7072442931458977},
    {SC_F_COS, 2.356, 0.0, -0.7069692424798688},
    {SC_F_TAN, 2.356, 0.0, -1.000389056057183},
    {SC_F_SIN, 10.0, 0.0, -0.5440211108893698},
    {SC_F_COS, 10.0, 0.0, -0.8390715290764524},
    {SC_F_TAN, 10.0, 0.0, 0.6483608274590866},
    {SC_F_SIN, 100.0, 0.0, -0.5063656411097588},
    {SC_F_COS, 100.0, 0.0, 0.8623188722876839},
    {SC_F_TAN, 100.0, 0.0, -0.5872139151569291},
    {SC_F_SIN, 1234.5678, 0.0, 0.07803344920002027},
    {SC_F_COS, 1234.5678, 0.0, -0.9969507414140119},
    {SC_F_TAN, 1234.5678, 0.0, -0.07827212113744211},
    {SC_F_SIN, -4.0, 0.0, 0.7568024953079282},
    {SC_F_COS, -4.0, 0.0, -0.6536436208636119},
    {SC_F_TAN, -4.0, 0.0, -1.1578212823495775},
    {SC_F_SIN, 999999.0, 0.0, -0.9773520315382229},
    {SC_F_COS, 999999.0, 0.0, 0.21161995758460128},
    {SC_F_TAN, 999999.0, 0.0, -4.618430334707433},
    {SC_F_ATAN, 0.001, 0.0, 0.0009999996666668668},
    {SC_F_ATAN, 0.03, 0.0, 0.0299910048568779},
    {SC_F_ATAN, 0.3, 0.0, 0.2914567944778671},
    {SC_F_ATAN, 0.5, 0.0, 0.4636476090008061},
    {SC_F_ATAN, 1.0, 0.0, 0.7853981633974483},
    {SC_F_ATAN, 1.5, 0.0, 0.982793723247329},
    {SC_F_ATAN, 7.0, 0.0, 1.4288992721907328},
    {SC_F_ATAN, -30.0, 0.0, -1.5374753309166493},
    {SC_F_ATAN, 10000000000.0, 0.0, 1.5707963266948965},
    {SC_F_ATAN2, 1.0, 2.0, 0.4636476090008061},
    {SC_F_ATAN2, -3.0, -4.0, -2.498091544796509},
    {SC_F_ATAN2, 5.0, -0.001, 1.57099632679223},
    {SC_F_ATAN2, -1e-08, 7.0, -1.4285714285714286e-09},
    {SC_F_ATAN2, 2.0, 1.0, 1.1071487177940904},
    {SC_F_ATAN2, 1e-200, 1e-180, 1e-20},
    {SC_F_ASIN, 0.001, 0.0, 0.0010000001666667416},
    {SC_F_ACOS, 0.001, 0.0, 1.56979632662823},
    {SC_F_ASIN, 0.2, 0.0, 0.2013579207903308},
    {SC_F_ACOS, 0.2, 0.0, 1.369438406004566},
    {SC_F_ASIN, 0.5, 0.0, 0.5235987755982989},
    {SC_F_ACOS, 0.5, 0.0, 1.0471975511965979},
    {SC_F_ASIN, 0.7, 0.0, 0.775397496610753},
    {SC_F_ACOS, 0.7, 0.0, 0.7953988301841436},
    {SC_F_ASIN, 0.9, 0.0, 1.1197695149986342},
    {SC_F_ACOS, 0.9, 0.0, 0.45102681179626236},
    {SC_F_ASIN, 0.999999, 0.0, 1.5693821131146521},
    {SC_F_ACOS, 0.999999, 0.0, 0.0014142136802445852},
    {SC_F_ASIN, -0.6, 0.0, -0.6435011087932844},
    {SC_F_ACOS, -0.6, 0.0, 2.214297435588181},
    {SC_F_HYPOT, 3e-05, 4e-05, 5e-05},
    {SC_F_HYPOT, 1.0, 1e-09, 1.0},
    {SC_F_HYPOT, 0.1, 0.2, 0.223606797749979},
    {SC_F_HYPOT, 1e+200, 3e+199, 1.044030650891055e+200},
    {SC_F_EXP, 1.0, 0.0, 2.718281828459045},
    {SC_F_EXP, -1.0, 0.0, 0.36787944117144233},
    {SC_F_EXP, 0.5, 0.0, 1.6487212707001282},
    {SC_F_EXP, 1e-10, 0.0, 1.0000000001},
    {SC_F_EXP, 10.0, 0.0, 22026.465794806718},
    {SC_F_EXP, -20.0, 0.0, 2.061153622438558e-09},
    {SC_F_EXP, 300.0, 0.0, 1.9424263952412558e+130},
    {SC_F_EXP, -700.0, 0.0, 9.85967654375977e-305},
    {SC_F_EXP, -0.118, 0.0, 0.8886960526146174},
    {SC_F_LOG, 2.0, 0.0, 0.6931471805599453},
    {SC_F_LOG10, 2.0, 0.0, 0.3010299956639812},
    {SC_F_LOG, 0.1, 0.0, -2.3025850929940455},
    {SC_F_LOG10, 0.1, 0.0, -1.0},
    {SC_F_LOG, 1e-300, 0.0, -690.7755278982137},
    {SC_F_LOG10, 1e-300, 0.0, -300.0},
    {SC_F_LOG, 1e+300, 0.0, 690.7755278982137},
    {SC_F_LOG10, 1e+300, 0.0, 300.0},
    {SC_F_LOG, 1.0000001, 0.0, 9.999999505838704e-08},
    {SC_F_LOG10, 1.0000001, 0.0, 4.3429446044209946e-08},
    {SC_F_LOG, 123456.789, 0.0, 11.723646487185881},
    {SC_F_LOG10, 123456.789, 0.0, 5.09151497716927},
    {SC_F_LOG1P, 1e-10, 0.0, 9.999999999500001e-11},
    {SC_F_LOG1P, 0.25, 0.0, 0.22314355131420976},
    {SC_F_LOG1P, 1.0, 0.0, 0.6931471805599453},
    {SC_F_LOG1P, 3.0, 0.0, 1.3862943611198906},
    {SC_F_LOG1P, 1000000.0, 0.0, 13.815511557963774},
    {SC_F_LOG1P, -0.5, 0.0, -0.6931471805599453},
    {SC_F_LOG1P, -0.999, 0.0, -6.907755278982136},
    {SC_F_ERF, 1e-12, 0.0, 1.1283791670955126e-12},
    {SC_F_ERF, 0.1, 0.0, 0.1124629160182849},
    {SC_F_ERF, 0.4, 0.0, 0.42839235504666845},
    {SC_F_ERF, 0.5, 0.0, 0.5204998778130465},
    {SC_F_ERF, 1.0, 0.0, 0.8427007929497149},
    {SC_F_ERF, 1.5, 0.0, 0.9661051464753108},
    {SC_F_ERF, 2.0, 0.0, 0.9953222650189527},
    {SC_F_ERF, 3.5, 0.0, 0.9999992569016276},
    {SC_F_ERF, -0.7, 0.0, -0.6778011938374184},
    {SC_F_ERF, 5.0, 0.0, 0.9999999999984626},
};

static double eval(const sc_ref_t *r)
{
    switch (r->fn) {
    case SC_F_SIN:
        return starcal_sin(r->x);
    case SC_F_COS:
        return starcal_cos(r->x);
    case SC_F_TAN:
        return starcal_tan(r->x);
    case SC_F_ATAN:
        return starcal_atan(r->x);
    case SC_F_ATAN2:
        return starcal_atan2(r->x, r->y);
    case SC_F_ASIN:
        return starcal_asin(r->x);
    case SC_F_ACOS:
        return starcal_acos(r->x);
    case SC_F_HYPOT:
        return starcal_hypot(r->x, r->y);
    case SC_F_EXP:
        return starcal_exp(r->x);
    case SC_F_LOG:
        return starcal_log(r->x);
    case SC_F_LOG10:
        return starcal_log10(r->x);
    case SC_F_LOG1P:
        return starcal_log1p(r->x);
    case SC_F_ERF:
        return starcal_erf(r->x);
    }
    return 0.0;
}

static void test_reference_values(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof k_ref / sizeof k_ref[0]; ++i) {
        const double got = eval(&k_ref[i]);
        if (!(fabs(got - k_ref[i].want) <= TOL_ULP_REL * fabs(k_ref[i].want))) {
            fail_msg("row %u (fn %d, x %.17g, y %.17g): got %.17g want %.17g", (unsigned)i,
                     (int)k_ref[i].fn, k_ref[i].x, k_ref[i].y, got, k_ref[i].want);
        }
    }
}

static uint64_t bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static void assert_same(double got, double want)
{
    if (!(bits(got) == bits(want) || (got != got && want != want))) {
        fail_msg("got %.17g (%08lx%08lx) want %.17g", got, (unsigned long)(bits(got) >> 32),
                 (unsigned long)(bits(got) & 0xffffffffu), want);
    }
}

static void test_special_values(void **state)
{
    (void)state;
    const double inf = HUGE_VAL;
    const double nan = inf - inf;
    const double pi = 3.141592653589793;
    assert_same(starcal_sin(-0.0), -0.0);
    assert_same(starcal_cos(-0.0), 1.0);
    assert_same(starcal_tan(-0.0), -0.0);
    assert_same(starcal_atan(-0.0), -0.0);
    assert_same(starcal_asin(-0.0), -0.0);
    assert_same(starcal_erf(-0.0), -0.0);
    assert_same(starcal_sin(inf), nan);
    assert_same(starcal_cos(-inf), nan);
    assert_same(starcal_sin(nan), nan);
    assert_same(starcal_tan(2e6), nan);  // beyond STARCAL_ELEM_TRIG_MAX_RAD
    assert_same(starcal_atan(inf), pi / 2);
    assert_same(starcal_atan(-inf), -pi / 2);
    assert_same(starcal_asin(1.5), nan);
    assert_same(starcal_acos(-1.0), pi);
    assert_same(starcal_acos(1.0), 0.0);
    assert_same(starcal_exp(inf), inf);
    assert_same(starcal_exp(-inf), 0.0);
    assert_same(starcal_exp(1000.0), inf);
    assert_same(starcal_log(0.0), -inf);
    assert_same(starcal_log(-1.0), nan);
    assert_same(starcal_log1p(-1.0), -inf);
    assert_same(starcal_log10(1000.0), 3.0);
    assert_same(starcal_erf(inf), 1.0);
    assert_same(starcal_erf(-7.0), -1.0);
    assert_same(starcal_hypot(-inf, nan), inf);
    assert_same(starcal_hypot(3.0, -4.0), 5.0);
    // atan2 signed zeros and infinities (C99 Annex F F.9.1.4).
    assert_same(starcal_atan2(0.0, -0.0), pi);
    assert_same(starcal_atan2(-0.0, -0.0), -pi);
    assert_same(starcal_atan2(0.0, 0.0), 0.0);
    assert_same(starcal_atan2(-0.0, 0.0), -0.0);
    assert_same(starcal_atan2(-0.0, -2.0), -pi);
    assert_same(starcal_atan2(1.0, 0.0), pi / 2);
    assert_same(starcal_atan2(-1.0, -0.0), -pi / 2);
    assert_same(starcal_atan2(inf, inf), pi / 4);
    assert_same(starcal_atan2(-inf, -inf), -3.0 * pi / 4);
    assert_same(starcal_atan2(1.0, -inf), pi);
    assert_same(starcal_atan2(-1.0, inf), -0.0);
    assert_same(starcal_atan2(nan, 1.0), nan);
}

static void test_identities(void **state)
{
    (void)state;
    sc_rng_t r = {0x5eedu};
    for (int i = 0; i < N_RANDOM; ++i) {
        const double x = sc_rng_range(&r, -10.0, 10.0);
        double s;
        double c;
        starcal_sincos(x, &s, &c);
        SC_ASSERT_NEAR(s * s + c * c, 1.0, TOL_IDENTITY);
        assert_same(s, starcal_sin(x));
        assert_same(c, starcal_cos(x));
        assert_same(starcal_sin(-x), -s);  // odd and even by construction
        assert_same(starcal_cos(-x), c);
        const double wrapped = x - 6.283185307179586 * floor(x / 6.283185307179586 + 0.5);
        SC_ASSERT_NEAR(starcal_atan2(s, c), wrapped, 4.0 * TOL_IDENTITY);
        const double u = sc_rng_range(&r, -1.0, 1.0);
        SC_ASSERT_NEAR(starcal_sin(starcal_asin(u)), u, TOL_IDENTITY);
        SC_ASSERT_NEAR(starcal_asin(u) + starcal_acos(u), 3.141592653589793 / 2,
                       2.0 * TOL_IDENTITY);
        const double e = sc_rng_range(&r, -30.0, 30.0);
        SC_ASSERT_NEAR(starcal_log(starcal_exp(e)), e, TOL_IDENTITY * (fabs(e) + 1.0));
        SC_ASSERT_NEAR(starcal_erf(u) + starcal_erf(-u), 0.0, 0.0);
        // v with 1 + v exact, so log1p(v) and log(1 + v) are the same value, each 1 ulp.
        const double v = floor(u * 1048576.0) * 0x1p-30;
        SC_ASSERT_NEAR(starcal_log1p(v), starcal_log(1.0 + v), 2.0 * TOL_ULP_REL * fabs(v));
    }
}

// The design rests on sqrt being correctly rounded on every target (IEEE-754 requires
// it): s = sqrt(x) must satisfy |x - s^2| <= s ulp(s) (the midpoints (s +- ulp/2)^2 bound
// x), with x - s^2 formed exactly (Dekker product, Veltkamp split).
static void test_sqrt_correctly_rounded(void **state)
{
    (void)state;
    sc_rng_t r = {0xabcdu};
    unsigned bad = 0;
    for (int i = 0; i < 4 * N_RANDOM; ++i) {
        const double x =
            (i % 2) ? sc_rng_range(&r, 0.25, 4.0) : 1.0 - sc_rng_range(&r, 0.0, 1e-6);
        const double s = sqrt(x);
        const double c = 134217729.0 * s;
        const double sh = c - (c - s);
        const double sl = s - sh;
        const double p = s * s;
        const double e = (((sh * sh - p) + 2.0 * sh * sl)) + sl * sl;
        const double res = (x - p) - e;
        const double u = (s < 1.0) ? 0x1p-53 : 0x1p-52;
        if (!(fabs(res) <= s * u)) {
            if (bad < 5u) {
                print_message("sqrt(%.17g) = %.17g not correctly rounded (residual %.3g)\n", x, s,
                              res);
            }
            ++bad;
        }
    }
    assert_int_equal(bad, 0);
}

static double split_hi(double a)
{
    const double c = 134217729.0 * a;
    return c - (c - a);
}

// Division and multiplication must be correctly rounded too: q = a/b with
// |a - q b| <= |b| ulp(q)/2, p = a b with the exact error |a b - p| <= ulp(p)/2.
static void test_div_mul_correctly_rounded(void **state)
{
    (void)state;
    sc_rng_t r = {0x77u};
    unsigned bad = 0;
    for (int i = 0; i < 4 * N_RANDOM; ++i) {
        const double a = (i % 2) ? 1.0 : sc_rng_range(&r, 1.0, 2.0);
        const double b =
            (i % 4 < 2) ? 1.0 - sc_rng_range(&r, 0.0, 1e-6) : sc_rng_range(&r, 1.0, 2.0);
        // Scaled by powers of two (+-2^40) the quotient and product keep their mantissa:
        // this exercises the exponent paths of software double.
        const int ea = (int)(sc_rng_uniform(&r) * 80.0) - 40;
        const int eb = (int)(sc_rng_uniform(&r) * 80.0) - 40;
        const double sa = ldexp(a, ea);
        const double sb = ldexp(b, eb);
        if (sa / sb != ldexp(a / b, ea - eb) || sa * sb != ldexp(a * b, ea + eb)) {
            ++bad;
        }
        const double q = a / b;  // in (0.5, 2]
        const double qh = split_hi(q);
        const double ql = q - qh;
        const double bh = split_hi(b);
        const double bl = b - bh;
        const double p = q * b;
        const double e = (((qh * bh - p) + qh * bl) + ql * bh) + ql * bl;
        const double res = (a - p) - e;
        const double uq = (q < 1.0) ? 0x1p-53 : 0x1p-52;
        const double up = (p < 1.0) ? 0x1p-53 : 0x1p-52;
        if (!(fabs(res) <= 0.5 * b * uq) || !(fabs(e) <= 0.5 * up)) {
            if (bad < 5u) {
                print_message("%.17g / %.17g = %.17g: residual %.3g, product error %.3g\n", a, b,
                              q, res, e);
            }
            ++bad;
        }
    }
    assert_int_equal(bad, 0);
}

// v (an integer below 2^64) rounded to 53 significant bits, ties to even (the exact
// reference for sums of doubles that are multiples of 2^-62).
static uint64_t round53(uint64_t v)
{
    int msb = 63;
    while (msb > 0 && ((v >> (unsigned)msb) & 1u) == 0u) {
        --msb;
    }
    if (msb <= 52) {
        return v;
    }
    const unsigned sh = (unsigned)(msb - 52);
    uint64_t q = v >> sh;
    const uint64_t rem = v & ((UINT64_C(1) << sh) - 1u);
    const uint64_t half = UINT64_C(1) << (sh - 1u);
    if (rem > half || (rem == half && (q & 1u) != 0u)) {
        ++q;
    }
    return q << sh;
}

// Addition and subtraction are correctly rounded: a, b in [2^-10, 1.9) are multiples of
// 2^-62, so a + b and a - b are compared with the exact integer sum rounded to 53 bits.
static void test_add_sub_correctly_rounded(void **state)
{
    (void)state;
    sc_rng_t r = {0x4242u};
    unsigned bad = 0;
    for (int i = 0; i < 4 * N_RANDOM; ++i) {
        const double a = sc_rng_range(&r, 1.0, 1.9);
        const double b = ldexp(sc_rng_range(&r, 1.0, 1.9), -(int)(sc_rng_uniform(&r) * 11.0));
        const uint64_t ia = (uint64_t)ldexp(a, 62);
        const uint64_t ib = (uint64_t)ldexp(b, 62);
        const double sum = a + b;
        const double dif = a - b;
        if ((uint64_t)ldexp(sum, 62) != round53(ia + ib) ||
            (uint64_t)ldexp(fabs(dif), 62) != round53(ia > ib ? ia - ib : ib - ia)) {
            if (bad < 5u) {
                print_message("%a + %a = %a or - = %a not correctly rounded\n", a, b, sum, dif);
            }
            ++bad;
        }
    }
    assert_int_equal(bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reference_values),
        cmocka_unit_test(test_special_values),
        cmocka_unit_test(test_identities),
        cmocka_unit_test(test_sqrt_correctly_rounded),
        cmocka_unit_test(test_div_mul_correctly_rounded),
        cmocka_unit_test(test_add_sub_correctly_rounded),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
