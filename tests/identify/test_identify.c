// Unit tests of lib/identify on a synthetic sky built here: lost-in-space under the
// uncalibrated optics the issue names (focal length +1 %, principal point 20 px off,
// about 5 px of distortion at the corners, 0.3 px noise, 5 false spots, 30 % missed),
// tracking from a predicted attitude, fallback, ambiguity, and every bad input's status.
// Firmware-clean: no files, no malloc, big data in static storage.
// White-box part: the linearised leave-one-out of the verification is checked against
// the exact refit, so the library source is compiled into this test (its static helpers
// are visible; the archive's identify.o is then not linked).
#include "sc_test.h"

#include "identify.c"

#include <string.h>

#include "starcal_attitude.h"
#include "starcal_camera.h"
#include "starcal_identify.h"
#include "starcal_math.h"
// The small test catalogue of tests/catalog (Hp <= 3.0), for the catalogue-sky checks.
#include "../catalog/test_catalog_blob.inc"

#define PI_ STARCAL_PI
#define DEG (PI_ / 180.0)
#define ARCMIN (PI_ / 10800.0)

// Sky: stars uniform in a cap around +Z_I at the density of the real Hp <= 6 sky
// (4500 stars / 41253 deg^2), boresights well inside the cap.
#define SKY_CAP_RAD (40.0 * DEG)
#define SKY_STARS 560
#define SKY_MAX_PAIR_RAD (14.7 * DEG)
#define SKY_MAX_PAIRS 40000
#define BORESIGHT_MAX_RAD (26.0 * DEG)

#ifdef SC_FIRMWARE_TEST
// Under QEMU (about 50x slower than the host on a shared machine) a shorter run.
#define N_LIS_FRAMES 8
#define N_TRACK_FRAMES 6
#define N_NULL_FRAMES 1
#else
#define N_NULL_FRAMES 5
#define N_LIS_FRAMES 30
#define N_TRACK_FRAMES 12
#endif
#define MIN_TRUE_FOR_RATE 8      // frames with this many detected stars must be solved...
#define MIN_LIS_RATE 0.9         // ...at least this often
#define TOL_ATT_FLOOR_RAD ARCMIN // attitude vs the correct-identification attitude
#define NOISE_PX 0.3
#define N_FALSE 5
#define P_MISS 0.3
#define REF_PP_SHIFT_MM (20.0 * 0.00645) // the 20 px on the reference sensor
#define TOL_DEFAULT_REL 1e-9             // derived defaults vs their expectation

typedef struct {
    double u[SKY_STARS][3];
    float mag[SKY_STARS];
    uint32_t n;
    starcal_identify_pair_t pair[SKY_MAX_PAIRS];
    double pair_cos[SKY_MAX_PAIRS];
    uint32_t n_pairs;
} sky_t;

static sky_t g_sky;
static starcal_identify_t g_ctx;
static starcal_identify_result_t g_res;

static double gauss(sc_rng_t *r)
{
    const double u1 = 1.0 - sc_rng_uniform(r);
    const double u2 = sc_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI_ * u2);
}

static void random_cap(sc_rng_t *r, double cap, double u[3])
{
    const double cmin = cos(cap);
    const double c = cmin + (1.0 - cmin) * sc_rng_uniform(r);
    const double s = sqrt(1.0 - c * c);
    const double phi = 2.0 * PI_ * sc_rng_uniform(r);
    u[0] = s * cos(phi);
    u[1] = s * sin(phi);
    u[2] = c;
}

// ---- the synthetic catalogue's three queries --------------------------------------------

static starcal_status_t sky_star(const void *user, uint16_t idx, double u_i[3])
{
    const sky_t *s = (const sky_t *)user;
    if (idx >= s->n) {
        return STARCAL_ERR_RANGE;
    }
    memcpy(u_i, s->u[idx], sizeof s->u[idx]);
    return STARCAL_OK;
}

static starcal_status_t sky_mag(const void *user, uint16_t idx, float *mag)
{
    const sky_t *s = (const sky_t *)user;
    if (idx >= s->n) {
        return STARCAL_ERR_RANGE;
    }
    *mag = s->mag[idx];
    return STARCAL_OK;
}

// First pair index whose cos is below c (strict) or, with strict = 0, at most c; pairs are
// sorted by cos descending (angle ascending).
static uint32_t first_index(const sky_t *s, double c, int strict)
{
    uint32_t lo = 0;
    uint32_t hi = s->n_pairs;
    while (lo < hi) {
        const uint32_t mid = (lo + hi) / 2;
        const int before = strict ? (s->pair_cos[mid] >= c) : (s->pair_cos[mid] > c);
        if (before) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// Pairs with cos(hi) <= cos(angle) <= cos(lo).
static starcal_status_t sky_pairs(const void *user, double lo_rad, double hi_rad,
                                  starcal_identify_pair_t *out, size_t cap, size_t *n)
{
    const sky_t *s = (const sky_t *)user;
    const uint32_t start = first_index(s, cos(lo_rad), 0);
    const uint32_t end = first_index(s, cos(hi_rad), 1);
    const uint32_t count = (end > start) ? end - start : 0;
    const size_t m = (count < cap) ? count : cap;
    for (size_t i = 0; i < m; ++i) {
        out[i] = s->pair[start + i];
    }
    *n = m;
    return (count > cap) ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}

static starcal_status_t sky_cone(const void *user, const double dir_i[3], double radius_rad,
                                 uint16_t *out, size_t cap, size_t *n)
{
    const sky_t *s = (const sky_t *)user;
    const double c = cos(radius_rad);
    size_t k = 0;
    size_t found = 0;
    for (uint32_t i = 0; i < s->n; ++i) {
        if (starcal_v3_dot(s->u[i], dir_i) >= c) {
            if (k < cap) {
                out[k++] = (uint16_t)i;
            }
            ++found;
        }
    }
    *n = k;
    return (found > cap) ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}

// Heap sort of the pairs by cos descending (no libc qsort: keeps the test firmware-clean
// and deterministic).
static void sift(uint32_t root, uint32_t n)
{
    for (;;) {
        uint32_t child = 2 * root + 1;
        if (child >= n) {
            return;
        }
        if (child + 1 < n && g_sky.pair_cos[child + 1] < g_sky.pair_cos[child]) {
            ++child;
        }
        if (g_sky.pair_cos[root] <= g_sky.pair_cos[child]) {
            return;
        }
        const double tc = g_sky.pair_cos[root];
        const starcal_identify_pair_t tp = g_sky.pair[root];
        g_sky.pair_cos[root] = g_sky.pair_cos[child];
        g_sky.pair[root] = g_sky.pair[child];
        g_sky.pair_cos[child] = tc;
        g_sky.pair[child] = tp;
        root = child;
    }
}

static void build_sky(void)
{
    sc_rng_t r = {0x5C1u};
    g_sky.n = SKY_STARS;
    for (uint32_t i = 0; i < SKY_STARS; ++i) {
        random_cap(&r, SKY_CAP_RAD, g_sky.u[i]);
        // Magnitudes 1..6 with the number rising about 3x per magnitude.
        g_sky.mag[i] = (float)(6.0 - log(1.0 + 242.0 * sc_rng_uniform(&r)) / log(3.0));
    }
    const double cmax = cos(SKY_MAX_PAIR_RAD);
    uint32_t np = 0;
    for (uint32_t i = 0; i < SKY_STARS; ++i) {
        for (uint32_t j = i + 1; j < SKY_STARS; ++j) {
            const double c = starcal_v3_dot(g_sky.u[i], g_sky.u[j]);
            if (c >= cmax) {
                assert_true(np < SKY_MAX_PAIRS);
                g_sky.pair[np].a = (uint16_t)i;
                g_sky.pair[np].b = (uint16_t)j;
                g_sky.pair_cos[np] = c;
                ++np;
            }
        }
    }
    g_sky.n_pairs = np;
    // Min-heap on cos, then repeatedly move the smallest to the end: descending order.
    for (uint32_t i = np / 2; i-- > 0;) {
        sift(i, np);
    }
    for (uint32_t end = np; end-- > 1;) {
        const double tc = g_sky.pair_cos[0];
        const starcal_identify_pair_t tp = g_sky.pair[0];
        g_sky.pair_cos[0] = g_sky.pair_cos[end];
        g_sky.pair[0] = g_sky.pair[end];
        g_sky.pair_cos[end] = tc;
        g_sky.pair[end] = tp;
        sift(0, end);
    }
    for (uint32_t i = 1; i < np; ++i) {
        assert_true(g_sky.pair_cos[i - 1] >= g_sky.pair_cos[i]);
    }
}

static starcal_identify_sky_t sky_view(void)
{
    starcal_identify_sky_t s;
    memset(&s, 0, sizeof s);
    s.user = &g_sky;
    s.n_stars = g_sky.n;
    s.max_pair_rad = SKY_MAX_PAIR_RAD;
    s.star = sky_star;
    s.mag = sky_mag;
    s.pairs = sky_pairs;
    s.cone = sky_cone;
    return s;
}

// ---- cameras and frames ---------------------------------------------------------------------

static void nominal_camera(starcal_camera_t *cam)
{
    const starcal_camera_params_t p = {511.5, 511.5, 25.5, 0.0, 0.0, 0.0, 0.0};
    assert_int_equal(starcal_camera_init(cam, 1024, 1024, 0.00645, 0.00645, &p), STARCAL_OK);
}

// The truth: f +1 %, principal point (+20, -20) px, radial and tangential distortion.
static void true_camera(starcal_camera_t *cam)
{
    const starcal_camera_params_t p = {531.5, 491.5, 25.755, 2.3e-4, -4e-7, 1.4e-4, -1.4e-4};
    assert_int_equal(starcal_camera_init(cam, 1024, 1024, 0.00645, 0.00645, &p), STARCAL_OK);
}

typedef struct {
    starcal_spot_t spot[STARCAL_MAX_IDENTIFY_SPOTS];
    int truth[STARCAL_MAX_IDENTIFY_SPOTS]; // catalogue index or -1 for a false spot
    size_t n;
    size_t n_true;
    double q_si[4];
} frame_t;

static frame_t g_frame;

static void q_for_boresight(sc_rng_t *r, double q_si[4])
{
    // Boresight b_I in the cap, random roll: C_IS columns (x, y, b).
    double b[3];
    random_cap(r, BORESIGHT_MAX_RAD, b);
    double t[3] = {gauss(r), gauss(r), gauss(r)};
    double x[3];
    double y[3];
    starcal_v3_cross(b, t, x);
    assert_int_equal(starcal_v3_normalize(x, x), STARCAL_OK);
    starcal_v3_cross(b, x, y);
    double c_si[3][3];
    for (int k = 0; k < 3; ++k) {
        c_si[0][k] = x[k];
        c_si[1][k] = y[k];
        c_si[2][k] = b[k];
    }
    starcal_q_from_m3((const double(*)[3])c_si, q_si);
}

// Spots of the sky at q_si through cam: noise, misses and false spots; shuffled by flux.
static void make_frame(sc_rng_t *r, const starcal_camera_t *cam, const double q_si[4],
                       double noise_px, double p_miss, int n_false, frame_t *f)
{
    f->n = 0;
    f->n_true = 0;
    memcpy(f->q_si, q_si, sizeof f->q_si);
    for (uint32_t i = 0; i < g_sky.n && f->n < STARCAL_MAX_IDENTIFY_SPOTS; ++i) {
        double s[3];
        double uv[2];
        starcal_q_rotate(q_si, g_sky.u[i], s);
        // Only directions inside the optics' field (the polynomial distortion folds far
        // off-axis directions back onto the detector, which no real lens does).
        if (s[2] < cos(15.0 * DEG) ||
            starcal_camera_project(cam, s, uv, NULL, NULL) != STARCAL_OK) {
            continue;
        }
        uv[0] += noise_px * gauss(r);
        uv[1] += noise_px * gauss(r);
        if (uv[0] < 0.0 || uv[0] > 1023.0 || uv[1] < 0.0 || uv[1] > 1023.0) {
            continue;
        }
        if (sc_rng_uniform(r) < p_miss) {
            continue;
        }
        starcal_spot_t *sp = &f->spot[f->n];
        memset(sp, 0, sizeof *sp);
        sp->u_px = uv[0];
        sp->v_px = uv[1];
        sp->flux = (float)(1e5 * pow(10.0, -0.4 * (double)g_sky.mag[i]));
        f->truth[f->n] = (int)i;
        ++f->n;
        ++f->n_true;
    }
    for (int k = 0; k < n_false && f->n < STARCAL_MAX_IDENTIFY_SPOTS; ++k) {
        starcal_spot_t *sp = &f->spot[f->n];
        memset(sp, 0, sizeof *sp);
        sp->u_px = sc_rng_range(r, 0.0, 1023.0);
        sp->v_px = sc_rng_range(r, 0.0, 1023.0);
        sp->flux = (float)(1e5 * pow(10.0, -0.4 * sc_rng_range(r, 2.0, 6.0)));
        f->truth[f->n] = -1;
        ++f->n;
    }
}

// Every identified spot is its true star (false spots never tied). Returns the number of
// correctly identified spots; fails on any wrong one.
static int check_no_wrong(const frame_t *f, const starcal_identify_result_t *res)
{
    int good = 0;
    for (size_t j = 0; j < f->n; ++j) {
        const uint16_t s = res->star_of_spot[j];
        if (s == STARCAL_IDENTIFY_NONE) {
            continue;
        }
        if (f->truth[j] != (int)s) {
            fail_msg("spot %d (%.1f, %.1f) tied to star %u, truth %d", (int)j, f->spot[j].u_px,
                     f->spot[j].v_px, (unsigned)s, f->truth[j]);
        }
        ++good;
    }
    for (size_t j = f->n; j < STARCAL_MAX_IDENTIFY_SPOTS; ++j) {
        assert_int_equal(res->star_of_spot[j], STARCAL_IDENTIFY_NONE);
    }
    assert_int_equal(good, (int)res->n_matched);
    return good;
}

static double q_angle(const double a[4], const double b[4])
{
    double bc[4];
    double dq[4];
    starcal_q_conj(b, bc);
    starcal_q_mul(a, bc, dq);
    return 2.0 * atan2(sqrt(dq[1] * dq[1] + dq[2] * dq[2] + dq[3] * dq[3]), fabs(dq[0]));
}

// The attitude the correct identification gives with the same nominal camera, and the
// check that the result is within max(1', 5 sigma) of it.
static void check_attitude(const frame_t *f, const starcal_camera_t *nom,
                           const starcal_identify_result_t *res)
{
    static starcal_attitude_obs_t obs[STARCAL_MAX_IDENTIFY_SPOTS];
    size_t n = 0;
    for (size_t j = 0; j < f->n; ++j) {
        if (f->truth[j] < 0) {
            continue;
        }
        assert_int_equal(starcal_camera_unproject(nom, f->spot[j].u_px, f->spot[j].v_px,
                                                  obs[n].b_s),
                         STARCAL_OK);
        memcpy(obs[n].r_i, g_sky.u[f->truth[j]], sizeof obs[n].r_i);
        obs[n].sigma_rad = NOISE_PX * 0.00645 / 25.5;
        ++n;
    }
    starcal_attitude_result_t ref;
    assert_int_equal(starcal_attitude_solve(obs, n, STARCAL_ATTITUDE_DAVENPORT, &ref),
                     STARCAL_OK);
    double ev[3];
    double v[9];
    double c[9];
    for (int i = 0; i < 9; ++i) {
        c[i] = ref.cov_rad2[i / 3][i % 3];
    }
    assert_int_equal(starcal_mat_sym_eig(3, c, ev, v), STARCAL_OK);
    const double bound = fmax(TOL_ATT_FLOOR_RAD, 5.0 * sqrt(ev[2]));
    const double d = q_angle(res->q_si, ref.q_si);
    if (!(d <= bound)) {
        fail_msg("attitude %.1f arcsec from the correct-identification attitude (bound %.1f; "
                 "%d reference pairs, %u matched, reference %.1f arcsec from truth)",
                 d / ARCMIN * 60.0, bound / ARCMIN * 60.0, (int)n, (unsigned)res->n_matched,
                 q_angle(ref.q_si, f->q_si) / ARCMIN * 60.0);
    }
}

static void init_default(void)
{
    starcal_camera_t nom;
    nominal_camera(&nom);
    starcal_identify_config_t cfg;
    assert_int_equal(starcal_identify_config_default(&cfg, &nom), STARCAL_OK);
    const starcal_identify_sky_t sky = sky_view();
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &sky), STARCAL_OK);
}

// A new lost-in-space frame of the test sky (random boresight, the uncalibrated camera's
// disturbances) into g_frame, solved into g_res.
static void lis_frame(sc_rng_t *r, const starcal_camera_t *tru)
{
    double q[4];
    q_for_boresight(r, q);
    make_frame(r, tru, q, NOISE_PX, P_MISS, N_FALSE, &g_frame);
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                     STARCAL_OK);
}

static int setup(void **state)
{
    (void)state;
    build_sky();
    return 0;
}

static void test_lost_in_space_uncalibrated(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t nom;
    starcal_camera_t tru;
    nominal_camera(&nom);
    true_camera(&tru);
    // The distortion of the truth, largest over the four corners, is about 5 px (the
    // issue's bound).
    {
        starcal_camera_t nodist = tru;
        nodist.p.q1 = nodist.p.q2 = nodist.p.p1 = nodist.p.p2 = 0.0;
        double worst = 0.0;
        for (int c = 0; c < 4; ++c) {
            double s[3];
            double uv_d[2];
            double uv_u[2];
            assert_int_equal(starcal_camera_unproject(&tru, (c & 1) ? 1023.0 : 0.0,
                                                      (c & 2) ? 1023.0 : 0.0, s),
                             STARCAL_OK);
            assert_int_equal(starcal_camera_project(&tru, s, uv_d, NULL, NULL), STARCAL_OK);
            assert_int_equal(starcal_camera_project(&nodist, s, uv_u, NULL, NULL), STARCAL_OK);
            worst = fmax(worst, hypot(uv_d[0] - uv_u[0], uv_d[1] - uv_u[1]));
        }
        print_message("truth distortion, worst corner: %.2f px\n", worst);
        assert_true(worst > 4.5 && worst <= 5.5);
    }
    sc_rng_t r = {0x1D5u};
    int eligible = 0;
    int solved_eligible = 0;
    int solved = 0;
    for (int t = 0; t < N_LIS_FRAMES; ++t) {
        lis_frame(&r, &tru);
        assert_int_equal((int)g_res.n_spots, (int)g_frame.n);
        const int good = check_no_wrong(&g_frame, &g_res);
        if (g_res.solved) {
            assert_int_equal(g_res.mode, STARCAL_IDENTIFY_MODE_LIS);
            assert_true(good >= (int)6);
            check_attitude(&g_frame, &nom, &g_res);
            ++solved;
        } else {
            assert_int_equal((int)g_res.n_matched, 0);
        }
        if (g_frame.n_true >= MIN_TRUE_FOR_RATE) {
            ++eligible;
            solved_eligible += g_res.solved ? 1 : 0;
        }
    }
    print_message("lost in space: %d of %d solved; %d of %d frames with >= %d stars\n", solved,
                  N_LIS_FRAMES, solved_eligible, eligible, MIN_TRUE_FOR_RATE);
    assert_true(eligible >= N_LIS_FRAMES / 2);
    assert_true((double)solved_eligible >= MIN_LIS_RATE * (double)eligible);
}

static void test_tracking_and_fallback(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t tru;
    true_camera(&tru);
    sc_rng_t r = {0x7Au};
    double q[4];
    q_for_boresight(&r, q);
    q_for_boresight(&r, q);
    const double step[3] = {0.2 * DEG, -0.1 * DEG, 0.15 * DEG};
    double qk[4];
    memcpy(qk, q, sizeof qk);
    int tracked = 0;
    for (int k = 0; k < N_TRACK_FRAMES; ++k) {
        double dq[4];
        double qn[4];
        starcal_q_exp(step, dq);
        starcal_q_mul(dq, qk, qn);
        memcpy(qk, qn, sizeof qk);
        make_frame(&r, &tru, qk, NOISE_PX, 0.1, 2, &g_frame);
        // Prediction: the truth rotated by 0.1 degree (gyro + mounting error), covariance
        // saying 0.1 degree per axis.
        const double err[3] = {0.1 * DEG * gauss(&r), 0.1 * DEG * gauss(&r), 0.1 * DEG * gauss(&r)};
        double qe[4];
        double qp[4];
        starcal_q_exp(err, qe);
        starcal_q_mul(qe, qk, qp);
        const double s2 = (0.1 * DEG) * (0.1 * DEG);
        const double cov[3][3] = {{s2, 0, 0}, {0, s2, 0}, {0, 0, s2}};
        assert_int_equal(starcal_identify_track(&g_ctx, g_frame.spot, g_frame.n, qp, cov, &g_res),
                         STARCAL_OK);
        (void)check_no_wrong(&g_frame, &g_res);
        if (g_res.solved && g_res.mode == STARCAL_IDENTIFY_MODE_TRACKING) {
            ++tracked;
        }
    }
    print_message("tracking: %d of %d frames tracked\n", tracked, N_TRACK_FRAMES);
    assert_true(tracked >= N_TRACK_FRAMES - 1);
    // A prediction 5 degrees off that claims 0.01 degree: tracking must not accept a wrong
    // match set; lost-in-space then solves the frame.
    const double off[3] = {0.0, 5.0 * DEG, 0.0};
    double qe[4];
    double qp[4];
    starcal_q_exp(off, qe);
    starcal_q_mul(qe, qk, qp);
    const double s2 = (0.01 * DEG) * (0.01 * DEG);
    const double cov[3][3] = {{s2, 0, 0}, {0, s2, 0}, {0, 0, s2}};
    assert_int_equal(starcal_identify_track(&g_ctx, g_frame.spot, g_frame.n, qp, cov, &g_res),
                     STARCAL_OK);
    (void)check_no_wrong(&g_frame, &g_res);
    assert_true(g_res.solved);
    assert_int_equal(g_res.mode, STARCAL_IDENTIFY_MODE_LIS);
}

static void test_no_solution_cases(void **state)
{
    (void)state;
    init_default();
    sc_rng_t r = {0xF00u};
    starcal_camera_t tru;
    true_camera(&tru);
    // Only false spots: never a solution (each such frame runs the search to its caps).
    for (int t = 0; t < N_NULL_FRAMES; ++t) {
        double q[4];
        q_for_boresight(&r, q);
        make_frame(&r, &tru, q, NOISE_PX, 1.0, 20, &g_frame);
        assert_int_equal(g_frame.n_true, 0);
        assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                         STARCAL_OK);
        assert_false(g_res.solved);
        assert_int_equal(g_res.mode, STARCAL_IDENTIFY_MODE_NONE);
    }
    // 0, 1, 2 spots: no solution, not an error.
    double q[4];
    q_for_boresight(&r, q);
    make_frame(&r, &tru, q, NOISE_PX, 0.0, 0, &g_frame);
    for (size_t n = 0; n < 3; ++n) {
        assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, n, &g_res),
                         STARCAL_OK);
        assert_false(g_res.solved);
    }
    // A star with a second spot 0.6 px away (a blend split in two): that star is ambiguous
    // and neither spot may be tied to it; the rest still solves.
    make_frame(&r, &tru, q, NOISE_PX, 0.0, 0, &g_frame);
    assert_true(g_frame.n_true >= 10 && g_frame.n < STARCAL_MAX_IDENTIFY_SPOTS);
    g_frame.spot[g_frame.n] = g_frame.spot[3];
    g_frame.spot[g_frame.n].u_px += 0.6;
    g_frame.truth[g_frame.n] = -1;
    const int twin_star = g_frame.truth[3];
    g_frame.truth[3] = -1;
    g_frame.n++;
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                     STARCAL_OK);
    assert_true(g_res.solved);
    (void)check_no_wrong(&g_frame, &g_res);
    for (size_t j = 0; j < g_frame.n; ++j) {
        assert_true((int)g_res.star_of_spot[j] != twin_star);
    }
}

// A false spot exactly where an undetected star images (the one case geometry cannot
// tell), but 2.5 mag brighter than that star: the photometric check keeps it untied.
static void test_false_spot_on_missing_star(void **state)
{
    (void)state;
    init_default();
    sc_rng_t r = {0xFA15Eu};
    starcal_camera_t tru;
    true_camera(&tru);
    int tested = 0;
    for (int t = 0; t < 6; ++t) {
        double q[4];
        q_for_boresight(&r, q);
        make_frame(&r, &tru, q, NOISE_PX, 0.0, 0, &g_frame);
        if (g_frame.n_true < 10) {
            continue;
        }
        // Spot 4's star becomes "undetected"; a false spot takes its place, 10x brighter.
        const int star = g_frame.truth[4];
        g_frame.truth[4] = -1;
        g_frame.spot[4].u_px += 0.2;
        g_frame.spot[4].flux *= 10.0f;
        assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                         STARCAL_OK);
        assert_true(g_res.solved);
        (void)check_no_wrong(&g_frame, &g_res);
        assert_true((int)g_res.star_of_spot[4] != star);
        ++tested;
    }
    assert_true(tested >= 3);
}

// The photometric tolerance tightened by the frame's own scatter (docs/identify.md,
// "Photometric check"). A false spot 0.2 px from an undetected star's image, its flux
// DELTA mag off that star's, always inside the configured 1 mag; the other 13 matches carry
// magnitude offsets +-d. Expectation from the rule's statistics computed here: with exact
// photometry (d = 0) the spot goes when DELTA exceeds gate_sigma * photometric_floor_mag;
// with d > 0 when its leave-one-out Student-t statistic exceeds the two-sided critical
// value at erfc(gate_sigma / sqrt 2) for 12 degrees of freedom, T_CRIT_NU12, found by
// quadrature of the t density and bisection (independent of the library's closed-form
// sums); a floor of tol / gate_sigma turns the tightening off (the spot is kept: the
// configured tolerance alone cannot tell it, as in lis10k frame 6433).
#define PHOT_SPOTS 14
#define PHOT_FALSE 4
#define T_CRIT_NU12 5.987803 // P(|T_12| > t) = erfc(4 / sqrt 2) = 6.334e-5
#define PHOT_SCATTER_MAG 0.05
static void test_photometric_tightening(void **state)
{
    (void)state;
    static frame_t base;
    sc_rng_t r = {0x9A0707u};
    starcal_camera_t tru;
    true_camera(&tru);
    base.n_true = 0;
    for (int t = 0; t < 20 && base.n_true < PHOT_SPOTS; ++t) {
        double q[4];
        q_for_boresight(&r, q);
        make_frame(&r, &tru, q, NOISE_PX, 0.0, 0, &base);
    }
    assert_true(base.n_true >= PHOT_SPOTS);
    base.n = PHOT_SPOTS; // the other stars of the field go undetected
    const int star = base.truth[PHOT_FALSE];
    base.truth[PHOT_FALSE] = -1;
    base.spot[PHOT_FALSE].u_px += 0.2;
    starcal_camera_t nom;
    nominal_camera(&nom);
    starcal_identify_config_t cfg;
    assert_int_equal(starcal_identify_config_default(&cfg, &nom), STARCAL_OK);
    const double floor_tol = cfg.gate_sigma * cfg.photometric_floor_mag;
    const struct {
        double d;        // scatter of the others [mag]
        double x;        // DELTA: in floor_tol (d = 0) or in t thresholds (d > 0)
        double floor;    // photometric_floor_mag
        int dropped;     // expected
    } cases[] = {
        {0.0, 0.95, cfg.photometric_floor_mag, 0},
        {0.0, 1.05, cfg.photometric_floor_mag, 1},
        {0.0, 5.0, cfg.photometric_tol_mag / cfg.gate_sigma, 0},
        {PHOT_SCATTER_MAG, 0.97, cfg.photometric_floor_mag, 0},
        {PHOT_SCATTER_MAG, 1.03, cfg.photometric_floor_mag, 1},
    };
    const starcal_identify_sky_t sky = sky_view();
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        g_frame = base;
        // Offsets +-d of the others, their mean and sample standard deviation.
        double off[PHOT_SPOTS];
        double sum = 0.0;
        int m = 0;
        for (int j = 0; j < PHOT_SPOTS; ++j) {
            off[j] = (j % 2 == 0) ? cases[c].d : -cases[c].d;
            if (j != PHOT_FALSE) {
                sum += off[j];
                ++m;
            }
        }
        const double mu = sum / m;
        double ss = 0.0;
        for (int j = 0; j < PHOT_SPOTS; ++j) {
            ss += (j != PHOT_FALSE) ? (off[j] - mu) * (off[j] - mu) : 0.0;
        }
        const double sd = sqrt(ss / (m - 1));
        off[PHOT_FALSE] = (cases[c].d > 0.0)
                              ? mu + cases[c].x * T_CRIT_NU12 * sd * sqrt(1.0 + 1.0 / m)
                              : cases[c].x * floor_tol;
        assert_true(fabs(off[PHOT_FALSE] - mu) < 0.9 * cfg.photometric_tol_mag);
        for (int j = 0; j < PHOT_SPOTS; ++j) {
            g_frame.spot[j].flux *= (float)pow(10.0, -0.4 * off[j]);
        }
        starcal_identify_config_t cc = cfg;
        cc.photometric_floor_mag = cases[c].floor;
        assert_int_equal(starcal_identify_init(&g_ctx, &cc, &sky), STARCAL_OK);
        assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                         STARCAL_OK);
        assert_true(g_res.solved);
        for (int j = 0; j < PHOT_SPOTS; ++j) {
            if (j != PHOT_FALSE) {
                assert_int_equal((int)g_res.star_of_spot[j], g_frame.truth[j]);
            }
        }
        const int tied = (int)g_res.star_of_spot[PHOT_FALSE] == star;
        if (tied == cases[c].dropped ||
            g_res.n_matched != (uint32_t)(PHOT_SPOTS - cases[c].dropped)) {
            fail_msg("case %d: false spot %.3f mag off (others +-%.3f), %s, %u matched", (int)c,
                     off[PHOT_FALSE] - mu, cases[c].d, tied ? "tied" : "not tied",
                     (unsigned)g_res.n_matched);
        }
    }
}

static void test_bad_inputs(void **state)
{
    (void)state;
    starcal_camera_t nom;
    nominal_camera(&nom);
    starcal_identify_config_t cfg;
    assert_int_equal(starcal_identify_config_default(NULL, &nom), STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_config_default(&cfg, NULL), STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_config_default(&cfg, &nom), STARCAL_OK);
    starcal_identify_sky_t sky = sky_view();
    assert_int_equal(starcal_identify_init(NULL, &cfg, &sky), STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_init(&g_ctx, NULL, &sky), STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, NULL), STARCAL_ERR_NULL);
    // A failed init leaves the context unusable.
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, 3, &g_res),
                     STARCAL_ERR_NOT_INIT);
    // Each configuration field outside its range.
    const struct {
        int field;
        double value;
    } bad[] = {{0, 0.0}, {0, 6.0}, {0, NAN}, {1, -0.01}, {1, 0.06}, {2, -1.0}, {3, 51.0},
               {4, -0.1}, {5, 1.0}, {5, 11.0}, {6, 0.5}, {7, 3.0}, {8, 1.5}, {9, 2.0},
               {9, 17.0}, {10, 0.0}, {11, 0.0}, {11, 5000.0}, {12, 0.0}, {13, -1.0},
               {13, 11.0}, {14, -0.01}, {14, 1.5}, {14, NAN}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        starcal_identify_config_t c = cfg;
        switch (bad[i].field) {
        case 0: c.centroid_sigma_px = bad[i].value; break;
        case 1: c.focal_tol_rel = bad[i].value; break;
        case 2: c.pp_tol_px = bad[i].value; break;
        case 3: c.distortion_tol_px = bad[i].value; break;
        case 4: c.model_floor_px = bad[i].value; break;
        case 5: c.gate_sigma = bad[i].value; break;
        case 6: c.ambiguity_factor = bad[i].value; break;
        case 7: c.min_matches = (uint32_t)bad[i].value; break;
        case 8: c.min_match_fraction = bad[i].value; break;
        case 9: c.max_lis_spots = (uint32_t)bad[i].value; break;
        case 10: c.max_triangles = (uint32_t)bad[i].value; break;
        case 11: c.max_candidates_per_triangle = (uint32_t)bad[i].value; break;
        case 12: c.max_candidates = (uint32_t)bad[i].value; break;
        case 13: c.photometric_tol_mag = bad[i].value; break;
        default: c.photometric_floor_mag = bad[i].value; break;
        }
        if (starcal_identify_init(&g_ctx, &c, &sky) != STARCAL_ERR_CONFIG) {
            fail_msg("config case %d accepted", (int)i);
        }
    }
    // Field of view outside 3..40 degrees (f = 300 mm: 1.3 degrees).
    {
        starcal_identify_config_t c = cfg;
        c.camera.p.f_mm = 300.0;
        assert_int_equal(starcal_identify_init(&g_ctx, &c, &sky), STARCAL_ERR_CONFIG);
    }
    // Catalogue view problems.
    {
        starcal_identify_sky_t s = sky;
        s.pairs = NULL;
        assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &s), STARCAL_ERR_NULL);
        s = sky;
        s.n_stars = STARCAL_MAX_IDENTIFY_STARS + 1u;
        assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &s), STARCAL_ERR_CAPACITY);
        s = sky;
        s.max_pair_rad = 0.001;
        assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &s), STARCAL_ERR_CONFIG);
    }
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &sky), STARCAL_OK);
    sc_rng_t r = {0xBADu};
    starcal_camera_t tru;
    true_camera(&tru);
    double q[4];
    q_for_boresight(&r, q);
    make_frame(&r, &tru, q, NOISE_PX, 0.0, 0, &g_frame);
    assert_int_equal(starcal_identify_lost_in_space(NULL, g_frame.spot, g_frame.n, &g_res),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, NULL, 3, &g_res), STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, NULL),
                     STARCAL_ERR_NULL);
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot,
                                                    STARCAL_MAX_IDENTIFY_SPOTS + 1, &g_res),
                     STARCAL_ERR_CAPACITY);
    const double s2 = 1e-6;
    const double cov[3][3] = {{s2, 0, 0}, {0, s2, 0}, {0, 0, s2}};
    const double qbad[4] = {2.0, 0.0, 0.0, 0.0};
    assert_int_equal(starcal_identify_track(&g_ctx, g_frame.spot, g_frame.n, qbad, cov, &g_res),
                     STARCAL_ERR_RANGE);
    const double qnan[4] = {NAN, 0.0, 0.0, 0.0};
    assert_int_equal(starcal_identify_track(&g_ctx, g_frame.spot, g_frame.n, qnan, cov, &g_res),
                     STARCAL_ERR_NONFINITE);
    const double covneg[3][3] = {{-s2, 0, 0}, {0, s2, 0}, {0, 0, s2}};
    assert_int_equal(starcal_identify_track(&g_ctx, g_frame.spot, g_frame.n, q, covneg, &g_res),
                     STARCAL_ERR_RANGE);
    assert_int_equal(starcal_identify_track(&g_ctx, g_frame.spot, g_frame.n, NULL, cov, &g_res),
                     STARCAL_ERR_NULL);
    // A NaN spot is refused; the context still works afterwards.
    g_frame.spot[1].v_px = NAN;
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                     STARCAL_ERR_NONFINITE);
    make_frame(&r, &tru, q, NOISE_PX, 0.0, 0, &g_frame);
    assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_frame.spot, g_frame.n, &g_res),
                     STARCAL_OK);
    assert_true(g_res.solved);
    (void)check_no_wrong(&g_frame, &g_res);
}

// Corner displacement [px] of a pure cubic radial distortion k1 (q1 = k1 / f^2, CONVENTIONS
// §4) on camera `c`: the farthest corner's undistorted point projected with and without it.
static double cubic_corner_shift_px(const starcal_camera_t *c, double k1)
{
    const double w = (double)c->width_px - 1.0;
    const double h = (double)c->height_px - 1.0;
    const double du = (c->p.cx > 0.5 * w) ? -c->p.cx : w - c->p.cx;
    const double dv = (c->p.cy > 0.5 * h) ? -c->p.cy : h - c->p.cy;
    const double s[3] = {du * c->pu_mm, dv * c->pv_mm, c->p.f_mm};
    starcal_camera_params_t p = c->p;
    p.q1 = k1 / (c->p.f_mm * c->p.f_mm);
    starcal_camera_t dist;
    assert_int_equal(starcal_camera_init(&dist, c->width_px, c->height_px, c->pu_mm, c->pv_mm, &p),
                     STARCAL_OK);
    double a[2];
    double b[2];
    assert_int_equal(starcal_camera_project(c, s, a, NULL, NULL), STARCAL_OK);
    assert_int_equal(starcal_camera_project(&dist, s, b, NULL, NULL), STARCAL_OK);
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]));
}

// The default tolerances follow the sensor (docs/identify.md, "Tolerances"): exactly the
// issue's 20 px and 5 px on the reference sensor; elsewhere a 0.129 mm detector shift, and
// the reference's corner distortion fraction, reduced by the third-order law on a lens
// whose corner field angle is smaller.
static void test_default_tolerances_follow_sensor(void **state)
{
    (void)state;
    starcal_camera_t nom;
    nominal_camera(&nom);
    starcal_identify_config_t cfg;
    assert_int_equal(starcal_identify_config_default(&cfg, &nom), STARCAL_OK);
    assert_true(cfg.pp_tol_px == 20.0);        // bit for bit: the lis preset is unchanged
    assert_true(cfg.distortion_tol_px == 5.0);
    assert_true(cfg.focal_tol_rel == 0.01);
    const double ref_r = sqrt(2.0) * 511.5;
    // The k1 that moves the reference corner by 5 px (measured through the camera model).
    const double k1_ref = 5.0 / cubic_corner_shift_px(&nom, 1.0);
    // A 6 deg lens (1392 x 1040, 4.65 um, 61 mm) and a 27 deg one (1280 x 960, 12.45 mm).
    const struct {
        uint32_t w, h;
        double f_mm;
        int narrow;
    } cams[] = {{1392, 1040, 61.0, 1}, {1280, 960, 12.4549, 0}};
    for (size_t i = 0; i < sizeof cams / sizeof cams[0]; ++i) {
        const starcal_camera_params_t p = {0.5 * (cams[i].w - 1.0), 0.5 * (cams[i].h - 1.0),
                                           cams[i].f_mm, 0.0, 0.0, 0.0, 0.0};
        starcal_camera_t c;
        assert_int_equal(starcal_camera_init(&c, cams[i].w, cams[i].h, 0.00465, 0.00465, &p),
                         STARCAL_OK);
        assert_int_equal(starcal_identify_config_default(&cfg, &c), STARCAL_OK);
        SC_ASSERT_NEAR(cfg.pp_tol_px * 0.00465, REF_PP_SHIFT_MM, TOL_DEFAULT_REL * REF_PP_SHIFT_MM);
        const double r = 0.5 * sqrt((cams[i].w - 1.0) * (cams[i].w - 1.0) +
                                    (cams[i].h - 1.0) * (cams[i].h - 1.0));
        const double expect = cams[i].narrow ? cubic_corner_shift_px(&c, k1_ref)
                                             : 5.0 * r / ref_r;
        SC_ASSERT_NEAR(cfg.distortion_tol_px, expect, TOL_DEFAULT_REL * expect);
        if (cams[i].narrow) {
            assert_true(cfg.distortion_tol_px < 1.0); // 0.8 px: far tighter pair windows
        } else {
            assert_true(cubic_corner_shift_px(&c, k1_ref) > cfg.distortion_tol_px);
        }
        const starcal_identify_sky_t sky = sky_view();
        assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &sky), STARCAL_OK);
    }
    init_default();
}

// Linearised leave-one-out (loo_linear_one: one factorisation, Woodbury) against the exact
// refit without the match (loo_refit_one, the Gauss-Newton LOO it replaces) at the
// verified solutions of simulated uncalibrated frames, and once more with one matched spot
// moved LOO_FALSE_OFFSET_PX off its star (a wrong pair). loo_worst trusts the linear value
// only below 1/LOO_BAND of a threshold, so it must never be off by that factor: every
// ratio within LOO_RATIO_MAX (< LOO_BAND); typical matches agree to LOO_TYPICAL_REL.
#define LOO_RATIO_MAX 1.5
#define LOO_M2_FLOOR 0.5          // ratios of m2 below this are not meaningful
#define LOO_TYPICAL_REL 0.05      // median relative difference of m2 and lambda
#define LOO_FALSE_OFFSET_PX 4.0
#ifdef SC_FIRMWARE_TEST
#define LOO_FRAMES 6
#else
#define LOO_FRAMES 12
#endif

static double g_loo_rel[2][LOO_FRAMES * 2 * STARCAL_MAX_IDENTIFY_SPOTS];

static double median_of(double *v, uint32_t n)
{
    for (uint32_t i = 1; i < n; ++i) {
        const double x = v[i];
        uint32_t j = i;
        while (j > 0 && v[j - 1] > x) {
            v[j] = v[j - 1];
            --j;
        }
        v[j] = x;
    }
    return (n > 0) ? v[n / 2] : 0.0;
}

// Compare both at the current fit; returns the field index with the largest exact m2
// (the linear one must agree).
static uint32_t loo_compare(uint32_t *n_rel, double *worst_ratio)
{
    starcal_identify_t *ctx = &g_ctx;
    double hm[NPAR * NPAR];
    double g[NPAR];
    assert_true(normal_eq(ctx, FIT_ALL, 0.0, ctx->n_field, hm, g) >= 6);
    assert_int_equal(starcal_mat_cholesky(NPAR, hm), STARCAL_OK);
    uint32_t worst = ctx->n_field;
    double worst_m2 = -1.0;
    uint32_t worst_lin = ctx->n_field;
    double worst_m2_lin = -1.0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].spot == NONE16) {
            continue;
        }
        double m2 = 0.0;
        double lam = 0.0;
        double m2r = 0.0;
        double lamr = 0.0;
        assert_true(loo_linear_one(ctx, hm, k, &m2, &lam));
        assert_true(loo_refit_one(ctx, k, &m2r, &lamr));
        const double rl = fmax(lam / lamr, lamr / lam);
        *worst_ratio = fmax(*worst_ratio, rl);
        if (m2r >= LOO_M2_FLOOR) {
            *worst_ratio = fmax(*worst_ratio, fmax(m2 / m2r, m2r / m2));
        }
        g_loo_rel[0][*n_rel] = fabs(m2 - m2r) / fmax(m2r, LOO_M2_FLOOR);
        g_loo_rel[1][*n_rel] = fabs(lam - lamr) / lamr;
        ++*n_rel;
        if (m2r > worst_m2) {
            worst_m2 = m2r;
            worst = k;
        }
        if (m2 > worst_m2_lin) {
            worst_m2_lin = m2;
            worst_lin = k;
        }
    }
    assert_int_equal(worst_lin, worst);
    return worst;
}

static void test_loo_linear_vs_refit(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t tru;
    true_camera(&tru);
    sc_rng_t r = {0x100u};
    uint32_t n_rel = 0;
    double worst_ratio = 1.0;
    int frames = 0;
    int false_tested = 0;
    for (int t = 0; t < 4 * LOO_FRAMES && frames < LOO_FRAMES; ++t) {
        lis_frame(&r, &tru);
        if (!g_res.solved) {
            continue;
        }
        ++frames;
        (void)loo_compare(&n_rel, &worst_ratio);
        // A wrong pair: the spot of the first match moved off its star, the model refitted
        // with it; both must single it out as the worst, far outside the gate.
        uint32_t k0 = 0;
        while (k0 < g_ctx.n_field && g_ctx.field[k0].spot == NONE16) {
            ++k0;
        }
        assert_true(k0 < g_ctx.n_field);
        g_ctx.spots[g_ctx.field[k0].spot].u_px += LOO_FALSE_OFFSET_PX;
        assert_true(fit_model(&g_ctx, FIT_ALL, 0.0, g_ctx.n_field));
        const uint32_t w = loo_compare(&n_rel, &worst_ratio);
        int ok = 0;
        uint32_t wide = 0;
        if (g_res.n_matched >= 10) {
            // Enough matches that the offset is not absorbed by the camera terms.
            assert_int_equal(w, k0);
            double m2 = 0.0;
            double lam = 0.0;
            assert_true(loo_refit_one(&g_ctx, k0, &m2, &lam));
            assert_true(m2 > g_ctx.cfg.gate_sigma * g_ctx.cfg.gate_sigma);
            assert_int_equal(loo_worst(&g_ctx, 1, &wide, &ok), k0);
            assert_true(ok);
            ++false_tested;
        }
    }
    const double med_m2 = median_of(g_loo_rel[0], n_rel);
    const double med_lam = median_of(g_loo_rel[1], n_rel);
    print_message("LOO linear vs refit: %d frames, %u matches, worst ratio %.3f, median rel. "
                  "diff m2 %.4f lambda %.4f; %d false pairs singled out\n",
                  frames, (unsigned)n_rel, worst_ratio, med_m2, med_lam, false_tested);
    assert_true(frames >= LOO_FRAMES / 2);
    assert_true(false_tested >= 3);
    assert_true(worst_ratio <= LOO_RATIO_MAX);
    assert_true(worst_ratio < LOO_BAND);
    assert_true(med_m2 <= LOO_TYPICAL_REL);
    assert_true(med_lam <= LOO_TYPICAL_REL);
}

// The intermediate stop of the mid stage (fit_model_tol with FIT_DEC_TOL_INT and
// FIT_MID_STEPS): from the mid stage's start (attitude of the matches, nominal camera),
// the stopped fit's remaining decrement must be bounded and its predictions must lie
// within a small fraction of the mid gate of the fully converged fit's.
#define INT_FRAMES 8
#define INT_SHIFT_GATE_FRAC 0.1 // max prediction shift vs the converged fit / gate_mid_px
#define INT_REMAIN_MAX_SIGMA 10.0 // remaining decrement of any stopped fit [sigma]
static double pred_shift_px(const starcal_identify_t *ctx, const fit_view_t *a,
                            const fit_view_t *b)
{
    double worst = 0.0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        double s[3];
        double ua[2];
        double ub[2];
        rotate_q(a->q, ctx->field[k].r_i, s);
        const int pa = view_project(a, s, ua);
        rotate_q(b->q, ctx->field[k].r_i, s);
        if (!pa || !view_project(b, s, ub) || !ctx->field[k].visible) {
            continue;
        }
        const double d = hypot(ua[0] - ub[0], ua[1] - ub[1]);
        worst = (d > worst) ? d : worst;
    }
    return worst;
}

static void test_fit_intermediate_stop(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t tru;
    true_camera(&tru);
    sc_rng_t r = {0x200u};
    int frames = 0;
    double worst_shift = 0.0;
    double worst_remain = 0.0;
    for (int t = 0; t < 4 * INT_FRAMES && frames < INT_FRAMES; ++t) {
        lis_frame(&r, &tru);
        if (!g_res.solved) {
            continue;
        }
        ++frames;
        // The mid stage's start on the verified matches.
        g_ctx.fit_cam = g_ctx.cfg.camera;
        assert_true(attitude_from_matches(&g_ctx, g_ctx.fit_q_si));
        assert_true(fit_model_tol(&g_ctx, FIT_MID, g_ctx.gate_mid_px, g_ctx.n_field,
                                  FIT_DEC_TOL_INT, FIT_MID_STEPS));
        fit_view_t stopped;
        fit_view(&g_ctx, &stopped);
        // Remaining decrement at the stopped model: one more Gauss-Newton solve.
        double hm[NPAR * NPAR];
        double g[NPAR];
        double dx[NPAR];
        assert_true(normal_eq(&g_ctx, FIT_MID, g_ctx.gate_mid_px, g_ctx.n_field, hm, g) >= 2);
        assert_true(chol_fit(hm, FIT_MID));
        chol_fit_solve(hm, g, dx, FIT_MID);
        double dec2 = 0.0;
        for (int i = 0; i < NPAR; ++i) {
            dec2 += dx[i] * g[i];
        }
        worst_remain = (sqrt(dec2) > worst_remain) ? sqrt(dec2) : worst_remain;
        // The same fit converged to FIT_DEC_TOL.
        assert_true(fit_model_tol(&g_ctx, FIT_MID, g_ctx.gate_mid_px, g_ctx.n_field,
                                  FIT_DEC_TOL, FIT_MAX_IT));
        assert_true(g_ctx.fit_converged);
        fit_view_t full;
        fit_view(&g_ctx, &full);
        const double sh = pred_shift_px(&g_ctx, &stopped, &full);
        worst_shift = (sh > worst_shift) ? sh : worst_shift;
    }
    print_message("intermediate stop: %d frames, worst remaining decrement %.3f sigma, worst "
                  "prediction shift %.3f px (mid gate %.1f px)\n",
                  frames, worst_remain, worst_shift, g_ctx.gate_mid_px);
    assert_true(frames >= INT_FRAMES / 2);
    assert_true(worst_remain <= INT_REMAIN_MAX_SIGMA);
    assert_true(worst_shift <= INT_SHIFT_GATE_FRAC * g_ctx.gate_mid_px);
}

// ---- the sky's direct unit-vector view ------------------------------------------------------

#define VIEW_STRIDE 32u // as the catalogue blob's star records
#define VIEW_FRAMES 6

static uint8_t g_units[SKY_STARS * VIEW_STRIDE];
static frame_t g_view_frames[VIEW_FRAMES];
static starcal_identify_result_t g_view_res[VIEW_FRAMES];

// VIEW_FRAMES lost-in-space frames (seed, true camera) solved with the current context:
// the baseline of the equivalence tests below.
static void view_baseline(uint32_t seed, const starcal_camera_t *tru)
{
    sc_rng_t r = {seed};
    for (int t = 0; t < VIEW_FRAMES; ++t) {
        double q[4];
        q_for_boresight(&r, q);
        make_frame(&r, tru, q, NOISE_PX, P_MISS, N_FALSE, &g_view_frames[t]);
        assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_view_frames[t].spot,
                                                        g_view_frames[t].n, &g_view_res[t]),
                         STARCAL_OK);
    }
}

// The baseline frames solved again with the current context: the same result star for
// star, the attitude bit for bit. Returns the number solved.
static int view_compare(void)
{
    int solved = 0;
    for (int t = 0; t < VIEW_FRAMES; ++t) {
        const starcal_identify_result_t *a = &g_view_res[t];
        assert_int_equal(starcal_identify_lost_in_space(&g_ctx, g_view_frames[t].spot,
                                                        g_view_frames[t].n, &g_res),
                         STARCAL_OK);
        assert_int_equal(a->solved, g_res.solved);
        assert_int_equal(a->n_matched, g_res.n_matched);
        assert_int_equal(a->n_candidates, g_res.n_candidates);
        for (size_t j = 0; j < g_view_frames[t].n; ++j) {
            assert_int_equal(a->star_of_spot[j], g_res.star_of_spot[j]);
        }
        for (int k = 0; k < 4; ++k) {
            assert_true(a->q_si[k] == g_res.q_si[k]);
        }
        solved += a->solved;
    }
    return solved;
}

// The same identifications with the unit vectors read in place from little-endian
// records (ctx->units, as init sets it for starcal_identify_sky_from_catalog's sky) as
// through the star() callback: star for star, attitude bit for bit.
static void test_direct_unit_view(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t tru;
    true_camera(&tru);
    view_baseline(0x7E3u, &tru);
    for (uint32_t i = 0; i < g_sky.n; ++i) {
        for (int k = 0; k < 3; ++k) {
            uint64_t bits;
            memcpy(&bits, &g_sky.u[i][k], sizeof bits);
            for (int b = 0; b < 8; ++b) {
                g_units[i * VIEW_STRIDE + (uint32_t)(8 * k + b)] = (uint8_t)(bits >> (8 * b));
            }
        }
    }
    // The test sky is not the catalogue's, so init leaves the view off; switch it on by
    // hand (white box) over the same vectors in the blob's encoding.
    assert_true(g_ctx.units == NULL);
    g_ctx.units = g_units;
    g_ctx.unit_stride = VIEW_STRIDE;
    assert_true(view_compare() >= VIEW_FRAMES / 2);
    init_default(); // back to the callback-only view for the tests after this one
}

// ---- triangle order after failures -----------------------------------------------------------

// next_triangle hands out the triangles by their expected random matches, each multiplied
// by LIS_FAIL_PENALTY per failure recorded on its spots: a triangle searched without a
// solution (lis_failed) pushes back the later triangles that share its spots, and the
// whole order is the sort of that weight (checked against an independent sort here).
static void test_triangle_order_after_failures(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t tru;
    true_camera(&tru);
    sc_rng_t r = {0x2B7u};
    double q[4];
    q_for_boresight(&r, q);
    make_frame(&r, &tru, q, NOISE_PX, P_MISS, N_FALSE, &g_frame);
    assert_int_equal(prepare_spots(&g_ctx, g_frame.spot, g_frame.n), STARCAL_OK);
    const uint32_t m =
        (g_ctx.n_work < g_ctx.cfg.max_lis_spots) ? g_ctx.n_work : g_ctx.cfg.max_lis_spots;
    assert_true(m >= 6u);
    const uint32_t n_tri = rank_triangles(&g_ctx, m);
    // Without failures: ascending expectation.
    const uint32_t first = next_triangle(&g_ctx, n_tri);
    for (uint32_t t = 0; t < n_tri; ++t) {
        assert_true(g_ctx.tri_expect[first] <= g_ctx.tri_expect[t]);
    }
    // The first triangle fails: every other triangle's weight is its expectation times
    // LIS_FAIL_PENALTY per failure per shared spot; the order must follow those weights.
    const uint32_t tri0[3] = {g_ctx.tri[first][0], g_ctx.tri[first][1], g_ctx.tri[first][2]};
    lis_failed(&g_ctx, tri0);
    lis_failed(&g_ctx, tri0);
    double prev = 0.0;
    uint32_t shared_late = 0;
    for (uint32_t it = 1; it < n_tri; ++it) {
        const uint32_t t = next_triangle(&g_ctx, n_tri);
        assert_true(t < n_tri);
        uint32_t shared = 0;
        for (int v = 0; v < 3; ++v) {
            for (int w = 0; w < 3; ++w) {
                shared += (g_ctx.tri[t][v] == tri0[w]) ? 1u : 0u;
            }
        }
        const double w = g_ctx.tri_expect[t] * pow(LIS_FAIL_PENALTY, 2.0 * (double)shared);
        assert_true(w >= prev * (1.0 - 1e-12));
        prev = w;
        shared_late += (it > n_tri / 2 && shared > 0) ? 1u : 0u;
    }
    assert_int_equal(next_triangle(&g_ctx, n_tri), n_tri); // all handed out
    assert_true(shared_late > 0u); // the penalty moved triangles back (not vacuous)
}

// ---- in-place catalogue views ---------------------------------------------------------------

// The catalogue's sky reads star vectors and magnitudes in place and trusts its pairs;
// a sky that mixes the catalogue's callbacks with a larger star count or its own pairs
// gets the checked callbacks (no view may be indexed past the catalogue's stars, no
// foreign pair may reach the join untested).
static void test_catalog_views_only_for_its_stars(void **state)
{
    (void)state;
    static starcal_catalog_t cat;
    assert_int_equal(starcal_catalog_init(&cat, starcal_test_catalog_blob,
                                          starcal_test_catalog_blob_len),
                     STARCAL_OK);
    starcal_catalog_info_t info;
    assert_int_equal(starcal_catalog_info(&cat, &info), STARCAL_OK);
    starcal_camera_t nom;
    nominal_camera(&nom);
    starcal_identify_config_t cfg;
    assert_int_equal(starcal_identify_config_default(&cfg, &nom), STARCAL_OK);
    starcal_identify_sky_t sky;
    assert_int_equal(starcal_identify_sky_from_catalog(&sky, &cat), STARCAL_OK);
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &sky), STARCAL_OK);
    assert_true(g_ctx.units != NULL && g_ctx.mags != NULL && g_ctx.pairs_in_sky == 1);
    starcal_identify_sky_t more = sky;
    more.n_stars = info.star_count + 10u;
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &more), STARCAL_OK);
    assert_true(g_ctx.units == NULL && g_ctx.mags == NULL && g_ctx.pairs_in_sky == 1);
    starcal_identify_sky_t fewer = sky;
    fewer.n_stars = info.star_count - 1u;
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &fewer), STARCAL_OK);
    assert_true(g_ctx.units != NULL && g_ctx.mags != NULL && g_ctx.pairs_in_sky == 0);
    starcal_identify_sky_t own = sky;
    own.pairs = sky_pairs;
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &own), STARCAL_OK);
    assert_true(g_ctx.units != NULL && g_ctx.pairs_in_sky == 0);
    init_default();
}

// ---- pair windows by series ----------------------------------------------------------------

#define PAIRWIN_CASES 20000
#define PAIRWIN_TOL_REL 1e-14 // theta, against the library's correctly rounded angle
#define PAIRWIN_TOL_COS 1e-15 // window cosines, absolute

// pair_window's series (atan of s/c, cos and sin of eps) against starcal_v3_angle,
// eps_of and starcal_cos on random pairs from 0.001 deg to 40 deg (beyond tan^-1
// SEP_T_MAX = 20 deg it must take the library path itself: equal bit for bit).
static void test_pair_window_series(void **state)
{
    (void)state;
    init_default();
    sc_rng_t r = {0x91Cu};
    double worst_th = 0.0;
    double worst_c = 0.0;
    for (int t = 0; t < PAIRWIN_CASES; ++t) {
        double a[3];
        random_cap(&r, STARCAL_PI, a);
        double ax[3] = {1.0, 0.0, 0.0};
        if (fabs(a[0]) > 0.9) {
            ax[0] = 0.0;
            ax[1] = 1.0;
        }
        double pdir[3];
        starcal_v3_cross(a, ax, pdir);
        assert_int_equal(starcal_v3_normalize(pdir, pdir), STARCAL_OK);
        const double ang = (0.001 + 39.999 * sc_rng_uniform(&r)) * STARCAL_PI / 180.0;
        double b[3];
        for (int k = 0; k < 3; ++k) {
            b[k] = a[k] * cos(ang) + pdir[k] * sin(ang);
        }
        assert_int_equal(starcal_v3_normalize(b, b), STARCAL_OK);
        const double rho = sc_rng_uniform(&r);
        double th = 0.0;
        double hi = 0.0;
        double cw[2];
        pair_window(&g_ctx, a, b, rho, &th, cw, &hi);
        const double th_ref = starcal_v3_angle(a, b);
        const double hi_ref = hi_of(&g_ctx, th_ref, rho);
        const double c_hi = (hi_ref < STARCAL_PI) ? starcal_cos(hi_ref) : -1.0;
        const double c_lo = starcal_cos(lo_of(&g_ctx, th_ref, rho));
        if (ang > 20.5 * STARCAL_PI / 180.0) {
            assert_true(th == th_ref && cw[0] == c_hi && cw[1] == c_lo && hi == hi_ref);
            continue;
        }
        worst_th = fmax(worst_th, fabs(th - th_ref) / th_ref);
        worst_c = fmax(worst_c, fmax(fabs(cw[0] - c_hi), fabs(cw[1] - c_lo)));
        assert_true(fabs(hi - hi_ref) <= PAIRWIN_TOL_REL * hi_ref);
    }
    print_message("pair windows by series: theta %.2e relative, cosines %.2e\n", worst_th,
                  worst_c);
    assert_true(worst_th <= PAIRWIN_TOL_REL);
    assert_true(worst_c <= PAIRWIN_TOL_COS);
}

// ---- pairs outside the sky ------------------------------------------------------------------

#define FOREIGN_EVERY 5u // one foreign pair after every FOREIGN_EVERY true pairs

// The test sky's pairs with a pair naming a star outside the sky (n_stars and beyond, on
// alternating sides) after every FOREIGN_EVERY of them, within the same capacity.
static starcal_identify_pair_t g_foreign_buf[STARCAL_MAX_IDENTIFY_PAIRS];
static starcal_status_t sky_pairs_foreign(const void *user, double lo_rad, double hi_rad,
                                          starcal_identify_pair_t *out, size_t cap, size_t *n)
{
    const sky_t *s = (const sky_t *)user;
    size_t m = 0;
    const starcal_status_t st =
        sky_pairs(user, lo_rad, hi_rad, g_foreign_buf, STARCAL_MAX_IDENTIFY_PAIRS, &m);
    size_t k = 0;
    for (size_t i = 0; i < m && k < cap; ++i) {
        out[k++] = g_foreign_buf[i];
        if ((i + 1) % FOREIGN_EVERY == 0 && k < cap) {
            const uint16_t bad = (uint16_t)(s->n + (uint32_t)(i % 7u));
            out[k].a = (i & 1u) ? bad : g_foreign_buf[i].a;
            out[k].b = (i & 1u) ? g_foreign_buf[i].b : bad;
            ++k;
        }
    }
    *n = k;
    return (st == STARCAL_OK && k == m + m / FOREIGN_EVERY) ? STARCAL_OK : STARCAL_ERR_CAPACITY;
}

// A sky whose pair callback also hands out pairs of stars it does not have: the join
// drops them (it indexes its per-star chains without a test) and identifies exactly as
// with the clean pairs.
static void test_foreign_pairs_dropped(void **state)
{
    (void)state;
    starcal_camera_t tru;
    true_camera(&tru);
    init_default();
    assert_int_equal(g_ctx.pairs_in_sky, 0);
    view_baseline(0x4A1u, &tru);
    starcal_camera_t nom;
    nominal_camera(&nom);
    starcal_identify_config_t cfg;
    assert_int_equal(starcal_identify_config_default(&cfg, &nom), STARCAL_OK);
    starcal_identify_sky_t sky = sky_view();
    sky.pairs = sky_pairs_foreign;
    assert_int_equal(starcal_identify_init(&g_ctx, &cfg, &sky), STARCAL_OK);
    assert_true(view_compare() >= VIEW_FRAMES / 2);
    init_default();
}

// ---- fourth-star test and candidate order -------------------------------------------------

#define FOURTH_FRAMES 10
#define FOURTH_TRIANGLES 6       // true-star triangles tested per frame
#define FOURTH_MISS_MAX 0.005    // true pairs outside their window (3-sigma noise term)
#define FOURTH_BUCKET_PER_TRI 2  // candidates sharing the correct one's key bucket

// The conservative claim of the fourth-star test (docs/identify.md, step 3): with the
// correct candidate of a triangle of true stars, every other spot of a true star is a hit
// (its pair windows hold the true separations under the uncalibrated camera: f +1 %,
// principal point 20 px, 5 px distortion), so the test never drops a candidate the
// acceptance could need; and the photometric order puts the correct candidate in the
// first key bucket (this sky's fluxes follow the magnitudes exactly).
static void test_fourth_star_and_candidate_order(void **state)
{
    (void)state;
    init_default();
    starcal_camera_t tru;
    true_camera(&tru);
    sc_rng_t r = {0x4A5u};
    uint32_t tested = 0;
    uint32_t others = 0;
    uint32_t missed = 0;
    uint32_t first_bucket = 0;
    uint32_t all_cands = 0;
    for (int fr = 0; fr < FOURTH_FRAMES; ++fr) {
        double q[4];
        q_for_boresight(&r, q);
        make_frame(&r, &tru, q, NOISE_PX, P_MISS, N_FALSE, &g_frame);
        assert_int_equal(prepare_spots(&g_ctx, g_frame.spot, g_frame.n), STARCAL_OK);
        const uint32_t m = (g_ctx.n_work < g_ctx.cfg.max_lis_spots) ? g_ctx.n_work
                                                                     : g_ctx.cfg.max_lis_spots;
        const uint32_t n_tri = rank_triangles(&g_ctx, m);
        int done = 0;
        for (uint32_t it = 0; it < n_tri && done < FOURTH_TRIANGLES; ++it) {
            const uint32_t t = next_triangle(&g_ctx, n_tri);
            const uint32_t tri[3] = {g_ctx.tri[t][0], g_ctx.tri[t][1], g_ctx.tri[t][2]};
            int truth3[3];
            for (int v = 0; v < 3; ++v) {
                truth3[v] = g_frame.truth[g_ctx.order[tri[v]]];
            }
            if (truth3[0] < 0 || truth3[1] < 0 || truth3[2] < 0) {
                continue;
            }
            const double side[3] = {g_ctx.lis_ang[tri[1]][tri[2]], g_ctx.lis_ang[tri[0]][tri[2]],
                                    g_ctx.lis_ang[tri[0]][tri[1]]};
            int pv = 0;
            for (int i = 1; i < 3; ++i) {
                pv = (side[i] > side[pv]) ? i : pv;
            }
            const int vo[3] = {pv, (pv + 1) % 3, (pv + 2) % 3};
            const starcal_identify_spot_ws_t *const sv[3] = {
                &g_ctx.spots[g_ctx.order[tri[vo[0]]]], &g_ctx.spots[g_ctx.order[tri[vo[1]]]],
                &g_ctx.spots[g_ctx.order[tri[vo[2]]]]};
            starcal_status_t st = STARCAL_OK;
            const int nc = triangle_candidates(&g_ctx, sv, &st);
            assert_int_equal(st, STARCAL_OK);
            if (nc <= 0) {
                continue; // skipped triangle (flat, over capacity)
            }
            const uint16_t c3[3] = {(uint16_t)truth3[vo[0]], (uint16_t)truth3[vo[1]],
                                    (uint16_t)truth3[vo[2]]};
            int ci = -1;
            for (int c = 0; c < nc; ++c) {
                if (g_ctx.cand[c][0] == c3[0] && g_ctx.cand[c][1] == c3[1] &&
                    g_ctx.cand[c][2] == c3[2]) {
                    ci = c;
                }
            }
            assert_true(ci >= 0); // the triangle windows hold the correct candidate
            const uint32_t tri_pab[3] = {tri[vo[0]], tri[vo[1]], tri[vo[2]]};
            pyr_setup(&g_ctx, tri_pab, sv);
            uint32_t n_other = 0;
            for (uint32_t i = 0; i < g_ctx.n_work; ++i) {
                const int tr = g_frame.truth[g_ctx.order[i]];
                n_other += (i != tri[0] && i != tri[1] && i != tri[2] && tr >= 0) ? 1u : 0u;
            }
            // The largest `need` it passes = its hit count.
            uint32_t hits = 0;
            while (hits < g_ctx.n_pyr && pyr_pass(&g_ctx, c3, hits + 1u, &st) == 1) {
                ++hits;
            }
            assert_int_equal(st, STARCAL_OK);
            assert_true(hits >= g_ctx.cfg.min_matches - 3u || n_other < g_ctx.cfg.min_matches - 3u);
            assert_true(hits >= n_other - (n_other > 0u ? 1u : 0u)); // at most one miss each
            others += n_other;
            missed += (hits < n_other) ? n_other - hits : 0u;
            assert_true(order_candidates(&g_ctx, sv, (uint32_t)nc, &st));
            assert_int_equal(st, STARCAL_OK);
            for (int k = 1; k < nc; ++k) {
                assert_true(g_ctx.cand_key[g_ctx.cand_order[k - 1]] <=
                            g_ctx.cand_key[g_ctx.cand_order[k]]);
            }
            assert_int_equal(g_ctx.cand_key[ci], 0);
            for (int c = 0; c < nc; ++c) {
                first_bucket += (g_ctx.cand_key[c] == 0) ? 1u : 0u;
            }
            all_cands += (uint32_t)nc;
            ++tested;
            ++done;
        }
    }
    print_message("fourth-star test: %u true triangles, %u other true spots, %u not hit; "
                  "%u of %u candidates in the correct one's key bucket\n",
                  (unsigned)tested, (unsigned)others, (unsigned)missed,
                  (unsigned)first_bucket, (unsigned)all_cands);
    assert_true(tested >= FOURTH_FRAMES);
    assert_true((double)missed <= FOURTH_MISS_MAX * (double)others);
    assert_true(first_bucket <= FOURTH_BUCKET_PER_TRI * tested); // the key separates
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lost_in_space_uncalibrated),
        cmocka_unit_test(test_tracking_and_fallback),
        cmocka_unit_test(test_no_solution_cases),
        cmocka_unit_test(test_false_spot_on_missing_star),
        cmocka_unit_test(test_photometric_tightening),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_default_tolerances_follow_sensor),
        cmocka_unit_test(test_loo_linear_vs_refit),
        cmocka_unit_test(test_fit_intermediate_stop),
        cmocka_unit_test(test_fourth_star_and_candidate_order),
        cmocka_unit_test(test_direct_unit_view),
        cmocka_unit_test(test_foreign_pairs_dropped),
        cmocka_unit_test(test_pair_window_series),
        cmocka_unit_test(test_catalog_views_only_for_its_stars),
        cmocka_unit_test(test_triangle_order_after_failures),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
