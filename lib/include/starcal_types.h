/**
 * @file starcal_types.h
 * @brief Small data types shared by several pipeline stages.
 */
#ifndef STARCAL_TYPES_H
#define STARCAL_TYPES_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Spot flags (bit set in starcal_spot_t::flags). */
#define STARCAL_SPOT_SATURATED 0x0001u  /**< at least one pixel at full scale */
#define STARCAL_SPOT_EDGE 0x0002u       /**< touches the detector border */
#define STARCAL_SPOT_BLENDED 0x0004u    /**< more than one peak: possibly two stars */
#define STARCAL_SPOT_TOO_SMALL 0x0008u  /**< fewer pixels than the configured minimum */
#define STARCAL_SPOT_TOO_LARGE 0x0010u  /**< more pixels than the configured maximum */
#define STARCAL_SPOT_FALLBACK 0x0020u   /**< sub-pixel refinement failed: plainer method used */
#define STARCAL_SPOT_DEFECT 0x0040u     /**< a hot pixel / cosmic hit on the spot was excluded */

/**
 * One measured star spot: output of centroiding, input of identification. Positions are
 * in CONVENTIONS §3 pixel coordinates (centre of the top-left pixel is (0, 0)).
 */
typedef struct starcal_spot {
    double u_px;    /**< column of the centroid [px] */
    double v_px;    /**< row of the centroid [px] */
    float flux;     /**< flux above background [ADU, or file units]; >= 0, brighter is larger */
    float peak;     /**< peak pixel above background [ADU]; 0 when unknown */
    uint16_t n_pix; /**< pixels in the spot; 0 when unknown */
    uint16_t flags; /**< STARCAL_SPOT_* bits */
} starcal_spot_t;

/**
 * One identified star image in a correlation window (12 bytes): the measured spot and
 * the catalogue star it was identified as. The window stores these and the calibration
 * reads them in place, so both modules share this one type.
 */
typedef struct starcal_obs {
    float u_px;     /**< column [px] (CONVENTIONS §3; float: 6.1e-5 px below 1024 px) */
    float v_px;     /**< row [px] */
    uint16_t star;  /**< catalogue index of the identified star (lab: ignored) */
    uint16_t frame; /**< frame index within the window */
} starcal_obs_t;

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_TYPES_H */
