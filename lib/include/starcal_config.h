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
/** Largest number of frames in one calibration (per-frame state: 160 bytes each). */
#ifndef STARCAL_MAX_CALIB_FRAMES
#define STARCAL_MAX_CALIB_FRAMES 1024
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
