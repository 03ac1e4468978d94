// Cortex-M instruction counts per lost-in-space solve and per tracking update, on the
// onboard catalogue, with frames simulated here: random boresights, the optics
// errors (f +1 %, principal point (+20, -20) px, ~5 px distortion at the corners), 0.3 px
// noise, 30 % missed stars, 5 false spots. Run under QEMU -icount shift=7.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sc_icount.h"
#include "starcal_catalog.h"
#include "starcal_identify.h"
#include "starcal_math.h"

extern const unsigned char sc_catalog_blob[];
extern const size_t sc_catalog_blob_len;

#define N_FRAMES 12
#define PI_ STARCAL_PI

static starcal_catalog_t g_cat;
static starcal_identify_t g_ctx;
static starcal_identify_result_t g_res;
static starcal_spot_t g_spots[STARCAL_MAX_IDENTIFY_SPOTS];
static size_t g_n;
static double g_q_pred[4];
static double g_cov[3][3];
static uint16_t g_cone[512];
static uint64_t g_rng = 0x1234567u;

static double uni(void)
{
    g_rng ^= g_rng >> 12;
    g_rng ^= g_rng << 25;
    g_rng ^= g_rng >> 27;
    return (double)((g_rng * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

static double gauss(void)
{
    const double u1 = 1.0 - uni();
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI_ * uni());
}

static starcal_status_t g_st;

static void run_lis(void *arg)
{
    (void)arg;
    g_st = starcal_identify_lost_in_space(&g_ctx, g_spots, g_n, &g_res);
}

static void run_track(void *arg)
{
    (void)arg;
    g_st = starcal_identify_track(&g_ctx, g_spots, g_n, g_q_pred, (const double(*)[3])g_cov,
                                  &g_res);
}

static int make_frame(const starcal_camera_t *cam, double q_si[4])
{
    double t[4] = {gauss(), gauss(), gauss(), gauss()};
    if (starcal_q_normalize(t, q_si) != STARCAL_OK) {
        return -1;
    }
    const double z[3] = {0.0, 0.0, 1.0};
    const double q_is[4] = {q_si[0], -q_si[1], -q_si[2], -q_si[3]};
    double bore[3];
    starcal_q_rotate(q_is, z, bore);
    size_t nc = 0;
    const starcal_status_t st = starcal_catalog_cone(&g_cat, bore, 12.0 * PI_ / 180.0, g_cone,
                                                     512, &nc);
    if (st != STARCAL_OK && st != STARCAL_ERR_CAPACITY) {
        return -1;
    }
    nc = (nc > 512) ? 512 : nc;
    g_n = 0;
    for (size_t i = 0; i < nc && g_n < STARCAL_MAX_IDENTIFY_SPOTS - 5; ++i) {
        starcal_catalog_star_t s;
        double v[3];
        double uv[2];
        if (starcal_catalog_star(&g_cat, g_cone[i], &s) != STARCAL_OK) {
            return -1;
        }
        starcal_q_rotate(q_si, s.u_i, v);
        if (starcal_camera_project(cam, v, uv, NULL, NULL) != STARCAL_OK) {
            continue;
        }
        uv[0] += 0.3 * gauss();
        uv[1] += 0.3 * gauss();
        if (uv[0] < 0.0 || uv[0] > 1023.0 || uv[1] < 0.0 || uv[1] > 1023.0 || uni() < 0.3) {
            continue;
        }
        memset(&g_spots[g_n], 0, sizeof g_spots[g_n]);
        g_spots[g_n].u_px = uv[0];
        g_spots[g_n].v_px = uv[1];
        g_spots[g_n].flux = (float)(1e5 * pow(10.0, -0.4 * (double)s.mag));
        ++g_n;
    }
    for (int k = 0; k < 5; ++k) {
        memset(&g_spots[g_n], 0, sizeof g_spots[g_n]);
        g_spots[g_n].u_px = 1023.0 * uni();
        g_spots[g_n].v_px = 1023.0 * uni();
        g_spots[g_n].flux = (float)(1e5 * pow(10.0, -0.4 * (2.0 + 4.0 * uni())));
        ++g_n;
    }
    return 0;
}

static void sort_u64(uint64_t *a, int n)
{
    for (int i = 1; i < n; ++i) {
        const uint64_t x = a[i];
        int j = i;
        while (j > 0 && a[j - 1] > x) {
            a[j] = a[j - 1];
            --j;
        }
        a[j] = x;
    }
}

int main(void)
{
    if (sc_icount_init() != 0) {
        (void)printf("bench_identify_fw: run under QEMU -icount shift=7\n");
        return 1;
    }
    if (starcal_catalog_init(&g_cat, sc_catalog_blob, sc_catalog_blob_len) != STARCAL_OK) {
        (void)printf("bench_identify_fw: catalogue blob rejected\n");
        return 1;
    }
    const starcal_camera_params_t nom = {511.5, 511.5, 25.5, 0.0, 0.0, 0.0, 0.0};
    const starcal_camera_params_t tru = {531.5, 491.5, 25.755, 2.3e-4, -4e-7, 1.4e-4, -1.4e-4};
    starcal_camera_t cam_nom;
    starcal_camera_t cam_tru;
    starcal_identify_sky_t sky;
    starcal_identify_config_t cfg;
    if (starcal_camera_init(&cam_nom, 1024, 1024, 0.00645, 0.00645, &nom) != STARCAL_OK ||
        starcal_camera_init(&cam_tru, 1024, 1024, 0.00645, 0.00645, &tru) != STARCAL_OK ||
        starcal_identify_sky_from_catalog(&sky, &g_cat) != STARCAL_OK ||
        starcal_identify_config_default(&cfg, &cam_nom) != STARCAL_OK ||
        starcal_identify_init(&g_ctx, &cfg, &sky) != STARCAL_OK) {
        (void)printf("bench_identify_fw: setup failed\n");
        return 1;
    }
    uint64_t lis[N_FRAMES];
    uint64_t trk[N_FRAMES];
    int n_lis = 0;
    int n_trk = 0;
    int solved = 0;
    for (int f = 0; f < N_FRAMES; ++f) {
        double q[4];
        if (make_frame(&cam_tru, q) != 0) {
            return 1;
        }
        lis[n_lis++] = sc_icount_measure(run_lis, NULL);
        if (g_st != STARCAL_OK) {
            return 1;
        }
        (void)printf("frame %d: %u spots, LIS %lu instructions, solved %d, %u matched, "
                     "%u candidates\n", f, (unsigned)g_n, (unsigned long)lis[n_lis - 1],
                     (int)g_res.solved, (unsigned)g_res.n_matched,
                     (unsigned)g_res.n_candidates);
        if (!g_res.solved) {
            continue;
        }
        ++solved;
        // Tracking from the solved attitude turned by 0.05 deg, claiming 0.05 deg.
        const double e[3] = {0.05 * PI_ / 180.0, -0.03 * PI_ / 180.0, 0.02 * PI_ / 180.0};
        double dq[4];
        starcal_q_exp(e, dq);
        starcal_q_mul(dq, g_res.q_si, g_q_pred);
        const double s2 = pow(0.05 * PI_ / 180.0, 2);
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
                g_cov[a][b] = (a == b) ? s2 : 0.0;
            }
        }
        trk[n_trk++] = sc_icount_measure(run_track, NULL);
        if (g_st != STARCAL_OK) {
            return 1;
        }
        (void)printf("frame %d: tracking %lu instructions, mode %d\n", f,
                     (unsigned long)trk[n_trk - 1], (int)g_res.mode);
    }
    sort_u64(lis, n_lis);
    sort_u64(trk, n_trk);
    (void)printf("identify M7: %d frames, %d solved; LIS instructions median %lu, worst %lu; "
                 "tracking median %lu, worst %lu; context %lu bytes\n",
                 n_lis, solved, (unsigned long)lis[n_lis / 2], (unsigned long)lis[n_lis - 1],
                 n_trk ? (unsigned long)trk[n_trk / 2] : 0ul,
                 n_trk ? (unsigned long)trk[n_trk - 1] : 0ul,
                 (unsigned long)sizeof(starcal_identify_t));
    (void)printf("PASS\n");
    return 0;
}
