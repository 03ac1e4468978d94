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
/** Catalogue stars (indexes are uint16_t). */
#ifndef STARCAL_MAX_IDENTIFY_STARS
#define STARCAL_MAX_IDENTIFY_STARS 8192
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

#endif /* STARCAL_CONFIG_H */
