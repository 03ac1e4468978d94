/**
 * @file starcal_centroid.h
 * @brief Centroiding: star spots from a raw detector frame, in fixed memory.
 *
 * Pipeline of starcal_centroid_run(), all in the caller-owned context:
 * 1. Background and noise per tile of `tile_px` x `tile_px` pixels from a subsample
 *    (every `sample_step_px`-th pixel of every `sample_step_px`-th row): median and the
 *    15.87 / 84.13 % percentiles (exact order statistics, from a one-ADU histogram of the
 *    samples or by quickselect when they leave it), then one round of 3-sigma clipping
 *    about the median; the clipped mean is the background and the clipped standard
 *    deviation (corrected for the clipping) the noise.
 * 2. One pass over the rows: a pixel is "on" when it exceeds background + k·sigma of its
 *    tile (linearly interpolated between tile centres along v, integer compare per
 *    pixel, no division; stretches of off-pixels are skipped 16 at a time by a
 *    word-parallel compare when the threshold is below half scale). Runs of on-pixels are joined into 8-connected regions with a
 *    union-find over a bounded label pool; each region accumulates integer moments and
 *    is finished as soon as a row does not continue it, so label memory is bounded by
 *    the regions crossing one row, not by the frame.
 * 3. Each finished region is tested and either kept (brightest `STARCAL_MAX_SPOTS`) or
 *    recorded as rejected with a reason: too small, too large, faint (3x3 box not
 *    significant: a noise peak), hot pixel (sharp in both axes), cosmic ray (sharp
 *    across one axis), trail (elongated).
 * 3a. Optionally (`join_gap_px` > 0), kept regions whose bounding boxes come within that
 *    gap of each other are joined into one spot (fragments of one trailed image).
 * 4. Kept spots are refined by re-reading a small window of the frame: plain thresholded
 *    centre of gravity (baseline), adaptive Gaussian-windowed centre of gravity, or a
 *    weighted least-squares fit of a pixel-integrated Gaussian (default).
 *
 * Coordinates are CONVENTIONS §3: (u, v) = (column, row), the centre of the top-left
 * pixel is (0, 0). Re-entrant per context; a context is not shared between threads.
 * No allocation; the frame is read in place and never written.
 */
#ifndef STARCAL_CENTROID_H
#define STARCAL_CENTROID_H

#include <stdint.h>

#include "starcal_config.h"
#include "starcal_status.h"
#include "starcal_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @cond INTERNAL: nodes of the Gauss fit's erf table (x = 0, 1/32, ..., 6). */
#define STARCAL_CENTROID_ERF_NODES 193
/** @endcond */

/** Sub-pixel method used for the reported position of a spot. */
typedef enum starcal_centroid_method {
    STARCAL_CENTROID_MEAN = 0,     /**< thresholded intensity-weighted mean (baseline) */
    STARCAL_CENTROID_WINDOWED = 1, /**< adaptive Gaussian-windowed centre of gravity */
    STARCAL_CENTROID_GAUSS_FIT = 2 /**< weighted LS fit of a pixel-integrated Gaussian */
} starcal_centroid_method_t;

/** Why a candidate region was rejected (starcal_centroid_reject_t::reason). */
typedef enum starcal_centroid_reason {
    STARCAL_CENTROID_REJ_TOO_SMALL = 0, /**< fewer than `min_pixels` pixels */
    STARCAL_CENTROID_REJ_TOO_LARGE = 1, /**< more than `max_pixels` pixels */
    STARCAL_CENTROID_REJ_HOT_PIXEL = 2, /**< sharp in both axes: hot pixel or 1-px hit */
    STARCAL_CENTROID_REJ_COSMIC = 3,    /**< sharp across one axis: cosmic-ray track */
    STARCAL_CENTROID_REJ_TRAIL = 4,     /**< elongation above `max_elongation` */
    STARCAL_CENTROID_REJ_FAINT = 5,     /**< 3x3 box SNR below `min_box_snr` (noise peak) */
    STARCAL_CENTROID_REJ_COUNT = 6      /**< number of reasons */
} starcal_centroid_reason_t;

/** Result flags (starcal_centroid_result_t::flags). */
#define STARCAL_CENTROID_OVERFLOW_SPOTS 0x01u    /**< more accepted spots than capacity */
#define STARCAL_CENTROID_OVERFLOW_LABELS 0x02u   /**< label pool exhausted: runs dropped */
#define STARCAL_CENTROID_OVERFLOW_RUNS 0x04u     /**< a row had more runs than capacity */
#define STARCAL_CENTROID_OVERFLOW_REJECTED 0x08u /**< more rejections than stored */
#define STARCAL_CENTROID_FRAME_SATURATED 0x10u   /**< median background at saturation */

/**
 * A read-only view of one frame. Exactly one of data8/data16 is non-NULL: data8 for
 * bit_depth 8, data16 for bit_depth 9..16 (values above 2^bit_depth - 1 count as
 * saturated). Pixel (u, v) is data[v * stride_px + u]. Never copied, never written.
 */
typedef struct starcal_frame_view {
    const uint8_t *data8;   /**< 8-bit pixels, or NULL */
    const uint16_t *data16; /**< 9..16-bit pixels, or NULL */
    uint32_t width_px;      /**< columns, 1..STARCAL_CENTROID_MAX_DIM */
    uint32_t height_px;     /**< rows, 1..STARCAL_CENTROID_MAX_DIM */
    uint32_t stride_px;     /**< pixels from one row start to the next, >= width_px */
    uint8_t bit_depth;      /**< 8..16 */
} starcal_frame_view_t;

/** Configuration; starcal_centroid_config_default() fills the documented defaults. */
typedef struct starcal_centroid_config {
    uint16_t tile_px;        /**< background tile side [px], 4..512; default 64. When a
                                  frame needs more than STARCAL_CENTROID_MAX_TILES tiles,
                                  tile and step are doubled until it fits */
    uint16_t sample_step_px; /**< background subsampling step [px], 1..16, and
                                  (tile_px/step)^2 <= STARCAL_CENTROID_MAX_TILE_SAMPLES;
                                  default 4 */
    float k_sigma;           /**< threshold above background [noise sigma], 1..100; 5 */
    float min_noise_adu;     /**< floor on the tile noise [ADU], 0.1..1000; 0.5 */
    float gain_e_per_adu;    /**< detector gain for the fit's shot-noise weights
                                  [e-/ADU], 0.01..1000; default 1 */
    uint32_t saturation_adu; /**< a pixel >= this is saturated [ADU]; 0 = full scale
                                  2^bit_depth - 1 (default 0) */
    uint32_t min_pixels;     /**< fewest on-pixels of a spot, >= 1; default 1 */
    uint32_t max_pixels;     /**< most on-pixels of a spot, min_pixels..
                                  STARCAL_CENTROID_MAX_SPOT_PIXELS; default the max */
    float min_sharp_ratio;   /**< hot-pixel/cosmic test: an axis is sharp when both of its
                                  neighbours of the peak are below this fraction of the
                                  peak (above background) minus one noise sigma; 0..1
                                  (0 disables); default 0.12 (a Gaussian of sigma 0.45 px
                                  has 0.12) */
    float max_elongation;    /**< trail test: axis ratio of the second moments (with the
                                  1/12 px^2 pixel term), > 1; default 3.0. An elongated
                                  region with two peaks separated by a clear dip is a
                                  blend (kept, BLENDED), not a trail */
    uint32_t trail_min_pixels; /**< the trail test applies from this many pixels; 3 */
    starcal_centroid_method_t method; /**< reported position; default GAUSS_FIT */
    uint16_t fit_half_px;    /**< refinement window half-size [px], 2..
                                  STARCAL_CENTROID_MAX_FIT_HALF; default 4 (9x9); grows
                                  with the spot's bounding box up to the max */
    float blend_contrast;    /**< a second local maximum >= 2 px from the peak marks the
                                  spot BLENDED when it rises above the lowest pixel on the
                                  line to the peak by this fraction of the peak (above
                                  background) and by 3 sigma of that pixel's noise
                                  (background + shot noise at the gain); 0..1;
                                  default 0.05 */
    float min_box_snr;       /**< the 3x3 sum above background around the peak over
                                  3 noise sigma must reach this, else the candidate is
                                  rejected as FAINT (a lone noise pixel); 0..1000
                                  (0 disables); default 5 (a lone noise pixel at
                                  a 5-sigma threshold reaches it with p ~ 2e-4; a star
                                  of SNR 10 and sigma 0.6-1.5 px has ~ 9.5) */
    uint16_t join_gap_px;    /**< fragment joining [px], 0..STARCAL_CENTROID_MAX_JOIN_GAP;
                                  0 (default) = off. Accepted regions whose bounding
                                  boxes come within this many pixels of each other
                                  (Chebyshev gap: at most this many pixel rows or
                                  columns between them; friends-of-friends, so chains
                                  join) are one star image broken up by the threshold
                                  (trailed or wide images whose pixels scatter about it)
                                  and are refined as one spot: union box, summed flux,
                                  flux-weighted centre, the brightest member's peak.
                                  For sensors whose images are a few pixels wide leave
                                  it 0 (two such regions that close are a blend, which
                                  the deblending handles) */
} starcal_centroid_config_t;

/** One accepted spot with everything centroiding knows about it. */
typedef struct starcal_centroid_spot_info {
    starcal_spot_t spot; /**< position (refined by `method`), flux, peak, n_pix, flags */
    float u_mean_px;     /**< baseline thresholded centre of gravity, column [px] */
    float v_mean_px;     /**< baseline thresholded centre of gravity, row [px] */
    float flux_thr_adu;  /**< sum above background of the on-pixels only [ADU] */
    float bg_adu;        /**< local background [ADU] (fitted when method is GAUSS_FIT) */
    float noise_adu;     /**< local background noise sigma [ADU] */
    float sigma_px;      /**< PSF sigma: fitted (GAUSS_FIT) or windowed size; 0 for MEAN */
    float elongation;    /**< second-moment axis ratio of the on-pixels, >= 1 */
    uint16_t x_min, x_max, y_min, y_max; /**< bounding box of the on-pixels [px] */
    uint16_t peak_x, peak_y; /**< brightest pixel of the spot (defects excluded) [px] */
    uint8_t method;      /**< starcal_centroid_method_t actually used (after fallback) */
    uint8_t n_peaks;     /**< significant local maxima (>= 2 when BLENDED) */
    uint8_t has_defect;  /**< 1: a sharp defect pixel (hot pixel / cosmic hit) on the
                              star was excluded (STARCAL_SPOT_DEFECT) */
    uint16_t defect_x, defect_y; /**< that pixel [px] */
    uint8_t split;       /**< 1: deblended from a region with several peaks; the pixels
                              nearer to the neighbour peak (other_x, other_y) were
                              excluded from the refinement (also BLENDED) */
    uint16_t other_x, other_y; /**< the nearest neighbour peak of a split spot [px] */
    uint8_t n_joined;    /**< detected regions joined into this spot by `join_gap_px`
                              (1: none joined; saturates at 255) */
} starcal_centroid_spot_t;

/** One rejected candidate and why. */
typedef struct starcal_centroid_reject {
    float u_px;       /**< thresholded centre of gravity, column [px] */
    float v_px;       /**< thresholded centre of gravity, row [px] */
    float flux;       /**< sum above background of the on-pixels [ADU] */
    float peak;       /**< peak above background [ADU] */
    uint32_t n_pix;   /**< on-pixels */
    uint16_t flags;   /**< STARCAL_SPOT_* bits */
    uint8_t reason;   /**< starcal_centroid_reason_t */
} starcal_centroid_reject_t;

/** Summary of one starcal_centroid_run(). */
typedef struct starcal_centroid_result {
    uint32_t n_spots;          /**< spots stored, brightest first, <= STARCAL_MAX_SPOTS */
    uint32_t n_accepted;       /**< accepted candidates found (> n_spots on overflow) */
    uint32_t n_rejected;       /**< rejected candidates found */
    uint32_t n_rejected_stored; /**< of those stored, <= STARCAL_CENTROID_MAX_REJECTED */
    uint32_t rejected_by_reason[STARCAL_CENTROID_REJ_COUNT]; /**< counts per reason */
    uint32_t n_regions;        /**< connected regions examined */
    uint32_t n_joined;         /**< accepted regions joined into a brighter one's spot
                                    (`join_gap_px`; not counted in n_accepted) */
    uint32_t flags;            /**< STARCAL_CENTROID_OVERFLOW_* / _FRAME_SATURATED */
    float bg_median_adu;       /**< median of the tile backgrounds [ADU] */
    float noise_median_adu;    /**< median of the tile noise sigmas [ADU] */
} starcal_centroid_result_t;

/** @cond INTERNAL: a bin count of the tile histogram (holds up to the tile samples). */
#if STARCAL_CENTROID_MAX_TILE_SAMPLES > 65535
typedef uint32_t starcal_centroid_hist_t;
#else
typedef uint16_t starcal_centroid_hist_t;
#endif
/** @endcond */

/** @cond INTERNAL: region accumulator (integer moments of on-pixel weights). */
typedef struct starcal_centroid_region {
    int64_t sw, swx, swy, swxx, swyy, swxy; /**< sums of w, w x, w y, w x^2, ... */
    int64_t sx, sy;    /**< unweighted sums of x and y */
    uint32_t n_pix;
    uint32_t n_sat;
    uint32_t peak;     /**< raw value of the peak pixel */
    uint16_t peak_x, peak_y;
    uint16_t x_min, x_max, y_min, y_max;
    uint16_t parent;   /**< union-find parent; == own index for a root */
    uint16_t last_row; /**< last row that added pixels */
    uint8_t state;     /**< free / root / alias / done */
} starcal_centroid_region_t;

/** A run of on-pixels in a row, with its region label. */
typedef struct starcal_centroid_segment {
    uint16_t x0, x1, label;
} starcal_centroid_segment_t;
/** @endcond */

/**
 * Working memory for one sensor head. Caller-owned (static storage is typical: see
 * starcal_centroid_context_bytes()); contents are private except through the accessors.
 */
typedef struct starcal_centroid_ctx {
    uint32_t magic;
    starcal_centroid_config_t cfg;
    /* per-frame */
    starcal_frame_view_t frame;
    uint32_t sat_adu;
    uint32_t tile_px, step_px; /* effective tile side and sampling step */
    uint32_t tiles_x, tiles_y;
    float tile_bg[STARCAL_CENTROID_MAX_TILES];
    float tile_noise[STARCAL_CENTROID_MAX_TILES];
    uint16_t samples[STARCAL_CENTROID_MAX_TILE_SAMPLES];
    starcal_centroid_hist_t hist[256]; /* one-ADU histogram of a tile's samples */
    int32_t row_thr[STARCAL_CENTROID_MAX_TILES];
    int32_t row_bg[STARCAL_CENTROID_MAX_TILES];
    float row_noise[STARCAL_CENTROID_MAX_TILES];
    starcal_centroid_region_t regions[STARCAL_CENTROID_MAX_LABELS];
    uint16_t free_list[STARCAL_CENTROID_MAX_LABELS];
    uint32_t n_free;
    uint16_t aliases[STARCAL_CENTROID_MAX_LABELS];
    uint32_t n_aliases;
    starcal_centroid_segment_t runs_a[STARCAL_CENTROID_MAX_RUNS];
    starcal_centroid_segment_t runs_b[STARCAL_CENTROID_MAX_RUNS];
    starcal_centroid_spot_t spots[STARCAL_MAX_SPOTS];
    float spot_key[STARCAL_MAX_SPOTS];
    uint16_t join_parent[STARCAL_MAX_SPOTS]; /* fragment joining's union-find */
    starcal_centroid_reject_t rejects[STARCAL_CENTROID_MAX_REJECTED];
    starcal_centroid_result_t result;
    /* refinement scratch: window pixels (-1 = saturated) and per-axis PSF terms */
    float win[(2 * STARCAL_CENTROID_MAX_FIT_HALF + 1) * (2 * STARCAL_CENTROID_MAX_FIT_HALF + 1)];
    double ax_e[2][2 * STARCAL_CENTROID_MAX_FIT_HALF + 1];
    double ax_dc[2][2 * STARCAL_CENTROID_MAX_FIT_HALF + 1];
    double ax_ds[2][2 * STARCAL_CENTROID_MAX_FIT_HALF + 1];
    double ax_t[2][2 * STARCAL_CENTROID_MAX_FIT_HALF + 1];
    float wgt[(2 * STARCAL_CENTROID_MAX_FIT_HALF + 1) * (2 * STARCAL_CENTROID_MAX_FIT_HALF + 1)];
    /* erf and h erf' at x = m h, h = 1/32, x in [0, 6] (Gauss fit; filled by _init) */
    double erf_tab[2 * STARCAL_CENTROID_ERF_NODES];
    uint8_t have_result;
} starcal_centroid_ctx_t;

/** @brief Fill a configuration with the documented defaults. cfg NULL is ignored. */
void starcal_centroid_config_default(starcal_centroid_config_t *cfg);

/**
 * @brief Validate a configuration and prepare a context.
 * @param ctx context, non-NULL; fully initialised on success, untouched on failure.
 * @param cfg configuration, non-NULL (see starcal_centroid_config_t for ranges).
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_NONFINITE (a float field is NaN or
 *         infinite); STARCAL_ERR_CONFIG (a field outside its range).
 * Not re-entrant for the same ctx. O(1) apart from clearing the context.
 */
STARCAL_WUR starcal_status_t starcal_centroid_init(starcal_centroid_ctx_t *ctx,
                                                  const starcal_centroid_config_t *cfg);

/**
 * @brief Find, test and refine the star spots of one frame.
 * @param ctx initialised context. Its previous results are replaced on success; on any
 *        failure they are cleared (no stale spots are readable).
 * @param frame read-only view (see starcal_frame_view_t), non-NULL.
 * @param result summary output, or NULL.
 * @return STARCAL_OK (also with zero spots); STARCAL_ERR_NULL; STARCAL_ERR_NOT_INIT;
 *         STARCAL_ERR_CENTROID_FRAME (no or two data pointers, size 0 or above
 *         STARCAL_CENTROID_MAX_DIM, stride < width, bit depth outside 8..16 or not
 *         matching the pointer); STARCAL_ERR_CAPACITY (the tile grid does not fit
 *         STARCAL_CENTROID_MAX_TILES even with tiles enlarged 2^16 times; unreachable
 *         for frames within STARCAL_CENTROID_MAX_DIM).
 * Time: one read of every pixel, plus 1/step^2 of them for the background, plus a
 * bounded window per kept spot, plus (join_gap_px > 0) n^2/2 box tests over the kept
 * spots. Stack: a few hundred bytes.
 */
STARCAL_WUR starcal_status_t starcal_centroid_run(starcal_centroid_ctx_t *ctx,
                                                 const starcal_frame_view_t *frame,
                                                 starcal_centroid_result_t *result);

/**
 * @brief The i-th spot of the last successful run (brightest first).
 * @return pointer into ctx, valid until the next run; NULL if ctx is NULL, has no
 *         result, or i >= n_spots.
 */
const starcal_centroid_spot_t *starcal_centroid_spot(const starcal_centroid_ctx_t *ctx,
                                                     uint32_t i);

/**
 * @brief The i-th stored rejected candidate of the last successful run (raster order).
 * @return pointer into ctx, valid until the next run; NULL if out of range or no result.
 */
const starcal_centroid_reject_t *starcal_centroid_rejected(const starcal_centroid_ctx_t *ctx,
                                                           uint32_t i);

/**
 * @brief Copy the spots of the last run into a caller array of plain starcal_spot_t.
 * @param out destination, non-NULL, capacity `cap` entries.
 * @param n_out number written (min(n_spots, cap)), non-NULL.
 * @return STARCAL_OK; STARCAL_ERR_NULL; STARCAL_ERR_STATE (no successful run yet);
 *         STARCAL_ERR_CAPACITY when cap < n_spots (the brightest cap are written).
 */
STARCAL_WUR starcal_status_t starcal_centroid_get_spots(const starcal_centroid_ctx_t *ctx,
                                                       starcal_spot_t *out, uint32_t cap,
                                                       uint32_t *n_out);

/** @brief Bytes of a context at the compiled capacities (for RAM budgets). */
uint32_t starcal_centroid_context_bytes(void);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_CENTROID_H */
