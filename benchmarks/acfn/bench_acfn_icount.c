// Cortex-M7 instruction counts (QEMU -icount shift=7, port/cortex-m/sc_icount.h) of a
// whole calibration on the paper scenario (450 frames, nav-grade gyro noise, 0.1 px,
// mounting fixed at truth): plain ACFCM and the gyro-noise-aware MAP mode (which runs
// plain ACFCM first). Data from tests/calib/calib_sim.h. Prints PASS when both converge.
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "calib_sim.h"
#include "sc_icount.h"

static sim_t g_sim;
static starcal_calib_t g_cal;
static starcal_calib_config_t g_cfg;
static starcal_calib_data_t g_data;
static starcal_status_t g_st;

static void run_calib(void *arg)
{
    (void)arg;
    g_st = starcal_calib_start(&g_cal, &g_cfg, &g_data);
    while (g_st == STARCAL_OK || g_st == STARCAL_IN_PROGRESS) {
        g_st = starcal_calib_step(&g_cal, 1u << 30);
        if (g_st == STARCAL_OK) {
            break;
        }
    }
}

static int measure(const char *name, int map)
{
    starcal_calib_model_t f;
    f.camera = g_sim.cam_init;
    memcpy(f.q_sg, g_sim.q_sg_true, sizeof f.q_sg);
    if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
        return 1;
    }
    starcal_calib_config_default(&g_cfg);
    g_cfg.mounting_mode = STARCAL_CALIB_MOUNT_FIXED;
    g_cfg.gyro_arw_rad_rts = 0.003 * SIM_DEG / 60.0;
    g_cfg.gyro_bias_sigma_rad_s = 0.01 * SIM_DEG / 3600.0;
    g_cfg.gyro_map = (uint8_t)map;
    sim_data(&g_sim, &g_data);
    const uint64_t n = sc_icount_measure(run_calib, NULL);
    starcal_calib_result_t r;
    if (g_st != STARCAL_OK || starcal_calib_result(&g_cal, &r) != STARCAL_OK ||
        r.status != STARCAL_CALIB_CONVERGED) {
        printf("%s: failed (%d)\n", name, (int)g_st);
        return 1;
    }
    // newlib-nano's printf has no %llu: print the count as a double.
    printf("%s: %u star images, %u frames, %u parameters, %u iterations: %.0f instructions "
           "(%.0f ms at 400 MHz, 1 instruction/cycle)\n",
           name, (unsigned)g_sim.n_obs, (unsigned)g_sim.n_frames, (unsigned)r.n_est,
           (unsigned)r.iterations, (double)n, (double)n / 400e6 * 1e3);
    return 0;
}

int main(void)
{
    if (sc_icount_init() != 0) {
        printf("needs QEMU -icount shift=7\n");
        return 1;
    }
    sim_paper_opts_t o;
    sim_paper_defaults(&o);
    o.noise_px = 0.1;
    o.arw_rad_rts = 0.003 * SIM_DEG / 60.0;
    o.seed = 11;
    sim_paper(&g_sim, &o);
    int fail = 0;
    fail |= measure("plain ACFCM, mounting fixed", 0);
    fail |= measure("gyro-noise-aware MAP, mounting fixed", 1);
    printf(fail ? "FAIL\n" : "PASS\n");
    return fail;
}
