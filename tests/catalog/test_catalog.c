// lib/catalog unit tests (host CMocka and Cortex-M firmware). The blob is compiled in:
// test_catalog_blob.inc is catalog_gen's C-source output for Hp <= 3.0, pairs <= 20 deg,
// 10 deg cells, 64 k-vector bins (command in tests.cmake; test_catalog_hip2 checks that it
// matches what catalog_gen builds now). Expectations are brute force over the stars, the
// exact CRC-32 check value, textbook formulas written here independently of lib.
#include "sc_test.h"

#include <string.h>

#include "starcal_catalog.h"
#include "test_catalog_blob.inc"

#define TOL_UNIT 1e-12               /* unit vector norm */
#define TOL_ABERR_FIRST_ORDER_ARCSEC 0.1 /* first-order vs exact aberration, |v| <= 40 km/s */
#define TOL_ABERR_EXACT_RAD 1e-12    /* lib vs Lorentz-boost derivation */
#define TOL_REFR_ARCSEC 0.1          /* lib vs Saemundsson table values */
#define TOL_REFR_BENNETT_ARCSEC 5.0  /* Saemundsson vs Bennett (Meeus: consistent to ~4") */
#define TOL_ZENITH_ARCSEC 1.0        /* lib vs Meeus sidereal time + IAU 1976 precession */
#define N_CONE_CASES 3000
#define N_PAIR_CASES 400
#define MAX_STARS 200
#define MAX_PAIRS 600
#define GUARD 0xA5A5u

static const double k_pi = 3.14159265358979323846;
static const double k_arcsec = 3.14159265358979323846 / 648000.0;
static const double k_deg = 3.14159265358979323846 / 180.0;

static starcal_catalog_t g_cat;
static uint8_t g_copy[sizeof starcal_test_catalog_blob];
static double g_u[MAX_STARS][3];
static uint16_t g_out[MAX_STARS + 2];
static starcal_catalog_pair_t g_pairs[MAX_PAIRS + 2];
static starcal_catalog_pair_t g_brute[MAX_PAIRS];
static double g_brute_dot[MAX_PAIRS];

static void init_cat(void)
{
    assert_int_equal(starcal_catalog_init(&g_cat, starcal_test_catalog_blob,
                                          starcal_test_catalog_blob_len),
                     STARCAL_OK);
}

static uint32_t count(void)
{
    starcal_catalog_info_t info;
    assert_int_equal(starcal_catalog_info(&g_cat, &info), STARCAL_OK);
    return info.star_count;
}

static void test_crc_check_value(void **state)
{
    (void)state;
    const uint8_t s[] = "123456789";
    assert_true(starcal_catalog_crc32(s, 9) == 0xCBF43926u);
    assert_true(starcal_catalog_crc32(s, 0) == 0u);
}

static void test_init_and_info(void **state)
{
    (void)state;
    init_cat();
    starcal_catalog_info_t info;
    assert_int_equal(starcal_catalog_info(&g_cat, &info), STARCAL_OK);
    SC_ASSERT_NEAR(info.epoch_jyear, 2027.0, 0.0);
    SC_ASSERT_NEAR(info.mag_limit, 3.0, 0.0);
    SC_ASSERT_NEAR(info.max_pair_angle_rad, 20.0 * k_deg, 1e-15);
    SC_ASSERT_NEAR(info.close_radius_rad, 2.0 * 0.00645 / 25.6, 1e-15);
    assert_int_equal(info.close_rule, STARCAL_CATALOG_RULE_MERGE);
    assert_int_equal(info.kvec_bins, 64);
    assert_true(info.star_count > 100u && info.star_count <= MAX_STARS);
    assert_true(info.pair_count > 100u && info.pair_count <= MAX_PAIRS);
    // Brightest first; unit vectors; magnitudes within the limit.
    float prev = -10.0f;
    for (uint32_t i = 0; i < info.star_count; ++i) {
        starcal_catalog_star_t s;
        assert_int_equal(starcal_catalog_star(&g_cat, (uint16_t)i, &s), STARCAL_OK);
        SC_ASSERT_NEAR(s.u_i[0] * s.u_i[0] + s.u_i[1] * s.u_i[1] + s.u_i[2] * s.u_i[2], 1.0,
                       TOL_UNIT);
        assert_true(s.mag >= prev && s.mag <= 3.0005f);
        prev = s.mag;
    }
    // The direct view holds the same unit vectors, bit for bit.
    const uint8_t *units = NULL;
    size_t stride = 0;
    assert_int_equal(starcal_catalog_star_view(&g_cat, &units, &stride), STARCAL_OK);
    assert_true(units != NULL && stride >= 24u);
    for (uint32_t i = 0; i < info.star_count; ++i) {
        double u[3];
        assert_int_equal(starcal_catalog_unit(&g_cat, (uint16_t)i, u), STARCAL_OK);
        for (int k = 0; k < 3; ++k) {
            uint64_t bits = 0;
            for (int b = 7; b >= 0; --b) {
                bits = (bits << 8) | units[(size_t)i * stride + (size_t)(8 * k + b)];
            }
            double d;
            memcpy(&d, &bits, sizeof d);
            assert_true(d == u[k]);
        }
    }
    assert_int_equal(starcal_catalog_star_view(&g_cat, NULL, &stride), STARCAL_ERR_NULL);
    assert_int_equal(starcal_catalog_star_view(&g_cat, &units, NULL), STARCAL_ERR_NULL);
    // The magnitude view gives starcal_catalog_star's mag, bit for bit.
    const uint8_t *mags = NULL;
    size_t mstride = 0;
    assert_int_equal(starcal_catalog_mag_view(&g_cat, &mags, &mstride), STARCAL_OK);
    assert_true(mags != NULL && mstride >= 2u);
    for (uint32_t i = 0; i < info.star_count; ++i) {
        starcal_catalog_star_t s;
        assert_int_equal(starcal_catalog_star(&g_cat, (uint16_t)i, &s), STARCAL_OK);
        const uint8_t *p = mags + (size_t)i * mstride;
        const int16_t mm = (int16_t)(uint16_t)((uint16_t)p[0] | (uint16_t)(p[1] << 8));
        assert_true((float)mm * 0.001f == s.mag);
    }
    assert_int_equal(starcal_catalog_mag_view(&g_cat, NULL, &mstride), STARCAL_ERR_NULL);
    assert_int_equal(starcal_catalog_mag_view(&g_cat, &mags, NULL), STARCAL_ERR_NULL);
    // Index 0 is Sirius (HIP 32349), the brightest star.
    starcal_catalog_star_t s0;
    assert_int_equal(starcal_catalog_star(&g_cat, 0, &s0), STARCAL_OK);
    assert_int_equal(s0.hip, 32349);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    starcal_catalog_t c;
    memset(&c, 0x5A, sizeof c);
    assert_int_equal(starcal_catalog_init(NULL, starcal_test_catalog_blob, 100), STARCAL_ERR_NULL);
    assert_int_equal(starcal_catalog_init(&c, NULL, 100), STARCAL_ERR_NULL);
    assert_int_equal(starcal_catalog_init(&c, starcal_test_catalog_blob, 10),
                     STARCAL_ERR_CATALOG_SIZE);
    assert_int_equal(starcal_catalog_init(&c, starcal_test_catalog_blob,
                                          starcal_test_catalog_blob_len - 1),
                     STARCAL_ERR_CATALOG_SIZE);
    // A failed init leaves an unusable context.
    starcal_catalog_star_t s;
    assert_int_equal(starcal_catalog_star(&c, 0, &s), STARCAL_ERR_NOT_INIT);
    uint16_t idx = 0;
    assert_int_equal(starcal_catalog_find_hip(&c, 32349, &idx), STARCAL_ERR_NOT_INIT);
    init_cat();
    assert_int_equal(starcal_catalog_star(&g_cat, (uint16_t)count(), &s), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_star(&g_cat, 0, NULL), STARCAL_ERR_NULL);
    double u[3] = {1, 0, 0};
    size_t n = 99;
    assert_int_equal(starcal_catalog_cone(&g_cat, u, -0.1, g_out, 4, &n), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_cone(&g_cat, u, 4.0, g_out, 4, &n), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_cone(&g_cat, u, 0.1, NULL, 4, &n), STARCAL_ERR_NULL);
    const double zero[3] = {0, 0, 0};
    assert_int_equal(starcal_catalog_cone(&g_cat, zero, 0.1, g_out, 4, &n),
                     STARCAL_ERR_MATH_DEGENERATE);
    u[1] = NAN;
    assert_int_equal(starcal_catalog_cone(&g_cat, u, 0.1, g_out, 4, &n), STARCAL_ERR_NONFINITE);
    uint32_t first = 0, cnt = 0;
    assert_int_equal(starcal_catalog_pair_range(&g_cat, 0.2, 0.1, &first, &cnt),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_pair_range(&g_cat, NAN, 0.1, &first, &cnt),
                     STARCAL_ERR_NONFINITE);
    starcal_catalog_pair_t p;
    starcal_catalog_info_t info;
    assert_int_equal(starcal_catalog_info(&g_cat, &info), STARCAL_OK);
    assert_int_equal(starcal_catalog_pair(&g_cat, info.pair_count, &p, NULL), STARCAL_ERR_RANGE);
    starcal_catalog_pair_t blk[2];
    assert_int_equal(starcal_catalog_pair_block(&g_cat, info.pair_count - 1u, 2, blk),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_pair_block(&g_cat, info.pair_count + 1u, 0, blk),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_pair_block(&g_cat, 0, 1, NULL), STARCAL_ERR_NULL);
    assert_int_equal(starcal_catalog_pair_block(&g_cat, info.pair_count, 0, NULL), STARCAL_OK);
    assert_int_equal(starcal_catalog_pair_block(NULL, 0, 1, blk), STARCAL_ERR_NULL);
}

static void test_every_byte_corruption_detected(void **state)
{
    (void)state;
    const size_t len = starcal_test_catalog_blob_len;
    memcpy(g_copy, starcal_test_catalog_blob, len);
    starcal_catalog_t c;
    assert_int_equal(starcal_catalog_init(&c, g_copy, len), STARCAL_OK);
    for (size_t i = 0; i < len; ++i) {
        const uint8_t orig = g_copy[i];
        // A different non-zero pattern per position (all 255 occur).
        g_copy[i] = (uint8_t)(orig ^ (uint8_t)(1u + (i * 37u) % 255u));
        const starcal_status_t st = starcal_catalog_init(&c, g_copy, len);
        if (st == STARCAL_OK) {
            fail_msg("corruption of byte %u not detected", (unsigned)i);
        }
        assert_int_equal(c.valid, 0);
        g_copy[i] = orig;
    }
    // Specific codes for the fields checked before the CRC.
    g_copy[0] ^= 1u;
    assert_int_equal(starcal_catalog_init(&c, g_copy, len), STARCAL_ERR_CATALOG_MAGIC);
    g_copy[0] ^= 1u;
    g_copy[STARCAL_CATALOG_OFF_VERSION] ^= 2u;
    assert_int_equal(starcal_catalog_init(&c, g_copy, len), STARCAL_ERR_CATALOG_VERSION);
    g_copy[STARCAL_CATALOG_OFF_VERSION] ^= 2u;
    g_copy[len / 2] ^= 0x10u;
    assert_int_equal(starcal_catalog_init(&c, g_copy, len), STARCAL_ERR_CATALOG_CRC);
    g_copy[len / 2] ^= 0x10u;
    assert_int_equal(starcal_catalog_init(&c, g_copy, len), STARCAL_OK);
}

static void test_find_hip(void **state)
{
    (void)state;
    init_cat();
    const uint32_t n = count();
    for (uint32_t i = 0; i < n; ++i) {
        starcal_catalog_star_t s;
        assert_int_equal(starcal_catalog_star(&g_cat, (uint16_t)i, &s), STARCAL_OK);
        uint16_t idx = 0xFFFFu;
        assert_int_equal(starcal_catalog_find_hip(&g_cat, s.hip, &idx), STARCAL_OK);
        assert_int_equal(idx, i);
    }
    uint16_t idx = 77;
    assert_int_equal(starcal_catalog_find_hip(&g_cat, 1u, &idx), STARCAL_ERR_CATALOG_NOT_FOUND);
    assert_int_equal(starcal_catalog_find_hip(&g_cat, 999999u, &idx),
                     STARCAL_ERR_CATALOG_NOT_FOUND);
    assert_int_equal(idx, 77);
}

static void load_units(uint32_t n)
{
    for (uint32_t i = 0; i < n; ++i) {
        assert_int_equal(starcal_catalog_unit(&g_cat, (uint16_t)i, g_u[i]), STARCAL_OK);
    }
}

static void random_unit(sc_rng_t *r, double d[3])
{
    // Uniform on the sphere: z uniform, azimuth uniform.
    const double z = sc_rng_range(r, -1.0, 1.0);
    const double a = sc_rng_range(r, 0.0, 2.0 * k_pi);
    const double s = sqrt(1.0 - z * z);
    d[0] = s * cos(a);
    d[1] = s * sin(a);
    d[2] = z;
}

static void test_cone_equals_brute_force(void **state)
{
    (void)state;
    init_cat();
    const uint32_t n = count();
    load_units(n);
    sc_rng_t rng = {0x1234567887654321ull};
    for (int c = 0; c < N_CONE_CASES; ++c) {
        double d[3];
        random_unit(&rng, d);
        if (c % 10 == 0) {  // poles and exact axes too
            d[0] = 0.0;
            d[1] = 0.0;
            d[2] = (c % 20 == 0) ? 1.0 : -1.0;
        }
        const double r = (c % 7 == 0) ? sc_rng_range(&rng, 0.0, k_pi)
                                      : sc_rng_range(&rng, 0.0, 0.5);
        const double scale = 1.0 + 3.0 * sc_rng_uniform(&rng);  // un-normalised axis
        const double axis[3] = {d[0] * scale, d[1] * scale, d[2] * scale};
        uint8_t expect[MAX_STARS];
        size_t n_expect = 0;
        const double cr = cos(r);
        for (uint32_t i = 0; i < n; ++i) {
            expect[i] = (uint8_t)(g_u[i][0] * d[0] + g_u[i][1] * d[1] + g_u[i][2] * d[2] >= cr);
            n_expect += expect[i];
        }
        size_t found = 0;
        g_out[MAX_STARS] = GUARD;
        const starcal_status_t st = starcal_catalog_cone(&g_cat, axis, r, g_out, MAX_STARS, &found);
        assert_int_equal(st, STARCAL_OK);
        assert_int_equal(found, n_expect);
        assert_int_equal(g_out[MAX_STARS], GUARD);
        uint8_t seen[MAX_STARS];
        memset(seen, 0, sizeof seen);
        for (size_t k = 0; k < found; ++k) {
            assert_true(g_out[k] < n);
            assert_true(expect[g_out[k]]);
            assert_false(seen[g_out[k]]);
            seen[g_out[k]] = 1u;
        }
    }
}

static void test_cone_capacity(void **state)
{
    (void)state;
    init_cat();
    const double d[3] = {0.0, 0.0, 1.0};
    size_t found = 0;
    // Whole sky: every star, and a too-small buffer is never written past.
    assert_int_equal(starcal_catalog_cone(&g_cat, d, k_pi, g_out, MAX_STARS, &found), STARCAL_OK);
    assert_int_equal(found, count());
    g_out[5] = GUARD;
    g_out[6] = GUARD;
    assert_int_equal(starcal_catalog_cone(&g_cat, d, k_pi, g_out, 5, &found),
                     STARCAL_ERR_CAPACITY);
    assert_int_equal(found, count());
    assert_int_equal(g_out[5], GUARD);
    assert_int_equal(g_out[6], GUARD);
    assert_int_equal(starcal_catalog_cone(&g_cat, d, k_pi, NULL, 0, &found), STARCAL_ERR_CAPACITY);
    assert_int_equal(found, count());
}

static void test_pairs_equal_brute_force(void **state)
{
    (void)state;
    init_cat();
    const uint32_t n = count();
    load_units(n);
    starcal_catalog_info_t info;
    assert_int_equal(starcal_catalog_info(&g_cat, &info), STARCAL_OK);
    const double cmax = cos(info.max_pair_angle_rad);
    // Brute force once: every pair within the maximum angle, with its dot product. The
    // index must hold exactly these, in ascending angle.
    uint32_t n_brute = 0;
    for (uint32_t a = 0; a < n; ++a) {
        for (uint32_t b = a + 1; b < n; ++b) {
            const double dp = g_u[a][0] * g_u[b][0] + g_u[a][1] * g_u[b][1] + g_u[a][2] * g_u[b][2];
            if (dp >= cmax) {
                assert_true(n_brute < MAX_PAIRS);
                g_brute[n_brute].a = (uint16_t)a;
                g_brute[n_brute].b = (uint16_t)b;
                g_brute_dot[n_brute] = dp;
                ++n_brute;
            }
        }
    }
    assert_int_equal(info.pair_count, n_brute);
    double prev = 2.0;
    for (uint32_t k = 0; k < info.pair_count; ++k) {
        starcal_catalog_pair_t p;
        double cd = 0.0;
        assert_int_equal(starcal_catalog_pair(&g_cat, k, &p, &cd), STARCAL_OK);
        assert_true(p.a < p.b && p.b < n);
        assert_true(cd <= prev);
        prev = cd;
    }
    // starcal_catalog_pair_block: the same records as starcal_catalog_pair, in runs of
    // varying length and offset covering the whole index.
    for (uint32_t k = 0, len = 1; k < info.pair_count; k += len, len = len % 61u + 1u) {
        starcal_catalog_pair_t blk[61];
        const uint32_t nb = (len < info.pair_count - k) ? len : info.pair_count - k;
        assert_int_equal(starcal_catalog_pair_block(&g_cat, k, nb, blk), STARCAL_OK);
        for (uint32_t j = 0; j < nb; ++j) {
            starcal_catalog_pair_t p;
            assert_int_equal(starcal_catalog_pair(&g_cat, k + j, &p, NULL), STARCAL_OK);
            assert_int_equal(blk[j].a, p.a);
            assert_int_equal(blk[j].b, p.b);
        }
    }
    sc_rng_t rng = {0x9E3779B97F4A7C15ull};
    for (int c = 0; c < N_PAIR_CASES; ++c) {
        double lo = sc_rng_range(&rng, 0.0, 0.4);
        double hi = lo + sc_rng_range(&rng, 0.0, 0.05);
        if (c % 25 == 0) {
            lo = 0.0;
        }
        if (c % 40 == 1) {
            hi = k_pi;
        }
        const double c_lo = cos(hi);
        const double c_hi = cos(lo);
        const double c_max = hi > info.max_pair_angle_rad ? cmax : c_lo;
        uint32_t n_expect = 0;
        for (uint32_t k = 0; k < n_brute; ++k) {
            const double dp = g_brute_dot[k];
            n_expect += (dp >= c_max && dp <= c_hi);
        }
        size_t found = 0;
        g_pairs[MAX_PAIRS].a = GUARD;
        const starcal_status_t st = starcal_catalog_pairs(&g_cat, lo, hi, g_pairs, MAX_PAIRS, &found);
        assert_int_equal(st, STARCAL_OK);
        assert_int_equal(found, n_expect);
        assert_int_equal(g_pairs[MAX_PAIRS].a, GUARD);
        for (size_t k = 0; k < found; ++k) {
            const uint16_t a = g_pairs[k].a;
            const uint16_t b = g_pairs[k].b;
            const double dp = g_u[a][0] * g_u[b][0] + g_u[a][1] * g_u[b][1] + g_u[a][2] * g_u[b][2];
            assert_true(dp <= c_hi && dp >= c_max && dp >= cmax);
            for (size_t j = 0; j < k; ++j) {  // no duplicates
                assert_false(g_pairs[j].a == a && g_pairs[j].b == b);
            }
        }
    }
    // Capacity: truncated copy, guard intact.
    size_t found = 0;
    g_pairs[3].a = GUARD;
    assert_int_equal(starcal_catalog_pairs(&g_cat, 0.0, k_pi, g_pairs, 3, &found),
                     STARCAL_ERR_CAPACITY);
    assert_int_equal(found, info.pair_count);
    assert_int_equal(g_pairs[3].a, GUARD);
}

// Exact aberration derived independently: Lorentz boost of the photon four-momentum.
// In the catalogue frame the photon travels along n = -u with E = 1; the observer moves
// with beta; E' = gamma (E - beta.p), p' = p + ((gamma - 1) (p.bh) - gamma E |beta|) bh,
// and the apparent direction is -p'/|p'|.
static void aberr_lorentz(const double u[3], const double v_km_s[3], double out[3])
{
    const double c = 299792.458;
    const double beta[3] = {v_km_s[0] / c, v_km_s[1] / c, v_km_s[2] / c};
    const double b = sqrt(beta[0] * beta[0] + beta[1] * beta[1] + beta[2] * beta[2]);
    const double gamma = 1.0 / sqrt(1.0 - b * b);
    const double bh[3] = {beta[0] / b, beta[1] / b, beta[2] / b};
    const double p[3] = {-u[0], -u[1], -u[2]};
    const double pb = p[0] * bh[0] + p[1] * bh[1] + p[2] * bh[2];
    double q[3];
    for (int i = 0; i < 3; ++i) {
        q[i] = p[i] + ((gamma - 1.0) * pb - gamma * b) * bh[i];
    }
    const double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    for (int i = 0; i < 3; ++i) {
        out[i] = -q[i] / nq;
    }
}

static double angle_between(const double a[3], const double b[3])
{
    const double cx = a[1] * b[2] - a[2] * b[1];
    const double cy = a[2] * b[0] - a[0] * b[2];
    const double cz = a[0] * b[1] - a[1] * b[0];
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

static void test_aberration(void **state)
{
    (void)state;
    sc_rng_t rng = {42u};
    for (int c = 0; c < 2000; ++c) {
        double u[3];
        double vd[3];
        random_unit(&rng, u);
        random_unit(&rng, vd);
        const double speed = sc_rng_range(&rng, 0.1, 40.0);  // Earth orbit + LEO
        const double v[3] = {vd[0] * speed, vd[1] * speed, vd[2] * speed};
        double app[3];
        assert_int_equal(starcal_catalog_aberrate(u, v, app), STARCAL_OK);
        double ref[3];
        aberr_lorentz(u, v, ref);
        SC_ASSERT_NEAR(angle_between(app, ref), 0.0, TOL_ABERR_EXACT_RAD);
        // First order: u + beta - (u.beta) u (Explanatory Supplement eq. 7.2.3.3 to O(beta)).
        const double cl = 299792.458;
        const double ub = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / cl;
        double f[3];
        for (int i = 0; i < 3; ++i) {
            f[i] = u[i] + v[i] / cl - ub * u[i];
        }
        SC_ASSERT_NEAR(angle_between(app, f) / k_arcsec, 0.0, TOL_ABERR_FIRST_ORDER_ARCSEC);
        // Magnitude: |du| = beta sin(theta) to first order (20.5" at 30 km/s, 90 deg).
        const double th = angle_between(u, vd);
        SC_ASSERT_NEAR(angle_between(app, u) / k_arcsec, speed / cl * sin(th) / k_arcsec,
                       TOL_ABERR_FIRST_ORDER_ARCSEC);
    }
    const double u[3] = {1, 0, 0};
    const double fast[3] = {0, 3e5, 0};
    double app[3];
    assert_int_equal(starcal_catalog_aberrate(u, fast, app), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_aberrate(NULL, fast, app), STARCAL_ERR_NULL);
}

// Saemundsson R [arcsec] at P = 1010 hPa, T = 10 C, hand-computed from
// R' = 1.02 cot(h + 10.3/(h + 5.11)) + 0.0019279 (Meeus eq. 16.4 with his zenith offset).
static const double k_saem_h_deg[] = {0, 5, 10, 15, 20, 30, 45, 60, 75, 90};
static const double k_saem_arcsec[] = {1739.0313, 580.5633, 324.5765, 220.6137, 164.5879,
                                       104.8748, 60.8781, 35.2246, 16.3671, 0.0};

// Bennett's formula for the apparent elevation h0 [deg]: R' = cot(h0 + 7.31/(h0 + 4.4)).
static double bennett_arcsec(double h0_deg)
{
    return 60.0 / tan((h0_deg + 7.31 / (h0_deg + 4.4)) * k_deg);
}

static void test_refraction(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof k_saem_h_deg / sizeof k_saem_h_deg[0]; ++i) {
        double r = -1.0;
        assert_int_equal(starcal_catalog_refraction(k_saem_h_deg[i] * k_deg, 1010.0, 10.0, &r),
                         STARCAL_OK);
        SC_ASSERT_NEAR(r / k_arcsec, k_saem_arcsec[i], TOL_REFR_ARCSEC);
    }
    // Pressure and temperature scale R by (P/1010)(283/(273+T)): 860 hPa, 5 C at 45 deg.
    double r = 0.0;
    assert_int_equal(starcal_catalog_refraction(45.0 * k_deg, 860.0, 5.0, &r), STARCAL_OK);
    SC_ASSERT_NEAR(r / k_arcsec, 60.8781 * (860.0 / 1010.0) * (283.0 / 278.0), TOL_REFR_ARCSEC);
    // Saemundsson (true elevation) against Bennett (apparent elevation) above the horizon.
    for (double h = 0.0; h <= 90.0; h += 0.5) {
        assert_int_equal(starcal_catalog_refraction(h * k_deg, 1010.0, 10.0, &r), STARCAL_OK);
        const double h0 = h + r / k_deg;
        SC_ASSERT_NEAR(r / k_arcsec, bennett_arcsec(h0), TOL_REFR_BENNETT_ARCSEC);
    }
    assert_int_equal(starcal_catalog_refraction(-2.0 * k_deg, 1010.0, 10.0, &r), STARCAL_ERR_RANGE);
    assert_int_equal(starcal_catalog_refraction(0.5, 50.0, 10.0, &r), STARCAL_ERR_RANGE);
    // Direction form: lifted towards the zenith by R, in the vertical plane.
    const starcal_site_t site = {0.5, 1.0, 0.0, 1010.0, 10.0, 0.0};
    const double zen[3] = {0.0, 0.0, 1.0};
    const double el = 30.0 * k_deg;
    const double u[3] = {cos(el) * cos(0.3), cos(el) * sin(0.3), sin(el)};
    double app[3];
    double applied = 0.0;
    assert_int_equal(starcal_catalog_refract(&site, zen, u, app, &applied), STARCAL_OK);
    SC_ASSERT_NEAR(applied / k_arcsec, 104.8748, TOL_REFR_ARCSEC);
    SC_ASSERT_NEAR(asin(app[2]) - el, applied, 1e-12);
    SC_ASSERT_NEAR(atan2(app[1], app[0]), 0.3, 1e-12);
    // Zenith itself is not moved; below -1 deg is refused.
    assert_int_equal(starcal_catalog_refract(&site, zen, zen, app, &applied), STARCAL_OK);
    SC_ASSERT_NEAR(angle_between(app, zen), 0.0, 1e-12);
    const double low[3] = {1.0, 0.0, -0.1};
    assert_int_equal(starcal_catalog_refract(&site, zen, low, app, NULL), STARCAL_ERR_RANGE);
}

// Independent zenith: Meeus GMST (IAU 1982, eq. 12.4), zenith (RA = GMST + lon, Dec = lat)
// in the mean equator of date, precessed to J2000 with the IAU 1976 angles for a general
// start epoch (Meeus eqs. 21.2-21.4).
static void zenith_meeus(double lat, double lon, double jd_ut1, double out[3])
{
    const double tu = (jd_ut1 - 2451545.0) / 36525.0;
    double gmst_deg = 280.46061837 + 360.98564736629 * (jd_ut1 - 2451545.0) +
                      0.000387933 * tu * tu - tu * tu * tu / 38710000.0;
    gmst_deg = fmod(gmst_deg, 360.0);
    const double a0 = gmst_deg * k_deg + lon;
    const double d0 = lat;
    const double T = tu;  // from the date ...
    const double t = -T;  // ... to J2000
    const double zeta = ((2306.2181 + 1.39656 * T - 0.000139 * T * T) * t +
                         (0.30188 - 0.000344 * T) * t * t + 0.017998 * t * t * t) * k_arcsec;
    const double z = ((2306.2181 + 1.39656 * T - 0.000139 * T * T) * t +
                      (1.09468 + 0.000066 * T) * t * t + 0.018203 * t * t * t) * k_arcsec;
    const double th = ((2004.3109 - 0.85330 * T - 0.000217 * T * T) * t -
                       (0.42665 + 0.000217 * T) * t * t - 0.041833 * t * t * t) * k_arcsec;
    const double A = cos(d0) * sin(a0 + zeta);
    const double B = cos(th) * cos(d0) * cos(a0 + zeta) - sin(th) * sin(d0);
    const double C = sin(th) * cos(d0) * cos(a0 + zeta) + cos(th) * sin(d0);
    const double ra = atan2(A, B) + z;
    const double dec = asin(C);
    out[0] = cos(dec) * cos(ra);
    out[1] = cos(dec) * sin(ra);
    out[2] = sin(dec);
}

static void test_zenith(void **state)
{
    (void)state;
    sc_rng_t rng = {777u};
    for (int c = 0; c < 500; ++c) {
        starcal_site_t site;
        site.lat_rad = sc_rng_range(&rng, -0.5 * k_pi, 0.5 * k_pi);
        site.lon_rad = sc_rng_range(&rng, -k_pi, k_pi);
        site.height_m = 0.0;
        site.pressure_hpa = 1000.0;
        site.temperature_c = 10.0;
        site.dut1_s = sc_rng_range(&rng, -0.9, 0.9);
        const double jd = sc_rng_range(&rng, 2458849.5, 2464328.5);  // 2020 .. 2035
        double z[3];
        assert_int_equal(starcal_catalog_zenith(&site, jd, z), STARCAL_OK);
        double ref[3];
        zenith_meeus(site.lat_rad, site.lon_rad, jd + site.dut1_s / 86400.0, ref);
        SC_ASSERT_NEAR(angle_between(z, ref) / k_arcsec, 0.0, TOL_ZENITH_ARCSEC);
    }
    const starcal_site_t bad = {2.0, 0.0, 0.0, 1000.0, 10.0, 0.0};
    double z[3];
    assert_int_equal(starcal_catalog_zenith(&bad, 2461000.5, z), STARCAL_ERR_RANGE);
}

static void test_apparent_composition(void **state)
{
    (void)state;
    starcal_apparent_t cfg;
    memset(&cfg, 0, sizeof cfg);
    const double u[3] = {0.6, 0.0, 0.8};
    double out[3];
    // No flags: the catalogue direction, normalised.
    assert_int_equal(starcal_catalog_apparent(&cfg, u, out), STARCAL_OK);
    SC_ASSERT_NEAR(angle_between(out, u), 0.0, 1e-15);
    cfg.flags = STARCAL_APPARENT_ABERRATION | STARCAL_APPARENT_REFRACTION;
    cfg.v_obs_km_s[0] = 10.0;
    cfg.v_obs_km_s[1] = -25.0;
    cfg.v_obs_km_s[2] = 3.0;
    cfg.site.pressure_hpa = 860.0;
    cfg.site.temperature_c = 5.0;
    cfg.zenith_i[2] = 1.0;
    assert_int_equal(starcal_catalog_apparent(&cfg, u, out), STARCAL_OK);
    double a[3];
    double b[3];
    assert_int_equal(starcal_catalog_aberrate(u, cfg.v_obs_km_s, a), STARCAL_OK);
    assert_int_equal(starcal_catalog_refract(&cfg.site, cfg.zenith_i, a, b, NULL), STARCAL_OK);
    SC_ASSERT_NEAR(angle_between(out, b), 0.0, 1e-15);
    cfg.flags = 0x8u;
    assert_int_equal(starcal_catalog_apparent(&cfg, u, out), STARCAL_ERR_CONFIG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_init_and_info),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_every_byte_corruption_detected),
        cmocka_unit_test(test_find_hip),
        cmocka_unit_test(test_cone_equals_brute_force),
        cmocka_unit_test(test_cone_capacity),
        cmocka_unit_test(test_pairs_equal_brute_force),
        cmocka_unit_test(test_aberration),
        cmocka_unit_test(test_refraction),
        cmocka_unit_test(test_zenith),
        cmocka_unit_test(test_apparent_composition),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
