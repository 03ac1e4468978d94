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

#endif /* STARCAL_CONFIG_H */
