/* Gyro-noise-aware ACF benchmark on the library API (tests/calib/calib_sim.h scenario:
 * paper trajectory, uniform stars, mounting fixed at truth).
 * usage: bench_acfn mem | bound [SIGMA_PX] | mc RUNS ARW_SCALE BIAS_SCALE [mems] | time */
#define _POSIX_C_SOURCE 199309L
#define SIM_MAX_FRAMES 1000
#define SIM_MAX_OBS 16000
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "calib_sim.h"

#define NAV_ARW (0.003 * SIM_DEG / 60.0)
#define NAV_BIAS (0.01 * SIM_DEG / 3600.0)
#define MEMS_ARW (0.2 * SIM_DEG / 60.0)
#define MEMS_BIAS (10.0 * SIM_DEG / 3600.0)

static sim_t g_sim;
static starcal_calib_t g_cal;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int run(const starcal_calib_config_t *cfg, starcal_calib_result_t *res)
{
    starcal_calib_model_t f;
    f.camera = g_sim.cam_init;
    memcpy(f.q_sg, g_sim.q_sg_true, sizeof f.q_sg);
    if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
        return 1;
    }
    starcal_calib_data_t d;
    sim_data(&g_sim, &d);
    starcal_status_t st = starcal_calib_start(&g_cal, cfg, &d);
    while (st == STARCAL_OK || st == STARCAL_IN_PROGRESS) {
        st = starcal_calib_step(&g_cal, 100000u);
        if (st == STARCAL_OK) {
            return starcal_calib_result(&g_cal, res) != STARCAL_OK;
        }
    }
    return 1;
}

static void sim(uint32_t frames, double noise, double arw, double bias, uint64_t seed)
{
    sim_paper_opts_t o;
    sim_paper_defaults(&o);
    o.n_frames = frames;
    o.noise_px = noise;
    o.arw_rad_rts = arw;
    o.bias_rad_s[0] = bias;
    o.bias_rad_s[1] = -0.5 * bias;
    o.bias_rad_s[2] = 0.7 * bias;
    o.seed = seed;
    sim_paper(&g_sim, &o);
}

static void cfg_for(starcal_calib_config_t *c, int map, double arw, double bias)
{
    starcal_calib_config_default(c);
    c->mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    c->gyro_arw_rad_rts = arw;
    c->gyro_bias_sigma_rad_s = bias;
    c->gyro_map = (uint8_t)map;
}

int main(int argc, char **argv)
{
    const char *mode = (argc > 1) ? argv[1] : "mem";
    static starcal_calib_result_t r;
    if (strcmp(mode, "mem") == 0) {
        const size_t per = STARCAL_ACFN_BYTES_PER_FRAME;
        const size_t tot = sizeof(starcal_acfn_t);
        printf("sizeof(starcal_acfn_t) = %zu B for STARCAL_MAX_CALIB_FRAMES = %u\n", tot,
               (unsigned)STARCAL_MAX_CALIB_FRAMES);
        printf("per frame = %zu B, fixed workspace = %zu B (incl. the copied LM problem %zu B "
               "and the result %zu B)\n",
               per, tot - per * STARCAL_MAX_CALIB_FRAMES, sizeof(starcal_lm_problem_t),
               sizeof(starcal_lm_result_t));
        return 0;
    }
    if (strcmp(mode, "bound") == 0) {
        /* S^-1 at truth (noise-free data) with sigma-hat = 1: the bound incl. gyro noise */
        const double arws[2] = {NAV_ARW, MEMS_ARW};
        const double biases[2] = {NAV_BIAS, MEMS_BIAS};
        const uint32_t frames[3] = {450, 150, 450};
        for (int s = 0; s < 3; ++s) {
            const int g = (s == 0) ? 0 : 1;
            sim(frames[s], 0.0, 0.0, 0.0, 1);
            starcal_calib_config_t c;
            cfg_for(&c, 1, arws[g], biases[g]);
            c.centroid_sigma_px = (argc > 2) ? atof(argv[2]) : 0.1;
            c.gyro_map_sigma2 = 1.0;
            if (run(&c, &r)) {
                return 1;
            }
            printf("%s %u frames: bound incl. gyro noise sigma(cx, cy) = %.4f %.4f px, f %.3g mm\n",
                   g ? "mems" : "nav", frames[s], r.sigma[0], r.sigma[1], r.sigma[2]);
        }
        return 0;
    }
    if (strcmp(mode, "mc") == 0 && argc >= 5) {
        const int runs = atoi(argv[2]);
        const double as = atof(argv[3]);
        const double bs = atof(argv[4]);
        const int mems = (argc > 5 && strcmp(argv[5], "mems") == 0);
        const uint32_t frames = (argc > 6) ? (uint32_t)atoi(argv[6]) : 450u;
        const double arw = mems ? MEMS_ARW : NAV_ARW;
        const double bias = mems ? MEMS_BIAS : NAV_BIAS;
        /* environment: ACFN_SEED0 (first seed, default 1000), ACFN_NOISE (px, default 0.1),
         * ACFN_NMETHODS (2: MAP and plain only, default 3: also BA) */
        const char *e0 = getenv("ACFN_SEED0");
        const char *en = getenv("ACFN_NOISE");
        const char *em = getenv("ACFN_NMETHODS");
        const int seed0 = e0 ? atoi(e0) : 1000;
        const double noise = en ? atof(en) : 0.1;
        const int nm = em ? atoi(em) : 3;
        printf("seed,method,dcx,dcy,sig_cx,sig_cy,accepted,inc_chi2,res_chi2\n");
        for (int k = seed0 - 1000; k < seed0 - 1000 + runs; ++k) {
            sim(frames, noise, arw, bias, (uint64_t)(1000 + k));
            for (int m = 0; m < nm && m < 3; ++m) {
                starcal_calib_config_t c;
                cfg_for(&c, m == 0, arw * as, bias * bs);
                if (m == 2) {
                    c.method = STARCAL_CALIB_BA;
                }
                if (run(&c, &r)) {
                    continue;
                }
                printf("%d,%s,%.6g,%.6g,%.6g,%.6g,%d,%.4g,%.4g\n", k,
                       m == 0 ? "map" : (m == 1 ? "plain" : "ba"), r.camera.p.cx - g_sim.cam_true.p.cx,
                       r.camera.p.cy - g_sim.cam_true.p.cy, r.sigma[0], r.sigma[1], r.accepted,
                       r.increment_chi2_dof, r.residual_chi2_dof);
            }
            fflush(stdout);
        }
        return 0;
    }
    if (strcmp(mode, "time") == 0) {
        const uint32_t ns[6] = {100, 200, 400, 600, 800, 1000};
        printf("frames,obs,map_ms,plain_ms,map_minus_plain_ms_per_frame\n");
        for (int i = 0; i < 6; ++i) {
            sim(ns[i], 0.1, NAV_ARW, NAV_BIAS, 7);
            double best[2] = {1e9, 1e9};
            for (int rep = 0; rep < 3; ++rep) {
                for (int m = 0; m < 2; ++m) {
                    starcal_calib_config_t c;
                    cfg_for(&c, m == 0, NAV_ARW, NAV_BIAS);
                    c.estimate_bias = 1;
                    const double t0 = now_s();
                    if (run(&c, &r)) {
                        return 1;
                    }
                    const double dt = now_s() - t0;
                    best[m] = (dt < best[m]) ? dt : best[m];
                }
            }
            printf("%u,%u,%.1f,%.1f,%.3f\n", ns[i], g_sim.n_obs, 1e3 * best[0], 1e3 * best[1],
                   1e3 * (best[0] - best[1]) / (double)ns[i]);
        }
        return 0;
    }
    fprintf(stderr, "usage: bench_acfn mem | bound [SIGMA_PX] | mc RUNS ARW_SCALE BIAS_SCALE [nav|mems [FRAMES]] | time\n");
    return 2;
}
