// Accuracy of lib's own elementary functions (lib/src/elem.c) in units in the last place
// against an independent reference: glibc's long double (x87 80-bit, 64-bit mantissa)
// functions, 2^11 times finer than a double ulp. Random arguments over each function's
// range (>= 1e6 per function, 1.35e7 in all) plus edge tables: signed zeros, tiny and
// huge arguments, +-pi, multiples of pi/2, NaN, +-Inf, every atan2 sign/zero/infinity
// combination (expected values from C99 Annex F, checked with the host's std::atan2).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>

extern "C" {
#include "starcal_math.h"
}

namespace {

// Goal of issue #2 / #10 for every function on its stated range. exp is checked on
// [-708, 709.7] (normal results; subnormal results are rounded twice by design).
constexpr double kTolUlp = 1.0;
constexpr int kRandom = 1000000;

int g_fail = 0;

double ulp_of(long double ref)
{
    const double r = std::fabs(static_cast<double>(ref));
    if (r == 0.0) {
        return std::ldexp(1.0, -1074);
    }
    int e = 0;
    std::frexp(r, &e);  // r = m 2^e, m in [0.5, 1)
    return std::ldexp(1.0, (e - 53 < -1074) ? -1074 : e - 53);
}

double ulp_err(double got, long double ref)
{
    return static_cast<double>(std::fabs(static_cast<long double>(got) - ref)) / ulp_of(ref);
}

struct Stats {
    std::string name;
    double max_ulp = 0.0;
    double worst_x = 0.0;
    double worst_y = 0.0;
    long n = 0;
};

void report(const Stats &s)
{
    const bool ok = s.max_ulp <= kTolUlp;
    std::printf("%-8s %8ld args  max %.3f ulp (at %.17g%s%.17g)  %s\n", s.name.c_str(), s.n,
                s.max_ulp, s.worst_x, s.worst_y != 0.0 ? ", " : "", s.worst_y,
                ok ? "ok" : "FAIL");
    if (!ok) {
        ++g_fail;
    }
}

void sample1(Stats &s, double x, double got, long double ref)
{
    const double e = ulp_err(got, ref);
    ++s.n;
    if (!(e <= s.max_ulp)) {  // also catches NaN
        s.max_ulp = std::isnan(e) ? 1e30 : e;
        s.worst_x = x;
    }
}

void expect_bits(const char *what, double got, double want)
{
    std::uint64_t a;
    std::uint64_t b;
    std::memcpy(&a, &got, sizeof a);
    std::memcpy(&b, &want, sizeof b);
    const bool ok = (a == b) || (std::isnan(got) && std::isnan(want));
    if (!ok) {
        std::printf("FAIL edge %s: got %.17g want %.17g\n", what, got, want);
        ++g_fail;
    }
}

void expect_ulp(const char *what, double got, long double ref)
{
    const double e = ulp_err(got, ref);
    if (!(e <= kTolUlp)) {
        std::printf("FAIL edge %s: got %.17g ref %.21Lg, %.3g ulp\n", what, got, ref, e);
        ++g_fail;
    }
}

// Log-uniform magnitude in [2^lo, 2^hi] with a random sign.
double log_uniform(std::mt19937_64 &g, double lo, double hi, bool signed_arg)
{
    std::uniform_real_distribution<double> u(lo, hi);
    const double v = std::exp2(u(g));
    return (signed_arg && (g() & 1U)) ? -v : v;
}

void edges()
{
    const double inf = HUGE_VAL;
    const double nan = std::nan("");
    const double pi = 3.141592653589793;
    // Signed zeros and tiny arguments are returned exactly.
    expect_bits("sin(+0)", starcal_sin(0.0), 0.0);
    expect_bits("sin(-0)", starcal_sin(-0.0), -0.0);
    expect_bits("cos(-0)", starcal_cos(-0.0), 1.0);
    expect_bits("tan(-0)", starcal_tan(-0.0), -0.0);
    expect_bits("atan(-0)", starcal_atan(-0.0), -0.0);
    expect_bits("asin(-0)", starcal_asin(-0.0), -0.0);
    expect_bits("sin(1e-300)", starcal_sin(1e-300), 1e-300);
    expect_bits("sin(denorm)", starcal_sin(5e-324), 5e-324);
    expect_bits("erf(-0)", starcal_erf(-0.0), -0.0);
    expect_bits("log1p(-0)", starcal_log1p(-0.0), -0.0);
    expect_bits("exp(0)", starcal_exp(0.0), 1.0);
    expect_bits("log(1)", starcal_log(1.0), 0.0);
    expect_bits("log10(1)", starcal_log10(1.0), 0.0);
    expect_bits("acos(1)", starcal_acos(1.0), 0.0);
    expect_bits("hypot(0,-0)", starcal_hypot(0.0, -0.0), 0.0);
    // Out of domain, NaN and infinities: defined values.
    for (const double bad : {nan, inf, -inf, 1.0000001e6, -2e6, 1e300}) {
        expect_bits("sin(bad)", starcal_sin(bad), nan);
        expect_bits("cos(bad)", starcal_cos(bad), nan);
        expect_bits("tan(bad)", starcal_tan(bad), nan);
    }
    expect_bits("atan(nan)", starcal_atan(nan), nan);
    expect_bits("atan(inf)", starcal_atan(inf), pi / 2);
    expect_bits("atan(-inf)", starcal_atan(-inf), -pi / 2);
    expect_bits("atan(1e300)", starcal_atan(1e300), pi / 2);
    expect_bits("asin(1)", starcal_asin(1.0), pi / 2);
    expect_bits("asin(-1)", starcal_asin(-1.0), -pi / 2);
    expect_bits("asin(1+)", starcal_asin(1.0000000000000002), nan);
    expect_bits("acos(-1)", starcal_acos(-1.0), pi);
    expect_bits("acos(-1-)", starcal_acos(-1.0000000000000002), nan);
    expect_bits("asin(nan)", starcal_asin(nan), nan);
    expect_bits("exp(inf)", starcal_exp(inf), inf);
    expect_bits("exp(-inf)", starcal_exp(-inf), 0.0);
    expect_bits("exp(710)", starcal_exp(710.0), inf);
    expect_bits("exp(-746)", starcal_exp(-746.0), 0.0);
    expect_bits("exp(nan)", starcal_exp(nan), nan);
    expect_bits("log(0)", starcal_log(0.0), -inf);
    expect_bits("log(-0)", starcal_log(-0.0), -inf);
    expect_bits("log(-1)", starcal_log(-1.0), nan);
    expect_bits("log(inf)", starcal_log(inf), inf);
    expect_bits("log10(0)", starcal_log10(0.0), -inf);
    expect_bits("log1p(-1)", starcal_log1p(-1.0), -inf);
    expect_bits("log1p(-2)", starcal_log1p(-2.0), nan);
    expect_bits("log1p(inf)", starcal_log1p(inf), inf);
    expect_bits("erf(inf)", starcal_erf(inf), 1.0);
    expect_bits("erf(-inf)", starcal_erf(-inf), -1.0);
    expect_bits("erf(nan)", starcal_erf(nan), nan);
    expect_bits("hypot(inf,nan)", starcal_hypot(inf, nan), inf);
    expect_bits("hypot(nan,1)", starcal_hypot(nan, 1.0), nan);
    expect_bits("hypot(3,4)", starcal_hypot(3.0, 4.0), 5.0);
    expect_bits("hypot(3e300,4e300)", starcal_hypot(3e300, 4e300), 5e300);
    expect_bits("hypot(3e-300,4e-300)", starcal_hypot(3e-300, 4e-300), 5e-300);
    // atan2: every sign / zero / infinity / finite combination, C99 Annex F F.9.1.4.
    const double vals[] = {0.0, -0.0, 1.0, -1.0, inf, -inf, 1e-310, -3e300, nan};
    for (const double y : vals) {
        for (const double x : vals) {
            char what[64];
            std::snprintf(what, sizeof what, "atan2(%g, %g)", y, x);
            const double want = std::atan2(y, x);
            const double got = starcal_atan2(y, x);
            if (std::isfinite(y) && std::isfinite(x) && y != 0.0 && x != 0.0) {
                expect_ulp(what, got, std::atan2(static_cast<long double>(y),
                                                 static_cast<long double>(x)));
            } else {
                expect_bits(what, got, want);
            }
        }
    }
    // +-pi, multiples of pi/2 (the reduced argument cancels to ~1e-16 relative).
    for (int k = -2000; k <= 2000; ++k) {
        const double x = k * (pi / 2);
        const long double xl = x;
        char what[64];
        std::snprintf(what, sizeof what, "sin(%d pi/2)", k);
        expect_ulp(what, starcal_sin(x), sinl(xl));
        std::snprintf(what, sizeof what, "cos(%d pi/2)", k);
        expect_ulp(what, starcal_cos(x), cosl(xl));
        std::snprintf(what, sizeof what, "tan(%d pi/2)", k);
        expect_ulp(what, starcal_tan(x), tanl(xl));
        for (const double d : {std::nextafter(x, -inf), std::nextafter(x, inf)}) {
            expect_ulp("sin(k pi/2 +- 1 ulp)", starcal_sin(d), sinl(static_cast<long double>(d)));
            expect_ulp("cos(k pi/2 +- 1 ulp)", starcal_cos(d), cosl(static_cast<long double>(d)));
        }
    }
    // Largest reducible arguments and the doubles nearest multiples of pi/2 there.
    for (const double x : {1e6, -1e6, 999999.9999999999, 636619.0 * (pi / 2), 318309.0 * pi}) {
        expect_ulp("sin(huge)", starcal_sin(x), sinl(static_cast<long double>(x)));
        expect_ulp("cos(huge)", starcal_cos(x), cosl(static_cast<long double>(x)));
    }
    for (int k = 0; k <= 22; ++k) {
        const double x = std::pow(10.0, k);
        expect_ulp("log10(10^k)", starcal_log10(x), static_cast<long double>(k));
    }
    expect_ulp("exp(709.78)", starcal_exp(709.78), expl(static_cast<long double>(709.78)));
    expect_ulp("exp(-708)", starcal_exp(-708.0), expl(-708.0L));
    expect_ulp("log(denorm)", starcal_log(5e-324), logl(static_cast<long double>(5e-324)));
    expect_ulp("log(DBL_MAX)", starcal_log(1.7976931348623157e308),
               logl(static_cast<long double>(1.7976931348623157e308)));
    expect_ulp("erf(5.92)", starcal_erf(5.92), erfl(static_cast<long double>(5.92)));
    expect_ulp("erf(1)", starcal_erf(1.0), erfl(1.0L));
}

}  // namespace

int main()
{
    std::mt19937_64 g(20261215);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const double pi = 3.141592653589793;

    Stats ssin{"sin"}, scos{"cos"}, stan{"tan"};
    for (int i = 0; i < kRandom; ++i) {
        // 80 % in [-2pi, 2pi] (lib's arguments), 20 % log-uniform up to the range limit.
        const double x = (i % 5 != 0) ? (u01(g) * 4.0 - 2.0) * pi
                                      : log_uniform(g, -30.0, std::log2(1e6), true);
        double s;
        double c;
        starcal_sincos(x, &s, &c);
        const long double xl = x;
        sample1(ssin, x, s, sinl(xl));
        sample1(scos, x, c, cosl(xl));
        sample1(stan, x, starcal_tan(x), tanl(xl));
        if (s != starcal_sin(x) || c != starcal_cos(x)) {
            std::printf("FAIL sincos differs from sin/cos at %.17g\n", x);
            ++g_fail;
        }
    }
    report(ssin);
    report(scos);
    report(stan);

    Stats satan{"atan"};
    for (int i = 0; i < kRandom; ++i) {
        const double x = (i % 2) ? (u01(g) * 4.0 - 2.0) : log_uniform(g, -40.0, 40.0, true);
        sample1(satan, x, starcal_atan(x), atanl(static_cast<long double>(x)));
    }
    report(satan);

    Stats satan2{"atan2"};
    for (int i = 0; i < kRandom; ++i) {
        const double y = (i % 2) ? u01(g) * 2.0 - 1.0 : log_uniform(g, -30.0, 30.0, true);
        const double x = (i % 2) ? u01(g) * 2.0 - 1.0 : log_uniform(g, -30.0, 30.0, true);
        const double e = ulp_err(starcal_atan2(y, x),
                                 atan2l(static_cast<long double>(y), static_cast<long double>(x)));
        ++satan2.n;
        if (!(e <= satan2.max_ulp)) {
            satan2.max_ulp = std::isnan(e) ? 1e30 : e;
            satan2.worst_x = y;
            satan2.worst_y = x;
        }
    }
    report(satan2);

    Stats sasin{"asin"}, sacos{"acos"};
    for (int i = 0; i < kRandom; ++i) {
        // Uniform on [-1, 1], and every fourth close to +-1 (1 - 2^-k).
        double x = u01(g) * 2.0 - 1.0;
        if (i % 4 == 0) {
            x = (1.0 - log_uniform(g, -52.0, -1.0, false)) * ((g() & 1U) ? 1.0 : -1.0);
        }
        const long double xl = x;
        sample1(sasin, x, starcal_asin(x), asinl(xl));
        sample1(sacos, x, starcal_acos(x), acosl(xl));
    }
    report(sasin);
    report(sacos);

    Stats shyp{"hypot"};
    for (int i = 0; i < kRandom; ++i) {
        // Ratios |b/a| in [2^-40, 2^40], magnitudes over (almost) the whole range.
        const double a = (i % 2) ? u01(g) * 2.0 - 1.0 : log_uniform(g, -980.0, 980.0, true);
        const double b = (i % 2) ? u01(g) * 2.0 - 1.0 : a * log_uniform(g, -40.0, 40.0, true);
        const double e = ulp_err(starcal_hypot(a, b),
                                 hypotl(static_cast<long double>(a), static_cast<long double>(b)));
        ++shyp.n;
        if (!(e <= shyp.max_ulp)) {
            shyp.max_ulp = std::isnan(e) ? 1e30 : e;
            shyp.worst_x = a;
            shyp.worst_y = b;
        }
    }
    report(shyp);

    Stats sexp{"exp"};
    for (int i = 0; i < kRandom; ++i) {
        const double x = (i % 2) ? u01(g) * 100.0 - 50.0 : u01(g) * (709.7 + 708.0) - 708.0;
        sample1(sexp, x, starcal_exp(x), expl(static_cast<long double>(x)));
    }
    report(sexp);

    Stats slog{"log"}, slog10{"log10"}, slog1p{"log1p"};
    for (int i = 0; i < kRandom; ++i) {
        // Whole range (subnormals too) and every other argument near 1.
        const double x = (i % 2) ? log_uniform(g, -1074.0 + 1e-9, 1023.9, false)
                                 : 1.0 + log_uniform(g, -60.0, -1.0, true);
        const long double xl = x;
        sample1(slog, x, starcal_log(x), logl(xl));
        sample1(slog10, x, starcal_log10(x), log10l(xl));
        double y = log_uniform(g, -60.0, 60.0, false);
        if (i % 3 == 0) {
            y = -u01(g);  // (-1, 0]
        }
        sample1(slog1p, y, starcal_log1p(y), log1pl(static_cast<long double>(y)));
    }
    report(slog);
    report(slog10);
    report(slog1p);

    Stats serf{"erf"};
    for (int i = 0; i < kRandom; ++i) {
        const double x = (i % 4) ? u01(g) * 14.0 - 7.0 : log_uniform(g, -40.0, 2.6, true);
        sample1(serf, x, starcal_erf(x), erfl(static_cast<long double>(x)));
    }
    report(serf);

    edges();
    if (g_fail != 0) {
        std::printf("test_elem_ulp: %d failures\n", g_fail);
        return 1;
    }
    std::printf("PASS test_elem_ulp (tolerance %.1f ulp)\n", kTolUlp);
    return 0;
}
