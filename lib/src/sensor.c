// On-board pipeline of one sensor head: gyro → identification → window → calibration.
#include "starcal_sensor.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "starcal_math.h"
#include "starcal_port.h"

#define SENSOR_MAGIC 0x53454E53u // "SENS"
#define DEG (STARCAL_PI / 180.0)

static int sensor_ok(const starcal_sensor_t *s)
{
    return s != NULL && s->magic == SENSOR_MAGIC;
}

starcal_status_t starcal_sensor_config_default(starcal_sensor_config_t *cfg,
                                               const starcal_camera_t *camera,
                                               const double q_sg[4])
{
    if (cfg == NULL || camera == NULL || q_sg == NULL) {
        return STARCAL_ERR_NULL;
    }
    memset(cfg, 0, sizeof *cfg);
    cfg->factory.camera = *camera;
    for (int i = 0; i < 4; ++i) {
        cfg->factory.q_sg[i] = q_sg[i];
    }
    cfg->has_gyro = 1u;
    starcal_status_t st = starcal_gyro_config_default(&cfg->gyro);
    if (st == STARCAL_OK) {
        st = starcal_window_config_default(&cfg->window);
    }
    if (st == STARCAL_OK) {
        cfg->window.height_px = camera->height_px;
        st = starcal_identify_config_default(&cfg->identify, camera);
    }
    starcal_centroid_config_default(&cfg->centroid);
    cfg->mounting_sigma_rad = 3.0 * DEG;
    return st;
}

// Observer velocity at t_us: the constant one, or the table interpolated linearly (held
// at its ends), CONVENTIONS §5 velocity.csv.
static void sensor_velocity_at(const starcal_sensor_config_t *cfg, int64_t t_us, double v[3])
{
    const uint32_t n = cfg->n_velocity_rows;
    if (n == 0u) {
        memcpy(v, cfg->observer_velocity_km_s, sizeof(double) * 3u);
        return;
    }
    const starcal_sensor_velocity_row_t *r = cfg->velocity_rows;
    if (t_us <= r[0].t_us) {
        memcpy(v, r[0].v_km_s, sizeof(double) * 3u);
        return;
    }
    for (uint32_t i = 1u; i < n; ++i) {
        if (t_us <= r[i].t_us) {
            const double w = (double)(t_us - r[i - 1u].t_us) / (double)(r[i].t_us - r[i - 1u].t_us);
            for (int a = 0; a < 3; ++a) {
                v[a] = r[i - 1u].v_km_s[a] + w * (r[i].v_km_s[a] - r[i - 1u].v_km_s[a]);
            }
            return;
        }
    }
    memcpy(v, r[n - 1u].v_km_s, sizeof(double) * 3u);
}

starcal_status_t starcal_sensor_apparent(const starcal_sensor_config_t *cfg, int64_t t_us,
                                         starcal_apparent_t *a)
{
    if (cfg == NULL || a == NULL) {
        return STARCAL_ERR_NULL;
    }
    memset(a, 0, sizeof *a);
    if (cfg->has_velocity) {
        a->flags |= STARCAL_APPARENT_ABERRATION;
        sensor_velocity_at(cfg, t_us, a->v_obs_km_s);
    }
    if (cfg->has_site) {
        a->flags |= STARCAL_APPARENT_REFRACTION;
        a->site = cfg->site;
        const double jd = cfg->jd_utc_t0 + (double)t_us / 86400e6;
        return starcal_catalog_zenith(&cfg->site, jd, a->zenith_i);
    }
    return STARCAL_OK;
}

// Star directions for the solver: the catalogue unit vector made apparent (aberration,
// refraction) at the mid-exposure time of calib frame `frame`; the corrections of the
// last frame asked for are cached (the solver walks the star images frame by frame).
static starcal_status_t sensor_star_fn(void *user, uint16_t star, uint32_t frame, double u_i[3])
{
    starcal_sensor_t *s = (starcal_sensor_t *)user;
    starcal_status_t st = starcal_catalog_unit(s->cat, star, u_i);
    if (st != STARCAL_OK || (!s->cfg.has_velocity && !s->cfg.has_site)) {
        return st;
    }
    if (frame >= STARCAL_MAX_CALIB_FRAMES) {
        return STARCAL_ERR_RANGE;
    }
    if (frame != s->app_frame) {
        s->app_frame = UINT32_MAX;
        st = starcal_sensor_apparent(&s->cfg, s->calib_frames[frame].t_us, &s->app);
        if (st != STARCAL_OK) {
            return st;
        }
        s->app_frame = frame;
    }
    return starcal_catalog_apparent(&s->app, u_i, u_i);
}

// The apparent-direction part of the configuration (checked once at init).
static int sensor_apparent_config_ok(const starcal_sensor_config_t *cfg)
{
    if (cfg->has_velocity > 1u || cfg->has_site > 1u ||
        cfg->n_velocity_rows > STARCAL_SENSOR_MAX_VELOCITY_ROWS) {
        return 0;
    }
    if (cfg->has_velocity) {
        for (int i = 0; i < 3; ++i) {
            if (!isfinite(cfg->observer_velocity_km_s[i]) ||
                fabs(cfg->observer_velocity_km_s[i]) > 1000.0) {
                return 0;
            }
        }
        for (uint32_t k = 0; k < cfg->n_velocity_rows; ++k) {
            const starcal_sensor_velocity_row_t *r = &cfg->velocity_rows[k];
            if (k > 0u && !(r->t_us > cfg->velocity_rows[k - 1u].t_us)) {
                return 0;
            }
            for (int i = 0; i < 3; ++i) {
                if (!isfinite(r->v_km_s[i]) || fabs(r->v_km_s[i]) > 1000.0) {
                    return 0;
                }
            }
        }
    }
    if (cfg->has_site) {
        // The site's ranges are those of starcal_catalog_zenith / _refract: probe both at
        // t = 0 with a star at the zenith.
        starcal_apparent_t a;
        if (!(cfg->jd_utc_t0 >= 2400000.5 && cfg->jd_utc_t0 <= 2500000.0) ||
            starcal_sensor_apparent(cfg, 0, &a) != STARCAL_OK) {
            return 0;
        }
        double u[3];
        memcpy(u, a.zenith_i, sizeof u);
        if (starcal_catalog_apparent(&a, u, u) != STARCAL_OK) {
            return 0;
        }
    }
    return 1;
}

// (Re)initialise identification with the installed camera; on failure the old context
// stays usable because a fresh init never half-succeeds.
static starcal_status_t sensor_init_identify(starcal_sensor_t *s,
                                             const starcal_camera_t *camera)
{
    starcal_identify_config_t icfg = s->cfg.identify;
    icfg.camera = *camera;
    return starcal_identify_init(&s->id, &icfg, &s->sky);
}

starcal_status_t starcal_sensor_init(starcal_sensor_t *s, const starcal_sensor_config_t *cfg,
                                     const starcal_catalog_t *cat)
{
    if (s == NULL || cfg == NULL || cat == NULL) {
        return STARCAL_ERR_NULL;
    }
    s->magic = 0u;
    if (!(cfg->mounting_sigma_rad >= 0.0 && cfg->mounting_sigma_rad <= 0.5) ||
        cfg->has_gyro > 1u || !sensor_apparent_config_ok(cfg)) {
        return STARCAL_ERR_CONFIG;
    }
    s->cfg = *cfg;
    s->cat = cat;
    s->app_frame = UINT32_MAX;
    starcal_status_t st = starcal_identify_sky_from_catalog(&s->sky, cat);
    if (st == STARCAL_OK) {
        st = starcal_calib_init(&s->calib, &cfg->factory);
    }
    if (st == STARCAL_OK) {
        st = sensor_init_identify(s, &cfg->factory.camera);
    }
    if (st == STARCAL_OK) {
        st = starcal_gyro_init(&s->gyro, &cfg->gyro);
    }
    if (st == STARCAL_OK) {
        st = starcal_window_init(&s->win, &cfg->window);
    }
    if (st == STARCAL_OK) {
        st = starcal_centroid_init(&s->centroid, &cfg->centroid);
    }
    if (st != STARCAL_OK) {
        return st;
    }
    s->state = STARCAL_SENSOR_IDLE;
    s->have_last = 0;
    s->n_pending = 0u;
    s->window_has_segment = 0;
    memset(&s->sum, 0, sizeof s->sum);
    s->sum.close_reason = STARCAL_WINDOW_OPEN;
    s->magic = SENSOR_MAGIC;
    return STARCAL_OK;
}

// Add the oldest pending frames whose gyro attitude is final (or all when `force`).
static void sensor_flush_pending(starcal_sensor_t *s, int force)
{
    while (s->n_pending > 0u) {
        if (s->state != STARCAL_SENSOR_COLLECTING ||
            starcal_window_close_reason(&s->win) != STARCAL_WINDOW_OPEN) {
            s->sum.frames_dropped += s->n_pending;
            s->n_pending = 0u;
            return;
        }
        const int64_t t_us = s->pending_t_us[0];
        int64_t t_first = 0;
        int64_t t_final = 0;
        if (starcal_gyro_span(&s->gyro, &t_first, &t_final, NULL) != STARCAL_OK) {
            if (!force) {
                return;
            }
        } else if (t_us > t_final && !force) {
            return;
        }
        double q[4];
        double w[3];
        starcal_status_t st = starcal_gyro_attitude_at(&s->gyro, t_us, 0.0, q, w);
        if (st == STARCAL_OK) {
            const uint32_t seg = starcal_gyro_segment(&s->gyro);
            if (s->window_has_segment && seg != s->window_segment) {
                // The gyro restarted since the window's first frame: attitudes of the
                // two segments cannot be related, so the window ends here.
                const starcal_status_t cst =
                    starcal_window_close(&s->win, STARCAL_WINDOW_CLOSED_GYRO_GAP);
                st = (cst == STARCAL_OK) ? STARCAL_ERR_WINDOW_CLOSED : cst;
            } else {
                st = starcal_window_add_frame(&s->win, t_us, q, w, s->pending_stars[0],
                                              s->pending_n[0]);
                if (st == STARCAL_OK && !s->window_has_segment) {
                    s->window_segment = seg;
                    s->window_has_segment = 1;
                }
            }
        }
        if (st != STARCAL_OK) {
            ++s->sum.frames_dropped;
        }
        // Pop the head (at most STARCAL_SENSOR_MAX_PENDING entries move).
        for (uint32_t k = 1u; k < s->n_pending; ++k) {
            s->pending_t_us[k - 1u] = s->pending_t_us[k];
            s->pending_n[k - 1u] = s->pending_n[k];
            memcpy(s->pending_stars[k - 1u], s->pending_stars[k],
                   sizeof s->pending_stars[0][0] * s->pending_n[k]);
        }
        --s->n_pending;
    }
}

starcal_status_t starcal_sensor_feed_gyro(starcal_sensor_t *s, int64_t t_us, const double v[3])
{
    if (s == NULL || v == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (!s->cfg.has_gyro) {
        return STARCAL_ERR_STATE;
    }
    const starcal_status_t st = starcal_gyro_add(&s->gyro, t_us, v);
    if (st == STARCAL_ERR_GYRO_GAP || st == STARCAL_ERR_GYRO_SATURATED) {
        ++s->sum.gyro_breaks;
        // The old segment stays readable until a sample starts the next one: frames
        // waiting for it get what it has, and tracking restarts (an attitude of another
        // segment cannot be propagated).
        sensor_flush_pending(s, 1);
        s->have_last = 0;
        if (st == STARCAL_ERR_GYRO_GAP) {
            // The sample after a gap is refused but valid: it starts the new segment.
            // Frames of that segment then close the window (sensor_flush_pending).
            const starcal_status_t st2 = starcal_gyro_add(&s->gyro, t_us, v);
            if (st2 != STARCAL_OK) {
                ++s->sum.gyro_refused;
            }
        } else {
            ++s->sum.gyro_refused;
        }
        return st;
    }
    if (st != STARCAL_OK) {
        ++s->sum.gyro_refused;
        return st;
    }
    sensor_flush_pending(s, 0);
    return st;
}

// Prediction of frame t_us's attitude from the last identified frame, through the gyro:
// C_{S_k I} = C_SG ΔC_G(j→k) C_SGᵀ C_{S_j I} (paper eq. 29), with the gyro's σ, the
// mounting error's σ_m·θ (starcal_gyro.h) and the last attitude's covariance.
static int sensor_predict(const starcal_sensor_t *s, int64_t t_us, double q_pred[4],
                          double cov[3][3])
{
    if (!s->cfg.has_gyro || !s->have_last || t_us <= s->last_t_us) {
        return 0;
    }
    starcal_gyro_prediction_t p;
    if (starcal_gyro_predict(&s->gyro, s->last_t_us, t_us, &p) != STARCAL_OK) {
        return 0;
    }
    starcal_calib_model_t m;
    if (starcal_calib_installed(&s->calib, &m) != STARCAL_OK) {
        return 0;
    }
    double q_gs[4];
    double t1[4];
    double t2[4];
    double q_sk_sj[4];
    starcal_q_conj(m.q_sg, q_gs);
    starcal_q_mul(m.q_sg, p.q_to_from, t1);
    starcal_q_mul(t1, q_gs, q_sk_sj);
    starcal_q_mul(q_sk_sj, s->last_q_si, t2);
    if (starcal_q_normalize(t2, q_pred) != STARCAL_OK) {
        return 0;
    }
    double th[3];
    starcal_q_log(p.q_to_from, th);
    const double sm = s->cfg.mounting_sigma_rad * starcal_v3_norm(th);
    const double var = p.sigma_rad * p.sigma_rad + sm * sm;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            cov[i][j] = s->last_cov[i][j] + ((i == j) ? var : 0.0);
        }
    }
    return 1;
}

starcal_status_t starcal_sensor_feed_spots(starcal_sensor_t *s, int64_t t_us,
                                           const starcal_spot_t *spots, size_t n,
                                           starcal_sensor_frame_info_t *info)
{
    if (s == NULL || (spots == NULL && n > 0u)) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    for (size_t i = 0; i < n; ++i) {
        if (!isfinite(spots[i].u_px) || !isfinite(spots[i].v_px) || !isfinite(spots[i].flux)) {
            return STARCAL_ERR_NONFINITE;
        }
    }
    // Identification takes at most its capacity; the caller's list is brightest first
    // (centroiding's order), so the brightest are the ones kept.
    const size_t n_id = (n > STARCAL_MAX_IDENTIFY_SPOTS) ? STARCAL_MAX_IDENTIFY_SPOTS : n;
    double q_pred[4];
    double cov[3][3];
    starcal_status_t st;
    if (sensor_predict(s, t_us, q_pred, cov)) {
        st = starcal_identify_track(&s->id, spots, n_id, q_pred, (const double(*)[3])cov,
                                    &s->id_res);
    } else {
        st = starcal_identify_lost_in_space(&s->id, spots, n_id, &s->id_res);
    }
    if (st != STARCAL_OK) {
        return st;
    }
    const starcal_identify_result_t *r = &s->id_res;
    if (s->state == STARCAL_SENSOR_COLLECTING) {
        ++s->sum.frames_fed;
    }
    int32_t queued = 0;
    starcal_status_t out_st = STARCAL_OK;
    if (r->solved) {
        s->have_last = 1;
        s->last_t_us = t_us;
        for (int i = 0; i < 4; ++i) {
            s->last_q_si[i] = r->q_si[i];
        }
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                s->last_cov[i][j] = r->cov_rad2[i][j];
            }
        }
        if (s->state == STARCAL_SENSOR_COLLECTING) {
            ++s->sum.frames_solved;
            if (starcal_window_close_reason(&s->win) != STARCAL_WINDOW_OPEN) {
                ++s->sum.frames_dropped;
            } else if (s->n_pending >= STARCAL_SENSOR_MAX_PENDING) {
                ++s->sum.frames_dropped;
                out_st = STARCAL_ERR_SENSOR_PENDING_FULL;
            } else {
                const uint32_t k = s->n_pending;
                uint32_t m = 0u;
                // cppcheck carries n == 0 from the entry check (spots == NULL && n > 0) into
                // this path, where n_id = min(n, capacity) can be > 0 (a false positive).
                // cppcheck-suppress knownConditionTrueFalse ; n == 0 only if spots == NULL
                for (size_t i = 0; i < n_id; ++i) {
                    if (r->star_of_spot[i] != STARCAL_IDENTIFY_NONE) {
                        s->pending_stars[k][m].u_px = spots[i].u_px;
                        s->pending_stars[k][m].v_px = spots[i].v_px;
                        s->pending_stars[k][m].star = r->star_of_spot[i];
                        ++m;
                    }
                }
                s->pending_t_us[k] = t_us;
                s->pending_n[k] = m;
                ++s->n_pending;
                queued = 1;
                if (!s->cfg.has_gyro) {
                    // No gyro: frames enter with the identity (BA / IAICM ignore it).
                    const double q_id[4] = {1.0, 0.0, 0.0, 0.0};
                    if (starcal_window_add_frame(&s->win, t_us, q_id, NULL,
                                                 s->pending_stars[k], m) != STARCAL_OK) {
                        ++s->sum.frames_dropped;
                        queued = 0;
                    }
                    s->n_pending = 0u;
                } else {
                    sensor_flush_pending(s, 0);
                }
            }
        }
    }
    if (info != NULL) {
        info->solved = r->solved;
        info->mode = r->mode;
        info->n_spots = (uint32_t)n_id;
        info->n_matched = r->n_matched;
        for (int i = 0; i < 4; ++i) {
            info->q_si[i] = r->q_si[i];
        }
        info->queued = queued;
        info->star_of_spot = r->star_of_spot;
    }
    return out_st;
}

starcal_status_t starcal_sensor_feed_image(starcal_sensor_t *s, int64_t t_us,
                                           const starcal_frame_view_t *frame,
                                           starcal_sensor_frame_info_t *info)
{
    if (s == NULL || frame == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    starcal_status_t st = starcal_centroid_run(&s->centroid, frame, NULL);
    uint32_t n = 0u;
    if (st == STARCAL_OK) {
        st = starcal_centroid_get_spots(&s->centroid, s->spots, STARCAL_MAX_SPOTS, &n);
    }
    if (st != STARCAL_OK) {
        return st;
    }
    return starcal_sensor_feed_spots(s, t_us, s->spots, n, info);
}

starcal_status_t starcal_sensor_start(starcal_sensor_t *s, const starcal_calib_config_t *cfg)
{
    if (s == NULL || cfg == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (s->state == STARCAL_SENSOR_SOLVING) {
        return STARCAL_ERR_STATE;
    }
    if (cfg->method == STARCAL_CALIB_ACFCM && !s->cfg.has_gyro) {
        return STARCAL_ERR_CONFIG;
    }
    if (cfg->method == STARCAL_CALIB_LAB) {
        // The lab method takes rotation-table data, not sky frames.
        return STARCAL_ERR_CONFIG;
    }
    const starcal_status_t st = starcal_window_reset(&s->win);
    if (st != STARCAL_OK) {
        return st;
    }
    s->calib_cfg = *cfg;
    s->n_pending = 0u;
    s->window_has_segment = 0;
    memset(&s->sum, 0, sizeof s->sum);
    s->sum.close_reason = STARCAL_WINDOW_OPEN;
    s->state = STARCAL_SENSOR_COLLECTING;
    return STARCAL_OK;
}

// Window → solver input, and start the solver.
static starcal_status_t sensor_begin_solve(starcal_sensor_t *s)
{
    s->app_frame = UINT32_MAX; // calib_frames are rewritten below
    sensor_flush_pending(s, 1);
    if (starcal_window_close_reason(&s->win) == STARCAL_WINDOW_OPEN) {
        const starcal_status_t cst = starcal_window_close(&s->win, STARCAL_WINDOW_CLOSED_CALLER);
        if (cst != STARCAL_OK) {
            s->state = STARCAL_SENSOR_IDLE;
            return cst;
        }
    }
    s->sum.close_reason = starcal_window_close_reason(&s->win);
    uint32_t n_frames = starcal_window_n_frames(&s->win);
    s->sum.frames_in_window = n_frames;
    if (n_frames > STARCAL_MAX_CALIB_FRAMES) {
        s->sum.frames_truncated = n_frames - STARCAL_MAX_CALIB_FRAMES;
        n_frames = STARCAL_MAX_CALIB_FRAMES;
    }
    if (n_frames < 2u) {
        s->state = STARCAL_SENSOR_IDLE;
        return STARCAL_ERR_SENSOR_TOO_FEW_FRAMES;
    }
    uint32_t n_obs_all = 0u;
    const starcal_obs_t *obs = starcal_window_obs_view(&s->win, &n_obs_all);
    uint32_t n_obs = 0u;
    for (uint32_t k = 0u; k < n_frames; ++k) {
        starcal_window_frame_t f;
        const starcal_status_t st = starcal_window_frame(&s->win, k, &f);
        if (st != STARCAL_OK) {
            s->state = STARCAL_SENSOR_IDLE;
            return st;
        }
        starcal_calib_frame_t *c = &s->calib_frames[k];
        c->t_us = f.t_us;
        for (int i = 0; i < 4; ++i) {
            c->q_gk_g0[i] = f.q_gk_g0[i];
        }
        c->first_obs = f.first_obs;
        c->n_obs = (uint16_t)f.n_obs;
        c->segment = 0u;
        c->reserved = 0u;
        n_obs = f.first_obs + f.n_obs;
    }
    s->sum.frames_used = n_frames;
    s->sum.obs_in_window = n_obs_all;
    starcal_calib_data_t data;
    memset(&data, 0, sizeof data);
    data.frames = s->calib_frames;
    data.n_frames = n_frames;
    data.obs = obs;
    data.n_obs = n_obs;
    data.u_i = NULL;
    data.n_stars = 0u;
    data.star_fn = sensor_star_fn;
    data.star_user = s;
    data.table_rad = NULL;
    data.n_segments = 1u;
    starcal_calib_config_t cc = s->calib_cfg;
    cc.row_time_s = s->cfg.window.row_time_s;
    cc.time_offset_s = s->cfg.gyro.time_offset_s;
    const starcal_status_t st = starcal_calib_start(&s->calib, &cc, &data);
    if (st != STARCAL_OK) {
        s->state = STARCAL_SENSOR_IDLE;
        return st;
    }
    s->state = STARCAL_SENSOR_SOLVING;
    return STARCAL_OK;
}

starcal_status_t starcal_sensor_close(starcal_sensor_t *s)
{
    if (s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (s->state != STARCAL_SENSOR_COLLECTING) {
        return STARCAL_ERR_STATE;
    }
    return sensor_begin_solve(s);
}

starcal_status_t starcal_sensor_step(starcal_sensor_t *s, uint32_t max_obs)
{
    if (s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (max_obs == 0u) {
        return STARCAL_ERR_RANGE;
    }
    if (s->state == STARCAL_SENSOR_COLLECTING) {
        if (starcal_window_close_reason(&s->win) == STARCAL_WINDOW_OPEN) {
            return STARCAL_ERR_STATE;
        }
        const starcal_status_t st = sensor_begin_solve(s);
        if (st != STARCAL_OK) {
            return st;
        }
        return STARCAL_IN_PROGRESS;
    }
    if (s->state != STARCAL_SENSOR_SOLVING) {
        return STARCAL_ERR_STATE;
    }
    const starcal_status_t st = starcal_calib_step(&s->calib, max_obs);
    if (st == STARCAL_IN_PROGRESS) {
        return st;
    }
    // Finished (the result's own status says how) or failed for good.
    s->state = STARCAL_SENSOR_DONE;
    return st;
}

starcal_status_t starcal_sensor_result(const starcal_sensor_t *s, starcal_calib_result_t *out)
{
    if (s == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    return starcal_calib_result(&s->calib, out);
}

starcal_status_t starcal_sensor_summary(const starcal_sensor_t *s, starcal_sensor_summary_t *out)
{
    if (s == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    *out = s->sum;
    out->state = s->state;
    if (s->state == STARCAL_SENSOR_COLLECTING) {
        out->frames_in_window = starcal_window_n_frames(&s->win);
        out->obs_in_window = starcal_window_n_obs(&s->win);
        out->close_reason = starcal_window_close_reason(&s->win);
    }
    return STARCAL_OK;
}

// After the installed model changed: identification uses the new camera.
static starcal_status_t sensor_model_changed(starcal_sensor_t *s)
{
    starcal_calib_model_t m;
    starcal_status_t st = starcal_calib_installed(&s->calib, &m);
    if (st == STARCAL_OK) {
        st = sensor_init_identify(s, &m.camera);
    }
    s->have_last = 0;
    return st;
}

starcal_status_t starcal_sensor_accept(starcal_sensor_t *s)
{
    if (s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    const starcal_status_t st = starcal_calib_accept(&s->calib);
    if (st != STARCAL_OK) {
        return st;
    }
    return sensor_model_changed(s);
}

starcal_status_t starcal_sensor_restore(starcal_sensor_t *s, starcal_calib_restore_which_t which)
{
    if (s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    const starcal_status_t st = starcal_calib_restore(&s->calib, which);
    if (st != STARCAL_OK) {
        return st;
    }
    return sensor_model_changed(s);
}

starcal_status_t starcal_sensor_installed(const starcal_sensor_t *s, starcal_calib_model_t *out)
{
    if (s == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    return starcal_calib_installed(&s->calib, out);
}

starcal_status_t starcal_sensor_save(const starcal_sensor_t *s, uint8_t *buf, size_t cap,
                                     size_t *len)
{
    if (s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    return starcal_calib_save(&s->calib, buf, cap, len);
}

starcal_status_t starcal_sensor_load(starcal_sensor_t *s, const uint8_t *buf, size_t len)
{
    if (s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!sensor_ok(s)) {
        return STARCAL_ERR_NOT_INIT;
    }
    const starcal_status_t st = starcal_calib_load(&s->calib, buf, len);
    if (st != STARCAL_OK) {
        return st;
    }
    return sensor_model_changed(s);
}

const starcal_window_t *starcal_sensor_window(const starcal_sensor_t *s)
{
    return sensor_ok(s) ? &s->win : NULL;
}
