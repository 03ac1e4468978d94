/**
 * @file starcal_window.h
 * @brief The attitude-correlated frame window (paper §3.1, eq. 23): a bounded buffer of
 * frames, each with the gyro relative attitude to the window's first frame, and of the
 * identified star images (observations) of those frames.
 *
 * Frames (k = 0 .. n_frames-1, in time order) carry
 * - `t_us`: camera-clock mid-exposure time of the centre row [us] (CONVENTIONS §1);
 * - `q_gk_g0`: q_{G_k G_0} = ΔC_G(0→k), Hamilton scalar first (CONVENTIONS §2), mapping
 *   coordinates in the gyro frame at frame 0 to the gyro frame at frame k. Frame 0 holds
 *   the identity exactly. The sensor's relative attitude is then
 *   `C_{S_k I} = C_SG R(q_gk_g0) C_SGᵀ C_{S_0 I}` (paper eq. 29);
 * - `w_g_rad_s`: the angular rate of G in G at `t_us` (used only for a rolling shutter);
 * - `first_obs`, `n_obs`: its observations are obs[first_obs .. first_obs+n_obs-1].
 *
 * Observations (i = 0 .. n_obs-1, grouped by frame in frame order) carry the measured
 * spot `(u_px, v_px)` (CONVENTIONS §3, float: 6.1e-5 px resolution below 1024 px), the
 * catalogue index of the identified star and the frame index.
 *
 * Per-row attitude (rolling shutter, CONVENTIONS §5 `row_time_s`): row v of frame k is
 * exposed at `t_k + δ`, `δ = (v - (H-1)/2)·row_time_s`, and over that short time the gyro
 * turns by `-w_g δ` (dC_GI/dt = -[w_G×] C_GI), so
 * `q_{G(t_k+δ) G_0} = exp(-w_g δ) ⊗ q_gk_g0` (starcal_q_exp convention).
 * starcal_window_row_attitude() evaluates exactly this; with row_time_s = 0 it returns
 * q_gk_g0. The error of this first-order step is |ẇ| δ²/2 (1e-8 rad for 1°/s² over 15 ms).
 *
 * Memory (STARCAL_MAX_WINDOW_FRAMES, STARCAL_MAX_WINDOW_OBS in starcal_config.h):
 * 48 bytes per frame, 12 bytes per observation; 2500 frames + 37500 observations
 * = 570,000 bytes (557 KiB) plus a small header. A frame is stored as: time offset from
 * the window's first frame (uint32 us, hence max_duration_s <= 4000 s), the quaternion
 * (4 doubles), first observation (uint32), observation count (uint16) and the rate as
 * three int16 in units of `rate_full_scale_rad_s / 32767` (quantisation <= half a unit:
 * with the default 1 rad/s full scale and a 15 ms row offset, <= 2.3e-7 rad per row).
 *
 * Limits. The window closes, and then takes no more frames, when (reason in
 * starcal_window_close_reason()):
 * - it holds STARCAL_MAX_WINDOW_FRAMES frames (the frame that fills it is accepted);
 * - it holds STARCAL_MAX_WINDOW_OBS observations, or a new frame's observations do not
 *   fit (that frame is refused with STARCAL_ERR_WINDOW_FULL);
 * - a new frame is later than first frame + max_duration_s (refused with
 *   STARCAL_ERR_WINDOW_FULL; a frame exactly at the limit is accepted);
 * - the caller closes it (starcal_window_close()), e.g. for a gyro gap reported by
 *   starcal_gyro (STARCAL_WINDOW_CLOSED_GYRO_GAP: the window is broken, not bridged).
 * Irregular frame spacing alone never closes it. A refused frame can start the next
 * window after starcal_window_reset().
 *
 * Atomicity: starcal_window_add_frame() validates the whole frame (time, attitude, rate,
 * every observation) before writing anything; a refused frame leaves the window exactly
 * as it was (frames already in the window are never modified).
 *
 * Contexts are caller-owned (put them in static storage: ~557 KiB at default capacity),
 * no globals, no allocation; functions are re-entrant for distinct contexts.
 */
#ifndef STARCAL_WINDOW_H
#define STARCAL_WINDOW_H

#include <stdint.h>

#include "starcal_config.h"
#include "starcal_status.h"
#include "starcal_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Why the window is closed (STARCAL_WINDOW_OPEN while it still takes frames). */
typedef enum starcal_window_close {
    STARCAL_WINDOW_OPEN = 0,            /**< still accepting frames */
    STARCAL_WINDOW_CLOSED_FRAMES = 1,   /**< STARCAL_MAX_WINDOW_FRAMES frames held */
    STARCAL_WINDOW_CLOSED_OBS = 2,      /**< observation capacity reached */
    STARCAL_WINDOW_CLOSED_DURATION = 3, /**< a frame beyond max_duration_s was offered */
    STARCAL_WINDOW_CLOSED_GYRO_GAP = 4, /**< gyro gap: the window is broken, not bridged */
    STARCAL_WINDOW_CLOSED_CALLER = 5    /**< closed by the caller */
} starcal_window_close_t;

/** Window configuration (validated once by starcal_window_init). */
typedef struct starcal_window_config {
    /** Longest window: last frame time - first frame time [s]; (0, 4000]; default 500
     * (the paper's navigation-grade figure; a MEMS gyro needs much shorter). */
    double max_duration_s;
    /** Full scale of the stored per-frame rate, per axis [rad/s]; (0, 100]; default 1.
     * A frame whose |w_g| component exceeds it is refused (STARCAL_ERR_RANGE). */
    double rate_full_scale_rad_s;
    /** Rolling-shutter row time [s/row] (CONVENTIONS §5 row_time_s); [0, 1e-3]; default
     * 0 (global shutter). */
    double row_time_s;
    /** Detector rows H (row v's offset is v - (H-1)/2); 1..65535; default 1024. */
    uint32_t height_px;
} starcal_window_config_t;

/** One frame as read back (a decoded copy of the stored record). */
typedef struct starcal_window_frame {
    int64_t t_us;        /**< camera time, mid-exposure of the centre row [us] */
    double q_gk_g0[4];   /**< q_{G_k G_0} = ΔC_G(0→k), unit, w >= 0 not guaranteed */
    double w_g_rad_s[3]; /**< rate of G in G at t_us [rad/s] (quantised, see file doc) */
    uint32_t first_obs;  /**< index of its first observation */
    uint32_t n_obs;      /**< number of its observations */
} starcal_window_frame_t;

/** One star image as stored (12 bytes): the shared starcal_obs_t. */
typedef starcal_obs_t starcal_window_obs_t;

/** One star image offered with a new frame. */
typedef struct starcal_window_star {
    double u_px;   /**< column [px]; finite, |u| <= STARCAL_WINDOW_MAX_ABS_PX */
    double v_px;   /**< row [px]; finite, |v| <= STARCAL_WINDOW_MAX_ABS_PX */
    uint16_t star; /**< catalogue index of the identified star */
} starcal_window_star_t;

/** Largest |u|, |v| accepted [px] (float resolution there: 2e-3 px). */
#define STARCAL_WINDOW_MAX_ABS_PX 16384.0
/** Largest ||q| - 1| accepted for an offered attitude (it is renormalised on storing). */
#define STARCAL_WINDOW_Q_NORM_TOL 1e-6

/** Stored frame record (internal layout, 48 bytes; read through the accessors). */
typedef struct starcal_window_rec {
    double q_gk_g0[4];
    uint32_t dt_us;
    uint32_t first_obs;
    uint16_t n_obs;
    int16_t w_q[3];
} starcal_window_rec_t;

/** Window context: caller-owned, ~557 KiB at the default capacity. Fields are private. */
typedef struct starcal_window {
    uint32_t magic;
    starcal_window_config_t cfg;
    int64_t t0_us;           /* first frame time */
    double q_g0_gref[4];     /* reference the offered attitudes are relative to */
    uint32_t n_frames;
    uint32_t n_obs;
    starcal_window_close_t reason;
    starcal_window_rec_t frames[STARCAL_MAX_WINDOW_FRAMES];
    starcal_window_obs_t obs[STARCAL_MAX_WINDOW_OBS];
} starcal_window_t;

/**
 * @brief Fill a configuration with the documented defaults (500 s, 1 rad/s, global
 * shutter, 1024 rows).
 * @param cfg output, non-NULL.
 * @return STARCAL_OK, STARCAL_ERR_NULL.
 */
STARCAL_WUR starcal_status_t starcal_window_config_default(starcal_window_config_t *cfg);

/**
 * @brief Validate the configuration and make an empty, open window.
 * @param win context, non-NULL (unchanged on failure).
 * @param cfg configuration, non-NULL, every field in its documented range.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NONFINITE, STARCAL_ERR_CONFIG.
 */
STARCAL_WUR starcal_status_t starcal_window_init(starcal_window_t *win,
                                                 const starcal_window_config_t *cfg);

/**
 * @brief Empty the window and reopen it, keeping the configuration.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT.
 */
STARCAL_WUR starcal_status_t starcal_window_reset(starcal_window_t *win);

/**
 * @brief Add one frame with its gyro attitude and its identified star images, all or
 * nothing. O(n_stars).
 *
 * @param win initialised window.
 * @param t_us camera time of the frame (mid-exposure, centre row) [us]; strictly later
 *        than the previous frame's.
 * @param q_gk_gref q_{G_k G_ref}: the gyro attitude at t_us relative to any fixed gyro
 *        reference G_ref (e.g. starcal_gyro_attitude_at()), unit within
 *        STARCAL_WINDOW_Q_NORM_TOL, non-NULL. The first frame defines G_0; stored is
 *        q_{G_k G_0} = q_{G_k G_ref} ⊗ q_{G_0 G_ref}*.
 * @param w_g_rad_s rate of G in G at t_us [rad/s], each |component| <=
 *        rate_full_scale_rad_s; NULL stores zero (enough for a global shutter).
 * @param stars the frame's star images, n_stars of them (may be NULL if n_stars is 0).
 * @param n_stars 0..65535.
 * @return STARCAL_OK (frame stored; the window may now be closed by a capacity limit);
 *   STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_WINDOW_CLOSED (window already
 *   closed); STARCAL_ERR_NONFINITE (NaN/Inf in time-derived values, q, rate or a star);
 *   STARCAL_ERR_RANGE (|q| not unit, rate above full scale, |u| or |v| too large,
 *   n_stars too large); STARCAL_ERR_WINDOW_TIME (t_us not after the previous frame);
 *   STARCAL_ERR_WINDOW_FULL (t_us beyond max_duration_s or the stars do not fit: the
 *   frame is refused and the window closes with reason DURATION or OBS).
 *   On any error the window is unchanged except for that closing.
 */
STARCAL_WUR starcal_status_t starcal_window_add_frame(starcal_window_t *win, int64_t t_us,
                                                      const double q_gk_gref[4],
                                                      const double w_g_rad_s[3],
                                                      const starcal_window_star_t *stars,
                                                      uint32_t n_stars);

/**
 * @brief Close the window (no more frames); the first reason sticks.
 * @param reason STARCAL_WINDOW_CLOSED_GYRO_GAP or STARCAL_WINDOW_CLOSED_CALLER.
 * @return STARCAL_OK (also if already closed: the earlier reason is kept),
 *   STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_RANGE (other reason).
 */
STARCAL_WUR starcal_status_t starcal_window_close(starcal_window_t *win,
                                                  starcal_window_close_t reason);

/** @brief Number of frames (0 for NULL or uninitialised). */
uint32_t starcal_window_n_frames(const starcal_window_t *win);
/** @brief Number of observations (0 for NULL or uninitialised). */
uint32_t starcal_window_n_obs(const starcal_window_t *win);
/** @brief Last frame time - first frame time [us] (0 with fewer than 2 frames). */
int64_t starcal_window_duration_us(const starcal_window_t *win);
/** @brief Close reason, STARCAL_WINDOW_OPEN while open (and for NULL/uninitialised). */
starcal_window_close_t starcal_window_close_reason(const starcal_window_t *win);

/**
 * @brief Read frame k.
 * @param win initialised window; @param k 0..n_frames-1; @param out non-NULL.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_window_frame(const starcal_window_t *win, uint32_t k,
                                                  starcal_window_frame_t *out);

/**
 * @brief Read observation i.
 * @param win initialised window; @param i 0..n_obs-1; @param out non-NULL.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_window_obs(const starcal_window_t *win, uint32_t i,
                                                starcal_window_obs_t *out);

/**
 * @brief Read-only view of all observations (grouped by frame, frame order), for fast
 * iteration. Valid until the next add/reset/init on this window.
 * @param win initialised window; @param n_obs non-NULL, receives the count.
 * @return the array, or NULL (and *n_obs = 0) for a NULL/uninitialised window.
 */
const starcal_window_obs_t *starcal_window_obs_view(const starcal_window_t *win,
                                                    uint32_t *n_obs);

/**
 * @brief Gyro attitude at row v of frame k: q_{G(t_k+δ) G_0} = exp(-w_g δ) ⊗ q_gk_g0 with
 * δ = (v_px - (H-1)/2)·row_time_s (see the file doc); equals q_gk_g0 for a global
 * shutter.
 * @param win initialised window; @param k 0..n_frames-1; @param v_px row [px], finite.
 * @param q_out output q_{G(row) G_0}, non-NULL. @param dt_s NULL or output δ [s].
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_RANGE,
 *   STARCAL_ERR_NONFINITE.
 */
STARCAL_WUR starcal_status_t starcal_window_row_attitude(const starcal_window_t *win,
                                                         uint32_t k, double v_px,
                                                         double q_out[4], double *dt_s);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_WINDOW_H */
