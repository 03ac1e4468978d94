/**
 * @file starcal_gyro.h
 * @brief Strapdown gyro integration: gyro samples in, the gyro's relative attitude at
 * any camera time out, plus a prediction with an uncertainty for tracking.
 *
 * Frames and signs (CONVENTIONS §2). A rate sample is w_G, the angular velocity of the
 * gyro frame G relative to I in G, instantaneous at its stamp; `dC_GI/dt = -[w_G×] C_GI`.
 * An increment sample is the rotation vector ∫w_G dt over (previous stamp, stamp].
 * The attitude the module keeps is q_{G(t) G_ref} (Hamilton, scalar first): it maps
 * coordinates in G at the segment's first sample (G_ref) to G at time t, so
 * `ΔC_G(k→n) = R(q_{G_n G_ref}) R(q_{G_k G_ref})ᵀ` and the sensor's relative attitude is
 * `C_SG ΔC_G(k→n) C_SGᵀ`.
 *
 * Algorithm (one step per sample interval [t_n, t_{n+1}], h = t_{n+1} - t_n, irregular h
 * allowed). A polynomial model of w(t) is fitted through a stencil of `stencil` samples
 * centred on the interval (t_{n-L} .. t_{n+1+L}, L = stencil/2 - 1; one-sided near the
 * ends of a segment): for rates, the Lagrange polynomial of the samples; for increments,
 * the Lagrange polynomial α(t) of the cumulative angle at the stamps (exact: the
 * increments are its differences), and w = dα/dt. In s = (t - t_n)/h, w = Σ a_i s^i.
 * The rotation vector over [t_n, t_n + σh] is the Bortz equation
 * `φ' = w + ½ φ×w + (1/12) φ×(φ×w)` (Bortz 1971; Savage, Strapdown Analytics §7)
 * integrated by Picard iteration to second order:
 * ```
 * φ(σ) = α(σ) + ½ ∫ α×w dt
 *      = h Σ a_i σ^{i+1}/(i+1) + (h²/2) Σ_{i<j} (a_i×a_j)(1/(i+1) - 1/(j+1)) σ^{i+j+2}/(i+j+2)
 * ```
 * (the φ×(φ×w)/12 term and the next Picard term cancel at their leading order, h⁴) and
 * `q_{G(t_n+σh) G_ref} = exp(-φ(σ)) ⊗ q_{G(t_n) G_ref}` (starcal_q_exp convention,
 * exp(θ) = (cos(|θ|/2), sin(|θ|/2) θ/|θ|)). The same polynomial and formula with σ < 1
 * give the attitude between samples, so interpolation has the integrator's order.
 * With a stencil of 2 (w linear between rate samples; for increments w constant, no
 * coning term) the global error is O(h²); with 4, O(h⁴); with 6 (default), O(h⁶)
 * (measured by step halving in tests/gyro/test_gyro.c): for a 1° half-cone coning motion
 * at 1 Hz sampled at 100 Hz the default is off by 3.8e-5″ after 500 s, stencil 4 by
 * 0.047″, stencil 2 by 65″ (benchmarks/gyro/RESULTS.md). For increments the stencil-4 step is the
 * polynomial form of the classical multi-sample coning compensation; the increment over
 * the interval is reproduced exactly (φ(1) = Δθ + coning term).
 *
 * Latency: the attitude at stamps up to the L-th newest sample is final; the last L
 * intervals are evaluated provisionally with a one-sided stencil and become final when
 * L more samples arrive (at a segment's start, once `stencil` samples exist). Wait until
 * a frame time is <= the final time of starcal_gyro_span() for the final value.
 *
 * Segments and statuses. Samples form a segment while each is strictly after the
 * previous one and the interval is <= max_gap_s. A sample after a longer gap
 * (STARCAL_ERR_GYRO_GAP) or a saturated sample (STARCAL_ERR_GYRO_SATURATED) is refused
 * and ENDS the segment: the ended segment stays readable (queries, span, prediction, its
 * last intervals now evaluated as final with one-sided stencils) so that the frames it
 * covers can still be read, and the next accepted sample starts a new segment (re-submit
 * the gap sample to start it there): attitudes are then relative to the new segment's
 * first sample and the segment counter increments. Attitudes from different segments
 * cannot be related: close the correlation window (STARCAL_WINDOW_CLOSED_GYRO_GAP).
 * A duplicate or earlier stamp (STARCAL_ERR_GYRO_TIME) or a NaN/Inf value
 * (STARCAL_ERR_NONFINITE) refuses the sample; for rate input the segment continues (a
 * skipped rate sample only widens the interval, and the gap rule applies to it), for
 * increment input the segment is ended too (the angle it carried is lost).
 * A refused sample never changes any attitude already computed.
 *
 * Times: samples are stamped on the gyro clock [us]; queries take camera time [us] and
 * convert with `t_gyro = t_camera - time_offset_s` (CONVENTIONS §5: a sample stamped t
 * was taken at camera time t + time_offset_s) in double, so sub-microsecond offsets and
 * per-row times (dt_s argument) keep their precision.
 *
 * Memory: a ring of STARCAL_GYRO_HISTORY samples (64 bytes each) bounds how far back a
 * query can reach. No allocation, no globals; re-entrant for distinct contexts.
 */
#ifndef STARCAL_GYRO_H
#define STARCAL_GYRO_H

#include <stdint.h>

#include "starcal_config.h"
#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest |time| accepted for a stamp or a query [us] (2^62 us, 146,000 years): any
 * difference of two such times fits in int64. */
#define STARCAL_GYRO_MAX_ABS_TIME_US ((int64_t)1 << 62)

/** What a sample holds. */
typedef enum starcal_gyro_input {
    STARCAL_GYRO_RATE = 0,     /**< angular rate w_G at the stamp [rad/s] (gyro.csv) */
    STARCAL_GYRO_INCREMENT = 1 /**< rotation increment over (prev stamp, stamp] [rad]
                                    (gyro_inc.csv) */
} starcal_gyro_input_t;

/** Gyro configuration (validated once by starcal_gyro_init; defaults from
 * starcal_gyro_config_default). */
typedef struct starcal_gyro_config {
    starcal_gyro_input_t input; /**< sample kind; default STARCAL_GYRO_RATE */
    /** Samples in the interpolation stencil: 2, 4 or 6 (global error O(h^stencil));
     * default 6. Latency stencil/2 - 1 samples. */
    uint32_t stencil;
    /** Camera time minus gyro stamp [s] (CONVENTIONS §5 gyro.time_offset_s); |.| <= 100;
     * default 0. */
    double time_offset_s;
    /** Longest interval between consecutive samples inside one segment [s]; (0, 100];
     * default 0.05 (5 samples at 100 Hz). */
    double max_gap_s;
    /** Saturation limit per axis [rad/s] (for increments: |Δθ_i|/h); (0, 1000];
     * default 10. */
    double saturation_rad_s;
    /** Rate bias subtracted from every sample, in G [rad/s] (for increments: bias·h);
     * each |.| <= 1; default 0. sensor.json's bias_deg_h is a prior σ, not a bias. */
    double bias_rad_s[3];
    /** Angle random walk [rad/√s] for prediction (sensor.json arw_deg_rth · π/180/60);
     * [0, 1); default 0. */
    double arw_rad_rt_s;
    /** 1σ per axis of the (unsubtracted) rate bias for prediction [rad/s]
     * (sensor.json bias_deg_h · π/180/3600); [0, 1); default 0. */
    double bias_sigma_rad_s;
    /** Renormalise the attitude quaternion every this many steps; 1..1000000;
     * default 16 (norm drift stays below 1e-14). */
    uint32_t renorm_every;
} starcal_gyro_config_t;

/** One stored sample (internal; 64 bytes). */
typedef struct starcal_gyro_node {
    int64_t t_us;       /* gyro-clock stamp */
    double q_g_gref[4]; /* q_{G(t) G_ref} at the stamp (final nodes only) */
    double v[3];        /* bias-corrected rate [rad/s] or increment [rad] */
} starcal_gyro_node_t;

/** Gyro context: caller-owned (~8 KiB at the default history). Fields are private. */
typedef struct starcal_gyro {
    uint32_t magic;
    starcal_gyro_config_t cfg;
    starcal_gyro_node_t ring[STARCAL_GYRO_HISTORY];
    uint64_t n_total;   /* samples accepted into the current segment (index of next) */
    uint64_t n_final;   /* nodes 0..n_final-1 of the segment have final attitudes */
    uint64_t steps;     /* steps since the last renormalisation */
    uint32_t segment;   /* segment counter, starts at 0 */
    int broken;         /* the segment was ended; the next sample starts a new one */
    uint64_t n_refused; /* samples refused so far (all statuses) */
} starcal_gyro_t;

/** Prediction of the attitude at a later time (see starcal_gyro_predict). */
typedef struct starcal_gyro_prediction {
    double q_g_gref[4];    /**< predicted q_{G(t_to) G_ref} */
    double q_to_from[4];   /**< predicted q_{G(t_to) G(t_from)} = ΔC_G(from→to) */
    double sigma_rad;      /**< 1σ per axis of the rotation error of q_to_from [rad] */
    double extrapolated_s; /**< time beyond the newest sample [s] (0: interpolated) */
} starcal_gyro_prediction_t;

/**
 * @brief Fill a configuration with the documented defaults.
 * @return STARCAL_OK, STARCAL_ERR_NULL.
 */
STARCAL_WUR starcal_status_t starcal_gyro_config_default(starcal_gyro_config_t *cfg);

/**
 * @brief Validate the configuration and start with no samples (segment 0).
 * @param g context, non-NULL (unchanged on failure). @param cfg non-NULL.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NONFINITE, STARCAL_ERR_CONFIG.
 */
STARCAL_WUR starcal_status_t starcal_gyro_init(starcal_gyro_t *g,
                                               const starcal_gyro_config_t *cfg);

/**
 * @brief Add one sample. O(stencil²); no loops over the history.
 * @param g initialised context.
 * @param t_us gyro-clock stamp [us].
 * @param v rate [rad/s] or increment [rad] in G (per cfg.input), non-NULL.
 * @return STARCAL_OK (taken; if the previous segment had ended, this sample starts a
 *   new one and the old history is dropped);
 *   STARCAL_ERR_GYRO_GAP (refused: more than max_gap_s after the previous sample; the
 *   segment is ended and stays readable; re-submit the sample to start the new segment);
 *   STARCAL_ERR_GYRO_SATURATED (refused: a |component| above saturation_rad_s; the
 *   segment is ended, the next sample starts a new one);
 *   STARCAL_ERR_GYRO_TIME (refused: stamp not after the previous one; increments: the
 *   segment is ended);
 *   STARCAL_ERR_NONFINITE (refused: NaN/Inf value; increments: the segment is ended);
 *   STARCAL_ERR_RANGE (refused: |t_us| >= STARCAL_GYRO_MAX_ABS_TIME_US; increments: the
 *   segment is ended); STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT.
 *   The first sample of every segment only sets its time origin (an increment's angle
 *   over the preceding unknown interval is not used).
 */
STARCAL_WUR starcal_status_t starcal_gyro_add(starcal_gyro_t *g, int64_t t_us,
                                              const double v[3]);

/**
 * @brief Relative attitude (and rate) at camera time t_cam_us + dt_s.
 * @param g initialised context.
 * @param t_cam_us camera time [us] (e.g. a frame's mid-exposure time).
 * @param dt_s extra offset [s], finite, |dt_s| <= 1 (e.g. a row's (v-(H-1)/2)·row_time_s).
 * @param q_g_gref output q_{G(t) G_ref} of the current segment, non-NULL.
 * @param w_g_rad_s NULL or output: the model rate w_G at t [rad/s] (bias-corrected).
 * @return STARCAL_OK; STARCAL_ERR_GYRO_OUT_OF_SPAN (t before the oldest sample whose
 *   stencil is still in the history, or after the newest sample, or no segment with two
 *   samples); STARCAL_ERR_RANGE (|dt_s| > 1, |t_cam_us| >= STARCAL_GYRO_MAX_ABS_TIME_US);
 *   STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_NONFINITE.
 */
STARCAL_WUR starcal_status_t starcal_gyro_attitude_at(const starcal_gyro_t *g, int64_t t_cam_us,
                                                      double dt_s, double q_g_gref[4],
                                                      double w_g_rad_s[3]);

/**
 * @brief Predict the attitude at camera time t_to_cam_us (e.g. the next frame) from the
 * attitude at t_from_cam_us (e.g. the last frame), with an uncertainty from the noise
 * model.
 *
 * Inside the sampled span the prediction is starcal_gyro_attitude_at(); beyond the
 * newest sample t_N it extrapolates with the newest model rate w_N held constant,
 * `q(t) = exp(-w_N (t - t_N)) ⊗ q(t_N)`. The 1σ per axis of the relative rotation
 * from t_from to t_to, Δt = |t_to - t_from|, τ = time extrapolated, h = newest interval:
 * ```
 * σ² = ARW² Δt + (σ_bias Δt)² + (ARW/√h · τ)²
 * ```
 * (random walk, unsubtracted bias, noise of the rate used to extrapolate; unmodelled
 * angular acceleration a adds a τ²/2, not included). The sensor-frame relative rotation
 * `C_SG ΔC_G C_SGᵀ` has the same σ for an exact mounting; a mounting error with 1σ
 * σ_m per axis adds about σ_m·θ for a relative rotation of angle θ (the error of
 * C_SG ΔC C_SGᵀ is ≈ (δ×) applied to the rotation vector θ), i.e.
 * σ_S² ≈ σ² + (σ_m θ)².
 * @param g initialised context. @param t_from_cam_us inside the span.
 * @param t_to_cam_us >= t_from_cam_us, at most 10 s beyond the newest sample.
 * @param out non-NULL.
 * @return STARCAL_OK, STARCAL_ERR_GYRO_OUT_OF_SPAN, STARCAL_ERR_RANGE, STARCAL_ERR_NULL,
 *   STARCAL_ERR_NOT_INIT.
 */
STARCAL_WUR starcal_status_t starcal_gyro_predict(const starcal_gyro_t *g, int64_t t_from_cam_us,
                                                  int64_t t_to_cam_us,
                                                  starcal_gyro_prediction_t *out);

/**
 * @brief The queryable span of the current segment, in camera time [us, rounded].
 * @param t_first_cam_us, t_final_cam_us, t_last_cam_us outputs (any may be NULL): the
 *   oldest queryable time, the newest time whose attitude is final, the newest sample.
 * @return STARCAL_OK; STARCAL_ERR_GYRO_OUT_OF_SPAN (fewer than two samples in the
 *   segment); STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT.
 */
STARCAL_WUR starcal_status_t starcal_gyro_span(const starcal_gyro_t *g, int64_t *t_first_cam_us,
                                               int64_t *t_final_cam_us,
                                               int64_t *t_last_cam_us);

/** @brief Segment counter (0 for the first; +1 at every break; 0 for NULL). */
uint32_t starcal_gyro_segment(const starcal_gyro_t *g);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_GYRO_H */
