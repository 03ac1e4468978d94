// The attitude-correlated frame window (paper §3.1, eq. 23). See starcal_window.h.
#include "starcal_window.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "starcal_math.h"
#include "starcal_port.h"

#define WINDOW_MAGIC 0x57494e44u // "WIND"
#define MAX_DURATION_LIMIT_S 4000.0 // uint32 microsecond offsets reach 4294.97 s
#define RATE_FULL_SCALE_LIMIT 100.0
#define ROW_TIME_LIMIT_S 1e-3
#define RATE_LSB_COUNT 32767.0

_Static_assert(sizeof(starcal_window_rec_t) == 48, "frame record must stay 48 bytes");
_Static_assert(sizeof(starcal_window_obs_t) == 12, "observation must stay 12 bytes");

static int is_init(const starcal_window_t *win)
{
    return win != NULL && win->magic == WINDOW_MAGIC;
}

starcal_status_t starcal_window_config_default(starcal_window_config_t *cfg)
{
    if (cfg == NULL) {
        return STARCAL_ERR_NULL;
    }
    cfg->max_duration_s = 500.0;
    cfg->rate_full_scale_rad_s = 1.0;
    cfg->row_time_s = 0.0;
    cfg->height_px = 1024u;
    return STARCAL_OK;
}

static starcal_status_t check_config(const starcal_window_config_t *cfg)
{
    if (!isfinite(cfg->max_duration_s) || !isfinite(cfg->rate_full_scale_rad_s) ||
        !isfinite(cfg->row_time_s)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (!(cfg->max_duration_s > 0.0) || cfg->max_duration_s > MAX_DURATION_LIMIT_S) {
        return STARCAL_ERR_CONFIG;
    }
    if (!(cfg->rate_full_scale_rad_s > 0.0) ||
        cfg->rate_full_scale_rad_s > RATE_FULL_SCALE_LIMIT) {
        return STARCAL_ERR_CONFIG;
    }
    if (cfg->row_time_s < 0.0 || cfg->row_time_s > ROW_TIME_LIMIT_S) {
        return STARCAL_ERR_CONFIG;
    }
    if (cfg->height_px < 1u || cfg->height_px > 65535u) {
        return STARCAL_ERR_CONFIG;
    }
    return STARCAL_OK;
}

static void make_empty(starcal_window_t *win)
{
    win->t0_us = 0;
    starcal_q_identity(win->q_g0_gref);
    win->n_frames = 0u;
    win->n_obs = 0u;
    win->reason = STARCAL_WINDOW_OPEN;
}

starcal_status_t starcal_window_init(starcal_window_t *win, const starcal_window_config_t *cfg)
{
    if (win == NULL || cfg == NULL) {
        return STARCAL_ERR_NULL;
    }
    const starcal_status_t st = check_config(cfg);
    if (st != STARCAL_OK) {
        return st;
    }
    win->cfg = *cfg;
    make_empty(win);
    win->magic = WINDOW_MAGIC;
    return STARCAL_OK;
}

starcal_status_t starcal_window_reset(starcal_window_t *win)
{
    if (win == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(win)) {
        return STARCAL_ERR_NOT_INIT;
    }
    make_empty(win);
    return STARCAL_OK;
}

starcal_status_t starcal_window_close(starcal_window_t *win, starcal_window_close_t reason)
{
    if (win == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(win)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (reason != STARCAL_WINDOW_CLOSED_GYRO_GAP && reason != STARCAL_WINDOW_CLOSED_CALLER) {
        return STARCAL_ERR_RANGE;
    }
    if (win->reason == STARCAL_WINDOW_OPEN) {
        win->reason = reason;
    }
    return STARCAL_OK;
}

// Quantise one rate component to int16 units of full_scale/32767 (round to nearest).
static int16_t quantise_rate(double w_rad_s, double full_scale)
{
    const double units = w_rad_s * (RATE_LSB_COUNT / full_scale);
    const double r = units >= 0.0 ? floor(units + 0.5) : -floor(-units + 0.5);
    return (int16_t)r;
}

// t_us - t0_us > max_dt_us for t_us > t0_us, without overflowing int64.
static int beyond(int64_t t_us, int64_t t0_us, int64_t max_dt_us)
{
    if (t0_us < 0 && t_us > INT64_MAX + t0_us) {
        return 1;
    }
    return t_us - t0_us > max_dt_us;
}

// Validates everything about an offered frame without touching the window.
static starcal_status_t check_frame(const starcal_window_t *win, int64_t t_us,
                                    const double q[4], const double w[3],
                                    const starcal_window_star_t *stars, uint32_t n_stars)
{
    if (win->n_frames > 0u) {
        const int64_t t_last = win->t0_us + (int64_t)win->frames[win->n_frames - 1u].dt_us;
        if (t_us <= t_last) {
            return STARCAL_ERR_WINDOW_TIME;
        }
    }
    for (int i = 0; i < 4; ++i) {
        if (!isfinite(q[i])) {
            return STARCAL_ERR_NONFINITE;
        }
    }
    const double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (fabs(qn - 1.0) > STARCAL_WINDOW_Q_NORM_TOL) {
        return STARCAL_ERR_RANGE;
    }
    if (w != NULL) {
        for (int i = 0; i < 3; ++i) {
            if (!isfinite(w[i])) {
                return STARCAL_ERR_NONFINITE;
            }
            if (fabs(w[i]) > win->cfg.rate_full_scale_rad_s) {
                return STARCAL_ERR_RANGE;
            }
        }
    }
    if (n_stars > 65535u) {
        return STARCAL_ERR_RANGE;
    }
    for (uint32_t j = 0; j < n_stars; ++j) {
        const double u = stars[j].u_px;
        const double v = stars[j].v_px;
        if (!isfinite(u) || !isfinite(v)) {
            return STARCAL_ERR_NONFINITE;
        }
        if (fabs(u) > STARCAL_WINDOW_MAX_ABS_PX || fabs(v) > STARCAL_WINDOW_MAX_ABS_PX) {
            return STARCAL_ERR_RANGE;
        }
    }
    return STARCAL_OK;
}

starcal_status_t starcal_window_add_frame(starcal_window_t *win, int64_t t_us,
                                          const double q_gk_gref[4], const double w_g_rad_s[3],
                                          const starcal_window_star_t *stars, uint32_t n_stars)
{
    if (win == NULL || q_gk_gref == NULL || (stars == NULL && n_stars > 0u)) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(win)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (win->reason != STARCAL_WINDOW_OPEN) {
        return STARCAL_ERR_WINDOW_CLOSED;
    }
    const starcal_status_t st = check_frame(win, t_us, q_gk_gref, w_g_rad_s, stars, n_stars);
    if (st != STARCAL_OK) {
        return st;
    }
    // Limits, checked before anything is written. A duration is compared in integer
    // microseconds so that "exactly at the limit" is exact.
    const int64_t max_dt_us = (int64_t)floor(win->cfg.max_duration_s * 1e6 + 0.5);
    if (win->n_frames > 0u && beyond(t_us, win->t0_us, max_dt_us)) {
        win->reason = STARCAL_WINDOW_CLOSED_DURATION;
        return STARCAL_ERR_WINDOW_FULL;
    }
    if (n_stars > (uint32_t)STARCAL_MAX_WINDOW_OBS - win->n_obs) {
        win->reason = STARCAL_WINDOW_CLOSED_OBS;
        return STARCAL_ERR_WINDOW_FULL;
    }
    STARCAL_ASSERT(win->n_frames < (uint32_t)STARCAL_MAX_WINDOW_FRAMES);
    if (win->n_frames >= (uint32_t)STARCAL_MAX_WINDOW_FRAMES) {
        return STARCAL_ERR_STATE;
    }

    double q_unit[4];
    if (starcal_q_normalize(q_gk_gref, q_unit) != STARCAL_OK) {
        return STARCAL_ERR_RANGE;
    }
    const uint32_t k = win->n_frames;
    starcal_window_rec_t *rec = &win->frames[k];
    if (k == 0u) {
        win->t0_us = t_us;
        for (int i = 0; i < 4; ++i) {
            win->q_g0_gref[i] = q_unit[i];
        }
        starcal_q_identity(rec->q_gk_g0);
    } else {
        // q_{G_k G_0} = q_{G_k G_ref} (x) q_{G_ref G_0} = q_{G_k G_ref} (x) q_{G_0 G_ref}*
        double q_gref_g0[4];
        double q_rel[4];
        starcal_q_conj(win->q_g0_gref, q_gref_g0);
        starcal_q_mul(q_unit, q_gref_g0, q_rel);
        if (starcal_q_normalize(q_rel, rec->q_gk_g0) != STARCAL_OK) {
            return STARCAL_ERR_RANGE;
        }
    }
    rec->dt_us = (uint32_t)(t_us - win->t0_us);
    rec->first_obs = win->n_obs;
    rec->n_obs = (uint16_t)n_stars;
    for (int i = 0; i < 3; ++i) {
        rec->w_q[i] = 0;
        if (w_g_rad_s != NULL) {
            rec->w_q[i] = quantise_rate(w_g_rad_s[i], win->cfg.rate_full_scale_rad_s);
        }
    }
    for (uint32_t j = 0; j < n_stars; ++j) {
        starcal_window_obs_t *o = &win->obs[win->n_obs + j];
        o->u_px = (float)stars[j].u_px;
        o->v_px = (float)stars[j].v_px;
        o->star = stars[j].star;
        o->frame = (uint16_t)k;
    }
    win->n_obs += n_stars;
    win->n_frames = k + 1u;
    if (win->n_frames == (uint32_t)STARCAL_MAX_WINDOW_FRAMES) {
        win->reason = STARCAL_WINDOW_CLOSED_FRAMES;
    } else if (win->n_obs == (uint32_t)STARCAL_MAX_WINDOW_OBS) {
        win->reason = STARCAL_WINDOW_CLOSED_OBS;
    }
    return STARCAL_OK;
}

uint32_t starcal_window_n_frames(const starcal_window_t *win)
{
    return is_init(win) ? win->n_frames : 0u;
}

uint32_t starcal_window_n_obs(const starcal_window_t *win)
{
    return is_init(win) ? win->n_obs : 0u;
}

int64_t starcal_window_duration_us(const starcal_window_t *win)
{
    if (!is_init(win) || win->n_frames < 2u) {
        return 0;
    }
    return (int64_t)win->frames[win->n_frames - 1u].dt_us;
}

starcal_window_close_t starcal_window_close_reason(const starcal_window_t *win)
{
    return is_init(win) ? win->reason : STARCAL_WINDOW_OPEN;
}

starcal_status_t starcal_window_frame(const starcal_window_t *win, uint32_t k,
                                      starcal_window_frame_t *out)
{
    if (win == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(win)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (k >= win->n_frames) {
        return STARCAL_ERR_RANGE;
    }
    const starcal_window_rec_t *rec = &win->frames[k];
    out->t_us = win->t0_us + (int64_t)rec->dt_us;
    for (int i = 0; i < 4; ++i) {
        out->q_gk_g0[i] = rec->q_gk_g0[i];
    }
    const double lsb = win->cfg.rate_full_scale_rad_s / RATE_LSB_COUNT;
    for (int i = 0; i < 3; ++i) {
        out->w_g_rad_s[i] = (double)rec->w_q[i] * lsb;
    }
    out->first_obs = rec->first_obs;
    out->n_obs = rec->n_obs;
    return STARCAL_OK;
}

starcal_status_t starcal_window_obs(const starcal_window_t *win, uint32_t i,
                                    starcal_window_obs_t *out)
{
    if (win == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(win)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (i >= win->n_obs) {
        return STARCAL_ERR_RANGE;
    }
    *out = win->obs[i];
    return STARCAL_OK;
}

const starcal_window_obs_t *starcal_window_obs_view(const starcal_window_t *win,
                                                    uint32_t *n_obs)
{
    if (n_obs != NULL) {
        *n_obs = 0u;
    }
    if (!is_init(win) || n_obs == NULL) {
        return NULL;
    }
    *n_obs = win->n_obs;
    return win->obs;
}

starcal_status_t starcal_window_row_attitude(const starcal_window_t *win, uint32_t k,
                                             double v_px, double q_out[4], double *dt_s)
{
    if (win == NULL || q_out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(win)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (k >= win->n_frames) {
        return STARCAL_ERR_RANGE;
    }
    if (!isfinite(v_px)) {
        return STARCAL_ERR_NONFINITE;
    }
    const starcal_window_rec_t *rec = &win->frames[k];
    const double dt = (v_px - 0.5 * ((double)win->cfg.height_px - 1.0)) * win->cfg.row_time_s;
    if (dt_s != NULL) {
        *dt_s = dt;
    }
    if (win->cfg.row_time_s == 0.0) {
        for (int i = 0; i < 4; ++i) {
            q_out[i] = rec->q_gk_g0[i];
        }
        return STARCAL_OK;
    }
    // dC_GI/dt = -[w x] C_GI (CONVENTIONS §2): over dt the gyro frame turns by -w dt,
    // q_{G(t+dt) G(t)} = exp(-w dt) to first order in dt.
    const double lsb = win->cfg.rate_full_scale_rad_s / RATE_LSB_COUNT;
    double theta[3];
    for (int i = 0; i < 3; ++i) {
        theta[i] = -(double)rec->w_q[i] * lsb * dt;
    }
    double dq[4];
    starcal_q_exp(theta, dq);
    starcal_q_mul(dq, rec->q_gk_g0, q_out);
    return STARCAL_OK;
}
