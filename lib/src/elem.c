// Elementary functions of the library's own (see starcal_math.h, "Elementary functions").
//
// Why: glibc and newlib round sin, cos, atan2, exp, ... differently in the last bit, so
// results computed through libm differed between the host and the Cortex-M builds. Every
// function here uses only +, -, *, /, sqrt, fabs, floor, comparisons and exact bit-level
// moves of IEEE-754 doubles (building 2^k, reading the exponent). With
// -ffp-contract=off these are exactly rounded on every IEEE-754 binary64 target, so each
// result is the same bit pattern on the host, the M7 (hardware double) and the M4F
// (software double).
//
// Method, derived here (no code taken from any library):
// - Error-free transformations (Knuth TwoSum, Dekker FastTwoSum, Veltkamp split + Dekker
//   product, Dekker 1971 "A floating-point technique for extending the available
//   precision") carry a second word where a single rounding would cost accuracy.
// - sin/cos/tan: Cody-Waite reduction x = k pi/2 + r, |r| <= pi/4 (+ rounding), with
//   pi/2 in four parts P1..P3 of 33 bits (k*Pi exact for |k| < 2^20) plus P4 of 53 bits,
//   valid for |x| <= STARCAL_ELEM_TRIG_MAX_RAD = 1e6 (k <= 636620); beyond: NaN. Taylor
//   series of sin (to r^17, truncation r^19/19! < 2^-62 r) and cos (to r^16, truncation
//   < 2^-58), tan = sin/cos as a double-word quotient.
// - atan/atan2/asin/acos: atan(t) = atan(c) + atan((t - c)/(1 + t c)) with c = j/16
//   (table of atan(j/16) in two words), reduced |u| <= 1/32, Taylor to u^11 (truncation
//   u^13/13 < 2^-63 u); |t| > 1 by atan(t) = pi/2 - atan(1/t); asin(x) = atan2(x,
//   sqrt(1 - x^2)), acos(x) = atan2(sqrt(1 - x^2), x) with the square root in two words.
// - exp: x = k ln2 + r, |r| <= ln2/2, Taylor to r^14 (truncation < 2^-60), 2^k by bits.
// - log/log1p/log10: x = 2^e m, m in [sqrt(1/2), sqrt(2)), log m = 2 atanh(s),
//   s = (m - 1)/(m + 1) in two words, |s| <= 0.1716, series to s^23 (truncation < 2^-60).
// - erf: |x| < 0.4375: Taylor series at 0 to x^27; 0.4375 <= |x| < 5.9375: Taylor series
//   to h^12 at the nearest c = j/8, |h| <= 1/16, coefficients
//   erf^(n)(c)/n! = (2/sqrt(pi)) (-1)^(n-1) H_{n-1}(c) exp(-c^2)/n! tabulated; beyond,
//   +-1 (erfc(5.92) < 2^-54). Abramowitz & Stegun 7.1.5, 7.1.19, 22.2.14.
// Constants (parts of pi/2, ln 2, table values, Taylor coefficients rounded to nearest)
// were computed with mpmath at 400 bits and are written as C99 hexadecimal literals.
// Measured accuracy: tests/math/test_elem_ulp.cpp (host, long double reference) and
// benchmarks/port/RESULTS.md.
#include "starcal_math.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

// ---- exact building blocks -----------------------------------------------------------

// s + e = a + b exactly (Knuth TwoSum, any magnitudes, no overflow).
static double two_sum(double a, double b, double *e)
{
    const double s = a + b;
    const double bb = s - a;
    *e = (a - (s - bb)) + (b - bb);
    return s;
}

// s + e = a + b exactly when |a| >= |b| or a = 0 (Dekker FastTwoSum).
static double fast_two_sum(double a, double b, double *e)
{
    const double s = a + b;
    *e = b - (s - a);
    return s;
}

// a = hi + lo with hi holding the upper 26 bits (Veltkamp split, 2^27 + 1).
static void split(double a, double *hi, double *lo)
{
    const double c = 134217729.0 * a;
    const double h = c - (c - a);
    *hi = h;
    *lo = a - h;
}

// p + e = a b exactly (Dekker), for |a|, |b| < 2^995 and |a b| > 2^-969 (no over- or
// underflow of the partial products), which every caller below guarantees or tolerates.
static double two_prod(double a, double b, double *e)
{
    double ah;
    double al;
    double bh;
    double bl;
    const double p = a * b;
    split(a, &ah, &al);
    split(b, &bh, &bl);
    *e = (((ah * bh - p) + ah * bl) + al * bh) + al * bl;
    return p;
}

// p + e = a^2 exactly (two_prod with one split; every partial product is exact).
static double two_sqr(double a, double *e)
{
    double ah;
    double al;
    const double p = a * a;
    split(a, &ah, &al);
    *e = ((ah * ah - p) + 2.0 * ah * al) + al * al;
    return p;
}

// (ah + al) / (bh + bl) to about 2^-104 relative, returned as q + *ql.
static double dd_div(double ah, double al, double bh, double bl, double *ql)
{
    double pe;
    const double q = ah / bh;
    const double p = two_prod(q, bh, &pe);
    *ql = ((((ah - p) - pe) + al) - q * bl) / bh;
    return q;
}

static double bits_to_double(uint64_t u)
{
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

static uint64_t double_to_bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

// 2^k for -1022 <= k <= 1023 (a normal number), built from its bit pattern.
static double pow2i(int32_t k)
{
    return bits_to_double((uint64_t)(uint32_t)(k + 1023) << 52);
}

// The quiet NaN every out-of-domain call returns (a defined bit pattern, no float macro).
static double elem_nan(void)
{
    return bits_to_double(UINT64_C(0x7ff8000000000000));
}

static int elem_isnan(double x)
{
    return x != x;
}

static const double k_two_pm60 = 0x1p-60;
static const double k_two_p600 = 0x1p600;
static const double k_two_m600 = 0x1p-600;
static const double k_two_p500 = 0x1p500;
static const double k_two_m500 = 0x1p-500;

// pi/2 and pi in two words (hi = nearest double).
static const double k_pio2_hi = 0x1.921fb54442d18p+0;
static const double k_pio2_lo = 0x1.1a62633145c07p-54;
static const double k_pi_hi = 0x1.921fb54442d18p+1;
static const double k_pi_lo = 0x1.1a62633145c07p-53;

// ---- sin, cos, tan --------------------------------------------------------------------

// pi/2 = P1 + P2 + P3 + P4 + O(2^-156); P1..P3 have 33 significant bits.
static const double k_pio2_p1 = 0x1.921fb54400000p+0;
static const double k_pio2_p2 = 0x1.0b4611a600000p-34;
static const double k_pio2_p3 = 0x1.3198a2e000000p-69;
static const double k_pio2_p4 = 0x1.b839a252049c1p-104;
static const double k_2_over_pi = 0x1.45f306dc9c883p-1;
static const double k_pio4 = 0x1.921fb54442d18p-1;

// sin r = r + r z (S1 + z S2 + ... + z^7 S8), z = r^2, S_n = (-1)^n/(2n+1)!.
static const double k_sin_c[8] = {
    -0x1.5555555555555p-3, 0x1.1111111111111p-7,  -0x1.a01a01a01a01ap-13,
    0x1.71de3a556c734p-19, -0x1.ae64567f544e4p-26, 0x1.6124613a86d09p-33,
    -0x1.ae7f3e733b81fp-41, 0x1.952c77030ad4ap-49,
};
// cos r = 1 - z/2 + z^2 (C2 + z C3 + ... + z^6 C8), C_n = (-1)^n/(2n)!.
static const double k_cos_c[7] = {
    0x1.5555555555555p-5,  -0x1.6c16c16c16c17p-10, 0x1.a01a01a01a01ap-16,
    -0x1.27e4fb7789f5cp-22, 0x1.1eed8eff8d898p-29, -0x1.93974a8c07c9dp-37,
    0x1.ae7f3e733b81fp-45,
};

// x = k pi/2 + (rh + rl), |rh| <= pi/4 (1 + 2^-52); returns k mod 4. Requires
// |x| <= STARCAL_ELEM_TRIG_MAX_RAD. x - k P1 and k P2, k P3 are exact (k < 2^20, 33-bit
// parts, Sterbenz); the two TwoSums keep their rounding errors, so rh + rl has an
// absolute error below 2^20 (2^-156 + 2^-104 2^-53) < 2^-136.
static int32_t trig_reduce(double x, double *rh, double *rl)
{
    if (fabs(x) <= k_pio4) {
        *rh = x;
        *rl = 0.0;
        return 0;
    }
    const double kd = floor(x * k_2_over_pi + 0.5);
    const double t = x - kd * k_pio2_p1;
    double e1;
    double e2;
    double e3;
    const double a = two_sum(t, -(kd * k_pio2_p2), &e1);
    const double b = two_sum(a, -(kd * k_pio2_p3), &e2);
    const double lo = (e1 + e2) - kd * k_pio2_p4;
    *rh = two_sum(b, lo, &e3);
    *rl = e3;
    const double q = kd - 4.0 * floor(kd * 0.25);  // k mod 4 in {0, 1, 2, 3}, exact
    return (int32_t)q;
}

// sin(r + rl) = r + *tail (tail not yet added: the caller rounds once). |rl| <= ulp(r).
static double sin_kernel(double r, double rl, double *tail)
{
    const double z = r * r;
    double p = k_sin_c[7];
    for (int i = 6; i >= 0; --i) {
        p = k_sin_c[i] + z * p;
    }
    // d sin/dr = cos r ~ 1 - z/2 for the low word.
    *tail = rl * (1.0 - 0.5 * z) + (r * z) * p;
    return r;
}

// cos(r + rl) = w + *tail. z = r^2 is split into z + zl exactly and 1 - z/2 is formed
// with its rounding error kept (FastTwoSum), so only the small terms are rounded.
static double cos_kernel(double r, double rl, double *tail)
{
    double zl;
    const double z = two_sqr(r, &zl);
    const double hz = 0.5 * z;
    const double w = 1.0 - hz;
    double p = k_cos_c[6];
    for (int i = 5; i >= 0; --i) {
        p = k_cos_c[i] + z * p;
    }
    *tail = (((1.0 - w) - hz) - 0.5 * zl) + ((z * z) * p - r * rl);
    return w;
}

void starcal_sincos(double x, double *s, double *c)
{
    if (!(fabs(x) <= STARCAL_ELEM_TRIG_MAX_RAD)) {  // NaN, +-Inf, out of range
        *s = elem_nan();
        *c = elem_nan();
        return;
    }
    if (fabs(x) < 0x1p-27) {  // sin x = x (1 - x^2/6), cos x = 1 - x^2/2 round to x, 1
        *s = x;
        *c = 1.0;
        return;
    }
    double rh;
    double rl;
    double st;
    double ct;
    const int32_t q = trig_reduce(x, &rh, &rl);
    const double sh = sin_kernel(rh, rl, &st);
    const double ch = cos_kernel(rh, rl, &ct);
    const double sv = sh + st;
    const double cv = ch + ct;
    if (q == 0) {
        *s = sv;
        *c = cv;
    } else if (q == 1) {
        *s = cv;
        *c = -sv;
    } else if (q == 2) {
        *s = -sv;
        *c = -cv;
    } else {
        *s = -cv;
        *c = sv;
    }
}

// sin or cos alone: only the kernel the quadrant needs (sin x = +-sin r or +-cos r).
// Bit-identical to starcal_sincos (the same operations on the same values).
static double sin_or_cos(double x, int32_t shift)
{
    if (!(fabs(x) <= STARCAL_ELEM_TRIG_MAX_RAD)) {
        return elem_nan();
    }
    if (fabs(x) < 0x1p-27) {
        return shift == 0 ? x : 1.0;
    }
    double rh;
    double rl;
    double t;
    const int32_t q = (trig_reduce(x, &rh, &rl) + shift) & 3;
    // cos x = sin(x + pi/2): quadrant q + 1.
    double v;
    if ((q & 1) == 0) {
        v = sin_kernel(rh, rl, &t);
    } else {
        v = cos_kernel(rh, rl, &t);
    }
    const double r = v + t;
    return q >= 2 ? -r : r;
}

double starcal_sin(double x)
{
    return sin_or_cos(x, 0);
}

double starcal_cos(double x)
{
    return sin_or_cos(x, 1);
}

double starcal_tan(double x)
{
    if (!(fabs(x) <= STARCAL_ELEM_TRIG_MAX_RAD)) {
        return elem_nan();
    }
    if (fabs(x) < 0x1p-27) {  // tan x = x (1 + x^2/3) rounds to x
        return x;
    }
    double rh;
    double rl;
    double st;
    double ct;
    double ql;
    const int32_t q = trig_reduce(x, &rh, &rl);
    double sl;
    double cl;
    // sin and cos as normalised two-word numbers (|tail| < |head|: FastTwoSum exact).
    const double sh0 = sin_kernel(rh, rl, &st);
    const double ch0 = cos_kernel(rh, rl, &ct);
    const double sh = fast_two_sum(sh0, st, &sl);
    const double ch = fast_two_sum(ch0, ct, &cl);
    // tan = sin/cos in quadrants 0, 2 and -cos/sin in 1, 3; both words of the quotient.
    if ((q & 1) == 0) {
        const double t = dd_div(sh, sl, ch, cl, &ql);
        return t + ql;
    }
    const double t = dd_div(ch, cl, sh, sl, &ql);
    return -(t + ql);
}

// ---- atan, atan2, asin, acos ------------------------------------------------------------

// atan(j/16), j = 0..16, in two words.
static const double k_atan_tab[17][2] = {
    {0x0.0p+0, 0x0.0p+0},
    {0x1.ff55bb72cfdeap-5, -0x1.c934d86d23f1dp-60},
    {0x1.fd5ba9aac2f6ep-4, -0x1.cd37686760c17p-59},
    {0x1.7b97b4bce5b02p-3, 0x1.347b0b4f881cap-58},
    {0x1.f5b75f92c80ddp-3, 0x1.8ab6e3cf7afbdp-57},
    {0x1.362773707ebccp-2, -0x1.963a544b672d8p-57},
    {0x1.6f61941e4def1p-2, -0x1.c63aae6f6e918p-56},
    {0x1.a64eec3cc23fdp-2, -0x1.24dec1b50b7ffp-56},
    {0x1.dac670561bb4fp-2, 0x1.a2b7f222f65e2p-56},
    {0x1.0657e94db30d0p-1, -0x1.d5b495f6349e6p-56},
    {0x1.1e00babdefeb4p-1, -0x1.928df287a668fp-58},
    {0x1.345f01cce37bbp-1, 0x1.1021137c71102p-55},
    {0x1.4978fa3269ee1p-1, 0x1.2419a87f2a458p-56},
    {0x1.5d58987169b18p-1, 0x1.0028e4bc5e7cap-57},
    {0x1.700a7c5784634p-1, -0x1.8c34d25aadef6p-56},
    {0x1.819d0b7158a4dp-1, -0x1.bf76229d3b917p-56},
    {0x1.921fb54442d18p-1, 0x1.1a62633145c07p-55},
};
// atan u = u + u z (A1 + z A2 + ... + z^4 A5), A_n = (-1)^n/(2n+1).
static const double k_atan_c[5] = {
    -0x1.5555555555555p-2, 0x1.999999999999ap-3, -0x1.2492492492492p-3,
    0x1.c71c71c71c71cp-4,  -0x1.745d1745d1746p-4,
};

// atan(t + dt) = hi + *lo for 0 <= t <= 1, |dt| <= 2^-50 t. With c = j/16 nearest t,
// u = (t - c)/(1 + t c) (t - c exact by Sterbenz, t c and the quotient in two words),
// |u| <= 1/32, and atan(t) = atan(c) + atan(u).
static double atan_core(double t, double dt, double *lo)
{
    const double jd = floor(16.0 * t + 0.5);
    const int32_t j = (int32_t)jd;
    double u;
    double ul;
    if (j == 0) {
        u = t;
        ul = dt;
    } else {
        const double c = jd * 0.0625;
        const double n = t - c;
        double pe;
        double de;
        const double p = two_prod(t, c, &pe);
        const double d = fast_two_sum(1.0, p, &de);
        u = dd_div(n, dt, d, (de + pe) + dt * c, &ul);
    }
    const double z = u * u;
    double p = k_atan_c[4];
    for (int i = 3; i >= 0; --i) {
        p = k_atan_c[i] + z * p;
    }
    // d atan/du = 1/(1 + z) ~ 1 - z for the low word.
    const double tail = (u * z) * p + ul * (1.0 - z);
    if (j == 0) {
        *lo = tail;
        return u;
    }
    double e;
    const double s = fast_two_sum(k_atan_tab[j][0], u, &e);
    *lo = e + (k_atan_tab[j][1] + tail);
    return s;
}

// atan2 of two positive finite two-word numbers (y = yh + yl, x = xh + xl, |yl| and |xl|
// below 2^-50 of their high words): the angle in [0, pi/2] as hi + *lo.
static double atan2_pos(double yh, double yl, double xh, double xl, double *lo)
{
    if (yh <= xh) {
        if (yh < xh * k_two_pm60) {  // atan t = t (1 - t^2/3 ...), t < 2^-60
            *lo = 0.0;
            return yh / xh;
        }
    } else if (xh < yh * k_two_pm60) {  // pi/2 - x/y
        *lo = k_pio2_lo - xh / yh;
        return k_pio2_hi;
    }
    // Scale both by a power of two into [2^-560, 2^500] so the Dekker products below
    // neither overflow nor underflow (exact: the ratio is at least 2^-60).
    const double m = yh > xh ? yh : xh;
    double sc = 1.0;
    if (m > k_two_p500) {
        sc = k_two_m600;
    } else if (m < k_two_m500) {
        sc = k_two_p600;
    }
    yh *= sc;
    yl *= sc;
    xh *= sc;
    xl *= sc;
    double ql;
    double al;
    if (yh <= xh) {
        const double q = dd_div(yh, yl, xh, xl, &ql);
        return atan_core(q, ql, lo);
    }
    const double q = dd_div(xh, xl, yh, yl, &ql);
    const double ah = atan_core(q, ql, &al);
    double e;
    const double s = fast_two_sum(k_pio2_hi, -ah, &e);
    *lo = (e + k_pio2_lo) - al;
    return s;
}

double starcal_atan(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    const double ax = fabs(x);
    double r;
    if (ax <= 1.0) {
        double lo;
        const double hi = atan_core(ax, 0.0, &lo);
        r = hi + lo;
    } else if (ax > 0x1p60) {  // pi/2 - 1/x rounds to pi/2 (also for +-Inf)
        r = k_pio2_hi;
    } else {
        // atan x = pi/2 - atan(1/x), 1/x in two words.
        double pe;
        double lo;
        double e;
        const double u = 1.0 / ax;
        const double p = two_prod(u, ax, &pe);
        const double ul = ((1.0 - p) - pe) / ax;
        const double hi = atan_core(u, ul, &lo);
        const double s = fast_two_sum(k_pio2_hi, -hi, &e);
        r = s + ((e + k_pio2_lo) - lo);
    }
    return signbit(x) ? -r : r;
}

double starcal_atan2(double y, double x)
{
    if (elem_isnan(x) || elem_isnan(y)) {
        return x + y;
    }
    const int y_neg = signbit(y) != 0;
    const int x_neg = signbit(x) != 0;
    const double ay = fabs(y);
    const double ax = fabs(x);
    double r;
    if (ay == 0.0) {
        r = x_neg ? k_pi_hi : 0.0;  // atan2(+-0, +0 or x > 0) = +-0; (+-0, -0 or x < 0) = +-pi
    } else if (ax == HUGE_VAL) {
        if (ay == HUGE_VAL) {
            r = x_neg ? 0x1.2d97c7f3321d2p+1 : 0x1.921fb54442d18p-1;  // 3pi/4, pi/4
        } else {
            r = x_neg ? k_pi_hi : 0.0;
        }
    } else if (ax == 0.0 || ay == HUGE_VAL) {  // on the y axis
        r = k_pio2_hi;
    } else {
        double lo;
        const double hi = atan2_pos(ay, 0.0, ax, 0.0, &lo);
        if (x_neg) {  // pi - angle
            double e;
            const double s = fast_two_sum(k_pi_hi, -hi, &e);
            r = s + ((e + k_pi_lo) - lo);
        } else {
            r = hi + lo;
        }
    }
    return y_neg ? -r : r;
}

// sqrt(1 - x^2) = hi + *lo for 0 <= ax <= 1 (both words: 1 - x^2 is formed exactly in
// two words, the square root corrected by one Newton step on the two-word argument).
static double sqrt_one_minus_sq(double ax, double *lo)
{
    double wl;
    double w;
    if (ax <= 0.5) {
        double pe;
        double e;
        const double p = two_sqr(ax, &pe);
        w = fast_two_sum(1.0, -p, &e);
        wl = e - pe;
    } else {
        // (1 - x)(1 + x): 1 - x exact (Sterbenz), 1 + x in two words.
        double be;
        double pe;
        const double a = 1.0 - ax;
        const double b = fast_two_sum(1.0, ax, &be);
        w = two_prod(a, b, &pe);
        wl = pe + a * be;
    }
    if (!(w > 0.0)) {
        *lo = 0.0;
        return 0.0;
    }
    double se;
    const double s = sqrt(w);
    const double ss = two_sqr(s, &se);
    *lo = (((w - ss) - se) + wl) / (2.0 * s);
    return s;
}

double starcal_asin(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    const double ax = fabs(x);
    if (ax > 1.0) {
        return elem_nan();
    }
    if (ax < 0x1p-27) {  // asin x = x (1 + x^2/6) rounds to x
        return x;
    }
    double r;
    if (ax == 1.0) {
        r = k_pio2_hi;
    } else {
        double cl;
        double lo;
        const double ch = sqrt_one_minus_sq(ax, &cl);
        const double hi = atan2_pos(ax, 0.0, ch, cl, &lo);
        r = hi + lo;
    }
    return x < 0.0 ? -r : r;
}

double starcal_acos(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    const double ax = fabs(x);
    if (ax > 1.0) {
        return elem_nan();
    }
    if (ax < 0x1p-57) {  // pi/2 - x rounds to pi/2
        return k_pio2_hi;
    }
    if (ax == 1.0) {
        return x > 0.0 ? 0.0 : k_pi_hi;
    }
    double sl;
    double lo;
    const double sh = sqrt_one_minus_sq(ax, &sl);
    const double hi = atan2_pos(sh, sl, ax, 0.0, &lo);
    if (x < 0.0) {
        double e;
        const double s = fast_two_sum(k_pi_hi, -hi, &e);
        return s + ((e + k_pi_lo) - lo);
    }
    return hi + lo;
}

double starcal_hypot(double a, double b)
{
    double x = fabs(a);
    double y = fabs(b);
    if (x == HUGE_VAL || y == HUGE_VAL) {
        return HUGE_VAL;
    }
    if (elem_isnan(x) || elem_isnan(y)) {
        return x + y;
    }
    if (y > x) {
        const double t = x;
        x = y;
        y = t;
    }
    if (y <= x * 0x1p-30) {  // x sqrt(1 + (y/x)^2) rounds to x (also x = y = 0)
        return x;
    }
    double sc = 1.0;
    if (x > k_two_p500) {
        sc = k_two_p600;
        x *= k_two_m600;
        y *= k_two_m600;
    } else if (x < k_two_m500) {
        sc = k_two_m600;
        x *= k_two_p600;
        y *= k_two_p600;
    }
    // x^2 + y^2 in two words, then sqrt with one correction step.
    double e1;
    double e2;
    double es;
    double re;
    const double p1 = two_sqr(x, &e1);
    const double p2 = two_sqr(y, &e2);
    const double s = two_sum(p1, p2, &es);
    const double sl = es + (e1 + e2);
    const double r = sqrt(s);
    const double rr = two_sqr(r, &re);
    const double rl = (((s - rr) - re) + sl) / (2.0 * r);
    return (r + rl) * sc;
}

// ---- exp --------------------------------------------------------------------------------

// ln 2 = LN2_HI + LN2_LO, LN2_HI with 32 significant bits (k LN2_HI exact for |k| < 2^21).
static const double k_ln2_hi = 0x1.62e42fee00000p-1;
static const double k_ln2_lo = 0x1.a39ef35793c76p-33;
static const double k_inv_ln2 = 0x1.71547652b82fep+0;
// exp r = 1 + r + r^2 (E2 + r E3 + ... + r^12 E14), E_n = 1/n!.
static const double k_exp_c[13] = {
    0x1.0000000000000p-1,  0x1.5555555555555p-3,  0x1.5555555555555p-5,
    0x1.1111111111111p-7,  0x1.6c16c16c16c17p-10, 0x1.a01a01a01a01ap-13,
    0x1.a01a01a01a01ap-16, 0x1.71de3a556c734p-19, 0x1.27e4fb7789f5cp-22,
    0x1.ae64567f544e4p-26, 0x1.1eed8eff8d898p-29, 0x1.6124613a86d09p-33,
    0x1.93974a8c07c9dp-37,
};

// exp(x + xl) = hi + *lo (before the scaling by 2^*k), |x| <= 709.79, |xl| <= 2^-50 |x|.
static double exp_core(double x, double xl, int32_t *k, double *lo)
{
    const double kd = floor(x * k_inv_ln2 + 0.5);
    *k = (int32_t)kd;
    // x - k LN2_HI is exact (k LN2_HI has <= 43 bits, Sterbenz-like cancellation).
    double rl;
    const double rh0 = x - kd * k_ln2_hi;
    const double rh = two_sum(rh0, xl - kd * k_ln2_lo, &rl);
    double p = k_exp_c[12];
    for (int i = 11; i >= 0; --i) {
        p = k_exp_c[i] + rh * p;
    }
    const double q = (rh * rh) * p;
    double e;
    const double s = fast_two_sum(1.0, rh, &e);  // |rh| <= 0.35
    *lo = e + (rl * (1.0 + rh) + q);
    return s;
}

// v 2^k for any k in [-1100, 1100] (two exact power-of-two factors; a subnormal result is
// rounded once in the last multiplication).
static double scale2(double v, int32_t k)
{
    if (k > 1000) {
        return (v * pow2i(k - 1000)) * pow2i(1000);
    }
    if (k < -1000) {
        return (v * pow2i(k + 1000)) * pow2i(-1000);
    }
    return v * pow2i(k);
}

double starcal_exp(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    if (x > 0x1.62e42fefa39efp+9) {  // > ln(DBL_MAX): overflow
        return HUGE_VAL;
    }
    if (x < -0x1.74910d52d3052p+9) {  // < ln(2^-1075): underflow to +0
        return 0.0;
    }
    if (fabs(x) < 0x1p-54) {
        return 1.0 + x;
    }
    int32_t k;
    double lo;
    const double hi = exp_core(x, 0.0, &k, &lo);
    return scale2(hi + lo, k);
}

// ---- log, log1p, log10 ------------------------------------------------------------------

// 2 atanh s = 2 s + 2 s z (L1 + z L2 + ... + z^10 L11), z = s^2, L_n = 1/(2n+1).
static const double k_log_c[11] = {
    0x1.5555555555555p-2, 0x1.999999999999ap-3, 0x1.2492492492492p-3, 0x1.c71c71c71c71cp-4,
    0x1.745d1745d1746p-4, 0x1.3b13b13b13b14p-4, 0x1.1111111111111p-4, 0x1.e1e1e1e1e1e1ep-5,
    0x1.af286bca1af28p-5, 0x1.8618618618618p-5, 0x1.642c8590b2164p-5,
};

// log(x + xl) = hi + *lo for finite x > 0, |xl| <= 2^-52 x. x = 2^e m exactly with
// m in [sqrt(1/2), sqrt(2)); log m = 2 atanh((m - 1)/(m + 1)).
static double log_core(double x, double xl, double *lo)
{
    int32_t e = 0;
    if (x < 0x1p-1022) {  // subnormal: scale into the normal range first
        x *= 0x1p54;
        xl *= 0x1p54;
        e = -54;
    }
    const uint64_t bits = double_to_bits(x);
    e += (int32_t)((bits >> 52) & 0x7ffU) - 1023;
    // m = x 2^-e in [1, 2): the same mantissa bits with exponent field 1023.
    double m = bits_to_double((bits & UINT64_C(0x000fffffffffffff)) | UINT64_C(0x3ff0000000000000));
    double ml = (xl == 0.0) ? 0.0 : scale2(xl, -e);  // -e may exceed 1023
    if (m > 0x1.6a09e667f3bcdp+0) {  // > sqrt(2): m/2, exact
        m *= 0.5;
        ml *= 0.5;
        e += 1;
    }
    // s = (m - 1)/(m + 1) in two words: m - 1 exact (Sterbenz), m + 1 by TwoSum.
    const double f = m - 1.0;
    double de;
    const double d = two_sum(m, 1.0, &de);
    double sl;
    const double sh = dd_div(f, ml, d, de + ml, &sl);
    const double z = sh * sh;
    double p = k_log_c[10];
    for (int i = 9; i >= 0; --i) {
        p = k_log_c[i] + z * p;
    }
    // d(2 atanh s)/ds = 2/(1 - s^2) ~ 2 (1 + z) for the low word.
    const double lm_lo = 2.0 * sl * (1.0 + z) + (2.0 * sh * z) * p;
    const double ed = (double)e;
    double se;
    const double s = two_sum(ed * k_ln2_hi, 2.0 * sh, &se);
    *lo = se + (ed * k_ln2_lo + lm_lo);
    return s;
}

double starcal_log(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    if (x < 0.0) {
        return elem_nan();
    }
    if (x == 0.0) {
        return -HUGE_VAL;
    }
    if (x == HUGE_VAL) {
        return x;
    }
    double lo;
    const double hi = log_core(x, 0.0, &lo);
    return hi + lo;
}

double starcal_log1p(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    if (x < -1.0) {
        return elem_nan();
    }
    if (x == -1.0) {
        return -HUGE_VAL;
    }
    if (x == HUGE_VAL) {
        return x;
    }
    if (fabs(x) < 0x1p-54) {  // log1p x = x (1 - x/2) rounds to x
        return x;
    }
    double ul;
    double lo;
    const double u = two_sum(1.0, x, &ul);  // 1 + x exactly in two words
    const double hi = log_core(u, ul, &lo);
    return hi + lo;
}

// 1/ln 10 in two words.
static const double k_inv_ln10_hi = 0x1.bcb7b1526e50ep-2;
static const double k_inv_ln10_lo = 0x1.95355baaafad3p-57;

double starcal_log10(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    if (x < 0.0) {
        return elem_nan();
    }
    if (x == 0.0) {
        return -HUGE_VAL;
    }
    if (x == HUGE_VAL) {
        return x;
    }
    double lo;
    double pe;
    const double hi = log_core(x, 0.0, &lo);
    const double p = two_prod(hi, k_inv_ln10_hi, &pe);
    return p + ((pe + hi * k_inv_ln10_lo) + lo * k_inv_ln10_hi);
}

// ---- erf ----------------------------------------------------------------------------------

// 2/sqrt(pi) in two words.
static const double k_tsp_hi = 0x1.20dd750429b6dp+0;
static const double k_tsp_lo = 0x1.1ae3a914fed80p-56;
// erf x = (2/sqrt(pi)) x (1 + z (a1 + z a2 + ... + z^12 a13)), a_n = (-1)^n/(n! (2n+1)),
// z = x^2 < 0.1914 (truncation a14 z^14 < 2^-64).
static const double k_erf0_c[13] = {
    -0x1.5555555555555p-2, // n = 1
    0x1.999999999999ap-4, // n = 2
    -0x1.8618618618618p-6, // n = 3
    0x1.2f684bda12f68p-8, // n = 4
    -0x1.8d3018d3018d3p-11, // n = 5
    0x1.c01c01c01c01cp-14, // n = 6
    -0x1.bbd779334ef0bp-17, // n = 7
    0x1.87a00187a0018p-20, // n = 8
    -0x1.3777c55568ccdp-23, // n = 9
    0x1.c2e3054870b38p-27, // n = 10
    -0x1.2b67310aa9f3ap-30, // n = 11
    0x1.6f448e13e85e1p-34, // n = 12
    -0x1.a289ee7e40f74p-38, // n = 13
};
// Row i: the Taylor expansion of erf at the centre c = (i + 4)/8 (j = 4..47):
// erf(c + h) = erf c + sum_{n=1..12} a_n h^n, a_n = erf^(n)(c)/n!
//            = (2/sqrt(pi)) (-1)^(n-1) H_{n-1}(c) exp(-c^2)/n!  (A&S 7.1.19, 22.2.14),
// stored as erf c (two words), a_1 (two words), a_2..a_12. For |h| <= 1/16 the
// truncation is below 2^-64 of erf (computed with mpmath at 300 bits).
#define ELEM_ERF_ORDER 12
static const double k_erf_tab[44][ELEM_ERF_ORDER + 3] = {
    {
        0x1.0a7ef5c18edd2p-1, 0x1.5e809f1a31a28p-56, 0x1.c1efca49a5011p-1,
        0x1.4c081d7f49500p-55, -0x1.c1efca49a5011p-2, -0x1.2bf531866e00cp-3,
        0x1.76f27de80980ep-3, 0x1.dfeeb5a3e3346p-8, -0x1.99f13b26a7676p-5,
        0x1.623c617f0f515p-8, 0x1.493d480930d14p-7, -0x1.1c1645ee62c3cp-9,
        -0x1.9b6f2543cb46cp-10, 0x1.04c10aa85c4bdp-11, 0x1.9bca40e3c05b8p-13,
    },
    {
        0x1.3f196dcd0f135p-1, -0x1.f25f4f6fdf70bp-56, 0x1.86e9694134b9ep-1,
        -0x1.3bda1314b1d68p-55, -0x1.e8a3c39181e85p-2, -0x1.c8105021682e3p-5,
        0x1.6963c8a39d692p-3, -0x1.c1242dfffc503p-6, -0x1.52b2668e8627dp-5,
        0x1.c7cd9c1ca7367p-7, 0x1.b62f4a7484034p-8, -0x1.dc3b46fdc32b4p-9,
        -0x1.81148d81da2abp-11, 0x1.63796d17c397ep-11, 0x1.55121d5901343p-15,
    },
    {
        0x1.6c1c9759d0e5fp-1, 0x1.b1432f2cbc455p-55, 0x1.492e42d78d2c5p-1,
        -0x1.8bd386a7ba3f6p-55, -0x1.edc5644353c27p-2, 0x1.b6e8591f66e5bp-6,
        0x1.349b5eaa14598p-3, -0x1.b42a1890ce411p-5, -0x1.b8477966b3381p-6,
        0x1.2e0afb0bb961ep-6, 0x1.2db332f9e64d4p-9, -0x1.04105cd6d527ep-8,
        0x1.86234ec3372d9p-13, 0x1.4725abcb993b6p-11, -0x1.bd5eea735c608p-14,
    },
    {
        0x1.91724951b8fc6p-1, -0x1.27912dd352f8bp-55, 0x1.0cab61f084b93p-1,
        0x1.098a511a778e7p-56, -0x1.d62beb64e8441p-2, 0x1.7c9d756a115bbp-4,
        0x1.cc60567d78c2bp-4, -0x1.1350f4b222ac7p-4, -0x1.53bb4a5af4fbep-7,
        0x1.30ac21937fa54p-6, -0x1.e3f4d17a9ac97p-10, -0x1.aae22e15f782dp-9,
        0x1.d6e44e4c09455p-11, 0x1.9900077d94d8ap-12, -0x1.94ae412712f8bp-13,
    },
    {
        0x1.af767a741088bp-1, -0x1.c97f778122797p-56, 0x1.a911f096fbc26p-2,
        -0x1.086a09f735b33p-56, -0x1.a911f096fbc26p-2, 0x1.1b614b0f52819p-3,
        0x1.1b614b0f52819p-4, -0x1.1b614b0f52819p-4, 0x1.2e45a565ad570p-8,
        0x1.f096fd702f0efp-7, -0x1.391146bb981a2p-8, -0x1.ee30d995fae39p-10,
        0x1.4176c4374eb1ep-10, 0x1.66b6afbde3cc2p-14, -0x1.a38bca0efc115p-13,
    },
    {
        0x1.c6dad2829ec62p-1, -0x1.ab76d4cba3d05p-57, 0x1.45e99bcbb7915p-2,
        0x1.7bcd0125a8155p-56, -0x1.6ea6cf452e838p-2, 0x1.4cb3cf0aa0b9bp-3,
        0x1.ca5083167a246p-6, -0x1.f65d15f1cf8d7p-5, 0x1.fd1c6c11eda72p-7,
        0x1.3acc78420e9d3p-7, -0x1.8b43c43f205b7p-8, -0x1.79b04d104b47ap-12,
        0x1.2e527649b7b04p-10, -0x1.731a0a163486bp-13, -0x1.28de963721690p-13,
    },
    {
        0x1.d8865d98abe01p-1, -0x1.fcec4afb974d9p-55, 0x1.e4652fadcb6b2p-3,
        -0x1.e950836901024p-61, -0x1.2ebf3dcc9f22fp-2, 0x1.571d01c5c56bep-3,
        -0x1.93a9a7bb7ed94p-8, -0x1.8281ce0b34fa4p-5, 0x1.5d0003af70568p-6,
        0x1.db43c97264485p-9, -0x1.75672cebadac5p-8, 0x1.cc22555d6cd4ep-11,
        0x1.a0074f860d925p-11, -0x1.53b177f074426p-12, -0x1.ba66102895704p-15,
    },
    {
        0x1.e5768c3b4a3fcp-1, 0x1.8b62674f89890p-57, 0x1.5ce595c455b0ap-3,
        0x1.c317415c2c6e1p-59, -0x1.dfbbadedf5d2ep-3, 0x1.4374d82e04c67p-3,
        -0x1.f3b8d52d35665p-6, -0x1.f572c4c8c7b0cp-6, 0x1.6b16f52c58b2bp-6,
        -0x1.73ffa9b859606p-10, -0x1.1740474706a1cp-8, 0x1.9da3d48ffd0a3p-10,
        0x1.534f6c4dc679bp-12, -0x1.6392df39d614dp-12, 0x1.e13333b2abeefp-16,
    },
    {
        0x1.eea5557137ae0p-1, -0x1.385e445f2c96dp-55, 0x1.e723726b824a9p-4,
        -0x1.2203197eea764p-59, -0x1.6d5a95d0a1b7fp-3, 0x1.1c2a02beb6ab8p-3,
        -0x1.6d5a95d0a1b7fp-5, -0x1.e723726b824a9p-7, 0x1.3ca3d72c47e3bp-6,
        -0x1.36d73a61dbabfp-8, -0x1.35ae4e395fa0cp-9, 0x1.c0380c3978d47p-10,
        -0x1.85b5f522cea21p-14, -0x1.0acef87389254p-12, 0x1.45db0652058b6p-14,
    },
    {
        0x1.f4f693b67bd77p-1, -0x1.3a1ee1406c356p-56, 0x1.499d478bca735p-4,
        0x1.31c41d17378e2p-60, -0x1.0bcfca21947dbp-3, 0x1.d6631e1a28e9ep-4,
        -0x1.974c03686729dp-5, -0x1.17d430bd57df4p-9, 0x1.d857f2c4bc9b6p-7,
        -0x1.954ab0f57a01ep-8, -0x1.2e43eef270fc5p-11, 0x1.71cd78555df62p-10,
        -0x1.75457224274f8p-12, -0x1.07892ddcb78e9p-13, 0x1.70f93e04bd30dp-14,
    },
    {
        0x1.f92d077f8d56dp-1, 0x1.8b55ef493fce7p-56, 0x1.b055303221015p-5,
        0x1.cba9ea60ed019p-59, -0x1.7a4a8a2bdce13p-4, 0x1.7148c3d57c312p-4,
        -0x1.8a0da54306154p-5, 0x1.b22257dd01249p-8, 0x1.25b378c92a6c0p-7,
        -0x1.8d10fb6b8006fp-8, 0x1.7ec1d1d8d3387p-11, 0x1.d4cf0ad2e6ca3p-11,
        -0x1.d041eea2258aep-12, -0x1.6d70cffe71229p-18, 0x1.2007a6d7935c6p-14,
    },
    {
        0x1.fbe61eef4cf6ap-1, 0x1.15ded88667618p-55, 0x1.12ceb37ff9bc3p-5,
        0x1.a3b0b09d34761p-59, -0x1.01a1c847fa207p-4, 0x1.143d1c6f4f093p-4,
        -0x1.5a316520b81bap-5, 0x1.779b1e57043ccp-7, 0x1.0d099c7b29ddep-8,
        -0x1.42fcbaa85e8aap-8, 0x1.76ff57db443cap-10, 0x1.7bda79657b833p-12,
        -0x1.991c209f22659p-12, 0x1.353eeafcf9fccp-14, 0x1.2e9cb5a4b81e1p-15,
    },
    {
        0x1.fd9ae142795e3p-1, 0x1.972801904b9a3p-56, 0x1.529b9e8cf9a1ep-6,
        0x1.b47becf12c4e4p-61, -0x1.529b9e8cf9a1ep-5, 0x1.8b0ae3a478923p-5,
        -0x1.1a2c59757ab19p-5, 0x1.ace7404c2b226p-7, 0x1.e1935ea65d580p-12,
        -0x1.bae0ab9d91458p-9, 0x1.a11434425e8e8p-10, -0x1.a46c56b1bf347p-15,
        -0x1.13917bd98236ap-12, 0x1.b3399158e1fdap-14, 0x1.5efa63f686f78p-18,
    },
    {
        0x1.fea4218d6594ap-1, -0x1.e3333d8f7d98cp-58, 0x1.94624e78e0fafp-7,
        -0x1.41864737c78ffp-61, -0x1.ada873606f0aap-6, 0x1.0ea475da3be7fp-5,
        -0x1.afe553fa44f40p-6, 0x1.9973b489fa221p-7, -0x1.dd78ee1541166p-10,
        -0x1.ea03bb2493671p-10, 0x1.6aa2c0b920d39p-10, -0x1.2fdb2fcf76069p-12,
        -0x1.01788a2adcda8p-13, 0x1.8dd7aaa44262bp-14, -0x1.f70c69dddafe1p-17,
    },
    {
        0x1.ff404760319b4p-1, 0x1.f142071432025p-56, 0x1.d4143a9dfe965p-8,
        -0x1.6eec3c35c7ed7p-63, -0x1.074b60f8df349p-6, 0x1.63ef61e824425p-6,
        -0x1.38a98327890e6p-6, 0x1.5d3b17bbe0f22p-7, -0x1.7cae0d45b1a6ap-9,
        -0x1.5f8313b6fdd59p-11, 0x1.0602e33b9ef4ap-10, -0x1.8352cd05696b8p-12,
        -0x1.80c1330a27b22p-17, 0x1.11321ce0dc8f3p-14, -0x1.7ca5429a38511p-16,
    },
    {
        0x1.ff9960f3eb327p-1, -0x1.08b1ca6e97f80p-56, 0x1.06918b6355624p-8,
        0x1.21b463b8e3a00p-62, -0x1.37ccd585f564bp-7, 0x1.c1ec102e364f1p-7,
        -0x1.ae59615f8eb1ap-7, 0x1.11dae47350ddep-7, -0x1.982b274b81788p-9,
        0x1.0283e0b81b24ap-13, 0x1.377c452e88a90p-11, -0x1.61ec70a692e42p-12,
        0x1.cae81a7d269ecp-15, 0x1.092767732524fp-15, -0x1.5cf9e49762523p-16,
    },
    {
        0x1.ffcaa8f4c9beap-1, 0x1.b0cee160116f9p-55, 0x1.1d83170fbf6fbp-9,
        0x1.ea3671efbb74ap-63, -0x1.64e3dcd3af4bap-8, 0x1.119da0c46ccb1p-7,
        -0x1.1a89b97ceac69p-7, 0x1.90e81283faacep-8, -0x1.6ecdbf67c97f8p-9,
        0x1.1c610bcb9f2f4p-11, 0x1.11551df364bafp-12, -0x1.067178c82ec16p-12,
        0x1.4a84485ac08c0p-14, 0x1.58bd113f5a0acp-18, -0x1.d87265f65a35ap-17,
    },
    {
        0x1.ffe514bbdc197p-1, -0x1.cd963345b5c6dp-58, 0x1.2ce898809244ep-10,
        0x1.092b45493a9e8p-64, -0x1.8af14828bffa7p-9, 0x1.407fbd18f1201p-8,
        -0x1.62d4c6d49c7b0p-8, 0x1.146c4b3e28c45p-8, -0x1.267f3bc3eb5a4p-9,
        0x1.64f891b0c9bd5p-11, 0x1.229ef0be9e918p-15, -0x1.4006bb88db24fp-13,
        0x1.3631d47d55298p-14, -0x1.5a7e166eeb7a4p-17, -0x1.c0ce5a29eef4cp-18,
    },
    {
        0x1.fff2cfb0453d9p-1, 0x1.9a913686042a3p-55, 0x1.3360ccd23db3ap-11,
        0x1.39e15444e9dddp-69, -0x1.a6a519a114d70p-10, 0x1.69cf466ccdf62p-9,
        -0x1.ab0c273ac263ep-9, 0x1.6935960664d74p-9, -0x1.b2755bfd73556p-10,
        0x1.52b6263f0c0e7p-11, -0x1.7557726380065p-14, -0x1.2abb3cb37d67fp-14,
        0x1.cd592454e7d28p-15, -0x1.09d09f8254931p-16, -0x1.1f87c15445595p-20,
    },
    {
        0x1.fff9ba420e834p-1, 0x1.1379ec5aa630ep-56, 0x1.30538fbb77ecdp-12,
        0x1.8c5e8c1b3532fp-69, -0x1.b5781e9d7c647p-11, 0x1.89e17c074d373p-10,
        -0x1.ed4ac7daea43ep-10, 0x1.c11f27065ca3fp-10, -0x1.2add1ce773e8ep-10,
        0x1.151f7854a4982p-11, -0x1.1c63ff4200387p-13, -0x1.0ec4b7a0e2922p-16,
        0x1.1814499946fc1p-15, -0x1.f1014fd3fb252p-17, 0x1.119cf80980e9dp-19,
    },
    {
        0x1.fffd1ac4135f9p-1, 0x1.eeafa1ecd6cefp-55, 0x1.2408e9ba3327fp-13,
        -0x1.7e1d81587040cp-67, -0x1.b60d5e974cbbep-12, 0x1.9db74b1d1dcdep-11,
        -0x1.11c85b1e8ff57p-10, 0x1.0a7b5546b5147p-10, -0x1.82f235b05094ep-11,
        0x1.998b47c657967p-12, -0x1.1aa5e236f52b3p-13, 0x1.d2a33c9487ebdp-17,
        0x1.05ff38163998dp-16, -0x1.6a2c7a4c7a4fap-17, 0x1.96c6821168fd5p-19,
    },
    {
        0x1.fffeb3ebb267bp-1, 0x1.e47f697047cbap-57, 0x1.0f9e1b4dd36dfp-14,
        -0x1.3fedc80d9c7aep-71, -0x1.a8670aa99a5bcp-13, 0x1.a3737e2a2f2bcp-12,
        -0x1.24544f02d2a7ep-11, 0x1.2e7e763d3371bp-11, -0x1.da496e53546cfp-12,
        0x1.176cf6641d8cap-12, -0x1.d2ac6c8cdd1ebp-14, 0x1.aafdbd335f9fcp-16,
        0x1.03f2f284de14cp-18, -0x1.ab2ef5582c7b5p-18, 0x1.6e35d70bd3c3ep-19,
    },
    {
        0x1.ffff6f9f67e55p-1, 0x1.e1e4483ba034bp-55, 0x1.e9b5e8d00ce77p-16,
        -0x1.cbbe2ecd1cfacp-70, -0x1.8de3cd290a7c0p-14, 0x1.9aa489e3cad21p-13,
        -0x1.2c7d5ef053eb0p-12, 0x1.490a4d230eab9p-12, -0x1.145464ea2872bp-12,
        0x1.647f721c135ebp-13, -0x1.567479c97cce7p-14, 0x1.b2c3201a66dd9p-16,
        -0x1.38933c0f0c9fap-19, -0x1.8070948011d1bp-19, 0x1.ff3236f426a50p-20,
    },
    {
        0x1.ffffc316d9ed0p-1, -0x1.8b32f44f46b3bp-55, 0x1.abe09e9144b5ep-17,
        0x1.308300923fe4bp-71, -0x1.690585ca91f98p-15, 0x1.84522fe8815bcp-14,
        -0x1.298f8d45f650ap-13, 0x1.577577885f858p-13, -0x1.330aab77d471cp-13,
        0x1.ac9997dd049bcp-14, -0x1.cc1578b9af656p-15, 0x1.64c530bff5499p-16,
        -0x1.34f0301aa55b8p-18, -0x1.5f92b1610bdc3p-21, 0x1.1e1d7e12793fdp-20,
    },
    {
        0x1.ffffe710d565ep-1, 0x1.c9ea52d76dc04p-55, 0x1.6a597219a93dap-18,
        -0x1.cbf8fbc2cd5cdp-72, -0x1.3d0e43d67415ep-16, 0x1.62ccea63cb0c5p-15,
        -0x1.1c07721ac7fe5p-14, 0x1.586bafc9b9889p-14, -0x1.46153fb989863p-14,
        0x1.e827fafaa2516p-15, -0x1.1f6304de1316ep-15, 0x1.013525f7fb03fp-16,
        -0x1.377413bec5d3bp-18, 0x1.dd7f3b681270fp-22, 0x1.dc7faa4de456ap-22,
    },
    {
        0x1.fffff618c3da6p-1, -0x1.19309ce23aa3ep-58, 0x1.296a70f414053p-19,
        0x1.036e65808a17dp-74, -0x1.0d88765d3224bp-17, 0x1.394b1fa67116dp-16,
        -0x1.05760ad1bcf9ap-15, 0x1.4c1fe48a5aa68p-15, -0x1.4b98203383ad1p-15,
        0x1.085c0f8220827p-15, -0x1.510a3c05c70ffp-16, 0x1.516554a419344p-17,
        -0x1.f31a25c84a6cfp-19, 0x1.b0737cb186e0ep-21, 0x1.49b56fe56c743p-24,
    },
    {
        0x1.fffffc2f171e3p-1, 0x1.85edd0395f475p-55, 0x1.d9371e2ff7c35p-21,
        0x1.0aed0951e078dp-75, -0x1.bba3ac4cf8472p-19, 0x1.0b6a7b0f1b586p-17,
        -0x1.d06f586093ea7p-17, 0x1.3436bc9fc46f6p-16, -0x1.4357b5546e9f3p-16,
        0x1.110de49c0acd0p-16, -0x1.7566beee1bb2fp-17, 0x1.99f5c54c5ea75p-18,
        -0x1.5d6903bb02d10p-19, 0x1.a0431133a7b2dp-21, -0x1.833324e429526p-24,
    },
    {
        0x1.fffffe92ced93p-1, -0x1.d2db2ecfe14aep-55, 0x1.6ce1aa3fd7bddp-22,
        0x1.bf15b0bc56aabp-80, -0x1.617a9cedd8ffep-20, 0x1.b95fa39b39f7fp-19,
        -0x1.8e1fc41538bd9p-18, 0x1.137172180139ep-17, -0x1.2eb290b1828d4p-17,
        0x1.0d8c35cb01026p-17, -0x1.88856a366325dp-18, 0x1.d25c45f8a9f83p-19,
        -0x1.bbbb8753a480dp-20, 0x1.40016003f88c1p-21, -0x1.20d2ab47c8421p-23,
    },
    {
        0x1.ffffff7b91176p-1, 0x1.0b2865615db40p-56, 0x1.10b1488aeb235p-23,
        -0x1.cd75b4828c0c0p-81, -0x1.10b1488aeb235p-21, 0x1.603a5308c50dap-20,
        -0x1.4980e25286cabp-19, 0x1.da5f10dc53b57p-19, -0x1.10505376d0801p-18,
        0x1.fd7c656d671e1p-19, -0x1.88c7af5f0dc2ap-19, 0x1.f42465a91b073p-20,
        -0x1.0475684ebb659p-20, 0x1.ae54ff8450a05p-22, -0x1.021190700479cp-23,
    },
    {
        0x1.ffffffd169d0cp-1, 0x1.70a2bfb068e6fp-55, 0x1.8b0cfce0579e0p-25,
        -0x1.e8bad9967ec2cp-79, -0x1.976564c75a5afp-23, 0x1.0fdac559b6f5ep-21,
        -0x1.07600ca6e0e9cp-20, 0x1.89ca7745e4767p-20, -0x1.d73aa4e4aaf59p-20,
        0x1.cd9e0d8f2560bp-20, -0x1.7710b613c30dfp-20, 0x1.fc1a0fa573822p-21,
        -0x1.1dd3d347deeb6p-21, 0x1.06740b9513a19p-22, -0x1.774a00b925d73p-24,
    },
    {
        0x1.fffffff01a8b6p-1, 0x1.23370eca5ca6ap-60, 0x1.155a09065d4f7p-26,
        -0x1.7c5d6c7140f80p-81, -0x1.26afa996c3246p-24, 0x1.95ea6fdffb3afp-23,
        -0x1.96ba7366c000ep-22, 0x1.3b468019bd292p-21, -0x1.8868e1d27f2d6p-21,
        0x1.916e92305502ap-21, -0x1.566f01cad15b6p-21, 0x1.eab4e6fa86d63p-22,
        -0x1.2758b2a0beedcp-22, 0x1.27d982a66f4e9p-23, -0x1.e03eb4cee755cp-25,
    },
    {
        0x1.fffffffabd229p-1, -0x1.4dbe49bec3ef2p-57, 0x1.7974e743dea3dp-28,
        -0x1.b6101ddd90bdbp-82, -0x1.9cd7dcf23b832p-26, 0x1.252af6f48c16ep-24,
        -0x1.2f7354e6b6be4p-23, 0x1.e7102f88aac97p-23, -0x1.3ab0b0f09fe65p-22,
        0x1.4f6108472d72ap-22, -0x1.2b631fb5b771bp-22, 0x1.c3b77353e13ecp-23,
        -0x1.20cda17595a48p-23, 0x1.37a00bff086c9p-24, -0x1.176bceabb09f7p-25,
    },
    {
        0x1.fffffffe4fa30p-1, 0x1.d166bcb681c7bp-57, 0x1.f1e3523b41d7dp-30,
        -0x1.7303536c50b37p-84, -0x1.180fde4155096p-27, 0x1.99b8665618d99p-26,
        -0x1.b598cb4614debp-25, 0x1.6b1baf456a84ep-24, -0x1.e650e3452e100p-24,
        0x1.0d678f85bb98fp-23, -0x1.f5f31b5e1314cp-24, 0x1.8d2e638d9f75bp-24,
        -0x1.0c3a43aa7835ep-24, 0x1.34ee6a127de73p-25, -0x1.2cd5b428c9554p-26,
    },
    {
        0x1.ffffffff79626p-1, 0x1.5fbc52d650a89p-55, 0x1.3e44e45301b92p-31,
        0x1.1a5c00d13a5f2p-85, -0x1.6fffa7fff9fe1p-29, 0x1.1508f768eb555p-27,
        -0x1.30fd0c66a5b01p-26, 0x1.05563283e1361p-25, -0x1.6a3a9d4a6da46p-25,
        0x1.a06fc9ea921ebp-25, -0x1.93e268e746071p-25, 0x1.4e212f38f9c87p-25,
        -0x1.da89559e491c6p-26, 0x1.21b0c557b18cfp-26, -0x1.2ecea9af78a8fp-27,
    },
    {
        0x1.ffffffffd759dp-1, 0x1.f7bee7eb23420p-55, 0x1.8a61745ec7d1dp-33,
        0x1.9d509f787b50ep-88, -0x1.d453ba308d493p-31, 0x1.6a8aeba4765aep-29,
        -0x1.9b017abbf1539p-28, 0x1.6b43c95302c89p-27, -0x1.042f2a66410c6p-26,
        0x1.35dc831945a9bp-26, -0x1.3834e4e13dedcp-26, 0x1.0d4cf48c6599fp-26,
        -0x1.90aa132c72227p-27, 0x1.01e4c086668e5p-27, -0x1.1eeb043bb237dp-28,
    },
    {
        0x1.fffffffff4188p-1, 0x1.7a2cb3d056eacp-55, 0x1.d9a880f306bd8p-35,
        -0x1.fbec4689ff1dap-94, -0x1.20a2ae94181b8p-32, 0x1.cb2a2e5641b36p-31,
        -0x1.0bc6ecf6645d8p-29, 0x1.e7ba5766cb95ap-29, -0x1.6893476b33c38p-28,
        0x1.bc2ac3bce3ac4p-28, -0x1.d00ffcf73cab7p-28, 0x1.a05e56a71c912p-28,
        -0x1.43759506a0001p-28, 0x1.b5239a5e5cc2bp-29, -0x1.012853a8b8f19p-29,
    },
    {
        0x1.fffffffffc9e8p-1, -0x1.a759f7738935fp-56, 0x1.13af4f04f9998p-36,
        -0x1.0532e647cd418p-90, -0x1.589b22c637ffep-34, 0x1.196da0aa69776p-32,
        -0x1.516d3cb76c2a8p-31, 0x1.3c51d0aaa4419p-30, -0x1.e23586e1d0236p-30,
        0x1.32c72906e2a3cp-29, -0x1.4bcea4d4fbdb3p-29, 0x1.3505fd6432e1ep-29,
        -0x1.f41226936ced5p-30, 0x1.617998494db7cp-30, -0x1.b5969cc99e94fp-31,
    },
    {
        0x1.ffffffffff11ap-1, -0x1.3eafccbc6e8b7p-56, 0x1.370ab8327af5ep-38,
        -0x1.1cdf083ee84bcp-92, -0x1.8e85bc00ad8b0p-36, 0x1.4decacbf8701ap-34,
        -0x1.9b3c55800869ap-33, 0x1.8c78e44811b28p-32, -0x1.373cd6e3f4f4ap-31,
        0x1.988ab1c536dd3p-31, -0x1.c8c018018c16fp-31, 0x1.b8bfce1b6a364p-31,
        -0x1.729162312895bp-31, 0x1.112de726fe540p-31, -0x1.626354e33b833p-32,
    },
    {
        0x1.ffffffffffc05p-1, 0x1.07ba96a6b2e1ap-55, 0x1.5422ef5d8949dp-40,
        0x1.ff62258857350p-96, -0x1.be6dda2ac430ep-38, 0x1.7f8a0f3e23794p-36,
        -0x1.e4cb4aea710d1p-35, 0x1.e044b3eb1a717p-34, -0x1.83ea4ba25a448p-33,
        0x1.065958aed15d7p-32, -0x1.2ec54e940db0fp-32, 0x1.2e385fc3a026fp-32,
        -0x1.07815c45933cap-32, 0x1.9425acbdd20eap-33, -0x1.11c7574f11f87p-33,
    },
    {
        0x1.ffffffffffef8p-1, 0x1.14be6226402c7p-56, 0x1.68823e52970bep-42,
        0x1.24038ae49efbdp-98, -0x1.e46f03befaf7fp-40, 0x1.aa76120eb3034p-38,
        -0x1.146faeb890610p-36, 0x1.192d3b25dae4fp-35, -0x1.d2eaae6914ef6p-35,
        0x1.450d4b1246c74p-34, -0x1.82c3010c284b4p-34, 0x1.8ec2c7fcbecf9p-34,
        -0x1.67e90893f09ffp-34, 0x1.1e7a8e0ec8711p-34, -0x1.9435ee5852925p-35,
    },
    {
        0x1.fffffffffffbep-1, -0x1.182b326b228dcp-55, 0x1.7258610b3b233p-44,
        -0x1.60bc7761ca394p-101, -0x1.fd39856f71506p-42, 0x1.cb12e2f5ebf8fp-40,
        -0x1.31011e96bfdedp-38, 0x1.3e4a1f8967022p-37, -0x1.0f6e89cd80910p-36,
        0x1.84a4e0fbb7accp-36, -0x1.dc38bc64eeb79p-36, 0x1.fa7a9e1187297p-36,
        -0x1.d8771a9aefedbp-36, 0x1.85963d3fa1f4ep-36, -0x1.1d8920b8301b7p-36,
    },
    {
        0x1.ffffffffffff0p-1, -0x1.20ef3618f2d54p-56, 0x1.70beaf9c7ffb6p-46,
        -0x1.b0d0718f5cfd3p-103, -0x1.0346137a09fccp-43, 0x1.de74c0dc3aba0p-42,
        -0x1.459c8175c38afp-40, 0x1.5c5ee402a02eep-39, -0x1.30e3dc0ff1ab4p-38,
        0x1.c0877a56439cep-38, -0x1.1ab48f02f237fp-37, 0x1.35c64dfb4bc16p-37,
        -0x1.2a3cdc2bf640ap-37, 0x1.fca6a42cea8acp-38, -0x1.827c3541a2b74p-38,
    },
    {
        0x1.ffffffffffffcp-1, 0x1.8115fd1b12786p-56, 0x1.63daf8b4b1e0cp-48,
        0x1.f38800a69fe98p-105, -0x1.ff8ac583bfb31p-46, 0x1.e2d06d6fd401ap-44,
        -0x1.505d9535a1b81p-42, 0x1.70b70116486d4p-41, -0x1.4aed68293ee4fp-40,
        0x1.f3c5929c895efp-40, -0x1.43c123ee60917p-39, 0x1.6d18ea5326ed0p-39,
        -0x1.6a4e3a492865bp-39, 0x1.3f07e3641ce1cp-39, -0x1.f5afa7fd1b99ap-40,
    },
    {
        0x1.fffffffffffffp-1, 0x1.0439397b5f70ap-56, 0x1.4cd9c04158cd7p-50,
        0x1.533947579e54dp-104, -0x1.e8dfd25ffa6dcp-48, 0x1.d7c149fc9e073p-46,
        -0x1.50429df3842b0p-44, 0x1.796a3a04a8924p-43, -0x1.5b22817aba1d7p-42,
        0x1.0ce14dc9c5faap-41, -0x1.65b980f3348e2p-41, 0x1.9ebf43e481ac6p-41,
        -0x1.a7bb7dd3bf60fp-41, 0x1.80c169d78e7b0p-41, -0x1.3889b41660747p-41,
    },
};

double starcal_erf(double x)
{
    if (elem_isnan(x)) {
        return x + x;
    }
    const double ax = fabs(x);
    double r;
    if (ax >= 5.9375) {  // 1 - erf x < 2^-54 (also +-Inf)
        r = 1.0;
    } else if (ax < 0.4375) {
        // x (2/sqrt pi)(1 + t), t = z Q(z) >= -0.064, the product in two words.
        const double z = ax * ax;
        double p = k_erf0_c[12];
        for (int i = 11; i >= 0; --i) {
            p = k_erf0_c[i] + z * p;
        }
        const double t = z * p;
        double ce;
        double pe;
        const double ch = fast_two_sum(k_tsp_hi, k_tsp_hi * t + k_tsp_lo * (1.0 + t), &ce);
        const double ph = two_prod(ax, ch, &pe);
        r = ph + (pe + ax * ce);
    } else {
        // erf(c + h) from the table's expansion at the nearest centre c = j/8.
        const double jd = floor(8.0 * ax + 0.5);
        const int32_t j = (int32_t)jd;
        const double h = ax - jd * 0.125;  // exact (Sterbenz: c/2 <= ax <= 2c), |h| <= 1/16
        const double *row = k_erf_tab[j - 4];
        double p = row[ELEM_ERF_ORDER + 2];  // a_12
        for (int32_t n = ELEM_ERF_ORDER + 1; n >= 4; --n) {  // a_11 .. a_2
            p = row[n] + h * p;
        }
        const double rest = h * (h * p);  // sum_{n>=2} a_n h^n, below 0.07 |a_1 h|
        double e;
        double de;
        const double d = two_prod(row[2], h, &de);
        const double s = fast_two_sum(row[0], d, &e);  // |d| <= 0.071 < erf(c)
        r = s + (e + (row[1] + ((de + row[3] * h) + rest)));
    }
    return signbit(x) ? -r : r;
}
