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

#endif /* STARCAL_CONFIG_H */
