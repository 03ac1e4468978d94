/**
 * @file starcal_identify.h
 * @brief Star identification: lost-in-space from spots alone, and tracking from a
 * predicted attitude, both ending in the same verification, robust to the uncalibrated
 * optics that a recalibration is about to correct. Design and false-match reasoning:
 * docs/identify.md.
 *
 * Frames (CONVENTIONS §2): spots are pixel positions (§3); catalogue directions are u_I
 * in ICRS; the result attitude is q_SI (R(q_SI) = C_SI) and its covariance is that of
 * the error rotation dtheta in S, C_SI,est = exp([dtheta x]) C_SI,true [rad^2].
 *
 * Outline (lost in space):
 *  1. Spots -> unit vectors in S through the nominal camera; all triangles of the
 *     brightest `max_lis_spots` are ranked by the expected number of random star
 *     triangles that would match them (most distinctive first).
 *  2. For a triangle with pivot P between its two shorter sides: the catalogue pairs
 *     whose separation matches each of those sides within eps(theta) (pair-range search;
 *     eps grows with the separation, docs/identify.md), joined on the shared star, and the
 *     third side and the handedness (sign of the triple product) checked: candidate star
 *     triangles.
 *  3. Each candidate is verified: attitude from the three pairs, catalogue stars of the
 *     field (cone search) projected through the nominal camera and matched within a
 *     loose gate derived from the optics tolerances, the attitude re-solved from those
 *     matches and the field matched again; then a MAP fit of the attitude and
 *     all seven camera intrinsics (Gaussian priors = the configured tolerances) shrinks
 *     the residuals to the centroid noise, and the stars are matched again within a tight
 *     chi-square gate, twice. Every match is then checked on its own (leave-one-out
 *     residual, no second spot or star within the ambiguity radius, flux consistent with
 *     the star's magnitude); a match that fails is removed, not kept.
 *  4. Accepted only if at least `min_matches` verified matches and at least
 *     `min_match_fraction` of the spots (or of the catalogue stars predicted on the detector,
 *     when fewer) are explained; else the next candidate. No
 *     acceptable candidate within the caps -> "no solution" (never a best guess).
 *  5. The reported attitude is the q-method solution of the verified pairs with the
 *     nominal (uncalibrated) camera, weighted by the centroid sigma.
 *
 * Tracking starts at step 3 from the predicted attitude, with the loose gate widened by
 * the prediction's uncertainty (3-sigma of its covariance) and an ambiguity check
 * (a star is matched only when exactly one spot lies within the gate and that spot is
 * not within the gate of another star). If it fails, lost-in-space runs.
 *
 * Bounds: every loop is bounded by compile-time capacities and the configured caps
 * (triangles, candidates per triangle, candidates in all); the worst case is their
 * product with the per-candidate verification cost, not a timer.
 *
 * Memory: a starcal_identify_t holds all scratch (see STARCAL_MAX_IDENTIFY_*); no heap,
 * no globals, re-entrant across contexts. sizeof(starcal_identify_t) with the defaults is
 * about 375 KiB (383632 bytes on Cortex-M7), dominated by the two pair buffers, their join
 * links and the per-star join heads (64 KiB at STARCAL_MAX_IDENTIFY_STARS 32768).
 */
#ifndef STARCAL_IDENTIFY_H
#define STARCAL_IDENTIFY_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_attitude.h"
#include "starcal_camera.h"
#include "starcal_catalog.h"
#include "starcal_config.h"
#include "starcal_status.h"
#include "starcal_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Number of triangles of STARCAL_MAX_IDENTIFY_LIS_SPOTS spots. */
#define STARCAL_IDENTIFY_MAX_TRIANGLES                                                      \
    (STARCAL_MAX_IDENTIFY_LIS_SPOTS * (STARCAL_MAX_IDENTIFY_LIS_SPOTS - 1) *                \
     (STARCAL_MAX_IDENTIFY_LIS_SPOTS - 2) / 6)

/** Column buckets of the spot and predicted star indexes in the context (internal). */
#define STARCAL_IDENTIFY_VIS_BUCKETS 64

/** Catalogue index meaning "this spot is not identified". */
#define STARCAL_IDENTIFY_NONE 0xFFFFu

/** A catalogue star pair (indexes), as written by a pair-range search. */
typedef struct starcal_identify_pair {
    uint16_t a; /**< catalogue index of one star */
    uint16_t b; /**< catalogue index of the other */
} starcal_identify_pair_t;

/**
 * The catalogue as identification sees it: three read-only queries on an opaque object
 * (normally a starcal_catalog_t, through starcal_identify_sky_from_catalog when the
 * catalogue module is linked; tests may supply their own). Every function must be
 * re-entrant, must not allocate, and must return STARCAL_OK or a negative status.
 */
typedef struct starcal_identify_sky {
    const void *user;     /**< passed unchanged to each query */
    uint32_t n_stars;     /**< catalogue size, 3..STARCAL_MAX_IDENTIFY_STARS */
    double max_pair_rad;  /**< largest separation the pair query covers [rad], > 0 */
    /** Unit vector u_I of star idx (idx < n_stars). */
    starcal_status_t (*star)(const void *user, uint16_t idx, double u_i[3]);
    /** Magnitude of star idx (for the photometric check); NULL: no magnitudes, the
     * check is off. */
    starcal_status_t (*mag)(const void *user, uint16_t idx, float *mag);
    /** Every pair with separation in [lo_rad, hi_rad], written to out (at most cap);
     * *n = number written. STARCAL_ERR_CAPACITY if more exist (out then holds cap). */
    starcal_status_t (*pairs)(const void *user, double lo_rad, double hi_rad,
                              starcal_identify_pair_t *out, size_t cap, size_t *n);
    /** Every star within radius_rad of the unit vector dir_i, written to out (at most
     * cap); *n = number written. STARCAL_ERR_CAPACITY if more exist. */
    starcal_status_t (*cone)(const void *user, const double dir_i[3], double radius_rad,
                             uint16_t *out, size_t cap, size_t *n);
} starcal_identify_sky_t;

/**
 * Configuration. Every tolerance is a physical bound on what is uncertain about the
 * sensor; the angular and pixel gates are derived from these and the sensor geometry in
 * starcal_identify_init (formulas in docs/identify.md), never set directly.
 * starcal_identify_config_default() fills the defaults named below.
 */
typedef struct starcal_identify_config {
    starcal_camera_t camera;   /**< nominal (uncalibrated) camera, as in sensor.json */
    double centroid_sigma_px;  /**< 1-sigma centroid noise per axis [px], (0, 5];
                                    default 0.3 (sensor.json centroid_sigma_px when given) */
    double focal_tol_rel;      /**< bound on |f_true/f - 1|, [0, 0.05]; default 0.01 */
    double pp_tol_px;          /**< bound on the principal point error per axis [px],
                                    [0, 200]; default a 0.129 mm detector shift:
                                    20 px x 6.45 um / pitch (20 on the reference sensor) */
    double distortion_tol_px;  /**< bound on the distortion displacement at the detector
                                    corners [px], [0, 50]; default a third-order radial
                                    distortion k1 = 0.207 (Delta r / r = k1 tan^2 theta):
                                    5 r_max^3 / f_px^2 over the reference sensor's
                                    (5 px on it, 0.8 px at 6 deg, 15 px at 27 deg field) */
    double model_floor_px;     /**< residual left after the local camera fit that the model
                                    cannot absorb [px], [0, 5]; default 0.1 */
    double gate_sigma;         /**< tight gate radius in units of the per-axis residual
                                    sigma, [2, 10]; default 4 (a true star falls outside
                                    with probability exp(-8) = 3e-4) */
    double ambiguity_factor;   /**< a match is ambiguous when a second spot or star lies
                                    within this many tight gates, [1, 10]; default 2 */
    double photometric_tol_mag; /**< a match is dropped when its spot's flux is off the
                                    frame's flux-magnitude relation by more than this
                                    [mag], [0, 10]; 0 disables; default 1 */
    double photometric_floor_mag; /**< smallest 1-sigma magnitude scatter of true matches
                                    about that relation [mag], [0, 1]; default 0.01
                                    (1 % flux: the photon noise of a limiting-magnitude
                                    star of the reference sensor, Hp 6 in 0.15 s: 8000 e-).
                                    When the frame's other matches agree better than
                                    photometric_tol_mag allows, the tolerance tightens to
                                    what their scatter allows at gate_sigma, never below
                                    gate_sigma times this (docs/identify.md, "Photometric
                                    check"); a floor of photometric_tol_mag / gate_sigma
                                    or more turns the tightening off */
    uint32_t min_matches;      /**< verified matches needed to accept, [4, 64]; default 6 */
    double min_match_fraction; /**< fraction of the spots (or of the catalogue stars
                                    predicted on the detector, when fewer) that must be
                                    explained, [0, 1];
                                    default 0.3 */
    uint32_t max_lis_spots;    /**< brightest spots used to form triangles,
                                    [3, STARCAL_MAX_IDENTIFY_LIS_SPOTS]; default 12 */
    uint32_t max_triangles;    /**< spot triangles tried per lost-in-space call, >= 1;
                                    default 220 (every triangle of 12 spots) */
    uint32_t max_candidates_per_triangle; /**< star triangles verified per spot triangle
                                    (more: the triangle is skipped as too ambiguous),
                                    [1, STARCAL_MAX_IDENTIFY_CANDIDATES]; default 512 */
    uint32_t max_candidates;   /**< star triangles pre-checked (fourth-star test, then
                                    verified if they pass) per call in all, >= 1;
                                    default 20000 */
} starcal_identify_config_t;

/** How a result was obtained. */
typedef enum starcal_identify_mode {
    STARCAL_IDENTIFY_MODE_NONE = 0,     /**< no solution */
    STARCAL_IDENTIFY_MODE_LIS = 1,      /**< lost-in-space */
    STARCAL_IDENTIFY_MODE_TRACKING = 2  /**< tracking from the predicted attitude */
} starcal_identify_mode_t;

/** Result of one frame. */
typedef struct starcal_identify_result {
    uint16_t star_of_spot[STARCAL_MAX_IDENTIFY_SPOTS]; /**< catalogue index of each input
                                    spot (input order), STARCAL_IDENTIFY_NONE if not
                                    identified; entries beyond n_spots are NONE */
    uint32_t n_spots;          /**< spots given */
    uint32_t n_matched;        /**< verified matches (0 when not solved) */
    int32_t solved;            /**< 1: identified; 0: no solution (a normal outcome) */
    starcal_identify_mode_t mode; /**< how it was solved (NONE when not solved) */
    double q_si[4];            /**< q_SI from the verified pairs and the nominal camera
                                    (unit, w >= 0); identity when not solved */
    double cov_rad2[3][3];     /**< covariance of the attitude error in S [rad^2] from the
                                    centroid sigma (camera-model error not included) */
    double residual_rms_px;    /**< RMS residual of the matches after the local camera
                                    fit [px] */
    double nominal_rms_px;     /**< RMS residual with the nominal camera and q_si [px] */
    uint32_t n_triangles;      /**< spot triangles taken (a triangle taken again by the
                                    second lost-in-space pass counts again) */
    uint32_t n_candidates;     /**< candidate star triangles looked at (the second pass
                                    counts its own again) */
    uint32_t n_verified;       /**< of those, passed the fourth-star test and verified */
} starcal_identify_result_t;

/** Buckets of the candidates' photometric order key (internal). */
#define STARCAL_IDENTIFY_ORDER_KEYS 64

/** Per-spot working data (internal; in the context so that nothing is on the stack). */
typedef struct starcal_identify_spot_ws {
    double s_s[3];  /**< nominal-camera unit vector in S */
    double u_px;    /**< column [px] */
    double v_px;    /**< row [px] */
    double rho;     /**< bound on its radius from the true principal point over the
                         corner radius, <= 1 (the distortion tolerance's scale) */
    float flux;     /**< flux for brightness order */
    uint16_t valid; /**< 1 if it unprojected */
    uint16_t index; /**< position in the caller's list */
} starcal_identify_spot_ws_t;

/** A catalogue star of the field (internal). */
typedef struct starcal_identify_field_ws {
    double r_i[3];    /**< u_I */
    double uv_px[2];  /**< predicted position with the current model */
    uint16_t star;    /**< catalogue index */
    uint16_t spot;    /**< matched spot (work index) or STARCAL_IDENTIFY_NONE */
    int32_t visible;  /**< predicted inside the detector */
    double zp;        /**< photometric zero point log10(flux) + 0.4 mag of the match */
} starcal_identify_field_ws_t;

/**
 * Identification context: configuration, derived tolerances, catalogue view and all
 * scratch. Caller-owned (static storage recommended: it is large); one per sensor head.
 */
typedef struct starcal_identify {
    uint32_t magic;                        /**< set by init */
    starcal_identify_config_t cfg;         /**< validated configuration */
    starcal_identify_sky_t sky;            /**< catalogue queries */
    /* derived in init (docs/identify.md) */
    double ifov_rad;       /**< mean angular size of a pixel [rad] */
    double r_max_px;       /**< principal point to the farthest corner [px] */
    double field_radius_rad; /**< cone radius covering the detector with margins [rad] */
    double eps_noise_rad;  /**< pair-angle tolerance: centroid noise [rad] */
    double eps_dist_cap_rad; /**< ... distortion difference, largest [rad] */
    double eps_dist_rel;   /**< ... distortion difference per radian of separation */
    double eps_rel;        /**< ... focal length and principal point, per radian */
    double eps_abs_rad;    /**< eps_noise_rad + eps_dist_cap_rad [rad] */
    double gate_loose_px;  /**< prediction error bound after a triangle attitude [px] */
    double gate_mid_px;    /**< after fitting attitude and focal length [px] */
    double sigma_eff_px;   /**< per-axis residual sigma after the full fit [px] */
    double gate_tight_px;  /**< gate_sigma * sigma_eff_px [px] */
    double prior_sigma[7]; /**< prior 1-sigma of (cx, cy, f, q1, q2, p1, p2) */
    /* scratch */
    starcal_identify_spot_ws_t spots[STARCAL_MAX_IDENTIFY_SPOTS];
    uint16_t order[STARCAL_MAX_IDENTIFY_SPOTS];  /**< work spots, brightest first */
    uint32_t n_work;
    starcal_identify_field_ws_t field[STARCAL_MAX_IDENTIFY_FIELD];
    uint32_t n_field;
    uint16_t field_idx[STARCAL_MAX_IDENTIFY_FIELD];
    uint16_t prev_spot[STARCAL_MAX_IDENTIFY_FIELD]; /**< matches before a verify round */
    uint16_t kept_spot[STARCAL_MAX_IDENTIFY_FIELD]; /**< accepted matches while a
                                    verification tries to recover more */
    uint16_t removed[STARCAL_MAX_IDENTIFY_SPOTS]; /**< spots a verification removed
                                    (photometry, leave-one-out), never matched again in
                                    its recovery round */
    starcal_identify_pair_t pairs_ij[STARCAL_MAX_IDENTIFY_PAIRS];
    starcal_identify_pair_t pairs_ik[STARCAL_MAX_IDENTIFY_PAIRS];
    uint16_t head[STARCAL_MAX_IDENTIFY_STARS];   /**< join: first partner entry per star */
    uint16_t next[2 * STARCAL_MAX_IDENTIFY_PAIRS]; /**< join: next entry */
    uint16_t partner[2 * STARCAL_MAX_IDENTIFY_PAIRS]; /**< join: partner star */
    uint16_t cand[STARCAL_MAX_IDENTIFY_CANDIDATES][3]; /**< candidate star triangles */
    uint8_t tri[STARCAL_IDENTIFY_MAX_TRIANGLES][3]; /**< spot triangles (generation order) */
    double tri_expect[STARCAL_IDENTIFY_MAX_TRIANGLES]; /**< expected random matches */
    uint8_t tri_used[STARCAL_IDENTIFY_MAX_TRIANGLES]; /**< handed out by next_triangle */
    uint8_t lis_fail[STARCAL_MAX_IDENTIFY_LIS_SPOTS]; /**< lost in space: searched
                                    triangles without a solution that held the spot */
    uint8_t tri_deferred[STARCAL_IDENTIFY_MAX_TRIANGLES]; /**< lost in space: candidates
                                    left for the second pass */
    double lis_ang[STARCAL_MAX_IDENTIFY_LIS_SPOTS][STARCAL_MAX_IDENTIFY_LIS_SPOTS]; /**<
                                    separations of the brightest spots [rad] */
    double lis_pwin[STARCAL_MAX_IDENTIFY_LIS_SPOTS][STARCAL_MAX_IDENTIFY_LIS_SPOTS]; /**<
                                    chance of a random pair in each one's window */
    double lis_cwin[STARCAL_MAX_IDENTIFY_LIS_SPOTS][STARCAL_MAX_IDENTIFY_LIS_SPOTS][2]; /**<
                                    each separation's window [lo, hi] as (cos hi, cos lo),
                                    cos hi = -1 beyond pi */
    double lis_hi[STARCAL_MAX_IDENTIFY_LIS_SPOTS][STARCAL_MAX_IDENTIFY_LIS_SPOTS]; /**<
                                    upper end of each separation's window [rad] */
    uint32_t n_lis;                        /**< spots of the lis_ tables */
    uint16_t spot_match[STARCAL_MAX_IDENTIFY_SPOTS]; /**< field entry of each work spot */
    starcal_attitude_obs_t obs[STARCAL_MAX_IDENTIFY_SPOTS]; /**< final attitude pairs */
    double zp_sorted[STARCAL_MAX_IDENTIFY_SPOTS];  /**< photometric scratch */
    starcal_camera_t fit_cam;              /**< camera of the local fit */
    double fit_q_si[4];                    /**< attitude of the local fit */
    uint16_t u_order[STARCAL_MAX_IDENTIFY_SPOTS]; /**< work spots by column bucket */
    uint16_t spot_start[STARCAL_IDENTIFY_VIS_BUCKETS + 1]; /**< first u_order entry of each
                                    bucket (last: n_work) */
    uint16_t vis_order[STARCAL_MAX_IDENTIFY_FIELD]; /**< visible field stars by column
                                    bucket of the predicted u */
    uint16_t vis_start[STARCAL_IDENTIFY_VIS_BUCKETS + 1]; /**< first vis_order entry of
                                    each bucket (last: number of visible stars) */
    double vis_u0;                         /**< u of bucket 0's left edge [px] */
    double vis_bw;                         /**< bucket width [px] */
    /* fourth-star test of a spot triangle's candidates (docs/identify.md, step 3) */
    double pyr_win[STARCAL_MAX_IDENTIFY_SPOTS][6]; /**< per other spot D: cosine windows
                                    (lo, hi) of its separations from the vertices pyr_vtx,
                                    sorted by the first window's lo */
    uint32_t n_pyr;                        /**< entries of pyr_win */
    uint8_t pyr_vtx[3];                    /**< triangle vertex (0 = P, 1 = A, 2 = B) of
                                    each pyr_win window pair; the first is the cone's centre */
    double pyr_radius_rad;                 /**< largest first-window separation [rad] */
    double pyr_wmax;                       /**< widest first window (in cosine) */
    uint8_t pyr_hit[STARCAL_MAX_IDENTIFY_SPOTS]; /**< per pyr_win entry: a star found */
    uint16_t pyr_cone[STARCAL_MAX_IDENTIFY_FIELD]; /**< stars around the centre vertex */
    const uint8_t *units;                  /**< the catalogue's star records read in place
                                    (starcal_catalog_star_view) when the sky is
                                    starcal_identify_sky_from_catalog's, else NULL */
    size_t unit_stride;                    /**< bytes between stars in units */
    const uint8_t *mags;                   /**< the catalogue's magnitudes read in place
                                    (starcal_catalog_mag_view) when the sky's mag is
                                    starcal_identify_sky_from_catalog's, else NULL */
    size_t mag_stride;                     /**< bytes between stars in mags */
    int32_t pairs_in_sky;                  /**< the pairs come from the catalogue, whose
                                    stars starcal_catalog_init checked to be < n_stars */
    int32_t fit_converged;                 /**< the last local fit stopped by its step or
                                    decrement test, not by its iteration cap */
    uint8_t cand_key[STARCAL_MAX_IDENTIFY_CANDIDATES]; /**< photometric disagreement of
                                    each candidate, in 1/16 of the tolerance (order key) */
    uint16_t cand_order[STARCAL_MAX_IDENTIFY_CANDIDATES]; /**< candidates, best key first */
    uint16_t key_start[STARCAL_IDENTIFY_ORDER_KEYS + 1]; /**< counting-sort buckets */
} starcal_identify_t;

/**
 * @brief Make a catalogue view for identification from an initialised catalogue
 * (star -> starcal_catalog_unit, pairs -> starcal_catalog_pairs, cone ->
 * starcal_catalog_cone; max_pair_rad = the blob's maximum pair angle).
 * @param sky output, non-NULL.
 * @param cat initialised catalogue, non-NULL; must outlive every context using sky.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT (cat not initialised);
 *         STARCAL_ERR_CAPACITY (more stars than STARCAL_MAX_IDENTIFY_STARS).
 */
STARCAL_WUR starcal_status_t starcal_identify_sky_from_catalog(starcal_identify_sky_t *sky,
                                                              const starcal_catalog_t *cat);

/**
 * @brief Fill a configuration with the documented defaults for a camera.
 * @param cfg output, non-NULL.
 * @param camera nominal camera, non-NULL (copied).
 * @return STARCAL_OK, STARCAL_ERR_NULL.
 */
STARCAL_WUR starcal_status_t starcal_identify_config_default(starcal_identify_config_t *cfg,
                                                            const starcal_camera_t *camera);

/**
 * @brief Validate the configuration and the catalogue view once and derive the gates.
 * @param ctx context, non-NULL; on failure it is left not initialised (magic cleared).
 * @param cfg configuration, non-NULL (copied).
 * @param sky catalogue queries, non-NULL (copied; sky->user must outlive ctx).
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_CONFIG (a field outside its range,
 *         camera invalid, field of view outside 3..40 degrees, or the catalogue's pair
 *         index shorter than the largest spot separation that lost-in-space needs);
 *         STARCAL_ERR_CAPACITY (sky->n_stars above STARCAL_MAX_IDENTIFY_STARS).
 */
STARCAL_WUR starcal_status_t starcal_identify_init(starcal_identify_t *ctx,
                                                  const starcal_identify_config_t *cfg,
                                                  const starcal_identify_sky_t *sky);

/**
 * @brief Lost-in-space identification of one frame.
 * @param ctx initialised context.
 * @param spots n spots, non-NULL when n > 0 (any order; flux orders the brightest).
 * @param n number of spots, 0..STARCAL_MAX_IDENTIFY_SPOTS.
 * @param res output, non-NULL; always fully written on STARCAL_OK (solved or not).
 * @return STARCAL_OK (see res->solved); STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT;
 *         STARCAL_ERR_CAPACITY (n too large); STARCAL_ERR_NONFINITE (a spot position);
 *         or a status returned by a catalogue query.
 *         Fewer than 3 usable spots is not an error: res->solved = 0.
 */
STARCAL_WUR starcal_status_t starcal_identify_lost_in_space(starcal_identify_t *ctx,
                                                           const starcal_spot_t *spots,
                                                           size_t n,
                                                           starcal_identify_result_t *res);

/**
 * @brief Tracking: identify from a predicted attitude, falling back to lost-in-space.
 * @param ctx initialised context.
 * @param spots, n as for starcal_identify_lost_in_space.
 * @param q_si_pred predicted q_SI (unit within 1e-6), non-NULL.
 * @param cov_pred_rad2 covariance of the prediction error in S [rad^2] (gyro propagation
 *        plus what mounting and camera uncertainty add), symmetric, diagonal >= 0,
 *        non-NULL.
 * @param res output, non-NULL; res->mode tells whether tracking or lost-in-space solved.
 * @return as starcal_identify_lost_in_space, plus STARCAL_ERR_RANGE (q not unit,
 *         covariance diagonal negative) and STARCAL_ERR_NONFINITE (q or covariance).
 */
STARCAL_WUR starcal_status_t starcal_identify_track(starcal_identify_t *ctx,
                                                   const starcal_spot_t *spots, size_t n,
                                                   const double q_si_pred[4],
                                                   const double cov_pred_rad2[3][3],
                                                   starcal_identify_result_t *res);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_IDENTIFY_H */
