/**
 * @file starcal_calib.h
 * @brief Calibration engine: ACFCM, IAICM, rotation-table and per-frame bundle
 * adjustment on one camera model and one parameter vector, with covariance, acceptance
 * gates and the factory / previous / current model store.
 *
 * ## Parameter vector (one layout for every method; unused slots are absent)
 * | slot  | name            | unit  | meaning                                           |
 * |-------|-----------------|-------|---------------------------------------------------|
 * | 0..6  | cx cy f_mm q1 q2 p1 p2 | CONVENTIONS §4 | intrinsics                      |
 * | 7..9  | mount_x..z      | rad   | C_SG = exp([m x]) C_SG,0 (rotation vector in S); lab: C_ST likewise |
 * | 10..12| bias_x..z      | rad/s | gyro bias b in G (ACFCM)                          |
 * | 13    | time_offset     | s     | gyro sample at t_s was taken at camera time t_s + dt |
 * | 14+3s | att<s>_x..z    | rad   | segment s reference attitude C_{S_r I} = exp([a x]) C_{S_r I},0 |
 * | 14,15 | beta gamma     | rad   | lab only: collimator direction u_L (see below)    |
 * Per-frame attitudes (bundle adjustment) are local parameters eliminated by a Schur
 * complement inside the LM; the gyro-noise-aware mode (issue #11) adds per-frame
 * corrections the same way without changing this layout.
 *
 * ## Models
 * - ACFCM (paper eq. 30, estimated jointly, not by the paper's alternation): star image j
 *   of frame k in segment s (reference frame r):
 *   `s_S = C_SG R_k ΔC_G(r→k) exp([A_k b x]) C_SGᵀ C_{S_r I} u_I`, with
 *   ΔC_G(r→k) = q_{G_k G_0} q_{G_r G_0}*, A_k = ∫ C_{G_r G(t)} dt (trapezoid over frames,
 *   the first-order effect of a constant bias), and R_k = exp(-[ω_k τ x]) the shift by
 *   τ = (v - (H-1)/2) row_time_s - time_offset_s at the frame's rate ω_k (in G_k,
 *   central difference of neighbouring frames). Residual (project(s_S) - measured)/σ_c.
 * - IAICM (paper §2.3 eqs. 8-17, with distortion): per frame of n stars the 2n-3 cosines
 *   w_iᵀw_j - v_iᵀv_j of the rigid pair set (0,1), (0,j), (1,j), j >= 2, where w is the
 *   unprojected measured direction and v the catalogue direction; whitened with the
 *   Cholesky factor of their covariance propagated from the centroid noise (first
 *   order, at the current parameters).
 * - Rotation table (paper §2.2 eqs. 4-7, the same model as the simulator's `lab`
 *   preset, docs/scenario.md): `s_S = C_ST C_TL(θ1, θ2) u_L(β, γ)` with
 *   `C_TL = Ry(-θ2) Rx(-θ1)` (the paper's R2(θ2) R1(θ1): outer axis x turned by θ1 carries
 *   the inner axis y turned by θ2; Rx, Ry as CONVENTIONS §2) and the paper's
 *   `u_L = (cos β cos γ, sin β cos γ, sin γ)` in the table base frame (γ near 90° is the
 *   boresight at zero table angles; β, γ start from the frame nearest zero angles).
 *   C_ST is the mounting slot (q_sg holds q_ST, the simulator's C_SR). The table angles
 *   are per frame in starcal_calib_data_t.table_rad.
 * - Bundle adjustment: every frame has its own attitude C_{S_k I} (initialised by the
 *   q-method from the initial camera), eliminated per frame (variable projection: the
 *   attitude is refitted by Gauss–Newton for the current intrinsics before each frame's
 *   rows enter the normal equations).
 *
 * ## Covariance
 * `sigma` = sqrt(diag) of σ̂² (JᵀJ)⁻¹ (priors unscaled), plus for ACFCM the gyro noise
 * that the model treats as exact (sandwich H⁻¹ M H⁻¹, M from the angle random walk
 * ARW² Δt per axis per frame interval and, when the bias is not estimated, the bias
 * prior σ_b² through A_k); `sigma_plain` is the σ without that term.
 *
 * ## Gates (starcal_calib_accept installs a model only if none of these flags is set)
 * not_converged; residual_too_high (an RMS component above residual_factor·σ_c +
 * residual_floor_px); sigma_too_high:<p> (σ(cx), σ(cy) > sigma_pp_max_px, σ(f) >
 * sigma_f_max_mm, 1σ distortion displacement at a detector corner > dist_corner_max_px);
 * outside_limits:<p> (principal point off the detector, f outside f_ratio_limits of the
 * initial value, distortion at a corner above dist_limit_px); weakly_observable:<p>
 * (condition number of the scaled normal matrix above cond_max; <p> the parameter with
 * the largest share of the weakest eigenvector); insufficient_rotation and, when the
 * mounting is estimated, mounting_unobservable (the second principal extent of the
 * gyro-measured rotation vectors below min_rotation_rad); no_improvement (per-frame
 * refit RMS of the new camera not below the installed camera's on the same data by more
 * than the relative STARCAL_CALIB_IMPROVEMENT_MIN_REL).
 * Non-gating: outliers_rejected:<n>. Correlations are reported and never gate.
 */
#ifndef STARCAL_CALIB_H
#define STARCAL_CALIB_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_acfn.h"
#include "starcal_camera.h"
#include "starcal_config.h"
#include "starcal_lm.h"
#include "starcal_status.h"
#include "starcal_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Number of logical parameter slots (see the table above). */
#define STARCAL_CALIB_NSLOTS (14 + 3 * STARCAL_MAX_CALIB_SEGMENTS)
#if STARCAL_CALIB_NSLOTS > 40
#error "too many calibration segments for the slot table"
#endif

/** Slot indices. */
enum {
    STARCAL_CALIB_SLOT_CX = 0,
    STARCAL_CALIB_SLOT_CY = 1,
    STARCAL_CALIB_SLOT_F = 2,
    STARCAL_CALIB_SLOT_Q1 = 3,
    STARCAL_CALIB_SLOT_Q2 = 4,
    STARCAL_CALIB_SLOT_P1 = 5,
    STARCAL_CALIB_SLOT_P2 = 6,
    STARCAL_CALIB_SLOT_MOUNT = 7,
    STARCAL_CALIB_SLOT_BIAS = 10,
    STARCAL_CALIB_SLOT_TIME = 13,
    STARCAL_CALIB_SLOT_ATT = 14,
    STARCAL_CALIB_SLOT_LAB_BETA = 14,
    STARCAL_CALIB_SLOT_LAB_GAMMA = 15
};

/** Calibration method. */
typedef enum starcal_calib_method {
    STARCAL_CALIB_ACFCM = 0, /**< attitude-correlated frames + gyro, joint LM */
    STARCAL_CALIB_IAICM = 1, /**< interstar angles, no attitude, no gyro */
    STARCAL_CALIB_LAB = 2,   /**< rotation table + single collimated star */
    STARCAL_CALIB_BA = 3     /**< per-frame bundle adjustment, no gyro */
} starcal_calib_method_t;

/** How the sensor-to-gyro (lab: sensor-to-table) mounting enters. */
typedef enum starcal_calib_mounting_mode {
    STARCAL_CALIB_MOUNT_FIXED = 0,    /**< held at q_sg (principal point in the gyro frame) */
    STARCAL_CALIB_MOUNT_ESTIMATE = 1, /**< free */
    STARCAL_CALIB_MOUNT_PRIOR = 2     /**< free with prior N(q_sg, mounting_prior_sigma_rad) */
} starcal_calib_mounting_mode_t;

/** Outcome of the solve (CONVENTIONS §6 `status`). */
typedef enum starcal_calib_outcome {
    STARCAL_CALIB_CONVERGED = 0,
    STARCAL_CALIB_MAX_ITERATIONS = 1,
    STARCAL_CALIB_DIVERGED = 2,
    STARCAL_CALIB_FAILED = 3
} starcal_calib_outcome_t;

/** Flag bits (CONVENTIONS §6 names via starcal_calib_flag_name). */
enum {
    STARCAL_CALIB_F_INSUFFICIENT_ROTATION = 1u << 0,
    STARCAL_CALIB_F_MOUNTING_UNOBSERVABLE = 1u << 1,
    STARCAL_CALIB_F_WEAKLY_OBSERVABLE = 1u << 2,
    STARCAL_CALIB_F_NOT_CONVERGED = 1u << 3,
    STARCAL_CALIB_F_RESIDUAL_TOO_HIGH = 1u << 4,
    STARCAL_CALIB_F_SIGMA_TOO_HIGH = 1u << 5,
    STARCAL_CALIB_F_OUTSIDE_LIMITS = 1u << 6,
    STARCAL_CALIB_F_NO_IMPROVEMENT = 1u << 7,
    STARCAL_CALIB_F_OUTLIERS_REJECTED = 1u << 8, /**< informational, does not gate */
    STARCAL_CALIB_F_GYRO_COV_EXCLUDED = 1u << 9  /**< informational: σ treats gyro as exact */
};
/** Flags that gate acceptance. */
#define STARCAL_CALIB_GATING_FLAGS 0xFFu
/** Number of flag bits. */
#define STARCAL_CALIB_NFLAGS 10

/** Pseudo-slot for the distortion group in sigma_too_high / outside_limits details. */
#define STARCAL_CALIB_DETAIL_DISTORTION 31u

/** One frame of input (48 bytes). */
typedef struct starcal_calib_frame {
    int64_t t_us;         /**< mid-exposure time [us], increasing */
    double q_gk_g0[4];    /**< q_{G_k G_0} = ΔC_G(0→k), unit (ignored by IAICM/BA/lab) */
    uint32_t first_obs;   /**< index of the frame's first star image in obs[] */
    uint16_t n_obs;       /**< its number of star images (contiguous) */
    uint8_t segment;      /**< ACFCM reference-attitude segment, 0..n_segments-1 */
    uint8_t reserved;     /**< 0 */
} starcal_calib_frame_t;

/** One star image (12 bytes): the shared starcal_obs_t, read in place from the window. */
typedef starcal_obs_t starcal_calib_obs_t;

/** Star direction callback: write u_I (ICRS unit vector, apparent: the direction the
 * sensor observes) of catalogue index `star` as seen in frame `frame` (index into
 * starcal_calib_data_t::frames), so that time-dependent corrections (aberration with a
 * varying velocity, refraction) can use the frame's time. */
typedef starcal_status_t (*starcal_calib_star_fn)(void *user, uint16_t star, uint32_t frame,
                                                  double u_i[3]);

/** Input views; all arrays are read in place and must stay valid until the solve ends. */
typedef struct starcal_calib_data {
    const starcal_calib_frame_t *frames; /**< n_frames frames, sorted by time */
    uint32_t n_frames;                   /**< 2..STARCAL_MAX_CALIB_FRAMES (lab: >= 8) */
    const starcal_calib_obs_t *obs;      /**< n_obs star images grouped by frame */
    uint32_t n_obs;                      /**< 1..STARCAL_MAX_LM_BLOCKS */
    const double (*u_i)[3];              /**< star directions by catalogue index, or NULL */
    uint32_t n_stars;                    /**< entries in u_i */
    starcal_calib_star_fn star_fn;       /**< used when u_i is NULL */
    void *star_user;                     /**< passed to star_fn */
    const double (*table_rad)[2];        /**< lab: (θ1, θ2) per frame [rad]; else NULL */
    uint32_t n_segments;                 /**< ACFCM segments 1..STARCAL_MAX_CALIB_SEGMENTS */
} starcal_calib_data_t;

/** An installable model: camera + mounting. */
typedef struct starcal_calib_model {
    starcal_camera_t camera; /**< detector geometry + intrinsics */
    double q_sg[4];          /**< mounting q_SG (lab: q_ST) */
} starcal_calib_model_t;

/** Configuration of one calibration run; starcal_calib_config_default() fills defaults. */
typedef struct starcal_calib_config {
    starcal_calib_method_t method;          /**< default ACFCM */
    starcal_calib_mounting_mode_t mounting_mode; /**< default ESTIMATE */
    double mounting_prior_sigma_rad;        /**< PRIOR mode, per axis, > 0; default 10" */
    uint8_t use_initial;                    /**< 1: start from `initial`, else the installed model */
    starcal_calib_model_t initial;          /**< initial camera and mounting when use_initial */
    uint8_t fix_intrinsic[7];               /**< 1: hold that intrinsic; default all 0 */
    double centroid_sigma_px;               /**< σ_c, (0, 10]; default 0.1 */
    double row_time_s;                      /**< rolling-shutter row time, >= 0; default 0 */
    uint8_t estimate_bias;                  /**< ACFCM: estimate the gyro bias; default 0 */
    double gyro_bias_sigma_rad_s;           /**< bias prior σ per axis, >= 0 (0.01°/h default) */
    double gyro_arw_rad_rts;                /**< ARW [rad/sqrt(s)], >= 0 (0.003°/sqrt(h)) */
    uint8_t estimate_time_offset;           /**< ACFCM: estimate the time offset; default 0 */
    double time_offset_s;                   /**< initial/fixed time offset [s]; default 0 */
    double time_offset_sigma_s;             /**< its prior σ (0 = none); default 0 */
    uint8_t gyro_cov;                       /**< ACFCM: add gyro noise to σ; default 1 */
    uint8_t gyro_map;                       /**< ACFCM: gyro-noise-aware MAP mode (issue #11,
                                                 starcal_acfn.h): per-frame corrections under
                                                 the ARW prior, bias estimated with its prior;
                                                 needs gyro_arw_rad_rts > 0 and
                                                 gyro_bias_sigma_rad_s > 0; default 0 */
    double gyro_mismatch_ratio;             /**< gyro_map: gyro_noise_mismatch when the
                                                 increment χ²/dof is above this, > 1; default 4 */
    double gyro_map_sigma2;                 /**< gyro_map: σ̂² of the covariance, >= 0; 0 = from
                                                 the residuals (default); 1 = the Cramér–Rao
                                                 bound at the stated noise */
    starcal_lm_options_t lm;                /**< solver options (starcal_lm_options_default) */
    uint8_t no_coarse;                      /**< ACFCM: 1 = no coarse stage; default 0: with at
                                                 least 2 STARCAL_CALIB_COARSE_MIN_OBS star
                                                 images the LM's pass 0 runs on every S-th
                                                 frame of each segment (S = n_obs /
                                                 STARCAL_CALIB_COARSE_MIN_OBS, at most
                                                 STARCAL_CALIB_COARSE_MAX_STRIDE) and the
                                                 solve then finishes on all star images
                                                 (starcal_lm_problem_t.coarse): same minimum,
                                                 fewer full sweeps */
    /* gates */
    double residual_factor;                 /**< default 2.0 */
    double residual_floor_px;               /**< default 0.02 */
    double sigma_pp_max_px;                 /**< default 3 */
    double sigma_f_max_mm;                  /**< default 0.01 */
    double dist_corner_max_px;              /**< default 1 */
    double f_ratio_limits[2];               /**< default {0.9, 1.1} of the initial f */
    double dist_limit_px;                   /**< default 100 */
    double cond_max;                        /**< default 1e9 (paper scenario: 1.7e6 with the mounting free, < 1e3 fixed; benchmarks/calib/RESULTS.md) */
    double min_rotation_rad;                /**< default 10° */
    double prescreen_px;                    /**< drop star images further than this from the
                                                 per-frame attitude fit with the initial
                                                 camera (gross misidentifications), > 0;
                                                 0 = off; default 20 px */
} starcal_calib_config_t;

/** Result: everything CONVENTIONS §6's report needs. */
typedef struct starcal_calib_result_s {
    starcal_calib_method_t method;
    starcal_calib_mounting_mode_t mounting_mode;
    starcal_calib_outcome_t status;
    starcal_lm_stop_t lm_stop;
    starcal_camera_t camera;            /**< calibrated camera */
    double sigma[7];                    /**< 1σ of (cx, cy, f, q1, q2, p1, p2), incl. gyro noise */
    double sigma_plain[7];              /**< 1σ without the gyro-noise term */
    double q_sg[4];                     /**< mounting (input value when fixed) */
    double mounting_sigma_rad[3];       /**< 1σ of the rotation-vector error in S; 0 if fixed */
    double gyro_bias_rad_s[3];          /**< estimated (or 0) */
    double gyro_bias_sigma_rad_s[3];
    double time_offset_s, time_offset_sigma_s;
    double q_si_ref[STARCAL_MAX_CALIB_SEGMENTS][4]; /**< ACFCM reference attitudes */
    double lab_beta_gamma_rad[2];       /**< lab collimator direction */
    double residual_rms_px[2];          /**< [u, v] RMS of the used star images (IAICM: refit) */
    double refit_rms_px;                /**< per-frame attitude refit RMS, new camera */
    double refit_rms_installed_px;      /**< same with the installed camera */
    uint32_t stars_used, frames_used, iterations;
    uint32_t outliers_rejected;
    double condition_number;
    double rotation_extent_rad[3];      /**< principal extents of the gyro rotation (desc.) */
    uint32_t flags;                     /**< STARCAL_CALIB_F_* */
    uint32_t sigma_too_high_mask;       /**< bit = slot (bit 31 = distortion) */
    uint32_t outside_limits_mask;       /**< bit = slot (bit 31 = distortion) */
    uint32_t weak_slot;                 /**< weakly_observable detail */
    uint8_t accepted;                   /**< 1 exactly when no gating flag is set */
    uint8_t gyro_cov_included;          /**< 1 when sigma includes the gyro-noise term */
    uint32_t n_est;                     /**< estimated parameters */
    uint8_t est_slot[STARCAL_MAX_LM_PARAMS];     /**< slot of each estimated parameter */
    double correlation[STARCAL_MAX_LM_PARAMS][STARCAL_MAX_LM_PARAMS]; /**< in est_slot order */
    double dist_corner_sigma_px;        /**< 1σ distortion displacement at the worst corner */
    uint8_t gyro_map;                   /**< 1: solved in the gyro-noise-aware MAP mode */
    uint8_t gyro_noise_mismatch;        /**< gyro_map, non-gating: increment χ²/dof above
                                             gyro_mismatch_ratio (stated ARW too small) */
    double residual_chi2_dof;           /**< gyro_map: Σ|r|²/(rows − free parameters) */
    double increment_chi2_dof;          /**< gyro_map: Σ|δ_k − δ_{k−1}|²/q_k / (3 links) */
} starcal_calib_result_t;

/** Smallest relative decrease of the refit RMS that counts as an improvement (the
 * no_improvement gate): far above the numerical spread of two refits of one camera
 * (~1e-8), far below any calibration change that matters. */
#define STARCAL_CALIB_IMPROVEMENT_MIN_REL 1e-6

/** Star images per coarse-stage subset (see starcal_calib_config_t.no_coarse). */
#define STARCAL_CALIB_COARSE_MIN_OBS 1500u
/** Largest frame stride of the coarse stage. */
#define STARCAL_CALIB_COARSE_MAX_STRIDE 16u
/** Runs of the coarse stage: one per chosen frame (stride >= 2). */
#define STARCAL_CALIB_COARSE_MAX_RUNS (STARCAL_MAX_CALIB_FRAMES / 2u + STARCAL_MAX_CALIB_SEGMENTS)

/** Stars per frame used by IAICM (2n-3 angles fit one LM block). */
#define STARCAL_CALIB_IAICM_MAX_STARS ((STARCAL_LM_MAX_BLOCK_ROWS + 3) / 2)

/** IAICM per-frame scratch (private). */
typedef struct starcal_calib_iaicm_scratch {
    uint32_t idx[STARCAL_CALIB_IAICM_MAX_STARS];
    double sdir[STARCAL_CALIB_IAICM_MAX_STARS][3];
    double vdir[STARCAL_CALIB_IAICM_MAX_STARS][3];
    double dsdt[STARCAL_CALIB_IAICM_MAX_STARS][3][7];
    double dsduv[STARCAL_CALIB_IAICM_MAX_STARS][3][2];
    double sw[STARCAL_CALIB_IAICM_MAX_STARS][3];
    double dsduvw[STARCAL_CALIB_IAICM_MAX_STARS][3][2];
} starcal_calib_iaicm_scratch_t;

/** Context (caller-owned; large: keep it static). Fields are private. */
typedef struct starcal_calib {
    uint32_t magic;
    uint32_t state;
    uint32_t phase;
    starcal_calib_model_t factory, previous, installed;
    uint8_t has_previous;
    starcal_calib_config_t cfg;
    starcal_calib_data_t data;
    starcal_calib_model_t init_model;
    int32_t slot_to_lm[STARCAL_CALIB_NSLOTS];
    uint8_t lm_to_slot[STARCAL_MAX_LM_PARAMS];
    uint32_t n_lm;
    uint32_t n_jd;                 /* free intrinsics: their slots and LM columns */
    uint8_t jd_slot[7];
    uint32_t jd_lm[7];
    double q_si_ref0[STARCAL_MAX_CALIB_SEGMENTS][4];
    double q_sg0[4];
    uint32_t seg_ref[STARCAL_MAX_CALIB_SEGMENTS];
    uint32_t cursor, cursor2;
    int32_t last_frame;
    uint32_t last_block;
    double x_cur[STARCAL_MAX_LM_PARAMS];
    double q_si[STARCAL_MAX_CALIB_FRAMES][4];   /* per-frame attitude (BA / refit) */
    double inst_ss[STARCAL_MAX_CALIB_FRAMES];   /* INIT refit: squared residuals [px²] */
    uint32_t inst_n[STARCAL_MAX_CALIB_FRAMES];  /* and star images (0: no refit) */
    uint8_t init_is_installed;                  /* INIT camera == installed camera */
    double a_k[STARCAL_MAX_CALIB_FRAMES][3][3]; /* bias integral A_k per frame */
    double w_k[STARCAL_MAX_CALIB_FRAMES][3];    /* frame rate in G_k [rad/s] */
    double post[64];
    double gyro_b[STARCAL_MAX_LM_PARAMS][3];    /* B_k of the current frame */
    double gyro_p[STARCAL_MAX_LM_PARAMS][3];    /* prefix sum P_{k-1} */
    double gyro_q[STARCAL_MAX_LM_PARAMS][3];    /* sum P dt */
    double gyro_r[STARCAL_MAX_LM_PARAMS][STARCAL_MAX_LM_PARAMS]; /* sum P P^T dt */
    double gyro_d[STARCAL_MAX_LM_PARAMS][3];    /* sum B_k A_k */
    double gyro_sdt;
    union {
        /* post sweep: the gyro term M; IAICM's LM: the angle covariance */
        double mwork[STARCAL_LM_MAX_BLOCK_ROWS * STARCAL_LM_MAX_BLOCK_ROWS];
        /* ACFCM's LM (until the post sweep): the coarse-stage frames' star images */
        starcal_lm_range_t coarse[STARCAL_CALIB_COARSE_MAX_RUNS];
    };
    double jwork[STARCAL_LM_MAX_BLOCK_ROWS][2 * STARCAL_LM_MAX_BLOCK_ROWS];
    uint8_t prescreen_bad[(STARCAL_MAX_LM_BLOCKS + 7) / 8]; /* gross outliers at init */
    uint32_t n_prescreen_bad;
    starcal_calib_iaicm_scratch_t iaicm;
    double scr_a[STARCAL_MAX_LM_PARAMS * STARCAL_MAX_LM_PARAMS];
    double scr_b[STARCAL_MAX_LM_PARAMS * STARCAL_MAX_LM_PARAMS];
    double scr_cov[STARCAL_MAX_LM_PARAMS][STARCAL_MAX_LM_PARAMS];
    double prep_x[STARCAL_MAX_LM_PARAMS]; /* parameters the model cache was built for */
    uint32_t prep_gen;
    uint32_t prep_sweep;          /* solver sweep the cache was last checked in */
    double prep_store[192];       /* model terms at prep_x (private layout) */
    double fcache_store[96];      /* frame-level model terms (private layout) */
    double chain_m[STARCAL_LM_FACT_CHAIN * STARCAL_MAX_LM_PARAMS]; /* frame chain in LM columns */
    uint32_t chain_stamp;         /* frame-cache stamp chain_m was built for */
    uint8_t iaicm_freeze;         /* debug: IAICM whitening at iaicm_wcam */
    starcal_camera_t iaicm_wcam;
    starcal_lm_t lm;
    starcal_acfn_t acfn;          /* gyro-noise-aware MAP solver (cfg.gyro_map) */
    const double *map_d;          /* δ_k to add to the gyro error while evaluating, or NULL */
    double map_dcache[3];         /* δ the frame cache was built with */
    starcal_calib_result_t res;
} starcal_calib_t;

/** Fill `cfg` with the documented defaults. */
void starcal_calib_config_default(starcal_calib_config_t *cfg);

/**
 * @brief Initialise the engine with the factory model, which also becomes the installed
 * model. Cannot half-succeed.
 * @param c context, non-NULL. @param factory valid camera (starcal_camera_params_check)
 * and unit q_sg.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NONFINITE, STARCAL_ERR_CAMERA_PARAMS,
 *         STARCAL_ERR_RANGE (q_sg not unit to 1e-6).
 */
STARCAL_WUR starcal_status_t starcal_calib_init(starcal_calib_t *c,
                                               const starcal_calib_model_t *factory);

/**
 * @brief Start a calibration run (state IDLE or DONE → RUNNING). Validates the
 * configuration and the data views (sizes, indices, contiguity) but does no O(n) work
 * beyond the frame table.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (a run is
 *         in progress), STARCAL_ERR_CONFIG, STARCAL_ERR_RANGE (bad index/size),
 *         STARCAL_ERR_CAPACITY (more frames/parameters than the capacities).
 */
STARCAL_WUR starcal_status_t starcal_calib_start(starcal_calib_t *c,
                                                const starcal_calib_config_t *cfg,
                                                const starcal_calib_data_t *data);

/**
 * @brief Advance the run by at most `max_obs` star-image evaluations.
 * @return STARCAL_IN_PROGRESS, STARCAL_OK (run finished, result ready — its status may
 *         still be max_iterations/diverged/failed), STARCAL_ERR_NULL, STARCAL_ERR_RANGE
 *         (max_obs 0), STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE (no run in progress), or
 *         a star-callback error (run then finished with status failed).
 */
STARCAL_WUR starcal_status_t starcal_calib_step(starcal_calib_t *c, uint32_t max_obs);

/** @brief Abort a run in progress (RUNNING → IDLE). @return OK, NULL, NOT_INIT, STATE. */
STARCAL_WUR starcal_status_t starcal_calib_abort(starcal_calib_t *c);

/**
 * @brief The finished run's result.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_CALIB_NOT_READY.
 */
STARCAL_WUR starcal_status_t starcal_calib_result(const starcal_calib_t *c,
                                                 starcal_calib_result_t *out);

/**
 * @brief Install the finished run's camera and mounting if no gating flag is set; the
 * installed model becomes the previous one. A result can be accepted once.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT,
 *         STARCAL_ERR_CALIB_NOT_READY (no finished, unconsumed result),
 *         STARCAL_ERR_CALIB_REJECTED (a gate failed; installed model unchanged).
 */
STARCAL_WUR starcal_status_t starcal_calib_accept(starcal_calib_t *c);

/** Which stored model to restore. */
typedef enum starcal_calib_restore_which {
    STARCAL_CALIB_RESTORE_FACTORY = 0,
    STARCAL_CALIB_RESTORE_PREVIOUS = 1
} starcal_calib_restore_which_t;

/**
 * @brief Re-install the factory or the previously accepted model (not while RUNNING).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE,
 *         STARCAL_ERR_RANGE (unknown which), STARCAL_ERR_CALIB_NOT_READY (no previous).
 */
STARCAL_WUR starcal_status_t starcal_calib_restore(starcal_calib_t *c,
                                                  starcal_calib_restore_which_t which);

/** @brief Copy the installed model. @return STARCAL_OK, NULL, NOT_INIT. */
STARCAL_WUR starcal_status_t starcal_calib_installed(const starcal_calib_t *c,
                                                    starcal_calib_model_t *out);

/** Size in bytes of the serialised model blob. */
#define STARCAL_CALIB_BLOB_SIZE 124u

/**
 * @brief Serialise the installed model: magic "SCAL", version 1, W, H, pitch, the 7
 * intrinsics, q_SG (little-endian IEEE doubles), CRC-32 (IEEE 802.3) of the preceding
 * bytes.
 * @param buf output of at least STARCAL_CALIB_BLOB_SIZE bytes. @param cap its size.
 * @param len output: bytes written.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_CAPACITY.
 */
STARCAL_WUR starcal_status_t starcal_calib_save(const starcal_calib_t *c, uint8_t *buf,
                                               size_t cap, size_t *len);

/**
 * @brief Restore an installed model from a blob (not while RUNNING). On any error the
 * installed model is unchanged (the caller's fallback is the factory model already in
 * place after init).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE,
 *         STARCAL_ERR_CALIB_BLOB (wrong size, magic, version, CRC, or invalid content).
 */
STARCAL_WUR starcal_status_t starcal_calib_load(starcal_calib_t *c, const uint8_t *buf,
                                               size_t len);

/**
 * @brief Test/tool hook: evaluate LM block `b` (a star image; IAICM: a frame) of the
 * running or finished solve at LM parameter vector `x` (n_lm values in est order). For
 * bundle adjustment the stored per-frame attitude is used as is (no refit), so the
 * Jacobian is the partial one; for IAICM the whitening is held at the parameters of the
 * last call with want_j = 1 (the LM treats it as fixed within a linearisation).
 * Allowed once the LM phase has begun.
 * @param n_lm output: number of LM parameters (may be NULL).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE,
 *         STARCAL_ERR_RANGE (b out of range), or the star callback's status.
 */
STARCAL_WUR starcal_status_t starcal_calib_debug_eval(starcal_calib_t *c, uint32_t b,
                                                     const double *x, int want_j,
                                                     starcal_lm_block_t *out, uint32_t *n_lm);

/**
 * @brief Test/tool hook: the LM parameter vector at the start of the LM phase (x0) and
 * the slot of each entry. @param x output of STARCAL_MAX_LM_PARAMS doubles.
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NOT_INIT, STARCAL_ERR_STATE.
 */
STARCAL_WUR starcal_status_t starcal_calib_debug_x0(const starcal_calib_t *c, double *x, uint8_t *slots,
                                   uint32_t *n_lm);

/** @return the CONVENTIONS §6 name of flag bit `bit` ("insufficient_rotation", ...), or "". */
const char *starcal_calib_flag_name(uint32_t bit);
/** @return a one-line reason in words for a gating flag bit, or "". */
const char *starcal_calib_flag_reason(uint32_t bit);
/** @return the name of a parameter slot for a method ("cx", "f_mm", "mount_x", "att0_y",
 * lab "beta"/"gamma", STARCAL_CALIB_DETAIL_DISTORTION "distortion"), or "". */
const char *starcal_calib_slot_name(starcal_calib_method_t method, uint32_t slot);
/** @return the report name of a method ("acfcm", "iaicm", "lab", "ba"). */
const char *starcal_calib_method_name(starcal_calib_method_t m);
/** @return "fixed", "estimate" or "prior". */
const char *starcal_calib_mounting_mode_name(starcal_calib_mounting_mode_t m);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_CALIB_H */
