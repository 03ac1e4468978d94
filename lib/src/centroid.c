// Centroiding: background per tile, one-pass run-length connected regions with a bounded
// union-find label pool, candidate tests, and sub-pixel refinement in a small window.
#include "starcal_centroid.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "starcal_math.h"
#include "starcal_port.h"

#define CTX_MAGIC 0x43454E54u
#define NO_LABEL 0xFFFFu

enum { REG_FREE = 0, REG_ROOT = 1, REG_ALIAS = 2 };

// Standard deviation of a unit Gaussian truncated at +-3 sigma:
// sqrt(1 - 2*3*phi(3) / (1 - 2*Phi(-3))) = 0.98658 (clipped-sigma correction).
#define CLIP_K 3.0f
#define CLIP_SIGMA_CORR 0.98658f
// Clipping rounds after the percentile start (one suffices from a robust start).
#define CLIP_ROUNDS 1
#define SQRT2 1.4142135623730951
#define INV_SQRT_2PI 0.3989422804014327
#define INV_SQRT_PI 0.5641895835477563
// Gauss fit: bounds, iteration limits and the convergence step [px].
#define FIT_MAX_ITER 30
#define FIT_MAX_TRIES 8
#define FIT_STEP_TOL_PX 1e-3
// Steps below these (centre, width [px]; flux, relative) skip the LM chi^2 test.
#define FIT_TRUST_PX 0.02
#define FIT_TRUST_REL 0.02
#define FIT_SIGMA_MIN_PX 0.2
#define FIT_SIGMA_MAX_PX 8.0
// erf table of the Gauss fit: nodes every 1/ERF_TAB_PER_UNIT on [0, ERF_TAB_MAX].
#define ERF_TAB_PER_UNIT 32u
#define ERF_TAB_MAX 6.0
#define WIN_MAX_ITER 30
#define WIN_STEP_TOL_PX2 1e-10
#define BLEND_MIN_SEP_PX 2
// Window sentinels (pixel values are >= 0): excluded from every refinement sum.
#define WIN_SATURATED (-1.0f)
#define WIN_DEFECT (-2.0f)

/* ---- configuration ----------------------------------------------------------------- */

void starcal_centroid_config_default(starcal_centroid_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    memset(cfg, 0, sizeof *cfg);
    cfg->tile_px = 64u;
    cfg->sample_step_px = 4u;
    cfg->k_sigma = 5.0f;
    cfg->min_noise_adu = 0.5f;
    cfg->gain_e_per_adu = 1.0f;
    cfg->saturation_adu = 0u;
    cfg->min_pixels = 1u;
    cfg->max_pixels = STARCAL_CENTROID_MAX_SPOT_PIXELS;
    cfg->min_sharp_ratio = 0.12f;
    cfg->max_elongation = 3.0f;
    cfg->trail_min_pixels = 3u;
    cfg->method = STARCAL_CENTROID_GAUSS_FIT;
    cfg->fit_half_px = 4u;
    cfg->blend_contrast = 0.05f;
    cfg->min_box_snr = 5.0f;
    cfg->join_gap_px = 0u;
}

static int finite_f(float x)
{
    return isfinite(x) ? 1 : 0;
}

starcal_status_t starcal_centroid_init(starcal_centroid_ctx_t *ctx,
                                       const starcal_centroid_config_t *cfg)
{
    if (ctx == NULL || cfg == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!finite_f(cfg->k_sigma) || !finite_f(cfg->min_noise_adu) ||
        !finite_f(cfg->gain_e_per_adu) || !finite_f(cfg->min_sharp_ratio) ||
        !finite_f(cfg->max_elongation) || !finite_f(cfg->blend_contrast) ||
        !finite_f(cfg->min_box_snr)) {
        return STARCAL_ERR_NONFINITE;
    }
    const uint32_t per_side =
        cfg->sample_step_px > 0u ? ((uint32_t)cfg->tile_px + cfg->sample_step_px - 1u) /
                                       cfg->sample_step_px
                                 : 0u;
    if (cfg->tile_px < 4u || cfg->tile_px > 512u || cfg->sample_step_px < 1u ||
        cfg->sample_step_px > 16u || per_side * per_side > STARCAL_CENTROID_MAX_TILE_SAMPLES ||
        cfg->k_sigma < 1.0f || cfg->k_sigma > 100.0f || cfg->min_noise_adu < 0.1f ||
        cfg->min_noise_adu > 1000.0f || cfg->gain_e_per_adu < 0.01f ||
        cfg->gain_e_per_adu > 1000.0f || cfg->saturation_adu > 65535u ||
        cfg->min_pixels < 1u || cfg->max_pixels < cfg->min_pixels ||
        cfg->max_pixels > STARCAL_CENTROID_MAX_SPOT_PIXELS || cfg->min_sharp_ratio < 0.0f ||
        cfg->min_sharp_ratio > 1.0f || !(cfg->max_elongation > 1.0f) ||
        cfg->trail_min_pixels < 1u || cfg->fit_half_px < 2u ||
        cfg->fit_half_px > STARCAL_CENTROID_MAX_FIT_HALF || cfg->blend_contrast < 0.0f ||
        cfg->blend_contrast > 1.0f || cfg->min_box_snr < 0.0f || cfg->min_box_snr > 1000.0f ||
        cfg->join_gap_px > STARCAL_CENTROID_MAX_JOIN_GAP) {
        return STARCAL_ERR_CONFIG;
    }
    switch (cfg->method) {
    case STARCAL_CENTROID_MEAN:
    case STARCAL_CENTROID_WINDOWED:
    case STARCAL_CENTROID_GAUSS_FIT:
        break;
    default:
        return STARCAL_ERR_CONFIG;
    }
    memset(ctx, 0, sizeof *ctx);
    ctx->cfg = *cfg;
    // erf and h erf'(x) = h 2/sqrt(pi) exp(-x^2) at the nodes of erf_tab().
    for (uint32_t m = 0u; m < STARCAL_CENTROID_ERF_NODES; ++m) {
        const double x = (double)m / (double)ERF_TAB_PER_UNIT;
        const size_t i2 = (size_t)m * 2u;
        ctx->erf_tab[i2] = starcal_erf(x);
        ctx->erf_tab[i2 + 1u] = 2.0 * INV_SQRT_PI * starcal_exp(-x * x) / (double)ERF_TAB_PER_UNIT;
    }
    ctx->magic = CTX_MAGIC;
    return STARCAL_OK;
}

uint32_t starcal_centroid_context_bytes(void)
{
    return (uint32_t)sizeof(starcal_centroid_ctx_t);
}

/* ---- pixel access ------------------------------------------------------------------ */

static uint32_t px_at(const starcal_frame_view_t *f, uint32_t x, uint32_t y)
{
    const size_t i = (size_t)y * f->stride_px + x;
    return f->data8 != NULL ? (uint32_t)f->data8[i] : (uint32_t)f->data16[i];
}

/* ---- background -------------------------------------------------------------------- */

// k-th smallest of a[0..n-1] (partially reorders a). Iterative Hoare quickselect with a
// median-of-three pivot; each round shrinks [lo, hi], so it ends after at most n rounds.
// Defined for uint16_t (tile samples) and float (tile levels).
#define DEFINE_SELECT_KTH(NAME, T)                                                       \
    static T NAME(T a[], uint32_t n, uint32_t k)                                         \
    {                                                                                    \
        uint32_t lo = 0u;                                                                \
        uint32_t hi = n - 1u;                                                            \
        for (uint32_t guard = 0u; guard < n && lo < hi; ++guard) {                       \
            const uint32_t mid = lo + (hi - lo) / 2u;                                    \
            const T x = a[lo];                                                           \
            const T y = a[mid];                                                          \
            const T z = a[hi];                                                           \
            const T pivot = (x < y) ? ((y < z) ? y : ((x < z) ? z : x))                  \
                                    : ((x < z) ? x : ((y < z) ? z : y));                 \
            uint32_t i = lo;                                                             \
            uint32_t j = hi;                                                             \
            while (i <= j) {                                                             \
                while (a[i] < pivot) {                                                   \
                    ++i;                                                                 \
                }                                                                        \
                while (a[j] > pivot) {                                                   \
                    --j;                                                                 \
                }                                                                        \
                if (i <= j) {                                                            \
                    const T tmp = a[i];                                                  \
                    a[i] = a[j];                                                         \
                    a[j] = tmp;                                                          \
                    ++i;                                                                 \
                    if (j == 0u) {                                                       \
                        break;                                                           \
                    }                                                                    \
                    --j;                                                                 \
                }                                                                        \
            }                                                                            \
            if (k <= j) {                                                                \
                hi = j;                                                                  \
            } else if (k >= i) {                                                         \
                lo = i;                                                                  \
            } else {                                                                     \
                break;                                                                   \
            }                                                                            \
        }                                                                                \
        return a[k];                                                                     \
    }

DEFINE_SELECT_KTH(select_kth, uint16_t)
DEFINE_SELECT_KTH(select_kth_f, float)

// Histogram of one tile's samples: HIST_BINS one-ADU bins from a base HIST_BELOW_EST
// below the previous tile's background (8-bit frames: from 0, covering every value).
#define HIST_BINS 256u
#define HIST_BELOW_EST 96

// Order statistics of integer samples from their histogram: q[r] is the k[r]-th smallest
// (0-based; k ascending), exactly what a selection on the samples gives. n_below samples
// lie under the first bin. Returns 0 when a rank falls outside the bins.
static int hist_ranks(const starcal_centroid_hist_t *hist, uint32_t base, uint32_t n_below,
                      const uint32_t k[3], uint16_t q[3])
{
    if (k[0] < n_below) {
        return 0;
    }
    uint32_t cum = n_below;
    uint32_t r = 0u;
    for (uint32_t b = 0u; b < HIST_BINS && r < 3u; ++b) {
        cum += hist[b];
        while (r < 3u && k[r] < cum) {
            q[r] = (uint16_t)(base + b);
            ++r;
        }
    }
    return r == 3u ? 1 : 0;
}

// Tile statistics from the subsample: median and the 15.87th / 84.13th percentiles
// (median -+ 1 sigma for a Gaussian; robust to the few star pixels), then CLIP_ROUNDS
// rounds of 3-sigma clipping about the running centre (integer sums; mean and standard
// deviation of the kept samples, the latter corrected for the clipping). When the lower
// side is clipped (q16 is the minimum and median - q16 is less than half of
// q84 - median: a sky clipped at 0 in dark 8-bit frames) the noise is q84 - median.
// The order statistics and clipped sums come from a histogram of the samples when they
// fall in its bins (the usual case: a sky within -96..+159 ADU of the previous tile's),
// else from quickselect and a pass over the samples; both give identical results.
static void tile_stats(starcal_centroid_ctx_t *ctx, uint32_t tx, uint32_t ty)
{
    const starcal_frame_view_t *f = &ctx->frame;
    const uint32_t t = ctx->tile_px;
    const uint32_t s = ctx->step_px;
    const uint32_t x0 = tx * t;
    const uint32_t y0 = ty * t;
    const uint32_t x1 = (x0 + t < f->width_px) ? x0 + t : f->width_px;
    const uint32_t y1 = (y0 + t < f->height_px) ? y0 + t : f->height_px;
    const uint32_t offx = (s / 2u < x1 - x0) ? s / 2u : 0u;
    const uint32_t offy = (s / 2u < y1 - y0) ? s / 2u : 0u;
    const uint32_t it = ty * ctx->tiles_x + tx;
    uint32_t base = 0u;
    if (f->data8 == NULL) {
        const float est = it > 0u ? ctx->tile_bg[it - 1u] : (float)px_at(f, x0 + offx, y0 + offy);
        const float b = est - (float)HIST_BELOW_EST;
        base = b <= 0.0f ? 0u
                         : (b >= (float)(65536u - HIST_BINS) ? 65536u - HIST_BINS : (uint32_t)b);
    }
    starcal_centroid_hist_t *hist = ctx->hist;
    memset(hist, 0, sizeof ctx->hist);
    uint32_t n_below = 0u;
    uint32_t n = 0u;
    uint16_t vmin = 0xFFFFu;
    uint16_t *smp = ctx->samples;
    for (uint32_t y = y0 + offy; y < y1; y += s) {
        const size_t row = (size_t)y * f->stride_px;
        if (f->data8 != NULL) {
            for (uint32_t x = x0 + offx; x < x1 && n < STARCAL_CENTROID_MAX_TILE_SAMPLES; x += s) {
                smp[n] = f->data8[row + x];
                vmin = smp[n] < vmin ? smp[n] : vmin;
                ++hist[smp[n]];
                ++n;
            }
        } else {
            for (uint32_t x = x0 + offx; x < x1 && n < STARCAL_CENTROID_MAX_TILE_SAMPLES; x += s) {
                const uint16_t v = f->data16[row + x];
                smp[n] = v;
                vmin = v < vmin ? v : vmin;
                const uint32_t d = (uint32_t)v - base;
                if (d < HIST_BINS) {
                    ++hist[d];
                } else if (v < base) {
                    ++n_below;
                }
                ++n;
            }
        }
    }
    STARCAL_ASSERT(n > 0u);
    const uint32_t km = n / 2u;
    const uint32_t k16 = (uint32_t)(((uint64_t)n * 1587u) / 10000u);
    const uint32_t k84 = (uint32_t)(((uint64_t)n * 8413u) / 10000u);
    const uint32_t ranks[3] = {k16, km, k84};
    uint16_t qs[3];
    uint16_t med, q16, q84;
    if (hist_ranks(hist, base, n_below, ranks, qs)) {
        q16 = qs[0];
        med = qs[1];
        q84 = qs[2];
    } else {
        // After the median select, [0, n/2) <= median <= (n/2, n): the other
        // percentiles are selected within one half each.
        med = select_kth(smp, n, km);
        q16 = (k16 < km) ? select_kth(smp, km, k16) : med;
        q84 = (k84 > km) ? select_kth(smp + km + 1u, n - km - 1u, k84 - km - 1u) : med;
    }
    const float floor_sigma = ctx->cfg.min_noise_adu;
    const float upper = (float)(q84 - med), lower = (float)(med - q16);
    float c = (float)med;
    float sig = 0.5f * (upper + lower);
    if (sig < floor_sigma) {
        sig = floor_sigma;
    }
    for (int round = 0; round < CLIP_ROUNDS; ++round) {
        const float lo_f = c - CLIP_K * sig;
        const float hi_f = c + CLIP_K * sig;
        const uint32_t lo = lo_f <= 0.0f ? 0u : (uint32_t)lo_f + 1u;
        const uint32_t hi = hi_f >= 65535.0f ? 65535u : (uint32_t)hi_f;
        uint32_t s1 = 0u;
        uint64_t s2 = 0u;
        uint32_t m = 0u;
        if (lo >= base && hi < base + HIST_BINS) {
            for (uint32_t v = lo; v <= hi; ++v) {
                const uint32_t cnt = hist[v - base];
                s1 += cnt * v;
                s2 += (uint64_t)(cnt * v) * v;
                m += cnt;
            }
        } else {
            for (uint32_t i = 0u; i < n; ++i) {
                const uint32_t v = smp[i];
                if (v >= lo && v <= hi) {
                    s1 += v;
                    s2 += (uint64_t)v * v;
                    ++m;
                }
            }
        }
        if (m == 0u) {
            break;
        }
        const double mean = (double)s1 / (double)m;
        double var = (double)s2 / (double)m - mean * mean;
        if (var < 0.0) {
            var = 0.0;
        }
        c = (float)mean;
        sig = (float)sqrt(var) / CLIP_SIGMA_CORR;
        if (sig < floor_sigma) {
            sig = floor_sigma;
        }
    }
    if (q16 == vmin && lower < 0.5f * upper && sig < upper) {
        sig = upper;
    }
    ctx->tile_bg[it] = c;
    ctx->tile_noise[it] = sig;
}

// Centre coordinate of tile index i along an axis of length len with tile side t.
static float tile_centre(uint32_t i, uint32_t t, uint32_t len)
{
    const uint32_t start = i * t;
    const uint32_t size = (start + t <= len) ? t : len - start;
    return (float)start + 0.5f * (float)(size - 1u);
}

// Interpolation cell along one axis: tiles i0, i1 and weight w of i1 at coordinate c.
static void axis_interp(float c, uint32_t n_tiles, uint32_t t, uint32_t len, uint32_t *i0,
                        uint32_t *i1, float *w)
{
    const float c0 = tile_centre(0u, t, len);
    const float cl = tile_centre(n_tiles - 1u, t, len);
    if (n_tiles == 1u || c <= c0) {
        *i0 = 0u;
        *i1 = 0u;
        *w = 0.0f;
        return;
    }
    if (c >= cl) {
        *i0 = n_tiles - 1u;
        *i1 = n_tiles - 1u;
        *w = 0.0f;
        return;
    }
    uint32_t i = (uint32_t)((c - c0) / (float)t);
    if (i > n_tiles - 2u) {
        i = n_tiles - 2u;
    }
    const float a = tile_centre(i, t, len);
    const float b = tile_centre(i + 1u, t, len);
    *i0 = i;
    *i1 = i + 1u;
    *w = (c - a) / (b - a);
    if (*w < 0.0f) {
        *w = 0.0f;
    } else if (*w > 1.0f) {
        *w = 1.0f;
    }
}

// Bilinear background and noise at (u, v) from the tile grid.
static void bg_at(const starcal_centroid_ctx_t *ctx, float u, float v, float *bg, float *noise)
{
    const uint32_t t = ctx->tile_px;
    uint32_t x0, x1, y0, y1;
    float wx, wy;
    axis_interp(u, ctx->tiles_x, t, ctx->frame.width_px, &x0, &x1, &wx);
    axis_interp(v, ctx->tiles_y, t, ctx->frame.height_px, &y0, &y1, &wy);
    const uint32_t nx = ctx->tiles_x;
    const float b00 = ctx->tile_bg[y0 * nx + x0], b01 = ctx->tile_bg[y0 * nx + x1];
    const float b10 = ctx->tile_bg[y1 * nx + x0], b11 = ctx->tile_bg[y1 * nx + x1];
    const float n00 = ctx->tile_noise[y0 * nx + x0], n01 = ctx->tile_noise[y0 * nx + x1];
    const float n10 = ctx->tile_noise[y1 * nx + x0], n11 = ctx->tile_noise[y1 * nx + x1];
    *bg = (1.0f - wy) * ((1.0f - wx) * b00 + wx * b01) + wy * ((1.0f - wx) * b10 + wx * b11);
    *noise = (1.0f - wy) * ((1.0f - wx) * n00 + wx * n01) + wy * ((1.0f - wx) * n10 + wx * n11);
}

// Per-row levels: background and threshold per tile column, interpolated along v.
static void row_levels(starcal_centroid_ctx_t *ctx, uint32_t y)
{
    uint32_t y0, y1;
    float wy;
    axis_interp((float)y, ctx->tiles_y, ctx->tile_px, ctx->frame.height_px, &y0, &y1, &wy);
    const uint32_t nx = ctx->tiles_x;
    const float k = ctx->cfg.k_sigma;
    for (uint32_t tx = 0u; tx < nx; ++tx) {
        const float bg = (1.0f - wy) * ctx->tile_bg[y0 * nx + tx] + wy * ctx->tile_bg[y1 * nx + tx];
        const float nz =
            (1.0f - wy) * ctx->tile_noise[y0 * nx + tx] + wy * ctx->tile_noise[y1 * nx + tx];
        // bg and the threshold are >= 0, so truncation is floor (no libm call per tile).
        ctx->row_bg[tx] = (int32_t)bg;
        ctx->row_thr[tx] = (int32_t)(bg + k * nz);
        ctx->row_noise[tx] = nz;
    }
}

/* ---- regions ----------------------------------------------------------------------- */

static uint16_t find_root(const starcal_centroid_ctx_t *ctx, uint16_t i)
{
    for (uint32_t guard = 0u; guard < STARCAL_CENTROID_MAX_LABELS; ++guard) {
        const uint16_t p = ctx->regions[i].parent;
        if (p == i) {
            return i;
        }
        i = p;
    }
    STARCAL_ASSERT(0);
    return i;
}

static void region_merge(starcal_centroid_ctx_t *ctx, uint16_t keep, uint16_t gone)
{
    starcal_centroid_region_t *a = &ctx->regions[keep];
    starcal_centroid_region_t *b = &ctx->regions[gone];
    a->sw += b->sw;
    a->swx += b->swx;
    a->swy += b->swy;
    a->swxx += b->swxx;
    a->swyy += b->swyy;
    a->swxy += b->swxy;
    a->sx += b->sx;
    a->sy += b->sy;
    a->n_pix += b->n_pix;
    a->n_sat += b->n_sat;
    if (b->peak > a->peak) {
        a->peak = b->peak;
        a->peak_x = b->peak_x;
        a->peak_y = b->peak_y;
    }
    if (b->x_min < a->x_min) {
        a->x_min = b->x_min;
    }
    if (b->x_max > a->x_max) {
        a->x_max = b->x_max;
    }
    if (b->y_min < a->y_min) {
        a->y_min = b->y_min;
    }
    if (b->y_max > a->y_max) {
        a->y_max = b->y_max;
    }
    if (b->last_row > a->last_row) {
        a->last_row = b->last_row;
    }
    b->parent = keep;
    b->state = REG_ALIAS;
    STARCAL_ASSERT(ctx->n_aliases < STARCAL_CENTROID_MAX_LABELS);
    ctx->aliases[ctx->n_aliases++] = gone;
}

// Sums of one run of on-pixels, accumulated while scanning.
typedef struct {
    int64_t sw, swx, swxx;
    uint32_t peak, peak_x, n_sat;
} run_sums_t;

typedef struct {
    starcal_centroid_segment_t *prev;
    uint32_t n_prev;
    uint32_t pi;
    starcal_centroid_segment_t *cur;
    uint32_t n_cur;
} row_state_t;

// Attach a finished run [x0, x1] of row y to the regions of the previous row (8-connected).
static void end_run(starcal_centroid_ctx_t *ctx, row_state_t *rs, uint32_t y, uint32_t x0,
                    uint32_t x1, const run_sums_t *r)
{
    while (rs->pi < rs->n_prev && (uint32_t)rs->prev[rs->pi].x1 + 1u < x0) {
        ++rs->pi;
    }
    uint16_t label = NO_LABEL;
    for (uint32_t j = rs->pi; j < rs->n_prev && (uint32_t)rs->prev[j].x0 <= x1 + 1u; ++j) {
        const uint16_t root = find_root(ctx, rs->prev[j].label);
        if (label == NO_LABEL) {
            label = root;
        } else if (root != label) {
            region_merge(ctx, label, root);
        }
    }
    starcal_centroid_region_t *g;
    if (label == NO_LABEL) {
        if (ctx->n_free == 0u) {
            ctx->result.flags |= STARCAL_CENTROID_OVERFLOW_LABELS;
            return;
        }
        label = ctx->free_list[--ctx->n_free];
        g = &ctx->regions[label];
        memset(g, 0, sizeof *g);
        g->parent = label;
        g->state = REG_ROOT;
        g->x_min = (uint16_t)x0;
        g->x_max = (uint16_t)x1;
        g->y_min = (uint16_t)y;
    } else {
        g = &ctx->regions[label];
    }
    const int64_t yy = (int64_t)y;
    const int64_t len = (int64_t)x1 - (int64_t)x0 + 1;
    g->sw += r->sw;
    g->swx += r->swx;
    g->swy += yy * r->sw;
    g->swxx += r->swxx;
    g->swyy += yy * yy * r->sw;
    g->swxy += yy * r->swx;
    g->sx += len * ((int64_t)x0 + (int64_t)x1) / 2;
    g->sy += len * yy;
    g->n_pix += (uint32_t)len;
    g->n_sat += r->n_sat;
    if (r->peak > g->peak) {
        g->peak = r->peak;
        g->peak_x = (uint16_t)r->peak_x;
        g->peak_y = (uint16_t)y;
    }
    if (x0 < g->x_min) {
        g->x_min = (uint16_t)x0;
    }
    if (x1 > g->x_max) {
        g->x_max = (uint16_t)x1;
    }
    g->y_max = (uint16_t)y;
    g->last_row = (uint16_t)y;
    if (rs->n_cur < STARCAL_CENTROID_MAX_RUNS) {
        rs->cur[rs->n_cur].x0 = (uint16_t)x0;
        rs->cur[rs->n_cur].x1 = (uint16_t)x1;
        rs->cur[rs->n_cur].label = label;
        ++rs->n_cur;
    } else {
        ctx->result.flags |= STARCAL_CENTROID_OVERFLOW_RUNS;
    }
}

/* ---- candidate tests --------------------------------------------------------------- */

// One axis of the hot-pixel test: both neighbours of the peak along (dx, dy) are below
// ratio * peak - noise (all above background). Returns 0 when no neighbour exists.
static int axis_sharp(const starcal_centroid_ctx_t *ctx, uint32_t x, uint32_t y, int dx, int dy,
                      float bg, float noise, float peak_above, const int64_t excl[2])
{
    const starcal_frame_view_t *f = &ctx->frame;
    float m = -1e30f;
    int have = 0;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        const int64_t nx = (int64_t)x + (int64_t)sgn * dx;
        const int64_t ny = (int64_t)y + (int64_t)sgn * dy;
        if (nx < 0 || ny < 0 || nx >= (int64_t)f->width_px || ny >= (int64_t)f->height_px ||
            (nx == excl[0] && ny == excl[1])) {
            continue;
        }
        const float v = (float)px_at(f, (uint32_t)nx, (uint32_t)ny) - bg;
        if (v > m) {
            m = v;
        }
        have = 1;
    }
    if (!have) {
        return 0;
    }
    return m < ctx->cfg.min_sharp_ratio * peak_above - noise ? 1 : 0;
}

// Significance of the 3x3 box around the peak: sum above background over its
// background-limited noise (sqrt(n) sigma). A lone noise pixel at the threshold gives
// about k/3; a PSF of sigma >= 0.6 px with its peak at the threshold about 4k/5.
static float box_snr(const starcal_centroid_ctx_t *ctx, uint32_t x, uint32_t y, float bg,
                     float noise)
{
    const starcal_frame_view_t *f = &ctx->frame;
    float sum = 0.0f;
    uint32_t n = 0u;
    for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
            const int64_t xx = (int64_t)x + dx, yy = (int64_t)y + dy;
            if (xx < 0 || yy < 0 || xx >= (int64_t)f->width_px || yy >= (int64_t)f->height_px) {
                continue;
            }
            sum += (float)px_at(f, (uint32_t)xx, (uint32_t)yy) - bg;
            ++n;
        }
    }
    return sum / (noise * sqrtf((float)n));
}

static void store_reject(starcal_centroid_ctx_t *ctx, const starcal_centroid_reject_t *rj)
{
    starcal_centroid_result_t *res = &ctx->result;
    ++res->n_rejected;
    ++res->rejected_by_reason[rj->reason];
    if (res->n_rejected_stored < STARCAL_CENTROID_MAX_REJECTED) {
        ctx->rejects[res->n_rejected_stored++] = *rj;
    } else {
        res->flags |= STARCAL_CENTROID_OVERFLOW_REJECTED;
    }
}

// Keep the brightest STARCAL_MAX_SPOTS accepted candidates (key = thresholded flux).
static void store_spot(starcal_centroid_ctx_t *ctx, const starcal_centroid_spot_t *sp, float key)
{
    starcal_centroid_result_t *res = &ctx->result;
    ++res->n_accepted;
    if (res->n_spots < STARCAL_MAX_SPOTS) {
        ctx->spots[res->n_spots] = *sp;
        ctx->spot_key[res->n_spots] = key;
        ++res->n_spots;
        return;
    }
    res->flags |= STARCAL_CENTROID_OVERFLOW_SPOTS;
    uint32_t imin = 0u;
    for (uint32_t i = 1u; i < STARCAL_MAX_SPOTS; ++i) {
        if (ctx->spot_key[i] < ctx->spot_key[imin]) {
            imin = i;
        }
    }
    if (key > ctx->spot_key[imin]) {
        ctx->spots[imin] = *sp;
        ctx->spot_key[imin] = key;
    }
}

typedef struct {
    int32_t xa, ya;     // window origin (frame coordinates of win[0])
    uint32_t nx, ny;    // window size
} window_t;

static void load_window(starcal_centroid_ctx_t *ctx, int32_t cx, int32_t cy, int32_t half,
                        window_t *wd);
static uint8_t count_peaks(const starcal_centroid_ctx_t *ctx, const window_t *wd, int32_t px,
                           int32_t py, float bg, float noise, float peak_above, float dip_frac,
                           int32_t *pk_x, int32_t *pk_y, uint32_t pk_cap);

// An elongated region is a blend rather than a trail when it holds two peaks separated
// by a dip of at least TRAIL_BLEND_DIP of the lower peak's height (two PSFs far enough
// apart to reach the elongation limit dip by more than half; a trail's ridge only by
// noise).
#define TRAIL_BLEND_DIP 0.3f

static int is_two_star_blend(starcal_centroid_ctx_t *ctx, const starcal_centroid_region_t *g,
                             float bg, float noise, float peak_above)
{
    const int32_t ex = (int32_t)g->x_max - (int32_t)g->x_min;
    const int32_t ey = (int32_t)g->y_max - (int32_t)g->y_min;
    const int32_t half = (ex > ey ? ex : ey) / 2 + 1;
    if (half > STARCAL_CENTROID_MAX_FIT_HALF) {
        return 0;
    }
    window_t wd;
    load_window(ctx, ((int32_t)g->x_min + (int32_t)g->x_max) / 2,
                ((int32_t)g->y_min + (int32_t)g->y_max) / 2, half, &wd);
    return count_peaks(ctx, &wd, (int32_t)g->peak_x, (int32_t)g->peak_y, bg, noise, peak_above,
                       TRAIL_BLEND_DIP, NULL, NULL, 0u) >= 2u
               ? 1
               : 0;
}

// The region's peak is sharp, but is it a hot pixel or cosmic hit on a star? Yes when
// the region has other on-pixels and its brightest other pixel has no sharp axis (its
// neighbours checked without the defect). *second = that pixel above background.
static int defect_on_star(const starcal_centroid_ctx_t *ctx, const starcal_centroid_region_t *g,
                          float bg, float noise, float *second, uint32_t *sx, uint32_t *sy)
{
    const uint32_t area = ((uint32_t)g->x_max - g->x_min + 1u) * ((uint32_t)g->y_max - g->y_min + 1u);
    if (g->n_pix < 3u || area > (2u * STARCAL_CENTROID_MAX_FIT_HALF + 1u) *
                                    (2u * STARCAL_CENTROID_MAX_FIT_HALF + 1u)) {
        return 0;
    }
    const float thr = bg + ctx->cfg.k_sigma * noise;
    float best = thr;
    uint32_t qx = 0u, qy = 0u;
    int found = 0;
    for (uint32_t y = g->y_min; y <= g->y_max; ++y) {
        for (uint32_t x = g->x_min; x <= g->x_max; ++x) {
            if (x == g->peak_x && y == g->peak_y) {
                continue;
            }
            const float val = (float)px_at(&ctx->frame, x, y);
            if (val > best) {
                best = val;
                qx = x;
                qy = y;
                found = 1;
            }
        }
    }
    if (!found) {
        return 0;
    }
    const int64_t excl[2] = {(int64_t)g->peak_x, (int64_t)g->peak_y};
    const float q_above = best - bg;
    if (axis_sharp(ctx, qx, qy, 1, 0, bg, noise, q_above, excl) ||
        axis_sharp(ctx, qx, qy, 0, 1, bg, noise, q_above, excl)) {
        return 0;
    }
    *second = q_above;
    *sx = qx;
    *sy = qy;
    return 1;
}

// A region is complete: compute its moments, test it, and keep or reject it.
static void finalize_region(starcal_centroid_ctx_t *ctx, uint16_t label)
{
    const starcal_centroid_region_t *g = &ctx->regions[label];
    const starcal_frame_view_t *f = &ctx->frame;
    ++ctx->result.n_regions;
    float bg, noise;
    bg_at(ctx, (float)g->peak_x, (float)g->peak_y, &bg, &noise);
    // The pass weighted pixels by (value - floor(bg_row)); re-reference the sums to the
    // interpolated background: w' = w - c with c = bg - floor(bg) (unweighted sums kept).
    const double c = (double)bg - floor((double)bg);
    const double sw = (double)g->sw - c * (double)g->n_pix;
    double u, v;
    if (sw > 0.0) {
        u = ((double)g->swx - c * (double)g->sx) / sw;
        v = ((double)g->swy - c * (double)g->sy) / sw;
    } else {
        u = (double)g->sx / (double)g->n_pix;
        v = (double)g->sy / (double)g->n_pix;
    }
    // Second moments about the mean (weights w from the pass), plus 1/12 px^2 for the
    // pixel size so a one-pixel-wide line of length L has axis ratio sqrt(L^2 + 1).
    double elong = 1.0;
    if (g->sw > 0) {
        const double w = (double)g->sw;
        const double mx = (double)g->swx / w;
        const double my = (double)g->swy / w;
        const double mxx = (double)g->swxx / w - mx * mx + 1.0 / 12.0;
        const double myy = (double)g->swyy / w - my * my + 1.0 / 12.0;
        const double mxy = (double)g->swxy / w - mx * my;
        const double tr = 0.5 * (mxx + myy);
        const double dd = sqrt(0.25 * (mxx - myy) * (mxx - myy) + mxy * mxy);
        const double l2 = tr - dd;
        if (l2 > 1e-9) {
            elong = sqrt((tr + dd) / l2);
        } else {
            elong = 1e3;
        }
    }
    uint16_t flags = 0u;
    if (g->n_sat > 0u) {
        flags |= STARCAL_SPOT_SATURATED;
    }
    if (g->x_min == 0u || g->y_min == 0u || (uint32_t)g->x_max + 1u == f->width_px ||
        (uint32_t)g->y_max + 1u == f->height_px) {
        flags |= STARCAL_SPOT_EDGE;
    }
    float peak_above = (float)g->peak - bg;
    int reason = -1;
    int has_defect = 0;
    float second_peak = 0.0f;
    uint32_t second_x = 0u, second_y = 0u;
    if (g->n_pix > ctx->cfg.max_pixels) {
        reason = STARCAL_CENTROID_REJ_TOO_LARGE;
        flags |= STARCAL_SPOT_TOO_LARGE;
    } else if (g->n_pix < ctx->cfg.min_pixels) {
        reason = STARCAL_CENTROID_REJ_TOO_SMALL;
        flags |= STARCAL_SPOT_TOO_SMALL;
    } else if (box_snr(ctx, g->peak_x, g->peak_y, bg, noise) < ctx->cfg.min_box_snr) {
        reason = STARCAL_CENTROID_REJ_FAINT;
    } else if (ctx->cfg.min_sharp_ratio > 0.0f) {
        const int64_t none[2] = {-1, -1};
        const int sx = axis_sharp(ctx, g->peak_x, g->peak_y, 1, 0, bg, noise, peak_above, none);
        const int sy = axis_sharp(ctx, g->peak_x, g->peak_y, 0, 1, bg, noise, peak_above, none);
        if ((sx || sy) && defect_on_star(ctx, g, bg, noise, &second_peak, &second_x, &second_y)) {
            has_defect = 1;
        } else if (sx && sy) {
            reason = STARCAL_CENTROID_REJ_HOT_PIXEL;
        } else if (sx || sy) {
            reason = STARCAL_CENTROID_REJ_COSMIC;
        }
    }
    if (reason < 0 && g->n_pix >= ctx->cfg.trail_min_pixels &&
        elong > (double)ctx->cfg.max_elongation &&
        !is_two_star_blend(ctx, g, bg, noise, peak_above)) {
        reason = STARCAL_CENTROID_REJ_TRAIL;
    }
    if (reason >= 0) {
        starcal_centroid_reject_t rj;
        rj.u_px = (float)u;
        rj.v_px = (float)v;
        rj.flux = (float)sw;
        rj.peak = peak_above;
        rj.n_pix = g->n_pix;
        rj.flags = flags;
        rj.reason = (uint8_t)reason;
        store_reject(ctx, &rj);
        return;
    }
    starcal_centroid_spot_t sp;
    memset(&sp, 0, sizeof sp);
    if (has_defect) {
        // Remove the defect pixel from the sums (its weight above the background).
        const double wd = (double)g->peak - (double)bg;
        const double sw2 = sw - wd;
        if (sw2 > 0.0) {
            u = (u * sw - wd * (double)g->peak_x) / sw2;
            v = (v * sw - wd * (double)g->peak_y) / sw2;
        }
        sp.defect_x = g->peak_x;
        sp.defect_y = g->peak_y;
        sp.has_defect = 1u;
        flags |= STARCAL_SPOT_DEFECT;
        peak_above = second_peak;
    }
    sp.peak_x = has_defect ? (uint16_t)second_x : g->peak_x;
    sp.peak_y = has_defect ? (uint16_t)second_y : g->peak_y;
    sp.spot.u_px = u;
    sp.spot.v_px = v;
    sp.spot.flux = (float)sw;
    sp.spot.peak = peak_above;
    sp.spot.n_pix = (uint16_t)(g->n_pix > 65535u ? 65535u : g->n_pix);
    sp.spot.flags = flags;
    sp.u_mean_px = (float)u;
    sp.v_mean_px = (float)v;
    sp.flux_thr_adu = (float)sw;
    sp.bg_adu = bg;
    sp.noise_adu = noise;
    sp.elongation = (float)elong;
    sp.x_min = g->x_min;
    sp.x_max = g->x_max;
    sp.y_min = g->y_min;
    sp.y_max = g->y_max;
    sp.method = (uint8_t)STARCAL_CENTROID_MEAN;
    sp.n_peaks = 1u;
    sp.n_joined = 1u;
    store_spot(ctx, &sp, (float)sw);
}

// End of row y: finish the regions of row y-1 that row y did not continue, point the
// current runs at their roots, and recycle the labels merged away during this row.
static void end_row(starcal_centroid_ctx_t *ctx, row_state_t *rs, uint32_t y, int last)
{
    for (uint32_t j = 0u; j < rs->n_prev; ++j) {
        const uint16_t lab = rs->prev[j].label;
        starcal_centroid_region_t *g = &ctx->regions[lab];
        if (g->state == REG_ROOT && (last || (uint32_t)g->last_row != y)) {
            finalize_region(ctx, lab);
            g->state = REG_FREE;
            ctx->free_list[ctx->n_free++] = lab;
        }
    }
    for (uint32_t j = 0u; j < rs->n_cur; ++j) {
        rs->cur[j].label = find_root(ctx, rs->cur[j].label);
    }
    for (uint32_t j = 0u; j < ctx->n_aliases; ++j) {
        const uint16_t lab = ctx->aliases[j];
        ctx->regions[lab].state = REG_FREE;
        ctx->free_list[ctx->n_free++] = lab;
    }
    ctx->n_aliases = 0u;
    starcal_centroid_segment_t *t = rs->prev;
    rs->prev = rs->cur;
    rs->n_prev = rs->n_cur;
    rs->cur = t;
    rs->n_cur = 0u;
    rs->pi = 0u;
}

// Word-parallel skip over off-pixels (SIMD within a register, Warren, Hacker's Delight
// 2nd ed. §6-1): with lanes of L bits (L = 8 or 16) and 0 <= thr < 2^(L-1), a lane value
// a is above thr exactly when the lane's top bit is set in a | (a + c), c = 2^(L-1)-1-thr:
// for a < 2^(L-1) the sum stays below 2^L (no carry leaves the lane) and has its top bit
// iff a >= thr + 1; a >= 2^(L-1) sets the top bit of a itself. A carry into the next lane
// only comes from a lane that is on, so the word test is exactly "some lane above thr",
// whatever the byte order. Returns the start of the first 16-pixel block in [x, xe)
// holding an on-pixel (or where fewer than 16 remain); the scalar loop takes it from
// there. Thresholds outside the lane range leave x unchanged (scalar path only).
#define SKIP_BLOCK_PX 16u
static uint32_t skip_off16(const uint16_t *row, uint32_t x, uint32_t xe, int32_t thr)
{
    if (thr < 0 || thr > 0x7FFF) {
        return x;
    }
    const uint32_t c = (uint32_t)(0x7FFF - thr) * 0x00010001u;
    while (x + SKIP_BLOCK_PX <= xe) {
        uint32_t m = 0u;
        for (uint32_t k = 0u; k < SKIP_BLOCK_PX; k += 2u) {
            uint32_t wv;
            memcpy(&wv, row + x + k, sizeof wv);
            m |= wv | (wv + c);
        }
        if ((m & 0x80008000u) != 0u) {
            break;
        }
        x += SKIP_BLOCK_PX;
    }
    return x;
}

static uint32_t skip_off8(const uint8_t *row, uint32_t x, uint32_t xe, int32_t thr)
{
    if (thr < 0 || thr > 0x7F) {
        return x;
    }
    const uint32_t c = (uint32_t)(0x7F - thr) * 0x01010101u;
    while (x + SKIP_BLOCK_PX <= xe) {
        uint32_t m = 0u;
        for (uint32_t k = 0u; k < SKIP_BLOCK_PX; k += 4u) {
            uint32_t wv;
            memcpy(&wv, row + x + k, sizeof wv);
            m |= wv | (wv + c);
        }
        if ((m & 0x80808080u) != 0u) {
            break;
        }
        x += SKIP_BLOCK_PX;
    }
    return x;
}

// The pixel scan of one row for either pixel type. Pixels are compared against the
// integer threshold of their tile column; the off-pixel stretch between runs is skipped
// 16 pixels per step by SKIP (word-parallel compare), then 8 per step (compare and
// branch only), and only on-pixels do any further work.
#define SCAN_ROW_BODY(PIX, SKIP)                                                         \
    do {                                                                                 \
        uint32_t x = 0u;                                                                 \
        int in_run = 0;                                                                  \
        uint32_t run_x0 = 0u;                                                            \
        run_sums_t rsum = {0, 0, 0, 0u, 0u, 0u};                                         \
        for (uint32_t tx = 0u; tx < ctx->tiles_x; ++tx) {                                \
            const int32_t thr = ctx->row_thr[tx];                                        \
            const int32_t bgi = ctx->row_bg[tx];                                         \
            const uint32_t xe = (tx + 1u) * t < w ? (tx + 1u) * t : w;                  \
            while (x < xe) {                                                             \
                if (!in_run) {                                                           \
                    x = SKIP((PIX), x, xe, thr);                                         \
                    while (x + 8u <= xe && (int32_t)(PIX)[x] <= thr &&                   \
                           (int32_t)(PIX)[x + 1u] <= thr && (int32_t)(PIX)[x + 2u] <= thr && \
                           (int32_t)(PIX)[x + 3u] <= thr && (int32_t)(PIX)[x + 4u] <= thr && \
                           (int32_t)(PIX)[x + 5u] <= thr && (int32_t)(PIX)[x + 6u] <= thr && \
                           (int32_t)(PIX)[x + 7u] <= thr) {                              \
                        x += 8u;                                                         \
                    }                                                                    \
                    while (x < xe && (int32_t)(PIX)[x] <= thr) {                         \
                        ++x;                                                             \
                    }                                                                    \
                    if (x >= xe) {                                                       \
                        break;                                                           \
                    }                                                                    \
                    in_run = 1;                                                          \
                    run_x0 = x;                                                          \
                    rsum.sw = 0;                                                         \
                    rsum.swx = 0;                                                        \
                    rsum.swxx = 0;                                                       \
                    rsum.peak = 0u;                                                      \
                    rsum.peak_x = x;                                                     \
                    rsum.n_sat = 0u;                                                     \
                }                                                                        \
                for (; x < xe; ++x) {                                                    \
                    const int32_t val = (int32_t)(PIX)[x];                               \
                    if (val <= thr) {                                                    \
                        break;                                                           \
                    }                                                                    \
                    const int64_t wt = (int64_t)(val - bgi);                             \
                    const int64_t xx = (int64_t)x;                                       \
                    rsum.sw += wt;                                                       \
                    rsum.swx += wt * xx;                                                 \
                    rsum.swxx += wt * xx * xx;                                           \
                    if ((uint32_t)val > rsum.peak) {                                     \
                        rsum.peak = (uint32_t)val;                                       \
                        rsum.peak_x = x;                                                 \
                    }                                                                    \
                    if ((uint32_t)val >= sat) {                                          \
                        ++rsum.n_sat;                                                    \
                    }                                                                    \
                }                                                                        \
                if (x < xe) {                                                            \
                    in_run = 0;                                                          \
                    end_run(ctx, &rs, y, run_x0, x - 1u, &rsum);                         \
                    ++x;                                                                 \
                }                                                                        \
            }                                                                            \
        }                                                                                \
        if (in_run) {                                                                    \
            end_run(ctx, &rs, y, run_x0, w - 1u, &rsum);                                 \
        }                                                                                \
    } while (0)

static void extract_regions(starcal_centroid_ctx_t *ctx)
{
    const starcal_frame_view_t *f = &ctx->frame;
    const uint32_t w = f->width_px;
    const uint32_t t = ctx->tile_px;
    const uint32_t sat = ctx->sat_adu;
    ctx->n_free = 0u;
    for (uint32_t i = STARCAL_CENTROID_MAX_LABELS; i > 0u; --i) {
        ctx->regions[i - 1u].state = REG_FREE;
        ctx->free_list[ctx->n_free++] = (uint16_t)(i - 1u);
    }
    ctx->n_aliases = 0u;
    row_state_t rs = {ctx->runs_a, 0u, 0u, ctx->runs_b, 0u};
    for (uint32_t y = 0u; y < f->height_px; ++y) {
        row_levels(ctx, y);
        if (f->data8 != NULL) {
            const uint8_t *row = f->data8 + (size_t)y * f->stride_px;
            SCAN_ROW_BODY(row, skip_off8);
        } else {
            const uint16_t *row = f->data16 + (size_t)y * f->stride_px;
            SCAN_ROW_BODY(row, skip_off16);
        }
        end_row(ctx, &rs, y, 0);
    }
    end_row(ctx, &rs, f->height_px, 1);
}

/* ---- fragment joining ------------------------------------------------------------- */

// Chebyshev gap between the bounding boxes of two spots: the larger of the numbers of
// pixel columns and rows strictly between them (0 when they touch or overlap).
static uint32_t box_gap(const starcal_centroid_spot_t *a, const starcal_centroid_spot_t *b)
{
    const uint32_t lo_x = a->x_min > b->x_min ? a->x_min : b->x_min;
    const uint32_t hi_x = a->x_max < b->x_max ? a->x_max : b->x_max;
    const uint32_t lo_y = a->y_min > b->y_min ? a->y_min : b->y_min;
    const uint32_t hi_y = a->y_max < b->y_max ? a->y_max : b->y_max;
    const uint32_t gx = lo_x > hi_x + 1u ? lo_x - hi_x - 1u : 0u;
    const uint32_t gy = lo_y > hi_y + 1u ? lo_y - hi_y - 1u : 0u;
    return gx > gy ? gx : gy;
}

static uint32_t join_root(const uint16_t *parent, uint32_t i)
{
    for (uint32_t guard = 0u; guard < STARCAL_MAX_SPOTS && parent[i] != i; ++guard) {
        i = parent[i];
    }
    return i;
}

// Fragment joining (config join_gap_px > 0): the kept regions are linked friends-of-
// friends (the percolation grouping of Davis, Efstathiou, Frenk & White 1985, ApJ 292,
// 371, with the box gap as the linking length) when their bounding boxes are at most
// join_gap_px apart (box_gap), and every
// group becomes one spot before the refinement: the member with the largest thresholded
// flux is kept, with the union box, the summed flux and pixel count, the flux-weighted
// thresholded centre (weights max(flux_thr, 0), equal when all are 0), the OR of the
// flags, and the peak pixel of the member with the highest peak (the refinement's
// primary peak and window centre follow from them). O(n^2) in the kept spots.
static void join_fragments(starcal_centroid_ctx_t *ctx)
{
    const uint32_t gap = ctx->cfg.join_gap_px;
    const uint32_t n = ctx->result.n_spots;
    if (gap == 0u || n < 2u) {
        return;
    }
    uint16_t *parent = ctx->join_parent;
    for (uint32_t i = 0u; i < n; ++i) {
        parent[i] = (uint16_t)i;
    }
    for (uint32_t i = 0u; i < n; ++i) {
        for (uint32_t j = i + 1u; j < n; ++j) {
            if (box_gap(&ctx->spots[i], &ctx->spots[j]) > gap) {
                continue;
            }
            const uint32_t ri = join_root(parent, i), rj = join_root(parent, j);
            if (ri == rj) {
                continue;
            }
            // The root is the brighter member (thresholded flux; ties: lower index).
            const float fi = ctx->spots[ri].flux_thr_adu, fj = ctx->spots[rj].flux_thr_adu;
            const int keep_i = fi > fj || (fi == fj && ri < rj);
            parent[keep_i ? rj : ri] = (uint16_t)(keep_i ? ri : rj);
        }
    }
    for (uint32_t i = 0u; i < n; ++i) {
        parent[i] = (uint16_t)join_root(parent, i);
    }
    for (uint32_t r = 0u; r < n; ++r) {
        if (parent[r] != r) {
            continue;
        }
        starcal_centroid_spot_t *g = &ctx->spots[r];
        double sw = 0.0, su = 0.0, sv = 0.0, su0 = 0.0, sv0 = 0.0;
        uint32_t n_members = 0u, n_pix = 0u, n_join = 0u;
        float flux = 0.0f;
        const starcal_centroid_spot_t *top = g;
        for (uint32_t i = 0u; i < n; ++i) {
            if (parent[i] != r) {
                continue;
            }
            const starcal_centroid_spot_t *m = &ctx->spots[i];
            const double w = m->flux_thr_adu > 0.0f ? (double)m->flux_thr_adu : 0.0;
            sw += w;
            su += w * (double)m->u_mean_px;
            sv += w * (double)m->v_mean_px;
            su0 += (double)m->u_mean_px;
            sv0 += (double)m->v_mean_px;
            ++n_members;
            n_pix += m->spot.n_pix;
            n_join += m->n_joined;
            flux += m->flux_thr_adu;
            if (m->spot.peak > top->spot.peak) {
                top = m;
            }
            if (i == r) {
                continue;
            }
            g->x_min = m->x_min < g->x_min ? m->x_min : g->x_min;
            g->x_max = m->x_max > g->x_max ? m->x_max : g->x_max;
            g->y_min = m->y_min < g->y_min ? m->y_min : g->y_min;
            g->y_max = m->y_max > g->y_max ? m->y_max : g->y_max;
            g->spot.flags |= (uint16_t)(m->spot.flags & (uint16_t)~STARCAL_SPOT_DEFECT);
            if (!g->has_defect && m->has_defect) {
                g->has_defect = 1u;
                g->defect_x = m->defect_x;
                g->defect_y = m->defect_y;
                g->spot.flags |= STARCAL_SPOT_DEFECT;
            }
        }
        if (n_members < 2u) {
            continue;
        }
        const double u = sw > 0.0 ? su / sw : su0 / (double)n_members;
        const double v = sw > 0.0 ? sv / sw : sv0 / (double)n_members;
        g->peak_x = top->peak_x;
        g->peak_y = top->peak_y;
        g->spot.peak = top->spot.peak;
        g->u_mean_px = (float)u;
        g->v_mean_px = (float)v;
        g->spot.u_px = u;
        g->spot.v_px = v;
        g->flux_thr_adu = flux;
        g->spot.flux = flux;
        g->spot.n_pix = (uint16_t)(n_pix > 65535u ? 65535u : n_pix);
        g->n_joined = (uint8_t)(n_join > 255u ? 255u : n_join);
    }
    uint32_t kept = 0u;
    for (uint32_t i = 0u; i < n; ++i) {
        if (parent[i] == i) {
            ctx->spots[kept++] = ctx->spots[i];
        }
    }
    ctx->result.n_joined = n - kept;
    ctx->result.n_accepted -= n - kept;
    ctx->result.n_spots = kept;
}

/* ---- refinement -------------------------------------------------------------------- */

// Copy a window of the frame around (cx, cy) into ctx->win; saturated pixels become -1.
static void load_window(starcal_centroid_ctx_t *ctx, int32_t cx, int32_t cy, int32_t half,
                        window_t *wd)
{
    const starcal_frame_view_t *f = &ctx->frame;
    int32_t xa = cx - half, xb = cx + half, ya = cy - half, yb = cy + half;
    if (xa < 0) {
        xa = 0;
    }
    if (ya < 0) {
        ya = 0;
    }
    if (xb > (int32_t)f->width_px - 1) {
        xb = (int32_t)f->width_px - 1;
    }
    if (yb > (int32_t)f->height_px - 1) {
        yb = (int32_t)f->height_px - 1;
    }
    wd->xa = xa;
    wd->ya = ya;
    wd->nx = (uint32_t)(xb - xa + 1);
    wd->ny = (uint32_t)(yb - ya + 1);
    for (uint32_t j = 0u; j < wd->ny; ++j) {
        for (uint32_t i = 0u; i < wd->nx; ++i) {
            const uint32_t val = px_at(f, (uint32_t)xa + i, (uint32_t)ya + j);
            ctx->win[j * wd->nx + i] = val >= ctx->sat_adu ? WIN_SATURATED : (float)val;
        }
    }
}

// erf from the context's table (filled by starcal_centroid_init): nodes x_m = m h,
// h = 1/ERF_TAB_PER_UNIT on [0, ERF_TAB_MAX], holding erf(x_m) and h erf'(x_m); cubic
// Hermite interpolation between nodes, error <= h^4/384 max|erf^(4)| = 4.4 h^4/384
// = 1.1e-8 (Burden & Faires, Numerical Analysis, Thm. 3.9); odd symmetry below 0,
// +-1 beyond ERF_TAB_MAX (1 - erf(6) = 2e-17).
static double erf_tab(const double *tab, double u)
{
    const double x = u < 0.0 ? -u : u;
    if (!(x < ERF_TAB_MAX)) {
        return u < 0.0 ? -1.0 : 1.0;
    }
    const double t = x * (double)ERF_TAB_PER_UNIT;
    const uint32_t m = (uint32_t)t;
    const double f = t - (double)m;
    const double *q = tab + (size_t)m * 2u;
    const double y0 = q[0], d0 = q[1], y1 = q[2], d1 = q[3];
    const double c2 = 3.0 * (y1 - y0) - 2.0 * d0 - d1;
    const double c3 = 2.0 * (y0 - y1) + d0 + d1;
    const double v = y0 + f * (d0 + f * (c2 + f * c3));
    return u < 0.0 ? -v : v;
}

// Pixel-integrated Gaussian along one axis (the PSF is separable):
//   E_i = 1/2 [erf((i + 1/2 - c)/(sqrt2 s)) - erf((i - 1/2 - c)/(sqrt2 s))]
//   dE_i/dc = phi(i - 1/2 - c) - phi(i + 1/2 - c),  phi(t) = exp(-t^2/(2 s^2))/(sqrt(2 pi) s)
//   dE_i/ds = -[(i + 1/2 - c) phi(i + 1/2 - c) - (i - 1/2 - c) phi(i - 1/2 - c)] / s
// The Gaussian at the n + 1 pixel edges t_m = t_0 + m by recurrence from the edge m0
// nearest the centre outwards: g(t + 1) = g(t) r, then r <- r q, with
// r = exp(-(2t + 1) a), q = exp(-2a), a = 1/(2 s^2) (downwards likewise with t -> -t):
// four exp per axis, every ratio <= 1 (no overflow), relative error ~ n ulp.
static void axis_terms(const double *tab, double c, double s, int32_t start, uint32_t n,
                       double *e, double *dc, double *ds)
{
    const double k = 1.0 / (SQRT2 * s);
    const double t_first = (double)start - 0.5 - c;
    double erf_lo = erf_tab(tab, t_first * k);
    for (uint32_t i = 0u; i < n; ++i) {
        const double erf_hi = erf_tab(tab, (t_first + (double)(i + 1u)) * k);
        e[i] = 0.5 * (erf_hi - erf_lo);
        erf_lo = erf_hi;
    }
    if (dc == NULL) {
        return;
    }
    double g[2 * STARCAL_CENTROID_MAX_FIT_HALF + 2];
    const double a = 1.0 / (2.0 * s * s);
    const uint32_t m0 = -t_first <= 0.0 ? 0u
                        : (-t_first >= (double)n ? n : (uint32_t)(-t_first + 0.5));
    const double t0 = t_first + (double)m0;
    const double q = starcal_exp(-2.0 * a);
    g[m0] = starcal_exp(-t0 * t0 * a);
    double r = starcal_exp(-(2.0 * t0 + 1.0) * a);
    for (uint32_t m = m0; m < n; ++m) {
        g[m + 1u] = g[m] * r;
        r *= q;
    }
    r = starcal_exp(-(1.0 - 2.0 * t0) * a);
    for (uint32_t m = m0; m > 0u; --m) {
        g[m - 1u] = g[m] * r;
        r *= q;
    }
    const double norm = INV_SQRT_2PI / s;
    for (uint32_t i = 0u; i < n; ++i) {
        const double t_lo = t_first + (double)i;
        const double phi_lo = norm * g[i], phi_hi = norm * g[i + 1u];
        dc[i] = phi_lo - phi_hi;
        ds[i] = -((t_lo + 1.0) * phi_hi - t_lo * phi_lo) / s;
    }
}

// Weighted chi^2 of the model with parameters p = (x, y, F, s, B) over the window with
// the per-pixel weights ctx->wgt of the current iteration (trial axis terms in ax_t).
static double fit_chi2(starcal_centroid_ctx_t *ctx, const window_t *wd, const double p[5])
{
    double *ex = ctx->ax_t[0];
    double *ey = ctx->ax_t[1];
    axis_terms(ctx->erf_tab, p[0], p[3], wd->xa, wd->nx, ex, NULL, NULL);
    axis_terms(ctx->erf_tab, p[1], p[3], wd->ya, wd->ny, ey, NULL, NULL);
    double chi2 = 0.0;
    for (uint32_t j = 0u; j < wd->ny; ++j) {
        for (uint32_t i = 0u; i < wd->nx; ++i) {
            const uint32_t k = j * wd->nx + i;
            const float d = ctx->win[k];
            if (d < 0.0f) {
                continue;
            }
            const double r = (double)d - (p[4] + p[2] * ex[i] * ey[j]);
            chi2 += (double)ctx->wgt[k] * r * r;
        }
    }
    return chi2;
}

// Normal equations of the Gauss fit at p = (x, y, F, s, B): A = J^T W J (lower triangle
// filled, then mirrored), g = J^T W r, returns chi^2 = r^T W r, with the weights
// W = 1/(noise^2 + F E/gain) of this p stored in ctx->wgt. The Jacobian of
// mu_ij = B + F Ex_i Ey_j is, per row j, a combination of four functions of i,
// u = (dEx/dc, Ex, dEx/ds, 1):
//   J_x = (F Ey) u0, J_y = (F dEy/dc) u1, J_F = Ey u1, J_s = (F dEy/ds) u1 + (F Ey) u2,
//   J_B = u3
// (separable PSF: dE/ds of the product is Ex' Ey + Ex Ey'), so each row accumulates the
// 4 x 4 sums S = sum_i w u u^T and R = sum_i w u r, and A, g follow from them once per
// row: 17 accumulations per pixel instead of 21, 30 multiplications fewer.
static double fit_normal_eq(starcal_centroid_ctx_t *ctx, const window_t *wd, const double p[5],
                            double noise2, double inv_gain, double a[25], double g[5])
{
    const double *ex = ctx->ax_e[0], *ey = ctx->ax_e[1];
    const double *dxc = ctx->ax_dc[0], *dyc = ctx->ax_dc[1];
    const double *dxs = ctx->ax_ds[0], *dys = ctx->ax_ds[1];
    const double flux = p[2], bg = p[4];
    memset(a, 0, 25u * sizeof a[0]);
    memset(g, 0, 5u * sizeof g[0]);
    double chi2 = 0.0;
    for (uint32_t j = 0u; j < wd->ny; ++j) {
        double s00 = 0.0, s01 = 0.0, s02 = 0.0, s03 = 0.0, s11 = 0.0, s12 = 0.0, s13 = 0.0;
        double s22 = 0.0, s23 = 0.0, s33 = 0.0, r0 = 0.0, r1 = 0.0, r2 = 0.0, r3 = 0.0;
        const double fy = flux * ey[j];
        const float *wrow = ctx->win + (size_t)j * wd->nx;
        float *wgt = ctx->wgt + (size_t)j * wd->nx;
        for (uint32_t i = 0u; i < wd->nx; ++i) {
            const float d = wrow[i];
            if (d < 0.0f) {
                continue;
            }
            const double m = fy * ex[i];
            const double sig = m > 0.0 ? m : 0.0;
            const double wt = 1.0 / (noise2 + sig * inv_gain);
            wgt[i] = (float)wt;
            const double r = (double)d - (bg + m);
            const double u0 = dxc[i], u1 = ex[i], u2 = dxs[i];
            const double w0 = wt * u0, w1 = wt * u1, w2 = wt * u2, wr = wt * r;
            s00 += w0 * u0;
            s01 += w0 * u1;
            s02 += w0 * u2;
            s03 += w0;
            s11 += w1 * u1;
            s12 += w1 * u2;
            s13 += w1;
            s22 += w2 * u2;
            s23 += w2;
            s33 += wt;
            r0 += wr * u0;
            r1 += wr * u1;
            r2 += wr * u2;
            r3 += wr;
            chi2 += wr * r;
        }
        // Row coefficients: J_x = al u0, J_y = be u1, J_F = ga u1, J_s = de u1 + al u2.
        const double al = fy, be = flux * dyc[j], ga = ey[j], de = flux * dys[j];
        const double t3 = de * s11 + al * s12; // sum w u1 J_s / (row coefficient of u1)
        a[0] += al * al * s00;
        a[5] += al * be * s01;
        a[6] += be * be * s11;
        a[10] += al * ga * s01;
        a[11] += be * ga * s11;
        a[12] += ga * ga * s11;
        a[15] += al * (de * s01 + al * s02);
        a[16] += be * t3;
        a[17] += ga * t3;
        a[18] += de * de * s11 + 2.0 * al * de * s12 + al * al * s22;
        a[20] += al * s03;
        a[21] += be * s13;
        a[22] += ga * s13;
        a[23] += de * s13 + al * s23;
        a[24] += s33;
        g[0] += al * r0;
        g[1] += be * r1;
        g[2] += ga * r1;
        g[3] += de * r1 + al * r2;
        g[4] += r3;
    }
    for (int m = 0; m < 5; ++m) {
        for (int q = 0; q < m; ++q) {
            a[q * 5 + m] = a[m * 5 + q];
        }
    }
    return chi2;
}

// Weighted least-squares fit of a pixel-integrated Gaussian with free centre, flux,
// width and background (Levenberg-Marquardt, Madsen-Nielsen-Tingleff 2004 §3.2, with
// iteratively re-weighted variances noise^2 + signal/gain: the ML estimate for
// Poisson + Gaussian noise at high counts). Returns 1 on success with p filled.
static int fit_gauss(starcal_centroid_ctx_t *ctx, const window_t *wd, double p[5],
                     double noise, double max_shift)
{
    const double noise2 = noise * noise;
    const double inv_gain = 1.0 / (double)ctx->cfg.gain_e_per_adu;
    const double x_init = p[0];
    const double y_init = p[1];
    double lambda = 1e-3;
    uint32_t n_used = 0u;
    for (uint32_t i = 0u; i < wd->nx * wd->ny; ++i) {
        if (ctx->win[i] >= 0.0f) {
            ++n_used;
        }
    }
    if (n_used < 8u) {
        return 0;
    }
    for (int it = 0; it < FIT_MAX_ITER; ++it) {
        axis_terms(ctx->erf_tab, p[0], p[3], wd->xa, wd->nx, ctx->ax_e[0], ctx->ax_dc[0],
                   ctx->ax_ds[0]);
        axis_terms(ctx->erf_tab, p[1], p[3], wd->ya, wd->ny, ctx->ax_e[1], ctx->ax_dc[1],
                   ctx->ax_ds[1]);
        double a[25];
        double g[5];
        const double chi2 = fit_normal_eq(ctx, wd, p, noise2, inv_gain, a, g);
        int accepted = 0;
        double step[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
        for (int tr = 0; tr < FIT_MAX_TRIES && !accepted; ++tr) {
            double l[25];
            memcpy(l, a, sizeof l);
            for (int m = 0; m < 5; ++m) {
                l[m * 5 + m] *= 1.0 + lambda;
            }
            if (starcal_mat_cholesky(5u, l) != STARCAL_OK) {
                lambda *= 10.0;
                continue;
            }
            starcal_mat_chol_solve(5u, l, g, step);
            double pn[5];
            for (int m = 0; m < 5; ++m) {
                pn[m] = p[m] + step[m];
            }
            if (!(pn[3] >= FIT_SIGMA_MIN_PX && pn[3] <= FIT_SIGMA_MAX_PX && pn[2] > 0.0) ||
                !isfinite(pn[0]) || !isfinite(pn[1]) || !isfinite(pn[4])) {
                lambda *= 10.0;
                continue;
            }
            // A small step (near the minimum the Gauss-Newton model is accurate: the PSF
            // changes by < 3 % of a sigma) is taken without the chi^2 test.
            const int small = fabs(step[0]) < FIT_TRUST_PX && fabs(step[1]) < FIT_TRUST_PX &&
                              fabs(step[3]) < FIT_TRUST_PX && fabs(step[2]) < FIT_TRUST_REL * p[2];
            if (small || fit_chi2(ctx, wd, pn) <= chi2) {
                memcpy(p, pn, sizeof pn);
                lambda = lambda > 1e-9 ? lambda * 0.1 : lambda;
                accepted = 1;
            } else {
                lambda *= 10.0;
            }
        }
        if (!accepted) {
            break; // no step lowers chi^2: at the minimum (or stuck; checked below)
        }
        if (fabs(step[0]) < FIT_STEP_TOL_PX && fabs(step[1]) < FIT_STEP_TOL_PX) {
            break;
        }
    }
    if (!isfinite(p[0]) || !isfinite(p[1]) || fabs(p[0] - x_init) > max_shift ||
        fabs(p[1] - y_init) > max_shift || !(p[2] > 0.0) || p[3] < FIT_SIGMA_MIN_PX ||
        p[3] > FIT_SIGMA_MAX_PX) {
        return 0;
    }
    return 1;
}

// Adaptive Gaussian-windowed centre of gravity (SExtractor's winpos iteration with the
// window size adapted as in Bernstein & Jarvis 2002): with weights
// W = exp(-r^2/(2 s^2)) on the background-subtracted pixels I,
//   c <- c + 2 sum(W I (x - c)) / sum(W I),   s^2 <- sum(W I r^2) / sum(W I)
// (for a Gaussian of width sigma and s = sigma the factor 2 makes the step exact, and
// the weighted second moment r^2 is 2 s^2 sigma^2 / (s^2 + sigma^2) = sigma^2).
// Separable weights: one exp per row and column per iteration. Returns 1 on success.
static int windowed_centroid(starcal_centroid_ctx_t *ctx, const window_t *wd, double bg,
                             double *xc, double *yc, double *s_out, double max_shift)
{
    double x = *xc, y = *yc;
    double s = *s_out;
    double *wx = ctx->ax_e[0];
    double *wy = ctx->ax_e[1];
    int ok = 0;
    for (int it = 0; it < WIN_MAX_ITER; ++it) {
        const double inv2s2 = 1.0 / (2.0 * s * s);
        for (uint32_t i = 0u; i < wd->nx; ++i) {
            const double d = (double)(wd->xa + (int32_t)i) - x;
            wx[i] = starcal_exp(-d * d * inv2s2);
        }
        for (uint32_t j = 0u; j < wd->ny; ++j) {
            const double d = (double)(wd->ya + (int32_t)j) - y;
            wy[j] = starcal_exp(-d * d * inv2s2);
        }
        double sw = 0.0, sx = 0.0, sy = 0.0, sr = 0.0;
        for (uint32_t j = 0u; j < wd->ny; ++j) {
            const double dy = (double)(wd->ya + (int32_t)j) - y;
            for (uint32_t i = 0u; i < wd->nx; ++i) {
                const float dv = ctx->win[j * wd->nx + i];
                if (dv < 0.0f) {
                    continue;
                }
                const double dx = (double)(wd->xa + (int32_t)i) - x;
                const double wi = wx[i] * wy[j] * ((double)dv - bg);
                sw += wi;
                sx += wi * dx;
                sy += wi * dy;
                sr += wi * (dx * dx + dy * dy);
            }
        }
        if (!(sw > 0.0)) {
            return 0;
        }
        const double ddx = 2.0 * sx / sw;
        const double ddy = 2.0 * sy / sw;
        x += ddx;
        y += ddy;
        // Per-axis weighted second moment sr/(2 sw) = s^2 sigma^2/(s^2 + sigma^2); the
        // update s^2 <- 2 m is the fixed point s = sigma.
        double s2 = sr / sw;
        if (s2 < 0.09) {
            s2 = 0.09;
        } else if (s2 > 36.0) {
            s2 = 36.0;
        }
        s = sqrt(s2);
        if (ddx * ddx + ddy * ddy < WIN_STEP_TOL_PX2) {
            ok = 1;
            break;
        }
    }
    if (!ok || !isfinite(x) || !isfinite(y) || fabs(x - *xc) > max_shift ||
        fabs(y - *yc) > max_shift) {
        return 0;
    }
    *xc = x;
    *yc = y;
    *s_out = s;
    return 1;
}

// Count significant local maxima in the window: strict 8-neighbour maxima at least
// BLEND_MIN_SEP_PX from the primary peak that rise above the lowest pixel on the
// straight line to the primary by max(3 noise, blend_contrast * peak).
static uint8_t count_peaks(const starcal_centroid_ctx_t *ctx, const window_t *wd, int32_t px,
                           int32_t py, float bg, float noise, float peak_above, float dip_frac,
                           int32_t *pk_x, int32_t *pk_y, uint32_t pk_cap)
{
    const float need = ctx->cfg.blend_contrast * peak_above;
    const float inv_gain = 1.0f / ctx->cfg.gain_e_per_adu;
    const float thr = bg + ctx->cfg.k_sigma * noise;
    uint32_t n = 1u;
    const int32_t nx = (int32_t)wd->nx, ny = (int32_t)wd->ny;
    for (int32_t j = 0; j < ny; ++j) {
        for (int32_t i = 0; i < nx; ++i) {
            float v = ctx->win[j * nx + i];
            if (v < 0.0f || v <= thr) {
                continue; // saturated plateaus and sub-threshold pixels are no peaks
            }
            const int32_t gx = wd->xa + i, gy = wd->ya + j;
            const int32_t ddx = gx - px, ddy = gy - py;
            if ((ddx < 0 ? -ddx : ddx) < BLEND_MIN_SEP_PX &&
                (ddy < 0 ? -ddy : ddy) < BLEND_MIN_SEP_PX) {
                continue;
            }
            int is_max = 1;
            for (int32_t b = -1; b <= 1 && is_max; ++b) {
                for (int32_t a = -1; a <= 1; ++a) {
                    if ((a == 0 && b == 0) || i + a < 0 || i + a >= nx || j + b < 0 ||
                        j + b >= ny) {
                        continue;
                    }
                    const float q = ctx->win[(j + b) * nx + (i + a)];
                    if (q < 0.0f || q >= v) {
                        is_max = 0;
                        break;
                    }
                }
            }
            if (!is_max) {
                continue;
            }
            // Lowest pixel on the segment to the primary peak (nearest-pixel samples).
            const int32_t steps = (ddx < 0 ? -ddx : ddx) > (ddy < 0 ? -ddy : ddy)
                                      ? (ddx < 0 ? -ddx : ddx)
                                      : (ddy < 0 ? -ddy : ddy);
            float lowest = v;
            for (int32_t k = 1; k < steps; ++k) {
                const float fx = (float)gx - (float)ddx * (float)k / (float)steps;
                const float fy = (float)gy - (float)ddy * (float)k / (float)steps;
                const int32_t sx = (int32_t)floorf(fx + 0.5f) - wd->xa;
                const int32_t sy = (int32_t)floorf(fy + 0.5f) - wd->ya;
                if (sx < 0 || sy < 0 || sx >= nx || sy >= ny) {
                    continue;
                }
                const float q = ctx->win[sy * nx + sx];
                if (q >= 0.0f && q < lowest) {
                    lowest = q;
                }
            }
            // 3 sigma of the peak pixel's own noise (background + shot noise at the gain).
            const float pix_sig = sqrtf(noise * noise + (v - bg) * inv_gain);
            float need_here = need > 3.0f * pix_sig ? need : 3.0f * pix_sig;
            if (need_here < dip_frac * (v - bg)) {
                need_here = dip_frac * (v - bg);
            }
            if (v - lowest >= need_here && n < 255u) {
                if (n - 1u < pk_cap) {
                    pk_x[n - 1u] = gx;
                    pk_y[n - 1u] = gy;
                }
                ++n;
            }
        }
    }
    return (uint8_t)n;
}

// Two deblended spots nearer than this [px] are one star.
#define DUP_RADIUS_PX 1.5
// Deblending: at most this many secondary peaks of one region become spots of their own.
#define MAX_SPLIT 3

// Exclude the window pixels nearer to the neighbour peak (ox, oy) than to (cx, cy).
static void mask_neighbour(starcal_centroid_ctx_t *ctx, const window_t *wd, int32_t cx,
                           int32_t cy, int32_t ox, int32_t oy)
{
    for (uint32_t j = 0u; j < wd->ny; ++j) {
        for (uint32_t i = 0u; i < wd->nx; ++i) {
            const int32_t x = wd->xa + (int32_t)i, y = wd->ya + (int32_t)j;
            const int32_t d_own = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            const int32_t d_nb = (x - ox) * (x - ox) + (y - oy) * (y - oy);
            if (d_nb < d_own) {
                ctx->win[j * wd->nx + i] = WIN_DEFECT;
            }
        }
    }
}

// A secondary peak on a star's wing is a defect when its 4 neighbours average less than
// CHILD_SHARP_RATIO of its height above background (a linear wing cancels in the mean
// of opposite neighbours; a PSF of sigma >= 0.6 px has >= 0.33).
#define CHILD_SHARP_RATIO 0.2f
static int is_sharp_on_wing(const starcal_centroid_ctx_t *ctx, const window_t *wd, uint32_t i,
                            uint32_t j, float bg, float q_above)
{
    float sum = 0.0f;
    uint32_t n = 0u;
    const int32_t di[4] = {-1, 1, 0, 0}, dj[4] = {0, 0, -1, 1};
    for (int k = 0; k < 4; ++k) {
        const int32_t a = (int32_t)i + di[k], b = (int32_t)j + dj[k];
        if (a < 0 || b < 0 || a >= (int32_t)wd->nx || b >= (int32_t)wd->ny) {
            continue;
        }
        const float v = ctx->win[(uint32_t)b * wd->nx + (uint32_t)a];
        if (v < 0.0f) {
            continue;
        }
        sum += v - bg;
        ++n;
    }
    return (n > 0u && sum / (float)n < CHILD_SHARP_RATIO * q_above) ? 1 : 0;
}

// Split a region with secondary peaks separated by a clear dip (TRAIL_BLEND_DIP) into
// one spot per peak: the children are appended to the spot list (refined later in the
// same loop), and sp is re-centred on its own peak. Returns 1 when it split.
static int split_spot(starcal_centroid_ctx_t *ctx, starcal_centroid_spot_t *sp,
                      const window_t *wd, int32_t px, int32_t py, float bg, float noise)
{
    int32_t qx[MAX_SPLIT], qy[MAX_SPLIT];
    const uint8_t n = count_peaks(ctx, wd, px, py, bg, noise, sp->spot.peak, TRAIL_BLEND_DIP,
                                  qx, qy, MAX_SPLIT);
    if (n < 2u) {
        return 0;
    }
    uint32_t ns = (uint32_t)n - 1u;
    if (ns > MAX_SPLIT) {
        ns = MAX_SPLIT;
    }
    uint32_t kn = 0u;
    uint32_t n_children = 0u;
    int32_t dn = 0x7FFFFFFF;
    for (uint32_t k = 0u; k < ns; ++k) {
        const int32_t d = (qx[k] - px) * (qx[k] - px) + (qy[k] - py) * (qy[k] - py);
        const uint32_t i = (uint32_t)(qx[k] - wd->xa), j = (uint32_t)(qy[k] - wd->ya);
        const float q_above = ctx->win[j * wd->nx + i] - bg;
        if (is_sharp_on_wing(ctx, wd, i, j, bg, q_above)) {
            // A sharp secondary peak is a defect on the wing, not a star.
            if (!sp->has_defect) {
                sp->has_defect = 1u;
                sp->defect_x = (uint16_t)qx[k];
                sp->defect_y = (uint16_t)qy[k];
                sp->spot.flags |= STARCAL_SPOT_DEFECT;
            }
            continue;
        }
        ++n_children;
        starcal_centroid_spot_t child = *sp;
        child.spot.u_px = (double)qx[k];
        child.spot.v_px = (double)qy[k];
        child.spot.peak = q_above;
        child.peak_x = (uint16_t)qx[k];
        child.peak_y = (uint16_t)qy[k];
        if (d < dn) {
            dn = d;
            kn = k;
        }
        child.spot.flags |= STARCAL_SPOT_BLENDED;
        child.split = 1u;
        child.other_x = (uint16_t)px;
        child.other_y = (uint16_t)py;
        child.u_mean_px = (float)qx[k];
        child.v_mean_px = (float)qy[k];
        ++ctx->result.n_accepted;
        if (ctx->result.n_spots < STARCAL_MAX_SPOTS) {
            ctx->spots[ctx->result.n_spots++] = child;
        } else {
            ctx->result.flags |= STARCAL_CENTROID_OVERFLOW_SPOTS;
        }
    }
    if (n_children == 0u) {
        return 0;
    }
    sp->split = 1u;
    sp->other_x = (uint16_t)qx[kn];
    sp->other_y = (uint16_t)qy[kn];
    sp->spot.u_px = (double)px;
    sp->spot.v_px = (double)py;
    sp->spot.flags |= STARCAL_SPOT_BLENDED;
    return 1;
}

// Starting width of the Gauss fit from the peak and its four neighbours (above the
// background bg): for a sampled Gaussian, ln I(c - 1) + ln I(c + 1) - 2 ln I(c) =
// -1/s^2 along each axis (three-point Gaussian interpolation), and pixel integration
// adds ~1/12 px^2 to s^2. Averaged over the two axes, clamped to [0.3, 3] px; 1 px (the
// middle of the designed range) when a neighbour is missing, flagged or not below the
// peak. Only the start: the fit's minimum does not depend on it, its iterations do.
static double fit_start_sigma(const starcal_centroid_ctx_t *ctx, const window_t *wd,
                              int32_t px, int32_t py, float bg)
{
    const int32_t i = px - wd->xa, j = py - wd->ya;
    if (i < 1 || j < 1 || i + 1 >= (int32_t)wd->nx || j + 1 >= (int32_t)wd->ny) {
        return 1.0;
    }
    const float *w = ctx->win + (size_t)j * wd->nx + (size_t)i;
    const int32_t nx = (int32_t)wd->nx;
    const double c0 = (double)w[0] - (double)bg;
    const double xm = (double)w[-1] - (double)bg, xp = (double)w[1] - (double)bg;
    const double ym = (double)w[-nx] - (double)bg, yp = (double)w[nx] - (double)bg;
    if (w[0] < 0.0f || w[-1] < 0.0f || w[1] < 0.0f || w[-nx] < 0.0f || w[nx] < 0.0f ||
        !(xm > 0.0 && xp > 0.0 && ym > 0.0 && yp > 0.0) ||
        !(c0 > xm && c0 > xp && c0 > ym && c0 > yp)) {
        return 1.0;
    }
    const double kx = starcal_log(c0 * c0 / (xm * xp)), ky = starcal_log(c0 * c0 / (ym * yp));
    double s2 = 0.5 * (1.0 / kx + 1.0 / ky) - 1.0 / 12.0;
    if (s2 < 0.09) {
        s2 = 0.09;
    } else if (s2 > 9.0) {
        s2 = 9.0;
    }
    return sqrt(s2);
}

static void refine_spot(starcal_centroid_ctx_t *ctx, starcal_centroid_spot_t *sp)
{
    window_t wd;
    int32_t half = (int32_t)ctx->cfg.fit_half_px;
    float bg = sp->bg_adu, noise = sp->noise_adu;
    for (int pass = 0; pass < 2; ++pass) {
        const int32_t cx = (int32_t)floor(sp->spot.u_px + 0.5);
        const int32_t cy = (int32_t)floor(sp->spot.v_px + 0.5);
        half = (int32_t)ctx->cfg.fit_half_px;
        if (!sp->split) {
            // Large (bright, saturated) spots get a window covering their box.
            int32_t ext = (int32_t)(sp->x_max - sp->x_min);
            if ((int32_t)(sp->y_max - sp->y_min) > ext) {
                ext = (int32_t)(sp->y_max - sp->y_min);
            }
            if (ext / 2 + 2 > half) {
                half = ext / 2 + 2;
            }
            if (half > STARCAL_CENTROID_MAX_FIT_HALF) {
                half = STARCAL_CENTROID_MAX_FIT_HALF;
            }
        }
        load_window(ctx, cx, cy, half, &wd);
        if (sp->has_defect) {
            const int32_t i = (int32_t)sp->defect_x - wd.xa, j = (int32_t)sp->defect_y - wd.ya;
            if (i >= 0 && j >= 0 && i < (int32_t)wd.nx && j < (int32_t)wd.ny) {
                ctx->win[(uint32_t)j * wd.nx + (uint32_t)i] = WIN_DEFECT;
            }
        }
        if (sp->split) {
            mask_neighbour(ctx, &wd, cx, cy, (int32_t)sp->other_x, (int32_t)sp->other_y);
        }
        bg_at(ctx, (float)sp->spot.u_px, (float)sp->spot.v_px, &bg, &noise);
        sp->bg_adu = bg;
        sp->noise_adu = noise;
        // Primary peak: the region's own peak pixel (a brighter defect or neighbour in the
        // window must not take its place).
        const int32_t px = (int32_t)sp->peak_x, py = (int32_t)sp->peak_y;
        sp->n_peaks = count_peaks(ctx, &wd, px, py, bg, noise, sp->spot.peak, 0.0f, NULL, NULL, 0u);
        if (sp->n_peaks >= 2u) {
            sp->spot.flags |= STARCAL_SPOT_BLENDED;
        }
        if (pass == 0 && !sp->split && sp->n_peaks >= 2u &&
            split_spot(ctx, sp, &wd, px, py, bg, noise)) {
            continue;
        }
        break;
    }
    // Aperture flux over the window (background-subtracted; saturated pixels at full
    // scale), the flux of the MEAN and WINDOWED methods.
    double ap = 0.0;
    for (uint32_t j = 0u; j < wd.ny; ++j) {
        for (uint32_t i = 0u; i < wd.nx; ++i) {
            const float v = ctx->win[j * wd.nx + i];
            if (v == WIN_DEFECT) {
                continue;
            }
            ap += (v == WIN_SATURATED ? (double)ctx->sat_adu : (double)v) - (double)bg;
        }
    }
    if (ap < 0.0) {
        ap = 0.0;
    }
    const double max_shift = (double)half;
    const starcal_centroid_method_t m = ctx->cfg.method;
    int done = 0;
    if (m == STARCAL_CENTROID_GAUSS_FIT) {
        const double s_fit =
            fit_start_sigma(ctx, &wd, (int32_t)sp->peak_x, (int32_t)sp->peak_y, bg);
        double p[5] = {sp->spot.u_px, sp->spot.v_px, ap > 1.0 ? ap : 1.0, s_fit, (double)bg};
        if (fit_gauss(ctx, &wd, p, (double)noise, max_shift)) {
            sp->spot.u_px = p[0];
            sp->spot.v_px = p[1];
            sp->spot.flux = (float)p[2];
            sp->sigma_px = (float)p[3];
            sp->bg_adu = (float)p[4];
            sp->method = (uint8_t)STARCAL_CENTROID_GAUSS_FIT;
            done = 1;
        } else {
            sp->spot.flags |= STARCAL_SPOT_FALLBACK;
        }
    }
    if (!done && m != STARCAL_CENTROID_MEAN) {
        // Initial width from the on-pixel moments is biased low by the threshold: start
        // at 1 px, the middle of the designed range, and let the iterations adapt (the
        // fit starts from the peak's curvature, fit_start_sigma()).
        double x = sp->spot.u_px, y = sp->spot.v_px, s = 1.0;
        if (windowed_centroid(ctx, &wd, (double)bg, &x, &y, &s, max_shift)) {
            sp->spot.u_px = x;
            sp->spot.v_px = y;
            sp->sigma_px = (float)s;
            sp->method = (uint8_t)STARCAL_CENTROID_WINDOWED;
        } else {
            sp->spot.flags |= STARCAL_SPOT_FALLBACK;
        }
    }
    if (sp->method != (uint8_t)STARCAL_CENTROID_GAUSS_FIT) {
        sp->spot.flux = (float)ap;
    }
}

/* ---- entry points ------------------------------------------------------------------ */

static starcal_status_t check_frame(const starcal_frame_view_t *f)
{
    const int has8 = f->data8 != NULL;
    const int has16 = f->data16 != NULL;
    if (has8 == has16) {
        return STARCAL_ERR_CENTROID_FRAME;
    }
    if (f->width_px < 1u || f->height_px < 1u || f->width_px > STARCAL_CENTROID_MAX_DIM ||
        f->height_px > STARCAL_CENTROID_MAX_DIM || f->stride_px < f->width_px) {
        return STARCAL_ERR_CENTROID_FRAME;
    }
    if (f->bit_depth < 8u || f->bit_depth > 16u || (has8 && f->bit_depth != 8u) ||
        (has16 && f->bit_depth == 8u)) {
        return STARCAL_ERR_CENTROID_FRAME;
    }
    return STARCAL_OK;
}

// Median of n tile levels, using the row_noise buffer (size STARCAL_CENTROID_MAX_TILES)
// as scratch; only called between frames' passes.
static float median_of(float *scratch, const float *vals, uint32_t n)
{
    memcpy(scratch, vals, (size_t)n * sizeof *vals);
    return select_kth_f(scratch, n, n / 2u);
}

starcal_status_t starcal_centroid_run(starcal_centroid_ctx_t *ctx,
                                      const starcal_frame_view_t *frame,
                                      starcal_centroid_result_t *result)
{
    if (ctx == NULL || frame == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (ctx->magic != CTX_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    ctx->have_result = 0u;
    memset(&ctx->result, 0, sizeof ctx->result);
    const starcal_status_t st = check_frame(frame);
    if (st != STARCAL_OK) {
        return st;
    }
    // Tiles double in size (with the sampling step, so the samples per tile stay the
    // same) until the grid fits STARCAL_CENTROID_MAX_TILES.
    uint32_t t = ctx->cfg.tile_px;
    uint32_t step = ctx->cfg.sample_step_px;
    uint32_t tiles_x = (frame->width_px + t - 1u) / t;
    uint32_t tiles_y = (frame->height_px + t - 1u) / t;
    for (int guard = 0; guard < 16 && tiles_x * tiles_y > STARCAL_CENTROID_MAX_TILES; ++guard) {
        t *= 2u;
        step *= 2u;
        tiles_x = (frame->width_px + t - 1u) / t;
        tiles_y = (frame->height_px + t - 1u) / t;
    }
    if (tiles_x * tiles_y > STARCAL_CENTROID_MAX_TILES) {
        return STARCAL_ERR_CAPACITY;
    }
    ctx->tile_px = t;
    ctx->step_px = step;
    ctx->frame = *frame;
    ctx->tiles_x = tiles_x;
    ctx->tiles_y = tiles_y;
    const uint32_t full = (1u << frame->bit_depth) - 1u;
    ctx->sat_adu = (ctx->cfg.saturation_adu > 0u && ctx->cfg.saturation_adu < full)
                       ? ctx->cfg.saturation_adu
                       : full;
    for (uint32_t ty = 0u; ty < tiles_y; ++ty) {
        for (uint32_t tx = 0u; tx < tiles_x; ++tx) {
            tile_stats(ctx, tx, ty);
        }
    }
    const uint32_t n_tiles = tiles_x * tiles_y;
    ctx->result.bg_median_adu = median_of(ctx->row_noise, ctx->tile_bg, n_tiles);
    ctx->result.noise_median_adu = median_of(ctx->row_noise, ctx->tile_noise, n_tiles);
    if (ctx->result.bg_median_adu >= (float)ctx->sat_adu - 0.5f) {
        ctx->result.flags |= STARCAL_CENTROID_FRAME_SATURATED;
    }
    extract_regions(ctx);
    join_fragments(ctx);
    for (uint32_t i = 0u; i < ctx->result.n_spots; ++i) {
        refine_spot(ctx, &ctx->spots[i]);
    }
    // Deblended pieces whose refinement converged onto the same star: keep the brighter.
    uint32_t kept = 0u;
    for (uint32_t i = 0u; i < ctx->result.n_spots; ++i) {
        const starcal_centroid_spot_t *a = &ctx->spots[i];
        int dup = 0;
        for (uint32_t j = 0u; j < ctx->result.n_spots && !dup; ++j) {
            const starcal_centroid_spot_t *b = &ctx->spots[j];
            if (j == i || !(a->split || b->split)) {
                continue;
            }
            const double du = a->spot.u_px - b->spot.u_px, dv = a->spot.v_px - b->spot.v_px;
            if (du * du + dv * dv < DUP_RADIUS_PX * DUP_RADIUS_PX &&
                (b->spot.flux > a->spot.flux || (b->spot.flux == a->spot.flux && j < i))) {
                dup = 1;
            }
        }
        if (!dup) {
            ctx->spots[kept++] = ctx->spots[i];
        }
    }
    ctx->result.n_accepted -= ctx->result.n_spots - kept;
    ctx->result.n_spots = kept;
    // Brightest first (insertion sort on the final flux; n <= STARCAL_MAX_SPOTS).
    for (uint32_t i = 1u; i < ctx->result.n_spots; ++i) {
        const starcal_centroid_spot_t key = ctx->spots[i];
        uint32_t j = i;
        while (j > 0u && ctx->spots[j - 1u].spot.flux < key.spot.flux) {
            ctx->spots[j] = ctx->spots[j - 1u];
            --j;
        }
        ctx->spots[j] = key;
    }
    ctx->have_result = 1u;
    if (result != NULL) {
        *result = ctx->result;
    }
    return STARCAL_OK;
}

const starcal_centroid_spot_t *starcal_centroid_spot(const starcal_centroid_ctx_t *ctx,
                                                     uint32_t i)
{
    if (ctx == NULL || ctx->magic != CTX_MAGIC || !ctx->have_result ||
        i >= ctx->result.n_spots) {
        return NULL;
    }
    return &ctx->spots[i];
}

const starcal_centroid_reject_t *starcal_centroid_rejected(const starcal_centroid_ctx_t *ctx,
                                                           uint32_t i)
{
    if (ctx == NULL || ctx->magic != CTX_MAGIC || !ctx->have_result ||
        i >= ctx->result.n_rejected_stored) {
        return NULL;
    }
    return &ctx->rejects[i];
}

starcal_status_t starcal_centroid_get_spots(const starcal_centroid_ctx_t *ctx,
                                            starcal_spot_t *out, uint32_t cap, uint32_t *n_out)
{
    if (ctx == NULL || out == NULL || n_out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (ctx->magic != CTX_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (!ctx->have_result) {
        return STARCAL_ERR_STATE;
    }
    const uint32_t n = ctx->result.n_spots < cap ? ctx->result.n_spots : cap;
    for (uint32_t i = 0u; i < n; ++i) {
        out[i] = ctx->spots[i].spot;
    }
    *n_out = n;
    return ctx->result.n_spots > cap ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}
