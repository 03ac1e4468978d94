/**
 * @file starcal_config.h
 * @brief Compile-time capacities. Each is a default that a user config header can
 * override: define `STARCAL_USER_CONFIG` as `"my_config.h"` (or `<...>`) and define the
 * macros there. Every value is checked below.
 */
#ifndef STARCAL_CONFIG_H
#define STARCAL_CONFIG_H

#ifdef STARCAL_USER_CONFIG
#include STARCAL_USER_CONFIG
#endif

/** Largest dense matrix dimension handled by the math kernels (LM parameter count). */
#ifndef STARCAL_MAX_DENSE
#define STARCAL_MAX_DENSE 24
#endif

#if STARCAL_MAX_DENSE < 4 || STARCAL_MAX_DENSE > 64
#error "STARCAL_MAX_DENSE must be in 4..64"
#endif


/* ---- gyro and correlation window (lib/gyro.c, lib/window.c) ----------------------- */
/** Frames one correlation window holds (2500 = 500 s at 5 Hz); 2..65535 (the frame index
 * of an observation is 16 bit). 48 bytes each. */
#ifndef STARCAL_MAX_WINDOW_FRAMES
#define STARCAL_MAX_WINDOW_FRAMES 2500
#endif

/** Star images (observations) one window holds (15 per frame at default); 1..2^31.
 * 12 bytes each. */
#ifndef STARCAL_MAX_WINDOW_OBS
#define STARCAL_MAX_WINDOW_OBS 37500
#endif

/** Gyro samples kept for queries (64 bytes each; 128 = 1.28 s at 100 Hz): a frame's
 * attitude can be asked for while its time is within the newest HISTORY - stencil/2 + 1
 * samples (126 at the default stencil 6); 16..65536. */
#ifndef STARCAL_GYRO_HISTORY
#define STARCAL_GYRO_HISTORY 128
#endif

#if STARCAL_GYRO_HISTORY < 16 || STARCAL_GYRO_HISTORY > 65536
#error "STARCAL_GYRO_HISTORY must be in 16..65536"
#endif
#if STARCAL_MAX_WINDOW_FRAMES < 2 || STARCAL_MAX_WINDOW_FRAMES > 65535
#error "STARCAL_MAX_WINDOW_FRAMES must be in 2..65535"
#endif
#if STARCAL_MAX_WINDOW_OBS < 1 || STARCAL_MAX_WINDOW_OBS > 2147483647
#error "STARCAL_MAX_WINDOW_OBS must be in 1..2^31-1"
#endif

/* ---- centroid ----------------------------------------------------------------------
 * Working memory of starcal_centroid_ctx_t. RAM at the defaults is reported by
 * starcal_centroid_context_bytes() (benchmarks/centroid/RESULTS.md). */
/** Spots kept per frame (brightest first); also the most identification receives. */
#ifndef STARCAL_MAX_SPOTS
#define STARCAL_MAX_SPOTS 128
#endif
/** Region labels alive at once (regions crossing one row plus merges in that row). */
#ifndef STARCAL_CENTROID_MAX_LABELS
#define STARCAL_CENTROID_MAX_LABELS 512
#endif
/** Runs of above-threshold pixels in one row. */
#ifndef STARCAL_CENTROID_MAX_RUNS
#define STARCAL_CENTROID_MAX_RUNS 1024
#endif
/** Largest spot in on-pixels (larger regions are rejected as too large). */
#ifndef STARCAL_CENTROID_MAX_SPOT_PIXELS
#define STARCAL_CENTROID_MAX_SPOT_PIXELS 4096
#endif
/** Rejected candidates stored per frame (all are counted). */
#ifndef STARCAL_CENTROID_MAX_REJECTED
#define STARCAL_CENTROID_MAX_REJECTED 256
#endif
/** Background tiles per frame (tiles_x * tiles_y). */
#ifndef STARCAL_CENTROID_MAX_TILES
#define STARCAL_CENTROID_MAX_TILES 1024
#endif
/** Background samples per tile ((tile_px / sample_step_px)^2). */
#ifndef STARCAL_CENTROID_MAX_TILE_SAMPLES
#define STARCAL_CENTROID_MAX_TILE_SAMPLES 1024
#endif
/** Largest frame width or height [px]. */
#ifndef STARCAL_CENTROID_MAX_DIM
#define STARCAL_CENTROID_MAX_DIM 4096
#endif
/** Largest centroid fragment-joining gap, starcal_centroid_config_t::join_gap_px [px]. */
#ifndef STARCAL_CENTROID_MAX_JOIN_GAP
#define STARCAL_CENTROID_MAX_JOIN_GAP 16
#endif
/** Largest half-size of the refinement window [px] (window 2h+1 square). */
#ifndef STARCAL_CENTROID_MAX_FIT_HALF
#define STARCAL_CENTROID_MAX_FIT_HALF 12
#endif

#if STARCAL_MAX_SPOTS < 1 || STARCAL_MAX_SPOTS > 4096
#error "STARCAL_MAX_SPOTS must be in 1..4096"
#endif
#if STARCAL_CENTROID_MAX_LABELS < 4 || STARCAL_CENTROID_MAX_LABELS > 65535
#error "STARCAL_CENTROID_MAX_LABELS must be in 4..65535"
#endif
#if STARCAL_CENTROID_MAX_RUNS < 2 || STARCAL_CENTROID_MAX_RUNS > 32768
#error "STARCAL_CENTROID_MAX_RUNS must be in 2..32768"
#endif
#if STARCAL_CENTROID_MAX_SPOT_PIXELS < 1 || STARCAL_CENTROID_MAX_SPOT_PIXELS > 16777216
#error "STARCAL_CENTROID_MAX_SPOT_PIXELS must be in 1..2^24"
#endif
#if STARCAL_CENTROID_MAX_REJECTED < 1 || STARCAL_CENTROID_MAX_REJECTED > 65535
#error "STARCAL_CENTROID_MAX_REJECTED must be in 1..65535"
#endif
#if STARCAL_CENTROID_MAX_TILES < 1 || STARCAL_CENTROID_MAX_TILES > 65536
#error "STARCAL_CENTROID_MAX_TILES must be in 1..65536"
#endif
#if STARCAL_CENTROID_MAX_TILE_SAMPLES < 16 || STARCAL_CENTROID_MAX_TILE_SAMPLES > 65536
#error "STARCAL_CENTROID_MAX_TILE_SAMPLES must be in 16..65536"
#endif
#if STARCAL_CENTROID_MAX_DIM < 16 || STARCAL_CENTROID_MAX_DIM > 65535
#error "STARCAL_CENTROID_MAX_DIM must be in 16..65535"
#endif
#if STARCAL_CENTROID_MAX_FIT_HALF < 2 || STARCAL_CENTROID_MAX_FIT_HALF > 32
#error "STARCAL_CENTROID_MAX_FIT_HALF must be in 2..32"
#endif

/* ---- identify (lib/identify) --------------------------------------------------------
 * Capacities of starcal_identify_t. Its size grows with PAIRS (12 bytes per pair) and
 * STARS (2 bytes per catalogue star). */
/** Spots per frame that identification accepts. */
#ifndef STARCAL_MAX_IDENTIFY_SPOTS
#define STARCAL_MAX_IDENTIFY_SPOTS 64
#endif
/** Brightest spots that lost-in-space forms triangles from. */
#ifndef STARCAL_MAX_IDENTIFY_LIS_SPOTS
#define STARCAL_MAX_IDENTIFY_LIS_SPOTS 16
#endif
/** Catalogue stars in one field (cone search result). */
#ifndef STARCAL_MAX_IDENTIFY_FIELD
#define STARCAL_MAX_IDENTIFY_FIELD 256
#endif
/** Catalogue pairs per pair-angle window (one side of a spot triangle). */
#ifndef STARCAL_MAX_IDENTIFY_PAIRS
#define STARCAL_MAX_IDENTIFY_PAIRS 16384
#endif
/** Catalogue stars (indexes are uint16_t). 32768 holds Hipparcos-2 to Hp 7.8, which a
 * 5-6 degree field needs for a dozen stars in the field (catgen mag_limit_for_field). */
#ifndef STARCAL_MAX_IDENTIFY_STARS
#define STARCAL_MAX_IDENTIFY_STARS 32768
#endif
/** Candidate star triangles kept per spot triangle. */
#ifndef STARCAL_MAX_IDENTIFY_CANDIDATES
#define STARCAL_MAX_IDENTIFY_CANDIDATES 1024
#endif

#if STARCAL_MAX_IDENTIFY_SPOTS < 3 || STARCAL_MAX_IDENTIFY_SPOTS > 1024
#error "STARCAL_MAX_IDENTIFY_SPOTS must be in 3..1024"
#endif
#if STARCAL_MAX_IDENTIFY_LIS_SPOTS < 3 || STARCAL_MAX_IDENTIFY_LIS_SPOTS > STARCAL_MAX_IDENTIFY_SPOTS
#error "STARCAL_MAX_IDENTIFY_LIS_SPOTS must be in 3..STARCAL_MAX_IDENTIFY_SPOTS"
#endif
#if STARCAL_MAX_IDENTIFY_LIS_SPOTS > 64
#error "STARCAL_MAX_IDENTIFY_LIS_SPOTS must be at most 64 (uint8 triangle indices, n^2 and n^3/6 tables in the context)"
#endif
#if STARCAL_MAX_IDENTIFY_FIELD < 8 || STARCAL_MAX_IDENTIFY_FIELD > 4096
#error "STARCAL_MAX_IDENTIFY_FIELD must be in 8..4096"
#endif
#if STARCAL_MAX_IDENTIFY_PAIRS < 64 || STARCAL_MAX_IDENTIFY_PAIRS > 32767
#error "STARCAL_MAX_IDENTIFY_PAIRS must be in 64..32767 (join links are uint16_t)"
#endif
#if STARCAL_MAX_IDENTIFY_STARS < 3 || STARCAL_MAX_IDENTIFY_STARS > 65535
#error "STARCAL_MAX_IDENTIFY_STARS must be in 3..65535"
#endif
#if STARCAL_MAX_IDENTIFY_CANDIDATES < 1 || STARCAL_MAX_IDENTIFY_CANDIDATES > 4096
#error "STARCAL_MAX_IDENTIFY_CANDIDATES must be in 1..4096"
#endif

/* ---- lm: Levenberg-Marquardt solver ------------------------------------------------- */
/** Largest number of LM parameters (intrinsics + attitudes + mounting + gyro terms). */
#ifndef STARCAL_MAX_LM_PARAMS
#define STARCAL_MAX_LM_PARAMS 24
#endif
/** Largest number of residual rows in one LM block (IAICM: 2n-3 angles of an n-star frame). */
#ifndef STARCAL_LM_MAX_BLOCK_ROWS
#define STARCAL_LM_MAX_BLOCK_ROWS 64
#endif
/** Largest number of local (Schur-eliminated) parameters per block group. */
#ifndef STARCAL_LM_MAX_LOCAL
#define STARCAL_LM_MAX_LOCAL 6
#endif
/** Largest number of LM blocks (star images) in one solve; sets the rejection bitmap. */
#ifndef STARCAL_MAX_LM_BLOCKS
#define STARCAL_MAX_LM_BLOCKS 65535
#endif
/** Bins of the histogram median that gives the robust scale (1.4826 MAD). */
#ifndef STARCAL_LM_HIST_BINS
#define STARCAL_LM_HIST_BINS 1024
#endif

#if STARCAL_MAX_LM_PARAMS < 4 || STARCAL_MAX_LM_PARAMS > STARCAL_MAX_DENSE
#error "STARCAL_MAX_LM_PARAMS must be in 4..STARCAL_MAX_DENSE"
#endif
#if STARCAL_LM_MAX_BLOCK_ROWS < 2 || STARCAL_LM_MAX_BLOCK_ROWS > 1024
#error "STARCAL_LM_MAX_BLOCK_ROWS must be in 2..1024"
#endif
#if STARCAL_LM_MAX_LOCAL < 3 || STARCAL_LM_MAX_LOCAL > 12
#error "STARCAL_LM_MAX_LOCAL must be in 3..12"
#endif
#if STARCAL_MAX_LM_BLOCKS < 16 || STARCAL_MAX_LM_BLOCKS > 1048576
#error "STARCAL_MAX_LM_BLOCKS must be in 16..1048576"
#endif
#if STARCAL_LM_HIST_BINS < 64 || STARCAL_LM_HIST_BINS > 65536
#error "STARCAL_LM_HIST_BINS must be in 64..65536"
#endif

/* ---- calib: calibration engine ----------------------------------------------------- */
/** Largest number of frames in one calibration (per-frame state: 160 bytes each).
 * Default: the window's frame capacity, so a full correlation window (500 s at 5 Hz) is
 * solved whole (400 KB of solver state at 2500 frames); a smaller value makes the
 * on-board pipeline use the window's first frames and flag window_truncated. */
#ifndef STARCAL_MAX_CALIB_FRAMES
#define STARCAL_MAX_CALIB_FRAMES STARCAL_MAX_WINDOW_FRAMES
#endif
/** Largest number of window segments (each with its own reference attitude). */
#ifndef STARCAL_MAX_CALIB_SEGMENTS
#define STARCAL_MAX_CALIB_SEGMENTS 3
#endif

#if STARCAL_MAX_CALIB_FRAMES < 4 || STARCAL_MAX_CALIB_FRAMES > 65535
#error "STARCAL_MAX_CALIB_FRAMES must be in 4..65535"
#endif
#if STARCAL_MAX_CALIB_SEGMENTS < 1 || STARCAL_MAX_CALIB_SEGMENTS > 16
#error "STARCAL_MAX_CALIB_SEGMENTS must be in 1..16"
#endif

#endif /* STARCAL_CONFIG_H */
