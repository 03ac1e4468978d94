// Cortex-M7 instruction counts of whole calibrations under QEMU -icount shift=7
// (port/cortex-m/sc_icount.h): ACFCM on the paper scenario (450 frames, mounting
// estimated, 13 parameters) and on ~30,000 star images with 16 parameters (bias
// estimated), data generated here (tests/calib/calib_sim.h). Prints the counts quoted in
// benchmarks/calib/RESULTS.md and PASS when both runs converge. A second run of each
// problem steps in slices of 256 star images and charges each slice to the phase it
// started in (calibration INIT / LM sweep kind / POST), which gives the phase split.
#define SIM_MAX_STARS 6700
#define SIM_MAX_FRAMES 1000
#define SIM_MAX_OBS 32000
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

enum { SP_INIT, SP_LM_J, SP_LM_NOJ, SP_LM_SCALE, SP_LM_REJECT, SP_POST, SP_N };
static const char *const k_split_name[SP_N] = {"init", "LM sweeps with Jacobians",
                                               "LM sweeps without Jacobians",
                                               "LM scale sweeps", "LM rejection sweeps",
                                               "post"};
static uint64_t g_split[SP_N];

// Phase the next step call starts in (the private phase fields of the contexts; the
// values mirror the enums of calib.c and lm.c: calibration 1 INIT, 2 LM, 3 POST; LM 1
// EVAL, 2 SCALE, 3 REJECT).
static int split_of(void)
{
    if (g_cal.phase == 1u) {
        return SP_INIT;
    }
    if (g_cal.phase != 2u) {
        return SP_POST;
    }
    if (g_cal.lm.phase == 2u) {
        return SP_LM_SCALE;
    }
    if (g_cal.lm.phase == 3u) {
        return SP_LM_REJECT;
    }
    return g_cal.lm.first_no_j ? SP_LM_NOJ : SP_LM_J;
}

static void run_split(void)
{
    memset(g_split, 0, sizeof g_split);
    g_st = starcal_calib_start(&g_cal, &g_cfg, &g_data);
    while (g_st == STARCAL_OK || g_st == STARCAL_IN_PROGRESS) {
        const int sp = split_of();
        const uint64_t t0 = sc_icount_ticks();
        g_st = starcal_calib_step(&g_cal, 256u);
        g_split[sp] += sc_icount_ticks() - t0;
        if (g_st == STARCAL_OK) {
            break;
        }
    }
}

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

static int measure(const char *name, uint32_t frames, uint32_t sky_stars, int bias)
{
    sim_paper_opts_t o;
    sim_paper_defaults(&o);
    o.n_frames = frames;
    o.noise_px = 0.1;
    o.seed = 11;
    o.n_stars = sky_stars;
    sim_paper(&g_sim, &o);
    starcal_calib_model_t f;
    f.camera = g_sim.cam_init;
    memcpy(f.q_sg, g_sim.q_sg_init, sizeof f.q_sg);
    if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
        return 1;
    }
    starcal_calib_config_default(&g_cfg);
    g_cfg.estimate_bias = (uint8_t)bias;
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
    f.camera = g_sim.cam_init;
    if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
        return 1;
    }
    run_split();
    if (g_st != STARCAL_OK) {
        printf("%s: split run failed (%d)\n", name, (int)g_st);
        return 1;
    }
    for (int i = 0; i < SP_N; ++i) {
        printf("  %s: %.0f instructions\n", k_split_name[i],
               (double)sc_icount_ticks_to_instructions(g_split[i]));
    }
    return 0;
}

int main(void)
{
    if (sc_icount_init() != 0) {
        printf("needs QEMU -icount shift=7\n");
        return 1;
    }
    int fail = 0;
    fail |= measure("ACFCM paper scenario", 450u, 2400u, 0);
    fail |= measure("ACFCM 30k star images", 960u, 0u, 1);
    printf(fail ? "FAIL\n" : "PASS\n");
    return fail;
}
