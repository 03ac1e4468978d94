/**
 * @file starcal_sensor.h
 * @brief The on-board pipeline for one sensor head: the API firmware calls.
 *
 * One `starcal_sensor_t` owns the gyro integrator, identification, centroiding, the
 * correlation window and the calibration engine of a sensor head. Data flows one way:
 * frame → spots → matches → window → solver → result → accept.
 *
 * ## Call sequence
 * ```
 * starcal_sensor_config_default(&cfg, &factory_camera, q_sg);   // then adjust cfg
 * starcal_sensor_init(&s, &cfg, &catalog);                      // once
 * loop at the sensor rate (always, calibrating or not):
 *     starcal_sensor_feed_gyro(&s, t_us, w_g);                  // every gyro sample
 *     starcal_sensor_feed_spots(&s, t_frame_us, spots, n, &info);  // or feed_image
 * on command:
 *     starcal_sensor_start(&s, &calib_cfg);     // opens a new correlation window
 *     ... frames keep flowing; identified frames enter the window ...
 *     starcal_sensor_close(&s);                 // or the window closes on a limit
 *     while (starcal_sensor_step(&s, 2000) == STARCAL_IN_PROGRESS) { ...one per cycle... }
 *     starcal_sensor_result(&s, &res);          // report, flags, gates
 *     starcal_sensor_accept(&s);                // installs only if every gate passes
 *     starcal_sensor_save(&s, blob, sizeof blob, &len);  // to non-volatile memory
 * ```
 *
 * ## Timing contract
 * A frame's gyro attitude is read at its mid-exposure time once the integrator's value
 * there is final (a few gyro samples later). Frames fed before that wait in a small
 * queue (STARCAL_SENSOR_MAX_PENDING) and enter the window on a later feed_gyro; frames
 * older than the gyro history are dropped (counted in the summary). Feed gyro samples
 * and frames in time order, as they arrive.
 *
 * ## Windows and gyro gaps
 * A gyro gap, saturation or break during collection closes the window (it is broken,
 * never bridged): the calibration then uses the frames collected so far, and the summary
 * reports the close reason. Frames beyond STARCAL_MAX_CALIB_FRAMES are not used
 * (`frames_truncated` in the summary).
 *
 * ## Robustness
 * Every function checks its pointers, ranges and the call order and returns a status;
 * a refused call changes nothing. The installed model is changed only by accept, restore
 * and load, and load of a corrupt blob leaves it as it was.
 *
 * Contexts are caller-owned and large (keep them in static storage; size reported by
 * sizeof and in benchmarks/RESULTS.md); no globals, no allocation; re-entrant for
 * distinct contexts (two heads, two contexts). Not thread-safe for one context.
 */
#ifndef STARCAL_SENSOR_H
#define STARCAL_SENSOR_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_calib.h"
#include "starcal_catalog.h"
#include "starcal_centroid.h"
#include "starcal_config.h"
#include "starcal_gyro.h"
#include "starcal_identify.h"
#include "starcal_status.h"
#include "starcal_types.h"
#include "starcal_window.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Frames that may wait for final gyro data at once (1..16). */
#ifndef STARCAL_SENSOR_MAX_PENDING
#define STARCAL_SENSOR_MAX_PENDING 4
#endif
#if STARCAL_SENSOR_MAX_PENDING < 1 || STARCAL_SENSOR_MAX_PENDING > 16
#error "STARCAL_SENSOR_MAX_PENDING must be in 1..16"
#endif

/** Rows of the observer-velocity table in the configuration (1..1024; 32 bytes each,
 * held twice: in the caller's configuration and in the context). 256 rows cover a
 * 500 s window at 2 s spacing: linear interpolation of a low-orbit velocity (0.0086 km/s²)
 * over 2 s is off by < 5 m/s, < 0.004" of aberration. */
#ifndef STARCAL_SENSOR_MAX_VELOCITY_ROWS
#define STARCAL_SENSOR_MAX_VELOCITY_ROWS 256
#endif
#if STARCAL_SENSOR_MAX_VELOCITY_ROWS < 1 || STARCAL_SENSOR_MAX_VELOCITY_ROWS > 1024
#error "STARCAL_SENSOR_MAX_VELOCITY_ROWS must be in 1..1024"
#endif

/** One row of the observer-velocity table (CONVENTIONS §5 velocity.csv). */
typedef struct starcal_sensor_velocity_row {
    int64_t t_us;        /**< time on the frames' clock [us], strictly increasing */
    double v_km_s[3];    /**< ICRS observer velocity [km/s], |v_i| <= 1000 */
} starcal_sensor_velocity_row_t;

/** Configuration of a sensor head; starcal_sensor_config_default() fills it. */
typedef struct starcal_sensor_config {
    starcal_calib_model_t factory;  /**< factory camera and mounting q_SG (installed first) */
    uint8_t has_gyro;               /**< 1: gyro samples are fed (ACFCM possible); default 1 */
    starcal_gyro_config_t gyro;     /**< integrator (input kind, time offset, noise) */
    starcal_window_config_t window; /**< window limits (height_px set from the camera) */
    starcal_identify_config_t identify;  /**< identification tolerances (camera replaced
                                         by the installed model at init/accept) */
    starcal_centroid_config_t centroid;  /**< centroiding for feed_image */
    /** 1σ per axis of the installed mounting's error for tracking gates [rad], [0, 0.5];
     * default 3° (sensor.json's mounting can be degrees off: that is why we calibrate). */
    double mounting_sigma_rad;
    /* Apparent star directions for the solver (CONVENTIONS §5), evaluated at each
     * frame's mid-exposure time: aberration first, then refraction
     * (starcal_catalog_apparent). Identification uses catalogue directions (its gates
     * are wider than these corrections). */
    uint8_t has_velocity;           /**< 1: correct star directions for aberration */
    double observer_velocity_km_s[3]; /**< ICRS observer velocity [km/s] when has_velocity
                                           and n_velocity_rows == 0 */
    /** Rows of velocity_rows in use (0..STARCAL_SENSOR_MAX_VELOCITY_ROWS); with
     * has_velocity and n > 0 they override observer_velocity_km_s: the velocity is
     * interpolated linearly in time, held at the first/last row outside them. */
    uint32_t n_velocity_rows;
    starcal_sensor_velocity_row_t velocity_rows[STARCAL_SENSOR_MAX_VELOCITY_ROWS];
    uint8_t has_site;               /**< 1: ground data: refraction at each frame's time */
    starcal_site_t site;            /**< observing site when has_site (ranges: starcal_site_t) */
    double jd_utc_t0;               /**< Julian date (UTC) of frame time 0 when has_site,
                                         2400000.5..2500000 */
} starcal_sensor_config_t;

/** Outcome of one fed frame. */
typedef struct starcal_sensor_frame_info {
    int32_t solved;                 /**< 1: identified */
    starcal_identify_mode_t mode;   /**< lost-in-space or tracking */
    uint32_t n_spots;               /**< spots considered */
    uint32_t n_matched;             /**< verified matches */
    double q_si[4];                 /**< attitude q_SI with the installed camera (solved) */
    int32_t queued;                 /**< 1: taken for the correlation window */
    const uint16_t *star_of_spot;   /**< catalogue index per spot (STARCAL_IDENTIFY_NONE if
                                         not identified); valid until the next feed */
} starcal_sensor_frame_info_t;

/** Pipeline state. */
typedef enum starcal_sensor_state {
    STARCAL_SENSOR_IDLE = 0,       /**< identifying only; no calibration collecting */
    STARCAL_SENSOR_COLLECTING = 1, /**< identified frames enter the window */
    STARCAL_SENSOR_SOLVING = 2,    /**< window closed; step() runs the solver */
    STARCAL_SENSOR_DONE = 3        /**< result ready (accept or start again) */
} starcal_sensor_state_t;

/** Counters and window facts for telemetry and the report. */
typedef struct starcal_sensor_summary {
    starcal_sensor_state_t state;
    uint32_t frames_fed;         /**< since start */
    uint32_t frames_solved;      /**< identified, since start */
    uint32_t frames_in_window;   /**< in the window */
    uint32_t frames_used;        /**< handed to the solver (<= STARCAL_MAX_CALIB_FRAMES) */
    uint32_t frames_truncated;   /**< window frames beyond the solver's capacity */
    uint32_t frames_dropped;     /**< solved frames that could not enter the window */
    uint32_t obs_in_window;      /**< star images in the window */
    uint32_t gyro_refused;       /**< gyro samples refused (time, NaN, saturation) */
    uint32_t gyro_breaks;        /**< gyro gaps/breaks seen since start */
    starcal_window_close_t close_reason; /**< why the window closed (OPEN while open) */
} starcal_sensor_summary_t;

/** Sensor context (caller-owned, large). Fields are private. */
typedef struct starcal_sensor {
    uint32_t magic;
    starcal_sensor_state_t state;
    starcal_sensor_config_t cfg;
    const starcal_catalog_t *cat;
    starcal_identify_sky_t sky;
    starcal_gyro_t gyro;
    starcal_identify_t id;
    starcal_identify_result_t id_res;
    starcal_centroid_ctx_t centroid;
    starcal_spot_t spots[STARCAL_MAX_SPOTS];
    starcal_window_t win;
    starcal_calib_t calib;
    starcal_calib_config_t calib_cfg;
    starcal_calib_frame_t calib_frames[STARCAL_MAX_CALIB_FRAMES];
    /* last identified frame, for tracking */
    int32_t have_last;
    int64_t last_t_us;
    double last_q_si[4];
    double last_cov[3][3];
    /* frames waiting for final gyro data */
    uint32_t n_pending;
    int64_t pending_t_us[STARCAL_SENSOR_MAX_PENDING];
    uint32_t pending_n[STARCAL_SENSOR_MAX_PENDING];
    starcal_window_star_t pending_stars[STARCAL_SENSOR_MAX_PENDING][STARCAL_MAX_IDENTIFY_SPOTS];
    uint32_t window_segment;     /* gyro segment of the window's frames */
    int32_t window_has_segment;
    starcal_sensor_summary_t sum;
    /* apparent-direction corrections of the solver's last frame (cache) */
    uint32_t app_frame;          /* calib frame index of app, or UINT32_MAX */
    starcal_apparent_t app;
} starcal_sensor_t;

/**
 * @brief Defaults for a sensor head: gyro rate input with the default integrator,
 * 500 s window, identification tolerances of starcal_identify_config_default for the
 * camera, default centroiding, mounting σ 3°, no aberration, no refraction.
 * @param cfg output, non-NULL. @param camera factory camera, non-NULL (validated at
 * init). @param q_sg factory mounting q_SG, non-NULL.
 * @return STARCAL_OK, STARCAL_ERR_NULL.
 */
STARCAL_WUR starcal_status_t starcal_sensor_config_default(starcal_sensor_config_t *cfg,
                                                          const starcal_camera_t *camera,
                                                          const double q_sg[4]);

/**
 * @brief The apparent-direction corrections the solver applies to the star directions
 * of a frame at time @p t_us (CONVENTIONS §5): aberration with the constant velocity or
 * the velocity table interpolated at t_us (when has_velocity), refraction towards the
 * site's zenith at UTC jd_utc_t0 + t_us (when has_site); apply them with
 * starcal_catalog_apparent. For host tools that must see the directions the solver saw.
 * @param cfg configuration (as validated by starcal_sensor_init), non-NULL.
 * @param t_us frame time on the frames' clock [us].
 * @param out corrections, non-NULL (flags 0 when neither is configured).
 * @return STARCAL_OK; STARCAL_ERR_NULL; the statuses of starcal_catalog_zenith
 *   (STARCAL_ERR_RANGE, STARCAL_ERR_NONFINITE) for a site or time out of range.
 */
STARCAL_WUR starcal_status_t starcal_sensor_apparent(const starcal_sensor_config_t *cfg,
                                                    int64_t t_us, starcal_apparent_t *out);

/**
 * @brief Validate the configuration once and initialise every stage; the factory model
 * becomes the installed model. Cannot half-succeed: on failure the context is left
 * uninitialised.
 * @param s context, non-NULL. @param cfg configuration, non-NULL (copied).
 * @param cat initialised catalogue, non-NULL; must outlive s.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_CONFIG, or the failing stage's
 *   status (camera, gyro, window, identify, centroid, calib init).
 */
STARCAL_WUR starcal_status_t starcal_sensor_init(starcal_sensor_t *s,
                                                const starcal_sensor_config_t *cfg,
                                                const starcal_catalog_t *cat);

/**
 * @brief Feed one gyro sample (rate [rad/s] or increment [rad] in G, per cfg.gyro.input),
 * stamped on the gyro clock [us]. Frames waiting for gyro data may enter the window.
 * @return the integrator's status (STARCAL_OK; STARCAL_ERR_GYRO_GAP / _SATURATED / _TIME,
 *   STARCAL_ERR_NONFINITE: see starcal_gyro_add; a gap or break while collecting closes
 *   the window), STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (no gyro
 *   configured).
 */
STARCAL_WUR starcal_status_t starcal_sensor_feed_gyro(starcal_sensor_t *s, int64_t t_us,
                                                     const double v[3]);

/**
 * @brief Identify one frame's spots (tracking from the gyro prediction when a recent
 * frame was identified, else lost-in-space) and, while collecting, queue it for the
 * window.
 * @param t_us camera time of the frame, mid-exposure of the centre row [us].
 * @param spots n spots (brightest first is best; at most STARCAL_MAX_IDENTIFY_SPOTS are
 *   used, the brightest by flux). @param info output, may be NULL.
 * @return STARCAL_OK (also when not solved: see info->solved); STARCAL_ERR_NULL,
 *   STARCAL_ERR_NOT_INIT, STARCAL_ERR_NONFINITE (a spot), STARCAL_ERR_SENSOR_PENDING_FULL
 *   (frame identified but not queued: the gyro lags too far behind).
 */
STARCAL_WUR starcal_status_t starcal_sensor_feed_spots(starcal_sensor_t *s, int64_t t_us,
                                                      const starcal_spot_t *spots, size_t n,
                                                      starcal_sensor_frame_info_t *info);

/**
 * @brief Centroid a raw frame (read in place) and feed its spots.
 * @return as starcal_sensor_feed_spots, plus STARCAL_ERR_CENTROID_FRAME and
 *   STARCAL_ERR_CAPACITY from centroiding.
 */
STARCAL_WUR starcal_status_t starcal_sensor_feed_image(starcal_sensor_t *s, int64_t t_us,
                                                      const starcal_frame_view_t *frame,
                                                      starcal_sensor_frame_info_t *info);

/**
 * @brief Start a calibration by command: opens an empty correlation window (state IDLE
 * or DONE → COLLECTING). The installed model is the solver's initial value unless
 * cfg->use_initial is set.
 * @param cfg calibration configuration (starcal_calib_config_default, then method,
 *   mounting mode, noise...), non-NULL; validated now (the data later).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (solving),
 *   STARCAL_ERR_CONFIG (e.g. ACFCM without a gyro).
 */
STARCAL_WUR starcal_status_t starcal_sensor_start(starcal_sensor_t *s,
                                                 const starcal_calib_config_t *cfg);

/**
 * @brief Close the window now and hand it to the solver (COLLECTING → SOLVING). Frames
 * still waiting for gyro data enter with the integrator's current value.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (not
 *   collecting), STARCAL_ERR_SENSOR_TOO_FEW_FRAMES (back to IDLE), or the solver's
 *   start status (back to IDLE).
 */
STARCAL_WUR starcal_status_t starcal_sensor_close(starcal_sensor_t *s);

/**
 * @brief Run at most `max_obs` star-image evaluations of the solver. While collecting,
 * a window that closed on a limit is handed to the solver first.
 * @return STARCAL_IN_PROGRESS, STARCAL_OK (result ready, state DONE), STARCAL_ERR_NULL,
 *   STARCAL_ERR_NOT_INIT, STARCAL_ERR_RANGE (max_obs 0), STARCAL_ERR_STATE (nothing to
 *   solve), or the close/solver status.
 */
STARCAL_WUR starcal_status_t starcal_sensor_step(starcal_sensor_t *s, uint32_t max_obs);

/** @brief The finished calibration's result (see starcal_calib_result).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_CALIB_NOT_READY. */
STARCAL_WUR starcal_status_t starcal_sensor_result(const starcal_sensor_t *s,
                                                  starcal_calib_result_t *out);

/** @brief Counters, state and window facts. @return OK, NULL, NOT_INIT. */
STARCAL_WUR starcal_status_t starcal_sensor_summary(const starcal_sensor_t *s,
                                                   starcal_sensor_summary_t *out);

/**
 * @brief Install the finished result if every gate passes; identification then uses the
 * new camera and tracking the new mounting.
 * @return STARCAL_OK, STARCAL_ERR_CALIB_REJECTED (model unchanged), STARCAL_ERR_NULL,
 *   STARCAL_ERR_NOT_INIT, STARCAL_ERR_CALIB_NOT_READY.
 */
STARCAL_WUR starcal_status_t starcal_sensor_accept(starcal_sensor_t *s);

/** @brief Re-install the factory or previous model (see starcal_calib_restore). */
STARCAL_WUR starcal_status_t starcal_sensor_restore(starcal_sensor_t *s,
                                                   starcal_calib_restore_which_t which);

/** @brief The installed model. @return OK, NULL, NOT_INIT. */
STARCAL_WUR starcal_status_t starcal_sensor_installed(const starcal_sensor_t *s,
                                                     starcal_calib_model_t *out);

/** @brief Serialise the installed model (see starcal_calib_save). */
STARCAL_WUR starcal_status_t starcal_sensor_save(const starcal_sensor_t *s, uint8_t *buf,
                                                size_t cap, size_t *len);

/** @brief Restore a model from a blob; a corrupt blob returns STARCAL_ERR_CALIB_BLOB and
 * the installed model stays (see starcal_calib_load). */
STARCAL_WUR starcal_status_t starcal_sensor_load(starcal_sensor_t *s, const uint8_t *buf,
                                                size_t len);

/** @brief Read-only view of the window (for reports and plots). NULL if s is invalid. */
const starcal_window_t *starcal_sensor_window(const starcal_sensor_t *s);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_SENSOR_H */
