// End-to-end on-board pipeline on a recorded dataset, through the public C API only
// (starcal_sensor.h): lost-in-space on the first frame, tracking with gyro prediction,
// the correlation window, the ACFCM calibration with the mounting estimated, the
// acceptance gates, accept and save. The same file builds as the Cortex-M7 image
// fw_e2e.elf (SC_FW_E2E_FIRMWARE: default catalogue and dataset in flash, instruction
// counts per stage under QEMU -icount shift=7, stack per phase by stack painting) and as
// the host program fw_e2e_host; compare_fw_e2e.py checks that both print the same result
// (benchmarks/fw/RESULTS.md).
//
// Statuses are printed as numbers (status_str.c is not in the firmware library).
// Output: the result between "FWE2E BEGIN" and "FWE2E END <n>", one `key d <hex> <dec>`
// line per double (hex = the IEEE-754 bits) or `key i <int>` per integer; then the
// measurements (`icount ...`, `stack ...`, `ram ...`) and a human summary; "PASS fw_e2e"
// when the calibration was accepted.
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fw_e2e_data.h"
#include "starcal_camera.h"
#include "starcal_catalog.h"
#include "starcal_math.h"
#include "starcal_sensor.h"
#include "starcal_status.h"
#include "starcal_window.h"

#ifdef SC_FW_E2E_FIRMWARE
#include "sc_icount.h"
#include "sc_stack.h"
#endif

extern const uint8_t starcal_default_catalog_blob[];
extern const size_t starcal_default_catalog_blob_len;

/* Solver budget per step call (star-image evaluations), as `starcal calibrate` uses. */
#define FW_E2E_STEP_OBS 20000u
/* Upper bound on step calls: far more than any solve needs (bounded loop). */
#define FW_E2E_MAX_STEPS 100000u
/* Seconds of gyro data fed past a frame's time before the frame (as the CLI does). */
#define FW_E2E_GYRO_LEAD_US 100000

static starcal_sensor_t g_sensor;  // large: static storage
static starcal_catalog_t g_cat;
static starcal_calib_result_t g_res;
static uint8_t g_saved[1024];

static unsigned long g_lines;

static void put_f64(const char *key, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    // newlib-nano's printf has no %llx: the bits nibble by nibble.
    static const char digits[] = "0123456789abcdef";
    char hex[17];
    for (unsigned i = 0; i < 16u; ++i) {
        hex[i] = digits[(bits >> (60u - 4u * i)) & 0xFu];
    }
    hex[16] = '\0';
    (void)printf("%s d %s %.17g\n", key, hex, v);
    ++g_lines;
}

static void put_f64s(const char *key, const double *v, size_t n)
{
    char k[64];
    for (size_t i = 0; i < n; ++i) {
        (void)snprintf(k, sizeof k, "%s.%u", key, (unsigned)i);
        put_f64(k, v[i]);
    }
}

static void put_int(const char *key, long v)
{
    (void)printf("%s i %ld\n", key, v);
    ++g_lines;
}

/* ---- measurements (firmware under -icount only) ---- */
typedef struct stage {
    const char *name;
    uint32_t n;
    uint64_t sum, min, max;
} stage_t;

enum { ST_LIS, ST_TRACK, ST_GYRO, ST_GYRO_WIN, ST_WINADD, ST_CLOSE, ST_STEP, ST_ACCEPT, ST_N };
static stage_t g_stage[ST_N] = {
    {"feed_spots lost-in-space", 0, 0, UINT64_MAX, 0},
    {"feed_spots tracking", 0, 0, UINT64_MAX, 0},
    {"feed_gyro (no frame enters the window)", 0, 0, UINT64_MAX, 0},
    {"feed_gyro + window add (a waiting frame enters)", 0, 0, UINT64_MAX, 0},
    {"window add_frame (replay of the window's frames)", 0, 0, UINT64_MAX, 0},
    {"close (window -> solver)", 0, 0, UINT64_MAX, 0},
    {"step (20000 star-image evaluations max)", 0, 0, UINT64_MAX, 0},
    {"result + summary + accept + save", 0, 0, UINT64_MAX, 0},
};

#ifdef SC_FW_E2E_FIRMWARE
static int g_icount;           // 1: running under -icount shift=7
static uint64_t g_tick_bias;   // ticks of two back-to-back reads
static uint64_t now_ticks(void)
{
    return g_icount ? sc_icount_ticks() : 0u;
}
#else
static uint64_t now_ticks(void)
{
    return 0u;
}
#endif

static void stage_add(int k, uint64_t t0, uint64_t t1)
{
#ifdef SC_FW_E2E_FIRMWARE
    if (!g_icount) {
        return;
    }
    uint64_t d = t1 - t0;
    d = d > g_tick_bias ? d - g_tick_bias : 0u;
    const uint64_t ins = sc_icount_ticks_to_instructions(d);
    stage_t *s = &g_stage[k];
    s->n++;
    s->sum += ins;
    if (ins < s->min) {
        s->min = ins;
    }
    if (ins > s->max) {
        s->max = ins;
    }
#else
    (void)k;
    (void)t0;
    (void)t1;
#endif
}

/* Stack used by one phase [bytes] (firmware: painted stack; host: not measured). */
static uint32_t stack_begin(void)
{
#ifdef SC_FW_E2E_FIRMWARE
    return sc_stack_repaint();
#else
    return 0u;
#endif
}

static void stack_end(const char *phase, uint32_t base)
{
#ifdef SC_FW_E2E_FIRMWARE
    (void)printf("stack %s: %lu bytes\n", phase, (unsigned long)(sc_stack_high_water() - base));
#else
    (void)phase;
    (void)base;
#endif
}

#ifdef SC_FW_E2E_FIRMWARE
/* Measurement only (not part of the pipeline's RAM): the sensor adds each identified
 * frame to its window inside feed_spots (the gyro is already past the frame), so the add
 * alone is timed by replaying the window's frames into a second window. */
static starcal_window_t g_win_replay;
static void measure_window_add(const starcal_window_config_t *wcfg)
{
    static starcal_window_star_t stars[STARCAL_MAX_IDENTIFY_SPOTS];
    const starcal_window_t *w = starcal_sensor_window(&g_sensor);
    if (!g_icount || w == NULL || starcal_window_init(&g_win_replay, wcfg) != STARCAL_OK) {
        return;
    }
    const uint32_t nf = starcal_window_n_frames(w);
    for (uint32_t k = 0; k < nf; ++k) {
        starcal_window_frame_t f;
        if (starcal_window_frame(w, k, &f) != STARCAL_OK || f.n_obs > STARCAL_MAX_IDENTIFY_SPOTS) {
            return;
        }
        for (uint32_t i = 0; i < f.n_obs; ++i) {
            starcal_window_obs_t o;
            if (starcal_window_obs(w, f.first_obs + i, &o) != STARCAL_OK) {
                return;
            }
            stars[i].u_px = (double)o.u_px;
            stars[i].v_px = (double)o.v_px;
            stars[i].star = o.star;
        }
        const uint64_t t0 = now_ticks();
        const starcal_status_t st =
            starcal_window_add_frame(&g_win_replay, f.t_us, f.q_gk_g0, f.w_g_rad_s, stars, f.n_obs);
        const uint64_t t1 = now_ticks();
        if (st != STARCAL_OK) {
            (void)printf("fw_e2e: window replay frame %lu: status %d\n", (unsigned long)k, (int)st);
            return;
        }
        stage_add(ST_WINADD, t0, t1);
    }
}
#endif

static int fail(const char *what, starcal_status_t st)
{
    (void)printf("fw_e2e: %s: status %d\n", what, (int)st);
    return 1;
}

static void print_result(const starcal_calib_result_t *r, const starcal_sensor_summary_t *sum,
                         uint32_t n_lis, uint32_t n_track, const double q_lis[4],
                         starcal_status_t accept_st, const starcal_calib_model_t *inst,
                         size_t saved_len)
{
    (void)printf("FWE2E BEGIN\n");
    put_int("summary.frames_fed", (long)sum->frames_fed);
    put_int("summary.frames_solved", (long)sum->frames_solved);
    put_int("summary.frames_in_window", (long)sum->frames_in_window);
    put_int("summary.frames_used", (long)sum->frames_used);
    put_int("summary.frames_truncated", (long)sum->frames_truncated);
    put_int("summary.frames_dropped", (long)sum->frames_dropped);
    put_int("summary.obs_in_window", (long)sum->obs_in_window);
    put_int("summary.gyro_refused", (long)sum->gyro_refused);
    put_int("summary.gyro_breaks", (long)sum->gyro_breaks);
    put_int("summary.close_reason", (long)sum->close_reason);
    put_int("frames.lost_in_space", (long)n_lis);
    put_int("frames.tracking", (long)n_track);
    put_f64s("lis.q_si", q_lis, 4);
    put_int("result.method", (long)r->method);
    put_int("result.mounting_mode", (long)r->mounting_mode);
    put_int("result.status", (long)r->status);
    put_int("result.lm_stop", (long)r->lm_stop);
    put_f64("result.cx_px", r->camera.p.cx);
    put_f64("result.cy_px", r->camera.p.cy);
    put_f64("result.f_mm", r->camera.p.f_mm);
    put_f64("result.q1_mm-2", r->camera.p.q1);
    put_f64("result.q2_mm-4", r->camera.p.q2);
    put_f64("result.p1_mm-1", r->camera.p.p1);
    put_f64("result.p2_mm-1", r->camera.p.p2);
    put_f64s("result.sigma", r->sigma, 7);
    put_f64s("result.sigma_plain", r->sigma_plain, 7);
    put_f64s("result.q_sg", r->q_sg, 4);
    put_f64s("result.mounting_sigma_rad", r->mounting_sigma_rad, 3);
    put_f64s("result.gyro_bias_rad_s", r->gyro_bias_rad_s, 3);
    put_f64s("result.gyro_bias_sigma_rad_s", r->gyro_bias_sigma_rad_s, 3);
    put_f64("result.time_offset_s", r->time_offset_s);
    put_f64("result.time_offset_sigma_s", r->time_offset_sigma_s);
    put_f64s("result.residual_rms_px", r->residual_rms_px, 2);
    put_f64("result.refit_rms_px", r->refit_rms_px);
    put_f64("result.refit_rms_installed_px", r->refit_rms_installed_px);
    put_int("result.stars_used", (long)r->stars_used);
    put_int("result.frames_used", (long)r->frames_used);
    put_int("result.iterations", (long)r->iterations);
    put_int("result.outliers_rejected", (long)r->outliers_rejected);
    put_f64("result.condition_number", r->condition_number);
    put_f64s("result.rotation_extent_rad", r->rotation_extent_rad, 3);
    put_int("result.flags", (long)r->flags);
    put_int("result.sigma_too_high_mask", (long)r->sigma_too_high_mask);
    put_int("result.outside_limits_mask", (long)r->outside_limits_mask);
    put_int("result.weak_slot", (long)r->weak_slot);
    put_int("result.gyro_cov_included", (long)r->gyro_cov_included);
    put_int("result.n_est", (long)r->n_est);
    put_f64("result.dist_corner_sigma_px", r->dist_corner_sigma_px);
    put_int("result.accepted", (long)r->accepted);
    put_int("accept.status", (long)accept_st);
    put_f64("installed.cx_px", inst->camera.p.cx);
    put_f64("installed.cy_px", inst->camera.p.cy);
    put_f64("installed.f_mm", inst->camera.p.f_mm);
    put_f64s("installed.q_sg", inst->q_sg, 4);
    put_int("saved.bytes", (long)saved_len);
    (void)printf("FWE2E END %lu\n", g_lines);
}

static void print_summary(const starcal_calib_result_t *r, const starcal_sensor_summary_t *sum)
{
    static const char *const names[7] = {"cx", "cy", "f", "q1", "q2", "p1", "p2"};
    static const char *const units[7] = {"px", "px", "mm", "mm^-2", "mm^-4", "mm^-1", "mm^-1"};
    const double v[7] = {r->camera.p.cx, r->camera.p.cy, r->camera.p.f_mm, r->camera.p.q1,
                         r->camera.p.q2, r->camera.p.p1, r->camera.p.p2};
    (void)printf("dataset: %s\n", fw_e2e_data_name);
    (void)printf("frames: %lu fed, %lu identified, %lu in the window, %lu used; %lu star images\n",
                 (unsigned long)sum->frames_fed, (unsigned long)sum->frames_solved,
                 (unsigned long)sum->frames_in_window, (unsigned long)sum->frames_used,
                 (unsigned long)sum->obs_in_window);
    for (int i = 0; i < 7; ++i) {
        (void)printf("  %-2s = %.9g +- %.3g %s\n", names[i], v[i], r->sigma[i], units[i]);
    }
    const double rad2as = 1.0 / STARCAL_RAD_PER_ARCSEC;
    (void)printf("  mounting q_SG = (%.12f, %.12f, %.12f, %.12f), 1 sigma (%.3g, %.3g, %.3g) arcsec\n",
                 r->q_sg[0], r->q_sg[1], r->q_sg[2], r->q_sg[3], r->mounting_sigma_rad[0] * rad2as,
                 r->mounting_sigma_rad[1] * rad2as, r->mounting_sigma_rad[2] * rad2as);
    (void)printf("  residual RMS (u, v) = (%.4f, %.4f) px, %lu stars, %lu iterations, "
                 "rotation extents (%.1f, %.1f, %.1f) deg\n",
                 r->residual_rms_px[0], r->residual_rms_px[1], (unsigned long)r->stars_used,
                 (unsigned long)r->iterations, r->rotation_extent_rad[0] * 57.29577951308232,
                 r->rotation_extent_rad[1] * 57.29577951308232,
                 r->rotation_extent_rad[2] * 57.29577951308232);
    (void)printf("  flags 0x%lx, accepted %u\n", (unsigned long)r->flags, (unsigned)r->accepted);
}

static void print_ram(void)
{
    (void)printf("ram sizeof(starcal_sensor_t) %lu bytes\n", (unsigned long)sizeof(starcal_sensor_t));
    (void)printf("ram   window (starcal_window_t) %lu\n", (unsigned long)sizeof(starcal_window_t));
    (void)printf("ram   calibration (starcal_calib_t) %lu\n", (unsigned long)sizeof(starcal_calib_t));
    (void)printf("ram   calibration frames (starcal_calib_frame_t x %u) %lu\n",
                 (unsigned)STARCAL_MAX_CALIB_FRAMES,
                 (unsigned long)(sizeof(starcal_calib_frame_t) * STARCAL_MAX_CALIB_FRAMES));
    (void)printf("ram   identification (starcal_identify_t) %lu\n",
                 (unsigned long)sizeof(starcal_identify_t));
    (void)printf("ram   identification sky (starcal_identify_sky_t) %lu\n",
                 (unsigned long)sizeof(starcal_identify_sky_t));
    (void)printf("ram   identification result (starcal_identify_result_t) %lu\n",
                 (unsigned long)sizeof(starcal_identify_result_t));
    (void)printf("ram   centroiding (starcal_centroid_ctx_t) %lu\n",
                 (unsigned long)sizeof(starcal_centroid_ctx_t));
    (void)printf("ram   gyro (starcal_gyro_t) %lu\n", (unsigned long)sizeof(starcal_gyro_t));
    (void)printf("ram   spots (starcal_spot_t x %u) %lu\n", (unsigned)STARCAL_MAX_SPOTS,
                 (unsigned long)(sizeof(starcal_spot_t) * STARCAL_MAX_SPOTS));
    (void)printf("ram   pending frames' stars %lu\n",
                 (unsigned long)(sizeof(starcal_window_star_t) * STARCAL_SENSOR_MAX_PENDING *
                                 STARCAL_MAX_IDENTIFY_SPOTS));
    (void)printf("ram sizeof(starcal_catalog_t) %lu bytes\n", (unsigned long)sizeof(starcal_catalog_t));
    (void)printf("ram sizeof(starcal_calib_result_t) %lu bytes\n",
                 (unsigned long)sizeof(starcal_calib_result_t));
}

static void print_icount(void)
{
#ifdef SC_FW_E2E_FIRMWARE
    if (!g_icount) {
        (void)printf("icount: not under -icount shift=7, no instruction counts\n");
        return;
    }
    // newlib-nano's printf has no %llu and unsigned long is 32 bits here: counts go
    // through double, exact below 2^53.
    for (int k = 0; k < ST_N; ++k) {
        const stage_t *s = &g_stage[k];
        if (s->n == 0u) {
            continue;
        }
        (void)printf("icount %s: calls %lu mean %.0f min %.0f max %.0f total %.0f instructions\n",
                     s->name, (unsigned long)s->n, (double)(s->sum / s->n), (double)s->min,
                     (double)s->max, (double)s->sum);
    }
    const uint64_t solve = g_stage[ST_CLOSE].sum + g_stage[ST_STEP].sum;
    (void)printf("icount calibration solve (close + all steps): %.0f instructions = %.3f s at "
                 "400 MHz and 1 instruction/cycle\n",
                 (double)solve, (double)solve / 4e8);
#else
    (void)g_stage;  // host: no instruction counts
#endif
}

int main(void)
{
#ifdef SC_FW_E2E_FIRMWARE
    g_icount = sc_icount_init() == 0;
    if (g_icount) {
        const uint64_t a = sc_icount_ticks();
        const uint64_t b = sc_icount_ticks();
        g_tick_bias = b - a;
    }
#endif
    uint32_t sb = stack_begin();
    starcal_status_t st = starcal_catalog_init(&g_cat, starcal_default_catalog_blob,
                                               starcal_default_catalog_blob_len);
    if (st != STARCAL_OK) {
        return fail("catalogue", st);
    }
    starcal_camera_params_t p = {fw_e2e_camera[0], fw_e2e_camera[1], fw_e2e_camera[2],
                                 fw_e2e_camera[3], fw_e2e_camera[4], fw_e2e_camera[5],
                                 fw_e2e_camera[6]};
    starcal_camera_t cam;
    st = starcal_camera_init(&cam, fw_e2e_width_px, fw_e2e_height_px, fw_e2e_pitch_mm[0],
                             fw_e2e_pitch_mm[1], &p);
    if (st != STARCAL_OK) {
        return fail("camera", st);
    }
    // Configuration as `starcal calibrate --method acfcm --mounting estimate` sets it.
    starcal_sensor_config_t cfg;
    st = starcal_sensor_config_default(&cfg, &cam, fw_e2e_q_sg);
    if (st != STARCAL_OK) {
        return fail("config", st);
    }
    const double deg = STARCAL_PI / 180.0;
    const double arw_rad_rts = fw_e2e_arw_deg_rth * deg / 60.0;
    const double bias_rad_s = fw_e2e_bias_deg_h * deg / 3600.0;
    cfg.has_gyro = 1u;
    cfg.identify.centroid_sigma_px = fmin(fmax(fw_e2e_centroid_sigma_px, 0.05), 5.0);
    cfg.gyro.input = STARCAL_GYRO_RATE;
    cfg.gyro.time_offset_s = fw_e2e_time_offset_s;
    cfg.gyro.arw_rad_rt_s = fmin(arw_rad_rts, 0.99);
    cfg.gyro.bias_sigma_rad_s = fmin(bias_rad_s, 0.99);
    cfg.gyro.max_gap_s = fmin(fmax(5.0 / fmax(fw_e2e_gyro_rate_hz, 1e-3), 0.05), 100.0);
    cfg.window.row_time_s = fw_e2e_row_time_s;
    cfg.window.height_px = fw_e2e_height_px;
    st = starcal_sensor_init(&g_sensor, &cfg, &g_cat);
    if (st != STARCAL_OK) {
        return fail("sensor init", st);
    }
    starcal_calib_config_t cc;
    starcal_calib_config_default(&cc);
    cc.method = STARCAL_CALIB_ACFCM;
    cc.mounting_mode = STARCAL_CALIB_MOUNT_ESTIMATE;
    cc.centroid_sigma_px = fmin(fmax(fw_e2e_centroid_sigma_px, 1e-3), 10.0);
    cc.gyro_arw_rad_rts = arw_rad_rts;
    cc.gyro_bias_sigma_rad_s = bias_rad_s;
    st = starcal_sensor_start(&g_sensor, &cc);
    if (st != STARCAL_OK) {
        return fail("start", st);
    }
    stack_end("init (catalogue, camera, sensor init, start)", sb);

    // Frames with their gyro samples, in time order.
    const int64_t toff_us = (int64_t)llround(fw_e2e_time_offset_s * 1e6);
    uint32_t gi = 0;
    uint32_t n_lis = 0, n_track = 0;
    double q_lis[4] = {0, 0, 0, 0};
    uint32_t win_frames = 0;
    starcal_sensor_summary_t sum;
    uint32_t sf = 0;
    for (uint32_t k = 0; k < fw_e2e_n_frames; ++k) {
        const int64_t t_us = fw_e2e_frame_t_us[k];
        for (; gi < fw_e2e_n_gyro && fw_e2e_gyro_t_us[gi] + toff_us <= t_us + FW_E2E_GYRO_LEAD_US;
             ++gi) {
            const uint64_t t0 = now_ticks();
            const starcal_status_t gst = starcal_sensor_feed_gyro(&g_sensor, fw_e2e_gyro_t_us[gi],
                                                                  fw_e2e_gyro_w[gi]);
            const uint64_t t1 = now_ticks();
            if (gst != STARCAL_OK) {
                (void)printf("fw_e2e: gyro sample %lu: status %d\n", (unsigned long)gi, (int)gst);
            }
            if (starcal_sensor_summary(&g_sensor, &sum) != STARCAL_OK) {
                return fail("summary", STARCAL_ERR_STATE);
            }
            stage_add(sum.frames_in_window > win_frames ? ST_GYRO_WIN : ST_GYRO, t0, t1);
            win_frames = sum.frames_in_window;
        }
        const uint32_t a = fw_e2e_frame_first_spot[k];
        const size_t n = fw_e2e_frame_first_spot[k + 1u] - a;
        starcal_sensor_frame_info_t info;
        if (k == 0u) {
            sf = stack_begin();
        }
        const uint64_t t0 = now_ticks();
        st = starcal_sensor_feed_spots(&g_sensor, t_us, &fw_e2e_spots[a], n, &info);
        const uint64_t t1 = now_ticks();
        if (k == 0u) {
            stack_end("first frame (feed_spots, lost-in-space)", sf);
            sf = stack_begin();
        }
        if (st != STARCAL_OK) {
            (void)printf("fw_e2e: frame %lu: status %d\n", (unsigned long)fw_e2e_frame_id[k], (int)st);
            continue;
        }
        if (info.solved && info.mode == STARCAL_IDENTIFY_MODE_LIS) {
            if (n_lis == 0u) {
                memcpy(q_lis, info.q_si, sizeof q_lis);
            }
            ++n_lis;
            stage_add(ST_LIS, t0, t1);
        } else if (info.solved && info.mode == STARCAL_IDENTIFY_MODE_TRACKING) {
            ++n_track;
            stage_add(ST_TRACK, t0, t1);
        }
        if (starcal_sensor_summary(&g_sensor, &sum) != STARCAL_OK) {
            return fail("summary", STARCAL_ERR_STATE);
        }
        win_frames = sum.frames_in_window;
    }
    for (; gi < fw_e2e_n_gyro; ++gi) {
        const uint64_t t0 = now_ticks();
        const starcal_status_t gst =
            starcal_sensor_feed_gyro(&g_sensor, fw_e2e_gyro_t_us[gi], fw_e2e_gyro_w[gi]);
        const uint64_t t1 = now_ticks();
        if (gst != STARCAL_OK) {
            (void)printf("fw_e2e: gyro sample %lu: status %d\n", (unsigned long)gi, (int)gst);
        }
        if (starcal_sensor_summary(&g_sensor, &sum) != STARCAL_OK) {
            return fail("summary", STARCAL_ERR_STATE);
        }
        stage_add(sum.frames_in_window > win_frames ? ST_GYRO_WIN : ST_GYRO, t0, t1);
        win_frames = sum.frames_in_window;
    }
    stack_end("frames (feed_gyro, feed_spots tracking)", sf);

    // Close the window and solve in bounded steps.
    const uint32_t ss = stack_begin();
    uint64_t t0 = now_ticks();
    st = starcal_sensor_close(&g_sensor);
    stage_add(ST_CLOSE, t0, now_ticks());
    if (st != STARCAL_OK && st != STARCAL_ERR_STATE) {
        return fail("close", st);
    }
    uint32_t steps = 0;
    do {
        t0 = now_ticks();
        st = starcal_sensor_step(&g_sensor, FW_E2E_STEP_OBS);
        stage_add(ST_STEP, t0, now_ticks());
        ++steps;
    } while (st == STARCAL_IN_PROGRESS && steps < FW_E2E_MAX_STEPS);
    stack_end("solve (close, step)", ss);
    if (st != STARCAL_OK) {
        return fail("solver", st);
    }

#ifdef SC_FW_E2E_FIRMWARE
    measure_window_add(&cfg.window);
#endif
    const uint32_t sa = stack_begin();
    t0 = now_ticks();
    const starcal_status_t rst = starcal_sensor_result(&g_sensor, &g_res);
    const starcal_status_t sst = starcal_sensor_summary(&g_sensor, &sum);
    const starcal_status_t accept_st = starcal_sensor_accept(&g_sensor);
    starcal_calib_model_t inst;
    const starcal_status_t ist = starcal_sensor_installed(&g_sensor, &inst);
    size_t saved_len = 0;
    const starcal_status_t vst = starcal_sensor_save(&g_sensor, g_saved, sizeof g_saved, &saved_len);
    stage_add(ST_ACCEPT, t0, now_ticks());
    stack_end("result, accept, save", sa);
    if (rst != STARCAL_OK || sst != STARCAL_OK || ist != STARCAL_OK || vst != STARCAL_OK) {
        return fail("result/summary/installed/save", rst != STARCAL_OK ? rst : sst);
    }

    print_result(&g_res, &sum, n_lis, n_track, q_lis, accept_st, &inst, saved_len);
    (void)printf("solver steps: %lu\n", (unsigned long)steps);
    print_icount();
    print_ram();
    print_summary(&g_res, &sum);
    if (g_res.accepted && accept_st == STARCAL_OK) {
        (void)printf("PASS fw_e2e\n");
        return 0;
    }
    (void)printf("fw_e2e: calibration not accepted (flags 0x%lx, accept status %d)\n",
                 (unsigned long)g_res.flags, (int)accept_st);
    return 1;
}
