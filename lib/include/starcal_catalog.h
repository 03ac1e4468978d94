/**
 * @file starcal_catalog.h
 * @brief Onboard star catalogue: read-in-place view of a catalogue blob (layout in
 * starcal_catalog_format.h), star lookup, cone search, star-pair range search; and the
 * apparent-direction corrections (stellar aberration, atmospheric refraction, local
 * zenith) of CONVENTIONS §5.
 *
 * Usage:
 * @code
 *   static starcal_catalog_t cat;
 *   if (starcal_catalog_init(&cat, blob, blob_len) != STARCAL_OK) { ... reject blob ... }
 *   uint16_t idx[64]; size_t n;
 *   starcal_status_t st = starcal_catalog_cone(&cat, boresight_i, 0.13, idx, 64, &n);
 * @endcode
 *
 * Stars are addressed by a uint16_t catalogue index 0..star_count-1, brightest first.
 * The context only points into the blob: the blob must stay valid and unchanged while the
 * context is used. No function allocates; every loop is bounded by counts validated at
 * init. All functions are re-entrant; a context is read-only after init, so several tasks
 * may query one context concurrently.
 */
#ifndef STARCAL_CATALOG_H
#define STARCAL_CATALOG_H

#include <stddef.h>
#include <stdint.h>

#include "starcal_catalog_format.h"
#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Catalogue context: a validated view of one blob. Fields are private. */
typedef struct starcal_catalog {
    const uint8_t *blob;      /**< start of the blob (not owned) */
    uint32_t size;            /**< blob size [bytes] */
    uint32_t star_count;      /**< N */
    uint32_t band_count;      /**< B */
    uint32_t cell_count;      /**< C */
    uint32_t pair_count;      /**< P */
    uint32_t kvec_bins;       /**< K */
    uint32_t close_rule;      /**< STARCAL_CATALOG_RULE_* */
    uint32_t off_stars;       /**< section offsets [bytes] */
    uint32_t off_hip_order;
    uint32_t off_bands;
    uint32_t off_cell_start;
    uint32_t off_cell_members;
    uint32_t off_pairs;
    uint32_t off_kvec;
    uint32_t kvec_max_bin;
    double epoch_jyear;       /**< epoch of the directions [Julian year] */
    double mag_limit;         /**< magnitude limit [Hp mag] */
    double close_radius_rad;  /**< close-pair radius [rad] */
    double max_pair_angle_rad; /**< largest pair angle in the pair index [rad] */
    uint32_t valid;           /**< set by a successful init */
} starcal_catalog_t;

/** Summary of a catalogue (copy of header fields). */
typedef struct {
    uint32_t star_count;        /**< number of stars N */
    uint32_t pair_count;        /**< number of pairs P in the pair index */
    uint32_t cell_count;        /**< number of sky cells */
    uint32_t kvec_bins;         /**< number of k-vector bins */
    uint32_t close_rule;        /**< STARCAL_CATALOG_RULE_* */
    double epoch_jyear;         /**< epoch [Julian year] */
    double mag_limit;           /**< magnitude limit [Hp mag] */
    double close_radius_rad;    /**< close-pair radius [rad] */
    double max_pair_angle_rad;  /**< maximum pair angle [rad] */
} starcal_catalog_info_t;

/** One catalogue star. */
typedef struct {
    double u_i[3];   /**< unit vector, ICRS, at the catalogue epoch (no aberration) */
    uint32_t hip;    /**< Hipparcos number (brightest member if merged) */
    float mag;       /**< Hp magnitude [mag] (combined if merged) */
    uint16_t flags;  /**< STARCAL_CATALOG_STAR_* */
} starcal_catalog_star_t;

/** A star pair of the pair index: catalogue indices with a < b. */
typedef struct {
    uint16_t a; /**< first star (smaller index) */
    uint16_t b; /**< second star */
} starcal_catalog_pair_t;

/**
 * @brief Validates a blob and makes the context a view of it.
 *
 * Checks, in order: the magic, the format version, header size, that the total size
 * equals @p len, the CRC-32 over the whole blob, and then every section (in bounds,
 * non-overlapping with the header and CRC, counts within limits, monotone cell starts and
 * k-vector, every stored index < star count), so that no later query can read outside
 * the blob. Cost: one pass over the blob (CRC) plus one over the index sections.
 * On any failure the context is zeroed (not usable) and nothing of the blob is trusted.
 *
 * @param cat  context to fill; not NULL.
 * @param blob catalogue bytes, any alignment; not NULL; must outlive the context.
 * @param len  number of bytes at @p blob.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_CATALOG_SIZE (len too small, or not
 *   the size in the header, or a section out of bounds/inconsistent);
 *   STARCAL_ERR_CATALOG_MAGIC; STARCAL_ERR_CATALOG_VERSION; STARCAL_ERR_CATALOG_CRC;
 *   STARCAL_ERR_CATALOG_CORRUPT (CRC correct but content inconsistent).
 */
STARCAL_WUR starcal_status_t starcal_catalog_init(starcal_catalog_t *cat, const uint8_t *blob,
                                                 size_t len);

/**
 * @brief Header summary.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT.
 */
STARCAL_WUR starcal_status_t starcal_catalog_info(const starcal_catalog_t *cat,
                                                 starcal_catalog_info_t *info);

/**
 * @brief Star by catalogue index.
 * @param index 0..star_count-1.
 * @param star  output; not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_RANGE (index).
 */
STARCAL_WUR starcal_status_t starcal_catalog_star(const starcal_catalog_t *cat, uint16_t index,
                                                 starcal_catalog_star_t *star);

/**
 * @brief Unit vector u_I (ICRS, epoch of the blob) of a star; the fast path of
 * starcal_catalog_star.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_catalog_unit(const starcal_catalog_t *cat, uint16_t index,
                                                 double u_i[3]);

/**
 * @brief Catalogue index of a Hipparcos number (binary search, O(log N)). A star merged
 * into another entry is found only under the entry's own (brightest) HIP.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT;
 *   STARCAL_ERR_CATALOG_NOT_FOUND (no entry with that HIP; *index untouched).
 */
STARCAL_WUR starcal_status_t starcal_catalog_find_hip(const starcal_catalog_t *cat, uint32_t hip,
                                                     uint16_t *index);

/**
 * @brief All stars within @p radius_rad of a direction, through the sky-cell index.
 *
 * A star s is returned exactly when dot(u_s, dir) >= cos(radius_rad), with
 * dir = @p u_i / |u_i|. Order: by sky cell, then catalogue index within a cell.
 * At most @p capacity indices are written; @p n_found receives the number of stars in
 * the cone even when that is larger than the capacity.
 *
 * @param u_i       cone axis, ICRS; any non-zero length; not NULL.
 * @param radius_rad cone half-angle [rad], 0..pi.
 * @param out       output star indices; may be NULL only if capacity is 0.
 * @param capacity  entries available at @p out.
 * @param n_found   number of stars in the cone; not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_NONFINITE;
 *   STARCAL_ERR_RANGE (radius); STARCAL_ERR_MATH_DEGENERATE (zero axis);
 *   STARCAL_ERR_CAPACITY (more than @p capacity stars: the first @p capacity found are
 *   in @p out, *n_found is the full count).
 */
STARCAL_WUR starcal_status_t starcal_catalog_cone(const starcal_catalog_t *cat,
                                                 const double u_i[3], double radius_rad,
                                                 uint16_t *out, size_t capacity,
                                                 size_t *n_found);

/**
 * @brief Range of the pair index holding every pair with min_rad <= angle <= max_rad,
 * via the k-vector (O(1) bin lookup plus a binary search inside two bins). The pairs
 * are then starcal_catalog_pair(cat, first + i) for i < count, in ascending angle.
 * The angle test is on dot products: cos(max_rad) <= dot(u_a, u_b) <= cos(min_rad).
 * Intervals reaching past the index's maximum pair angle are cut there.
 *
 * @param min_rad, max_rad [rad], 0 <= min_rad <= max_rad <= pi.
 * @param first  index of the first pair in range; not NULL.
 * @param count  number of pairs in range (0 if none); not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_NONFINITE;
 *   STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_catalog_pair_range(const starcal_catalog_t *cat,
                                                       double min_rad, double max_rad,
                                                       uint32_t *first, uint32_t *count);

/**
 * @brief Pair k of the pair index (ascending angle).
 * @param k     0..pair_count-1.
 * @param pair  output; not NULL.
 * @param cos_angle optional (may be NULL): dot product of the two unit vectors.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_catalog_pair(const starcal_catalog_t *cat, uint32_t k,
                                                 starcal_catalog_pair_t *pair,
                                                 double *cos_angle);

/**
 * @brief Direct read-only view of the star records' unit vectors, for hot loops that
 * cannot afford a call per star: star i's u_I is the three little-endian IEEE 754
 * doubles (x, y, z) at units + i * stride (the blob's own bytes; decode with any
 * alignment, e.g. byte by byte). Valid while the catalogue's blob is.
 * @param units   output: address of star 0's x; not NULL.
 * @param stride  output: bytes between consecutive stars; not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT. Re-entrant.
 */
STARCAL_WUR starcal_status_t starcal_catalog_star_view(const starcal_catalog_t *cat,
                                                      const uint8_t **units, size_t *stride);

/**
 * @brief Direct read-only view of the star records' magnitudes, the companion of
 * starcal_catalog_star_view: star i's magnitude in millimag is the little-endian int16 at
 * mags + i * stride, and (float)value * 0.001f is the mag starcal_catalog_star returns
 * (bit for bit). Valid while the catalogue's blob is.
 * @param mags    output: address of star 0's magnitude; not NULL.
 * @param stride  output: bytes between consecutive stars; not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT. Re-entrant.
 */
STARCAL_WUR starcal_status_t starcal_catalog_mag_view(const starcal_catalog_t *cat,
                                                     const uint8_t **mags, size_t *stride);

/**
 * @brief Pairs first .. first+n-1 of the pair index (ascending angle) into a caller
 * buffer: starcal_catalog_pair for a run of indices, without the per-pair call.
 * @param first  index of the first pair; first + n <= pair_count.
 * @param n      number of pairs to copy (0 allowed).
 * @param out    output, n entries; may be NULL only if n is 0.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT; STARCAL_ERR_RANGE (the run
 *   leaves the index; nothing written). Re-entrant; O(n).
 */
STARCAL_WUR starcal_status_t starcal_catalog_pair_block(const starcal_catalog_t *cat,
                                                       uint32_t first, uint32_t n,
                                                       starcal_catalog_pair_t *out);

/**
 * @brief Copies the pairs with min_rad <= angle <= max_rad into a caller buffer
 * (starcal_catalog_pair_range + starcal_catalog_pair).
 * @param out       output pairs; may be NULL only if capacity is 0.
 * @param capacity  entries available at @p out.
 * @param n_found   number of pairs in the interval (may exceed capacity); not NULL.
 * @return as starcal_catalog_pair_range, plus STARCAL_ERR_CAPACITY when more than
 *   @p capacity pairs are in range (the first @p capacity, in ascending angle, are written).
 */
STARCAL_WUR starcal_status_t starcal_catalog_pairs(const starcal_catalog_t *cat, double min_rad,
                                                  double max_rad, starcal_catalog_pair_t *out,
                                                  size_t capacity, size_t *n_found);

/**
 * @brief CRC-32 (IEEE 802.3: reflected polynomial 0xEDB88320, init 0xFFFFFFFF, final
 * xor 0xFFFFFFFF; CRC("123456789") = 0xCBF43926) as used by the blob.
 * @param data bytes; may be NULL only if len is 0. @return the CRC.
 */
uint32_t starcal_catalog_crc32(const uint8_t *data, size_t len);

/* ---- apparent directions (CONVENTIONS §5) ----------------------------------------- */

/** Speed of light [km/s]. */
#define STARCAL_C_KM_S 299792.458

/**
 * @brief Stellar aberration, exact special-relativistic form.
 *
 * For an observer moving with velocity v (ICRS, relative to the solar-system barycentre,
 * the frame of the catalogue), beta = v/c, gamma = 1/sqrt(1 - |beta|^2), the apparent
 * direction of a source at unit direction u is (e.g. Klioner 2003, AJ 125, 1580, eq. 61;
 * Explanatory Supplement 3rd ed. §7.2.3.3)
 *   u' = ( u/gamma + beta + (u.beta) beta / (1 + 1/gamma) ) / (1 + u.beta).
 * To first order: u' = u + beta - (u.beta) u (|error| <= |beta|^2 ~ 1e-8 rad in orbit).
 * The result is renormalised. Earth orbit: |v| ~ 30 km/s (20.5"), LEO adds ~ 7.5 km/s.
 *
 * @param u_i        source unit vector (normalised internally), ICRS; not NULL.
 * @param v_obs_km_s observer velocity [km/s], ICRS, |v| < c; not NULL.
 * @param u_app      apparent unit vector (may alias u_i); not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NONFINITE; STARCAL_ERR_RANGE
 *   (|v| >= c); STARCAL_ERR_MATH_DEGENERATE (zero u).
 */
STARCAL_WUR starcal_status_t starcal_catalog_aberrate(const double u_i[3],
                                                     const double v_obs_km_s[3],
                                                     double u_app[3]);

/** Observing site for ground (in-field) data. */
typedef struct starcal_site {
    double lat_rad;        /**< geodetic latitude [rad], -pi/2..pi/2 */
    double lon_rad;        /**< longitude, east positive [rad] */
    double height_m;       /**< height above the ellipsoid [m]; used only to estimate
                                the pressure when pressure_hpa is 0 */
    double pressure_hpa;   /**< air pressure at the site [hPa], 0 = unknown (then
                                1013.25 exp(-height_m / 8434 m)), else 100..1100 */
    double temperature_c;  /**< air temperature [deg C], -80..60 */
    double dut1_s;         /**< UT1 - UTC [s], |dut1| < 1; 0 if unknown (error <= 13.5") */
} starcal_site_t;

/**
 * @brief Local zenith (ellipsoid normal) of a site in ICRS at a UTC instant.
 *
 * Model: UT1 = UTC + dut1; Earth rotation angle (IERS Conventions 2010 eq. 5.15)
 *   ERA = 2 pi (0.7790572732640 + 1.00273781191135448 D_U), D_U = JD(UT1) - 2451545;
 * GMST = ERA + precession in RA (Capitaine et al. 2003, A&A 412, 567, eq. 42, IAU 2006);
 * zenith of date in the mean equator/equinox of date (cos lat cos(GMST+lon),
 * cos lat sin(GMST+lon), sin lat), rotated to J2000 by the transposed IAU 2006 precession
 * P = R3(-z_A) R2(theta_A) R3(-zeta_A) (Capitaine et al. 2003, eq. 40; t in Julian
 * centuries TT, TT - UTC taken as 69.184 s). Neglected: nutation (<= ~20"), frame bias
 * (0.02"), polar motion (< 0.5"), TT - UTC error. Accuracy ~20" in direction, which
 * changes the refraction at 45 deg elevation by < 0.02".
 *
 * @param site   site (lat, lon, dut1 used); not NULL.
 * @param jd_utc Julian date of the instant, UTC (e.g. 2461387.0 = 2026-12-12T12:00Z);
 *               2400000.5..2500000.
 * @param zenith_i output unit vector, ICRS; not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NONFINITE; STARCAL_ERR_RANGE.
 */
STARCAL_WUR starcal_status_t starcal_catalog_zenith(const starcal_site_t *site, double jd_utc,
                                                   double zenith_i[3]);

/**
 * @brief Atmospheric refraction R for a true (geometric) elevation, Saemundsson's formula
 * (Sky & Telescope 72, 70, 1986; Meeus, Astronomical Algorithms, 2nd ed., eq. 16.4)
 * with Meeus' zenith offset so that R(90 deg) = 0 and his pressure/temperature factor:
 *   R [arcmin] = (1.02 cot(h + 10.3/(h + 5.11)) + 0.0019279) (P/1010) (283/(273 + T)),
 * h in degrees. Consistent with Bennett's formula to ~5"; about 5 % above the Pulkovo
 * tables at mid elevations (60.9" vs 58.0" at 45 deg), an error nearly proportional to R
 * (see docs/catalog.md for what that means for a calibration).
 *
 * @param elev_true_rad true elevation [rad], -1 deg..90 deg.
 * @param pressure_hpa  [hPa], 100..1100.
 * @param temperature_c [deg C], -80..60.
 * @param refraction_rad output R >= 0 [rad] (the apparent elevation is h + R); not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NONFINITE; STARCAL_ERR_RANGE
 *   (elevation below -1 deg or other argument out of range).
 */
STARCAL_WUR starcal_status_t starcal_catalog_refraction(double elev_true_rad, double pressure_hpa,
                                                       double temperature_c,
                                                       double *refraction_rad);

/**
 * @brief Refracted (apparent) direction: u rotated towards the zenith, in the plane of u
 * and the zenith, by the Saemundsson refraction of its true elevation (see
 * starcal_catalog_refraction), with the site's pressure and temperature.
 *
 * @param site     site (pressure, temperature, height); not NULL.
 * @param zenith_i local zenith, ICRS unit vector (starcal_catalog_zenith); not NULL.
 * @param u_i      star direction (normalised internally), ICRS; not NULL.
 * @param u_app    refracted unit vector (may alias u_i); not NULL.
 * @param refraction_rad optional (may be NULL): the applied R [rad].
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NONFINITE; STARCAL_ERR_RANGE (site
 *   values out of range, or star below -1 deg elevation: not observable);
 *   STARCAL_ERR_MATH_DEGENERATE (zero vector).
 */
STARCAL_WUR starcal_status_t starcal_catalog_refract(const starcal_site_t *site,
                                                    const double zenith_i[3],
                                                    const double u_i[3], double u_app[3],
                                                    double *refraction_rad);

/** starcal_apparent_t::flags: apply stellar aberration from v_obs_km_s. */
#define STARCAL_APPARENT_ABERRATION 0x0001u
/** starcal_apparent_t::flags: apply refraction with site and zenith_i. */
#define STARCAL_APPARENT_REFRACTION 0x0002u

/** What turns a catalogue direction into the observed one (CONVENTIONS §5). */
typedef struct starcal_apparent {
    uint32_t flags;        /**< STARCAL_APPARENT_* bits; 0 = catalogue direction unchanged */
    double v_obs_km_s[3];  /**< observer velocity, ICRS [km/s] (ABERRATION) */
    starcal_site_t site;   /**< site (REFRACTION: pressure, temperature, height) */
    double zenith_i[3];    /**< local zenith, ICRS, at the frame time (REFRACTION), from
                                starcal_catalog_zenith */
} starcal_apparent_t;

/**
 * @brief Apparent direction of a catalogue star: aberration first (barycentric to the
 * observer's frame), then refraction of that direction (starcal_catalog_aberrate,
 * starcal_catalog_refract), as selected by @p cfg->flags.
 * @param cfg   corrections; not NULL.
 * @param u_i   catalogue direction, ICRS; not NULL.
 * @param u_app apparent unit vector (may alias u_i); not NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_CONFIG (unknown flag bits); any status
 *   of starcal_catalog_aberrate / starcal_catalog_refract.
 */
STARCAL_WUR starcal_status_t starcal_catalog_apparent(const starcal_apparent_t *cfg,
                                                     const double u_i[3], double u_app[3]);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_CATALOG_H */
