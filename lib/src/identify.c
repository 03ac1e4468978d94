// Star identification: lost-in-space (triangles from the pair index, Mortari's pyramid
// order) and tracking, both through one verification with a local camera fit. See
// starcal_identify.h for the outline and docs/identify.md for the reasoning.
#include "starcal_identify.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "le_bytes.h"
#include "starcal_attitude.h"
#include "starcal_math.h"

#define IDENTIFY_MAGIC 0x49444E54u // "IDNT"
#define NONE16 ((uint16_t)STARCAL_IDENTIFY_NONE)
#define NPAR 10 // local fit: rotation (3) + intrinsics (cx, cy, f, q1, q2, p1, p2)
#define SQRT2 1.41421356237309504880

// Free parameters of the local fit: always the first n of x = (dtheta, cx, cy, f, q1, q2,
// p1, p2), so a fit of fewer than NPAR skips the trailing (distortion) columns outright.
#define FIT_MID 6 // attitude, principal point, focal length
#define FIT_ALL NPAR

// Gauss-Newton iterations per local fit, and the step (in prior sigmas / radians) below
// which it stops early.
#define FIT_MAX_IT 6
#define FIT_STEP_TOL 1e-9
// ... or once its Gauss-Newton decrement sqrt(dx^T H dx) is below FIT_DEC_TOL: the step
// then moves the model by less than that many of its own posterior sigmas, and every
// prediction by less than FIT_DEC_TOL * sigma_eff_px. With the camera terms the fits
// converge only linearly (rate ~0.4 per iteration: the principal point and the attitude
// tilt nearly compensate, and the residuals' curvature, which Gauss-Newton omits, is of
// the size of what the priors hold in that direction), so the decrement, not the step in
// parameter units, is the meaningful stop.
#define FIT_DEC_TOL 3e-2
// An intermediate fit (the mid stage's, the tight stage's robust first round) only decides
// which spots match at the next gate (~11 px and ~1.3 px, i.e. ~30 and ~4 sigma_eff), so
// it stops sooner: once its decrement is below FIT_DEC_TOL_INT (the step moves every
// prediction by less than 0.3 of its posterior sigma); a mid round is FIT_MID_STEPS
// Gauss-Newton steps at most. One step leaves a decrement of median 3.9, p99 23 sigma
// (lis2000, all candidates), about 1 px against the 11 px mid gate, and the tight stage's
// robust first round, at the same gate, converges from there. (A stop on the predicted
// next decrement d_k^2 / d_(k-1) < 1 sigma took the mid fits 2.31 builds instead of
// 1.) The fits whose model is accepted (the plain tight rounds, photometry,
// leave-one-out) keep FIT_DEC_TOL. lis2000: mid fits 3.33 -> 1 normal-equation build,
// tight first rounds 4.25 -> 3.16, the second rounds 1.41 -> 1.60 (they start farther
// from their solution).
#define FIT_DEC_TOL_INT 3e-1
#define FIT_MID_STEPS 1
// Rounds of "remove the worst failing match and re-verify" before a candidate is
// rejected outright.
#define VERIFY_MAX_ROUNDS 3
// Matches one verification records as removed in its two acceptance rounds (photometric,
// chi-square and width removals of accept_stage): each spot at most once, since the
// recovery round never matches a removed spot again.
#define VERIFY_MAX_REMOVED STARCAL_MAX_IDENTIFY_SPOTS
// Leave-one-out: a match whose linearised chi-square or prediction width lies within this
// factor of its threshold is re-judged by the exact nonlinear refit (loo_worst).
#define LOO_BAND 2.0
// Lost in space, pass 0: candidates whose photometric order key (1/16 of
// photometric_tol_mag) is at most this (run_lis).
#define LIS_PASS0_KEY 8u
// A triangle searched without a solution most likely holds a false spot: each of its
// spots then makes every later triangle holding it LIS_FAIL_PENALTY times less attractive
// (next_triangle), counted up to LIS_FAIL_CAP per spot.
#define LIS_FAIL_PENALTY 1.5
#define LIS_FAIL_CAP 8
// Largest loose gate used in matching, as a fraction of the smaller detector side: a gate
// wider than this cannot tell spots apart and the candidate is matched star by star only
// where unambiguous.
#define GATE_MAX_FRACTION 0.25

#define CM3(m) ((const double(*)[3])(m))

static double clampd(double x, double lo, double hi)
{
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}

// The sensor the issue's disturbance bounds are stated for (the lis preset): 1024 x 1024
// px of 6.45 um, f = 25.5 mm, principal point at the detector centre; on it the principal
// point is off by up to 20 px and the distortion moves the corners by up to 5 px.
#define REF_SENSOR_PX 1024
#define REF_PITCH_MM 0.00645
#define REF_F_MM 25.5
#define REF_PP_TOL_PX 20.0
#define REF_DISTORTION_TOL_PX 5.0

// Distance from (cx, cy) to the farthest detector corner [px].
static double corner_radius_px(uint32_t width_px, uint32_t height_px, double cx, double cy)
{
    const double w = (double)width_px - 1.0;
    const double h = (double)height_px - 1.0;
    double r_max = 0.0;
    for (int c = 0; c < 4; ++c) {
        const double du = ((c & 1) ? w : 0.0) - cx;
        const double dv = ((c & 2) ? h : 0.0) - cy;
        const double r = sqrt(du * du + dv * dv);
        r_max = (r > r_max) ? r : r_max;
    }
    return r_max;
}

starcal_status_t starcal_identify_config_default(starcal_identify_config_t *cfg,
                                                 const starcal_camera_t *camera)
{
    if (cfg == NULL || camera == NULL) {
        return STARCAL_ERR_NULL;
    }
    memset(cfg, 0, sizeof *cfg);
    cfg->camera = *camera;
    cfg->centroid_sigma_px = 0.3;
    cfg->focal_tol_rel = 0.01;
    // The reference sensor's bounds carried over to this sensor by their physics
    // (docs/identify.md, "Tolerances"). The principal point error is a mechanical shift of
    // the detector against the lens axis, 20 px x 6.45 um = 0.129 mm: it scales with the
    // pixel pitch. The distortion bound is a fraction of the corner radius, 5 px of the
    // reference's 723.4 px (0.69 %, at its corner field angle of 10.4 deg); a lens whose
    // corner sees a smaller field angle gets the third-order (Seidel) law's smaller
    // fraction, Delta r / r proportional to tan^2(theta): 0.8 px on a 6 deg lens. On the
    // reference sensor every ratio is exactly 1 (20 px, 5 px).
    const double pitch_mm = 0.5 * (camera->pu_mm + camera->pv_mm);
    const double ref_c = 0.5 * ((double)REF_SENSOR_PX - 1.0);
    const double ref_tan = corner_radius_px(REF_SENSOR_PX, REF_SENSOR_PX, ref_c, ref_c) /
                           (REF_F_MM / REF_PITCH_MM);
    const double ref_r = corner_radius_px(REF_SENSOR_PX, REF_SENSOR_PX, ref_c, ref_c);
    if (pitch_mm > 0.0 && camera->p.f_mm > 0.0 && camera->width_px > 1 && camera->height_px > 1) {
        const double r = corner_radius_px(camera->width_px, camera->height_px, camera->p.cx,
                                          camera->p.cy);
        const double tan_ratio = (r / (camera->p.f_mm / pitch_mm)) / ref_tan;
        const double seidel = (tan_ratio < 1.0) ? tan_ratio * tan_ratio : 1.0;
        cfg->pp_tol_px = clampd(REF_PP_TOL_PX * (REF_PITCH_MM / pitch_mm), 0.0, 200.0);
        cfg->distortion_tol_px =
            clampd(REF_DISTORTION_TOL_PX * (r / ref_r) * seidel, 0.0, 50.0);
    } else {
        // Not a valid camera (starcal_identify_init rejects it): the reference values.
        cfg->pp_tol_px = REF_PP_TOL_PX;
        cfg->distortion_tol_px = REF_DISTORTION_TOL_PX;
    }
    cfg->model_floor_px = 0.1;
    cfg->gate_sigma = 4.0;
    cfg->ambiguity_factor = 2.0;
    cfg->photometric_tol_mag = 1.0;
    cfg->photometric_floor_mag = 0.01;
    cfg->min_matches = 6;
    cfg->min_match_fraction = 0.3;
    cfg->max_lis_spots = 12;
    cfg->max_triangles = 220;
    cfg->max_candidates_per_triangle = 512;
    cfg->max_candidates = 20000;
    return STARCAL_OK;
}

// ---- catalogue adapter -------------------------------------------------------------------

static starcal_status_t cat_star(const void *user, uint16_t idx, double u_i[3])
{
    return starcal_catalog_unit((const starcal_catalog_t *)user, idx, u_i);
}

static starcal_status_t cat_mag(const void *user, uint16_t idx, float *mag)
{
    starcal_catalog_star_t star;
    const starcal_status_t st = starcal_catalog_star((const starcal_catalog_t *)user, idx, &star);
    if (st == STARCAL_OK) {
        *mag = star.mag;
    }
    return st;
}

static starcal_status_t cat_pairs(const void *user, double lo_rad, double hi_rad,
                                  starcal_identify_pair_t *out, size_t cap, size_t *n)
{
    const starcal_catalog_t *cat = (const starcal_catalog_t *)user;
    uint32_t first = 0;
    uint32_t count = 0;
    const starcal_status_t st = starcal_catalog_pair_range(cat, lo_rad, hi_rad, &first, &count);
    if (st != STARCAL_OK) {
        return st;
    }
    const size_t m = (count < cap) ? count : cap;
    // In blocks through a small buffer (starcal_catalog_pair_t and starcal_identify_pair_t
    // are distinct types of the same two fields).
    starcal_catalog_pair_t blk[64];
    for (size_t i = 0; i < m; i += 64u) {
        const uint32_t nb = (uint32_t)((m - i < 64u) ? m - i : 64u);
        const starcal_status_t sp = starcal_catalog_pair_block(cat, first + (uint32_t)i, nb, blk);
        if (sp != STARCAL_OK) {
            return sp;
        }
        // cppcheck-suppress knownConditionTrueFalse ; nb >= 1 here (i < m)
        for (uint32_t j = 0; j < nb; ++j) {
            out[i + j].a = blk[j].a;
            out[i + j].b = blk[j].b;
        }
    }
    *n = m;
    return (count > cap) ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}

static starcal_status_t cat_cone(const void *user, const double dir_i[3], double radius_rad,
                                 uint16_t *out, size_t cap, size_t *n)
{
    size_t found = 0;
    const starcal_status_t st =
        starcal_catalog_cone((const starcal_catalog_t *)user, dir_i, radius_rad, out, cap, &found);
    *n = (found < cap) ? found : cap;
    return st;
}

// starcal_v3_dot inlined for the join and fourth-star loops (same summation order).
static inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Unit vector of star idx (< n_stars): read in place from the catalogue blob when the sky
// is starcal_identify_sky_from_catalog's (three little-endian doubles, the values star()
// returns), else through star().
// sky_unit_at takes the view as arguments, so that a loop can keep it in registers.
static inline starcal_status_t sky_unit_at(const starcal_identify_t *ctx, const uint8_t *units,
                                           size_t stride, uint16_t idx, double u[3])
{
    if (units != NULL) {
        const uint8_t *p = units + (size_t)idx * stride;
        u[0] = starcal_le64_double(p);
        u[1] = starcal_le64_double(p + 8);
        u[2] = starcal_le64_double(p + 16);
        return STARCAL_OK;
    }
    return ctx->sky.star(ctx->sky.user, idx, u);
}

static inline starcal_status_t sky_unit(const starcal_identify_t *ctx, uint16_t idx,
                                        double u[3])
{
    return sky_unit_at(ctx, ctx->units, ctx->unit_stride, idx, u);
}

// Magnitude of star idx (< n_stars): in place from the blob for the catalogue's sky (the
// value cat_mag returns, bit for bit), else through mag() (which must not be NULL).
static inline starcal_status_t star_mag(const starcal_identify_t *ctx, uint16_t idx, float *mag)
{
    if (ctx->mags != NULL) {
        *mag = (float)(int16_t)starcal_le16(ctx->mags + (size_t)idx * ctx->mag_stride) * 0.001f;
        return STARCAL_OK;
    }
    return ctx->sky.mag(ctx->sky.user, idx, mag);
}

starcal_status_t starcal_identify_sky_from_catalog(starcal_identify_sky_t *sky,
                                                   const starcal_catalog_t *cat)
{
    if (sky == NULL || cat == NULL) {
        return STARCAL_ERR_NULL;
    }
    starcal_catalog_info_t info;
    const starcal_status_t st = starcal_catalog_info(cat, &info);
    if (st != STARCAL_OK) {
        return st;
    }
    if (info.star_count > STARCAL_MAX_IDENTIFY_STARS) {
        return STARCAL_ERR_CAPACITY;
    }
    sky->user = cat;
    sky->n_stars = info.star_count;
    sky->max_pair_rad = info.max_pair_angle_rad;
    sky->star = cat_star;
    sky->mag = cat_mag;
    sky->pairs = cat_pairs;
    sky->cone = cat_cone;
    return STARCAL_OK;
}

static int in_range(double x, double lo, double hi)
{
    return isfinite(x) && x >= lo && x <= hi;
}

starcal_status_t starcal_identify_init(starcal_identify_t *ctx,
                                       const starcal_identify_config_t *cfg,
                                       const starcal_identify_sky_t *sky)
{
    if (ctx == NULL) {
        return STARCAL_ERR_NULL;
    }
    ctx->magic = 0;
    if (cfg == NULL || sky == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (sky->star == NULL || sky->pairs == NULL || sky->cone == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (sky->n_stars > STARCAL_MAX_IDENTIFY_STARS) {
        return STARCAL_ERR_CAPACITY;
    }
    const starcal_camera_t *cam = &cfg->camera;
    starcal_camera_t check;
    if (starcal_camera_init(&check, cam->width_px, cam->height_px, cam->pu_mm, cam->pv_mm,
                            &cam->p) != STARCAL_OK) {
        return STARCAL_ERR_CONFIG;
    }
    if (sky->n_stars < 3 || !(sky->max_pair_rad > 0.0) || !isfinite(sky->max_pair_rad) ||
        !in_range(cfg->centroid_sigma_px, 1e-6, 5.0) || !in_range(cfg->focal_tol_rel, 0.0, 0.05) ||
        !in_range(cfg->pp_tol_px, 0.0, 200.0) || !in_range(cfg->distortion_tol_px, 0.0, 50.0) ||
        !in_range(cfg->model_floor_px, 0.0, 5.0) || !in_range(cfg->gate_sigma, 2.0, 10.0) ||
        !in_range(cfg->ambiguity_factor, 1.0, 10.0) ||
        !in_range(cfg->photometric_tol_mag, 0.0, 10.0) ||
        !in_range(cfg->photometric_floor_mag, 0.0, 1.0) || cfg->min_matches < 4 ||
        cfg->min_matches > 64 || !in_range(cfg->min_match_fraction, 0.0, 1.0) ||
        cfg->max_lis_spots < 3 || cfg->max_lis_spots > STARCAL_MAX_IDENTIFY_LIS_SPOTS ||
        cfg->max_triangles < 1 || cfg->max_candidates_per_triangle < 1 ||
        cfg->max_candidates_per_triangle > STARCAL_MAX_IDENTIFY_CANDIDATES ||
        cfg->max_candidates < 1) {
        return STARCAL_ERR_CONFIG;
    }
    // Derived geometry (docs/identify.md, "Tolerances").
    const double pitch_mm = 0.5 * (cam->pu_mm + cam->pv_mm);
    const double f_px = cam->p.f_mm / pitch_mm;
    const double w = (double)cam->width_px - 1.0;
    const double h = (double)cam->height_px - 1.0;
    double r_max = 0.0;
    for (int c = 0; c < 4; ++c) {
        const double du = ((c & 1) ? w : 0.0) - cam->p.cx;
        const double dv = ((c & 2) ? h : 0.0) - cam->p.cy;
        const double r = sqrt(du * du + dv * dv);
        r_max = (r > r_max) ? r : r_max;
    }
    const double fov_rad = 2.0 * starcal_atan(0.5 * (w > h ? w : h) / f_px);
    if (fov_rad < 3.0 * STARCAL_PI / 180.0 || fov_rad > 40.0 * STARCAL_PI / 180.0) {
        return STARCAL_ERR_CONFIG;
    }
    const double sig = cfg->centroid_sigma_px;
    const double d = cfg->distortion_tol_px;
    ctx->ifov_rad = 1.0 / f_px;
    ctx->r_max_px = r_max;
    // Cone: farthest corner, stretched by the focal and principal point tolerances, plus
    // the distortion and a loose gate's worth of margin.
    ctx->field_radius_rad = starcal_atan(r_max / f_px) * (1.0 + cfg->focal_tol_rel) +
                            (cfg->pp_tol_px + d + 8.0) / f_px;
    // Pair angle tolerance eps(theta) = eps_noise + min(eps_dist_cap, eps_dist_rel theta)
    // + eps_rel theta: 3-sigma noise of the difference of two centroids; the distortion
    // difference of two stars, at most twice the corner value and at most its largest
    // gradient (5 d / r_max for the quintic term of the model, 3 d / r_max for the cubic
    // and tangential ones) times their separation; the focal length error and the
    // principal point error (d theta / theta = dc r / f^2 for the gnomonic projection),
    // which scale with the angle.
    ctx->eps_noise_rad = 3.0 * SQRT2 * sig / f_px;
    ctx->eps_dist_cap_rad = 2.0 * d / f_px;
    ctx->eps_dist_rel = 5.0 * d / r_max;
    ctx->eps_rel = cfg->focal_tol_rel + cfg->pp_tol_px * r_max / (f_px * f_px);
    ctx->eps_abs_rad = ctx->eps_noise_rad + ctx->eps_dist_cap_rad;
    // Prediction error with an attitude from three stars (base part; the part growing
    // with the distance from the triangle is added per star), and after a fit of
    // attitude, focal length and principal point (distortion not yet fitted).
    ctx->gate_loose_px = 2.0 * d + 3.0 * SQRT2 * sig +
                         2.0 * cfg->pp_tol_px * (r_max / f_px) * (r_max / f_px);
    ctx->gate_mid_px = 2.0 * d + 3.0 * SQRT2 * sig + 1.0;
    ctx->sigma_eff_px = sqrt(sig * sig + cfg->model_floor_px * cfg->model_floor_px);
    ctx->gate_tight_px = cfg->gate_sigma * ctx->sigma_eff_px;
    // Priors of the local camera fit: one sigma = the configured bound (loose on purpose:
    // they only keep a fit on few stars well-posed). Distortion terms are scaled so that
    // each alone moves the farthest corner by distortion_tol_px.
    const double r_mm = r_max * pitch_mm;
    const double d_mm = (d > 0.0 ? d : 1e-6) * pitch_mm;
    ctx->prior_sigma[0] = (cfg->pp_tol_px > 0.0) ? cfg->pp_tol_px : 1e-6;
    ctx->prior_sigma[1] = ctx->prior_sigma[0];
    ctx->prior_sigma[2] = cam->p.f_mm * ((cfg->focal_tol_rel > 0.0) ? cfg->focal_tol_rel : 1e-9);
    ctx->prior_sigma[3] = d_mm / (r_mm * r_mm * r_mm);
    ctx->prior_sigma[4] = d_mm / (r_mm * r_mm * r_mm * r_mm * r_mm);
    ctx->prior_sigma[5] = d_mm / (2.0 * r_mm * r_mm);
    ctx->prior_sigma[6] = ctx->prior_sigma[5];
    // The pair index must cover the longest triangle side we can form: the diagonal,
    // stretched by the tolerance. Shorter indexes are allowed; longer sides are skipped.
    if (sky->max_pair_rad < 4.0 * ctx->eps_abs_rad) {
        return STARCAL_ERR_CONFIG;
    }
    ctx->cfg = *cfg;
    ctx->sky = *sky;
    // The catalogue's own sky: its unit vectors and magnitudes are read in place in the
    // hot loops, when every star index of the sky is one of the catalogue's (a sky may
    // mix the catalogue's callbacks with its own and a larger star count: then the
    // callbacks, which check the index). Its pairs need no test when every catalogue star
    // is one of the sky's (the join indexes by star).
    ctx->units = NULL;
    ctx->unit_stride = 0;
    ctx->mags = NULL;
    ctx->mag_stride = 0;
    ctx->pairs_in_sky = 0;
    const starcal_catalog_t *const cat = (const starcal_catalog_t *)sky->user;
    starcal_catalog_info_t info;
    memset(&info, 0, sizeof info);
    const int is_cat = (sky->star == cat_star || sky->mag == cat_mag || sky->pairs == cat_pairs) &&
                       starcal_catalog_info(cat, &info) == STARCAL_OK;
    if (is_cat && sky->star == cat_star && sky->n_stars <= info.star_count &&
        starcal_catalog_star_view(cat, &ctx->units, &ctx->unit_stride) != STARCAL_OK) {
        ctx->units = NULL;
        ctx->unit_stride = 0;
    }
    if (is_cat && sky->mag == cat_mag && sky->n_stars <= info.star_count &&
        starcal_catalog_mag_view(cat, &ctx->mags, &ctx->mag_stride) != STARCAL_OK) {
        ctx->mags = NULL;
        ctx->mag_stride = 0;
    }
    if (is_cat && sky->pairs == cat_pairs && info.star_count <= sky->n_stars) {
        ctx->pairs_in_sky = 1;
    }
    ctx->fit_converged = 0;
    for (uint32_t i = 0; i < STARCAL_MAX_IDENTIFY_STARS; ++i) {
        ctx->head[i] = NONE16;
    }
    ctx->n_work = 0;
    ctx->n_field = 0;
    ctx->n_lis = 0;
    ctx->magic = IDENTIFY_MAGIC;
    return STARCAL_OK;
}

// ---- spots ------------------------------------------------------------------------------

// A spot's distortion scale rho: its radius from the principal point over the corner
// radius r_max, both moved by the principal-point tolerance the unfavourable way (the
// true centre may lie sqrt(2) pp_tol_px away: the tolerance bounds each axis), at most 1.
static double spot_rho(const starcal_identify_t *ctx, double u, double v)
{
    const double du = u - ctx->cfg.camera.p.cx;
    const double dv = v - ctx->cfg.camera.p.cy;
    const double shift = SQRT2 * ctx->cfg.pp_tol_px;
    const double den = ctx->r_max_px - shift;
    const double rho = (den > 0.0) ? (sqrt(du * du + dv * dv) + shift) / den : 1.0;
    return (rho < 1.0) ? rho : 1.0;
}

static starcal_status_t prepare_spots(starcal_identify_t *ctx, const starcal_spot_t *spots,
                                      size_t n)
{
    ctx->n_work = 0;
    ctx->n_lis = 0; // the lis_ tables are this frame's once rank_triangles ran
    for (size_t i = 0; i < n; ++i) {
        if (!isfinite(spots[i].u_px) || !isfinite(spots[i].v_px)) {
            return STARCAL_ERR_NONFINITE;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        starcal_identify_spot_ws_t *w = &ctx->spots[i];
        w->u_px = spots[i].u_px;
        w->v_px = spots[i].v_px;
        w->flux = isfinite(spots[i].flux) ? spots[i].flux : 0.0f;
        w->index = (uint16_t)i;
        w->rho = spot_rho(ctx, w->u_px, w->v_px);
        w->valid = (starcal_camera_unproject(&ctx->cfg.camera, w->u_px, w->v_px, w->s_s) ==
                    STARCAL_OK)
                       ? 1u
                       : 0u;
        ctx->spot_match[i] = NONE16;
    }
    // Valid spots brightest first (insertion sort, n <= STARCAL_MAX_IDENTIFY_SPOTS; ties
    // keep the input order).
    uint32_t m = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!ctx->spots[i].valid) {
            continue;
        }
        uint32_t j = m;
        while (j > 0 && ctx->spots[ctx->order[j - 1]].flux < ctx->spots[i].flux) {
            ctx->order[j] = ctx->order[j - 1];
            --j;
        }
        ctx->order[j] = (uint16_t)i;
        ++m;
    }
    ctx->n_work = m;
    return STARCAL_OK;
}

// ---- the local model: attitude + camera -----------------------------------------------

static void model_params(const starcal_identify_t *ctx, double p[7])
{
    starcal_camera_params_to_array(&ctx->fit_cam.p, p);
}

// Column bucket of u in the visible-star index (clamped to the buckets).
static int vis_bucket(const starcal_identify_t *ctx, double u)
{
    // floor() by truncation: below 0 (floor <= -1 or truncation to 0) is bucket 0 anyway.
    const double b = (u - ctx->vis_u0) / ctx->vis_bw;
    return !(b >= 0.0) ? 0
                       : ((b >= (double)(STARCAL_IDENTIFY_VIS_BUCKETS - 1))
                              ? STARCAL_IDENTIFY_VIS_BUCKETS - 1
                              : (int)b);
}

// Column bucket of u in the spot index (STARCAL_IDENTIFY_VIS_BUCKETS equal buckets over
// the detector's columns, clamped; truncation = floor where it matters, as vis_bucket).
static int spot_bucket(const starcal_identify_t *ctx, double u)
{
    const double b = (u + 0.5) * (double)STARCAL_IDENTIFY_VIS_BUCKETS /
                     (double)ctx->cfg.camera.width_px;
    return !(b >= 0.0) ? 0
                       : ((b >= (double)(STARCAL_IDENTIFY_VIS_BUCKETS - 1))
                              ? STARCAL_IDENTIFY_VIS_BUCKETS - 1
                              : (int)b);
}

// Work spots by column bucket (counting sort into u_order / spot_start); once per frame,
// before the first match_field.
static void index_spots_u(starcal_identify_t *ctx)
{
    enum { NB = STARCAL_IDENTIFY_VIS_BUCKETS };
    uint16_t *start = ctx->spot_start;
    for (int b = 0; b <= NB; ++b) {
        start[b] = 0;
    }
    for (uint32_t i = 0; i < ctx->n_work; ++i) {
        start[spot_bucket(ctx, ctx->spots[ctx->order[i]].u_px) + 1]++;
    }
    for (int b = 0; b < NB; ++b) {
        start[b + 1] = (uint16_t)(start[b + 1] + start[b]);
    }
    for (uint32_t i = 0; i < ctx->n_work; ++i) {
        const uint16_t sj = ctx->order[i];
        ctx->u_order[start[spot_bucket(ctx, ctx->spots[sj].u_px)]++] = sj;
    }
    for (int b = NB; b > 0; --b) {
        start[b] = start[b - 1];
    }
    start[0] = 0;
}

static double dist2_px(const starcal_identify_spot_ws_t *s, const double uv[2])
{
    const double du = s->u_px - uv[0];
    const double dv = s->v_px - uv[1];
    return du * du + dv * dv;
}

// Match visible field stars to spots. Star k takes its nearest spot if that is within
// gate_k (gate_px, or gate_px + grow_per_px * distance from (cu, cv)) and no other spot is
// within amb * gate_k; a spot claimed by two stars, or lying within amb * gate_k of a
// second visible star, is left unmatched. Returns the number of matches.
static uint32_t match_field(starcal_identify_t *ctx, double gate_px, double grow_per_px,
                            double cu, double cv, double amb)
{
    const double gate_cap =
        GATE_MAX_FRACTION * (double)((ctx->cfg.camera.width_px < ctx->cfg.camera.height_px)
                                         ? ctx->cfg.camera.width_px
                                         : ctx->cfg.camera.height_px);
    for (uint32_t j = 0; j < ctx->n_work; ++j) {
        ctx->spot_match[ctx->order[j]] = NONE16;
    }
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        starcal_identify_field_ws_t *f = &ctx->field[k];
        f->spot = NONE16;
        if (!f->visible) {
            continue;
        }
        double g = gate_px;
        if (grow_per_px > 0.0) {
            const double du = f->uv_px[0] - cu;
            const double dv = f->uv_px[1] - cv;
            g += grow_per_px * sqrt(du * du + dv * dv);
        }
        g = (g > gate_cap) ? gate_cap : g;
        // Only spots and stars within the ambiguity radius r = amb g (>= g) decide: the
        // nearest spot must be inside g, the second and every other star outside r. Both
        // are searched in the column buckets that cover the band |du| <= r (widened by a
        // rounding margin), which hold every point within r (and others, which change
        // neither the nearest spot inside g nor whether a second one is inside r): the
        // same decision as a scan of all of them.
        const double r2 = amb * amb * g * g;
        const double band = amb * g * (1.0 + 1e-9) + 1e-9;
        double best = HUGE_VAL;
        double second = HUGE_VAL;
        uint16_t best_j = NONE16;
        const uint32_t j_end = ctx->spot_start[spot_bucket(ctx, f->uv_px[0] + band) + 1];
        for (uint32_t j = ctx->spot_start[spot_bucket(ctx, f->uv_px[0] - band)]; j < j_end;
             ++j) {
            const uint16_t sj = ctx->u_order[j];
            const double d2 = dist2_px(&ctx->spots[sj], f->uv_px);
            if (d2 < best) {
                second = best;
                best = d2;
                best_j = sj;
            } else if (d2 < second) {
                second = d2;
            }
        }
        if (best_j == NONE16 || best > g * g || second <= r2) {
            continue;
        }
        // The spot must not be near another visible star either.
        const double us = ctx->spots[best_j].u_px;
        int clash = 0;
        const uint32_t i_end = ctx->vis_start[vis_bucket(ctx, us + band) + 1];
        for (uint32_t i = ctx->vis_start[vis_bucket(ctx, us - band)]; i < i_end && !clash;
             ++i) {
            const uint16_t k2 = ctx->vis_order[i];
            if (k2 != k && dist2_px(&ctx->spots[best_j], ctx->field[k2].uv_px) <= r2) {
                clash = 1;
            }
        }
        if (clash) {
            continue;
        }
        f->spot = best_j;
    }
    // A spot claimed twice is dropped from both stars.
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        if (sj == NONE16) {
            continue;
        }
        if (ctx->spot_match[sj] == NONE16) {
            ctx->spot_match[sj] = (uint16_t)k;
        } else if (ctx->spot_match[sj] != 0xFFFEu) {
            ctx->field[ctx->spot_match[sj]].spot = NONE16;
            ctx->field[k].spot = NONE16;
            ctx->spot_match[sj] = 0xFFFEu;
        } else {
            ctx->field[k].spot = NONE16;
        }
    }
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].spot != NONE16) {
            ++n;
        }
    }
    for (uint32_t j = 0; j < ctx->n_work; ++j) {
        if (ctx->spot_match[ctx->order[j]] == 0xFFFEu) {
            ctx->spot_match[ctx->order[j]] = NONE16;
        }
    }
    return n;
}

// A model (attitude q and camera) as the per-star loops read it, loaded once per sweep
// (the stores into the normal equations could alias ctx, so the compiler would reload it
// every star).
typedef struct {
    double q[4];                      // q_si
    double cx, cy, f, q1, q2, p1, p2; // camera parameters
    double iu, iv;                    // inverse pixel pitches [px/mm]
} fit_view_t;

static void model_view(const starcal_camera_t *cam, const double q[4], fit_view_t *m)
{
    const starcal_camera_params_t *p = &cam->p;
    memcpy(m->q, q, sizeof m->q);
    m->cx = p->cx;
    m->cy = p->cy;
    m->f = p->f_mm;
    m->q1 = p->q1;
    m->q2 = p->q2;
    m->p1 = p->p1;
    m->p2 = p->p2;
    m->iu = 1.0 / cam->pu_mm;
    m->iv = 1.0 / cam->pv_mm;
}

// The local model (fit_q_si, fit_cam).
static void fit_view(const starcal_identify_t *ctx, fit_view_t *m)
{
    model_view(&ctx->fit_cam, ctx->fit_q_si, m);
}

// starcal_q_rotate inline: the same operations in the same order (bit-identical), without
// the call in the loops that run it for every star of every fit iteration.
static inline void rotate_q(const double q[4], const double v[3], double out[3])
{
    const double t0 = (q[2] * v[2] - q[3] * v[1]) * 2.0;
    const double t1 = (q[3] * v[0] - q[1] * v[2]) * 2.0;
    const double t2 = (q[1] * v[1] - q[2] * v[0]) * 2.0;
    const double u0 = q[2] * t2 - q[3] * t1;
    const double u1 = q[3] * t0 - q[1] * t2;
    const double u2 = q[1] * t1 - q[2] * t0;
    out[0] = v[0] + q[0] * t0 + u0;
    out[1] = v[1] + q[0] * t1 + u1;
    out[2] = v[2] + q[0] * t2 + u2;
}

// The pinhole and Brown-Conrady part of starcal_camera_project (CONVENTIONS §3) for the
// local model, with the same operations in the same order (bit-identical): the ideal
// focal-plane point (xb, yb) of direction s [mm], r2 = xb^2 + yb^2, the radial factor kr
// and the distorted point (xd, yd) [mm]. 0 if s is behind the camera or not finite.
typedef struct {
    double inv_z, xb, yb, r2, kr, xd, yd;
} focal_t;

static inline int focal(const fit_view_t *m, const double s[3], focal_t *p)
{
    if (!(s[2] > 0.0) || !isfinite(s[0]) || !isfinite(s[1]) || !isfinite(s[2])) {
        return 0;
    }
    p->inv_z = 1.0 / s[2];
    const double xb = m->f * s[0] * p->inv_z;
    const double yb = m->f * s[1] * p->inv_z;
    const double r2 = xb * xb + yb * yb;
    const double kr = m->q1 * r2 + m->q2 * r2 * r2;
    p->xb = xb;
    p->yb = yb;
    p->r2 = r2;
    p->kr = kr;
    p->xd = xb + xb * kr + m->p1 * (r2 + 2.0 * xb * xb) + 2.0 * m->p2 * xb * yb;
    p->yd = yb + yb * kr + m->p2 * (r2 + 2.0 * yb * yb) + 2.0 * m->p1 * xb * yb;
    return 1;
}

// Predicted position [px] of direction s (starcal_camera_project's value, bit-identical);
// 0 if s is behind the camera or not finite (uv then untouched).
static inline int view_project(const fit_view_t *m, const double s[3], double uv[2])
{
    focal_t fp;
    if (!focal(m, s, &fp)) {
        return 0;
    }
    uv[0] = m->cx + fp.xd * m->iu;
    uv[1] = m->cy + fp.yd * m->iv;
    return 1;
}

// Predict every field star with the current local model; visible = inside the detector
// grown by margin_px.
static void predict_field(starcal_identify_t *ctx, double margin_px)
{
    const double w = (double)ctx->cfg.camera.width_px - 0.5 + margin_px;
    const double h = (double)ctx->cfg.camera.height_px - 0.5 + margin_px;
    fit_view_t m;
    fit_view(ctx, &m);
    // One rotation matrix for the sweep (15 operations a star instead of the quaternion
    // rotation's 27); it rounds differently in the last bits, which only the gates see.
    double rm[3][3];
    starcal_q_to_m3(m.q, rm);
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        starcal_identify_field_ws_t *f = &ctx->field[k];
        const double *r = f->r_i;
        const double s[3] = {rm[0][0] * r[0] + rm[0][1] * r[1] + rm[0][2] * r[2],
                             rm[1][0] * r[0] + rm[1][1] * r[1] + rm[1][2] * r[2],
                             rm[2][0] * r[0] + rm[2][1] * r[1] + rm[2][2] * r[2]};
        f->visible = 0;
        if (view_project(&m, s, f->uv_px)) {
            f->visible = (f->uv_px[0] > -0.5 - margin_px && f->uv_px[0] < w &&
                          f->uv_px[1] > -0.5 - margin_px && f->uv_px[1] < h)
                             ? 1
                             : 0;
        }
    }
    // The visible stars by column bucket (counting sort: the visible u lie in
    // (u0, w), STARCAL_IDENTIFY_VIS_BUCKETS equal buckets), for match_field's band search.
    enum { NB = STARCAL_IDENTIFY_VIS_BUCKETS };
    const double u0 = -0.5 - margin_px;
    ctx->vis_u0 = u0;
    ctx->vis_bw = (w - u0) / (double)NB;
    uint16_t *start = ctx->vis_start;
    for (int b = 0; b <= NB; ++b) {
        start[b] = 0;
    }
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].visible) {
            start[vis_bucket(ctx, ctx->field[k].uv_px[0]) + 1]++;
        }
    }
    for (int b = 0; b < NB; ++b) {
        start[b + 1] = (uint16_t)(start[b + 1] + start[b]);
    }
    // Fill with start[] as running positions shifted by one bucket, then they are the
    // bucket starts again.
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].visible) {
            const int b = vis_bucket(ctx, ctx->field[k].uv_px[0]);
            ctx->vis_order[start[b]++] = (uint16_t)k;
        }
    }
    for (int b = NB; b > 0; --b) {
        start[b] = start[b - 1];
    }
    start[0] = 0;
}

// Residual (measured - predicted) of field star k with its spot, and the first n columns
// (FIT_MID or FIT_ALL) of the Jacobian of the prediction with respect to x = (dtheta, cx,
// cy, f, q1, q2, p1, p2), where the attitude is perturbed as C = exp([dtheta x]) C0, so
// ds/d(dtheta) = -[s x]. The projection is starcal_camera_project's (CONVENTIONS §3) with
// the same operations in the same order, so the fits are bit-identical to it; written out
// here without its NULL tests and the products with its Jacobians' structural zeros
// (d(xb, yb)/ds and d(u, v)/d(cx, cy)), which only ever add or multiply an exact 0 or 1.
static int residual_jac(const starcal_identify_t *ctx, const fit_view_t *m, uint32_t k,
                        int n, double e[2], double jac[2][NPAR])
{
    const starcal_identify_field_ws_t *f = &ctx->field[k];
    double s[3];
    rotate_q(m->q, f->r_i, s);
    focal_t fp;
    if (!focal(m, s, &fp)) {
        return 0;
    }
    const double inv_z = fp.inv_z;
    const double xb = fp.xb;
    const double yb = fp.yb;
    const double r2 = fp.r2;
    const double kr = fp.kr;
    const double dk = m->q1 + 2.0 * m->q2 * r2; // dk/d(r2)
    // d(xb + dx, yb + dy)/d(xb, yb).
    const double j00 = 1.0 + kr + 2.0 * xb * xb * dk + 6.0 * m->p1 * xb + 2.0 * m->p2 * yb;
    const double j01 = 2.0 * xb * yb * dk + 2.0 * m->p1 * yb + 2.0 * m->p2 * xb;
    const double j10 = 2.0 * xb * yb * dk + 2.0 * m->p2 * xb + 2.0 * m->p1 * yb;
    const double j11 = 1.0 + kr + 2.0 * yb * yb * dk + 6.0 * m->p2 * yb + 2.0 * m->p1 * xb;
    const starcal_identify_spot_ws_t *sp = &ctx->spots[f->spot];
    e[0] = sp->u_px - (m->cx + fp.xd * m->iu);
    e[1] = sp->v_px - (m->cy + fp.yd * m->iv);
    // d(u, v)/ds with d(xb)/ds = f (1/sz, 0, -sx/sz^2), d(yb)/ds = f (0, 1/sz, -sy/sz^2).
    const double fz = m->f * inv_z;
    const double xz = -xb * inv_z;
    const double yz = -yb * inv_z;
    const double ds0[3] = {j00 * fz * m->iu, j01 * fz * m->iu, (j00 * xz + j01 * yz) * m->iu};
    const double ds1[3] = {j10 * fz * m->iv, j11 * fz * m->iv, (j10 * xz + j11 * yz) * m->iv};
    // -ds [s x], written out (the same sums as the product with the skew matrix).
    jac[0][0] = ds0[2] * s[1] - ds0[1] * s[2];
    jac[0][1] = ds0[0] * s[2] - ds0[2] * s[0];
    jac[0][2] = ds0[1] * s[0] - ds0[0] * s[1];
    jac[1][0] = ds1[2] * s[1] - ds1[1] * s[2];
    jac[1][1] = ds1[0] * s[2] - ds1[2] * s[0];
    jac[1][2] = ds1[1] * s[0] - ds1[0] * s[1];
    jac[0][3] = 1.0;
    jac[0][4] = 0.0;
    jac[1][3] = 0.0;
    jac[1][4] = 1.0;
    // d(xb, yb)/df = (xb, yb)/f.
    jac[0][5] = (j00 * xb + j01 * yb) / m->f * m->iu;
    jac[1][5] = (j10 * xb + j11 * yb) / m->f * m->iv;
    if (n == FIT_ALL) {
        const double xy2 = 2.0 * xb * yb;
        jac[0][6] = xb * r2 * m->iu;
        jac[0][7] = xb * r2 * r2 * m->iu;
        jac[0][8] = (r2 + 2.0 * xb * xb) * m->iu;
        jac[0][9] = xy2 * m->iu;
        jac[1][6] = yb * r2 * m->iv;
        jac[1][7] = yb * r2 * r2 * m->iv;
        jac[1][8] = xy2 * m->iv;
        jac[1][9] = (r2 + 2.0 * yb * yb) * m->iv;
    }
    return 1;
}

// Row i of the normal matrix gains (w J0_i) J0_j + (w J1_i) J1_j, j <= i, and the gradient
// (w J0_i) e0 + (w J1_i) e1, for the first n parameters. Columns 3 and 4 (cx, cy) of J are
// the unit vectors, so the cx row and column take w J0 alone and the cy ones w J1 alone:
// the same values as the full products, which only add exact zeros to them. Called with a
// constant n, every loop has a fixed length, unrolled and paired by the compiler (the
// pragma for the distortion rows, which GCC's own heuristics keep a loop: 3 % of verify).
static inline void normal_add(double hm[NPAR * NPAR], double g[NPAR], const double jac[2][NPAR],
                              const double e[2], double wgt, int n)
{
    for (int i = 0; i < 3; ++i) {
        const double w0 = wgt * jac[0][i];
        const double w1 = wgt * jac[1][i];
        double *row = &hm[(size_t)i * NPAR];
        g[i] += w0 * e[0] + w1 * e[1];
        for (int j = 0; j <= i; ++j) {
            row[j] += w0 * jac[0][j] + w1 * jac[1][j];
        }
    }
    double *row = &hm[(size_t)3 * NPAR];
    g[3] += wgt * e[0];
    for (int j = 0; j < 3; ++j) {
        row[j] += wgt * jac[0][j];
    }
    row[3] += wgt;
    row = &hm[(size_t)4 * NPAR];
    g[4] += wgt * e[1];
    for (int j = 0; j < 3; ++j) {
        row[j] += wgt * jac[1][j];
    }
    row[4] += wgt;
#pragma GCC unroll 8
    for (int i = 5; i < n; ++i) {
        const double w0 = wgt * jac[0][i];
        const double w1 = wgt * jac[1][i];
        row = &hm[(size_t)i * NPAR];
        g[i] += w0 * e[0] + w1 * e[1];
        for (int j = 0; j < 3; ++j) {
            row[j] += w0 * jac[0][j] + w1 * jac[1][j];
        }
        row[3] += w0;
        row[4] += w1;
        for (int j = 5; j <= i; ++j) {
            row[j] += w0 * jac[0][j] + w1 * jac[1][j];
        }
    }
}

// The field indices of the matches except `skip` (a field index, or n_field for none), in
// field order, into list; returns their number. A spot has at most one star, so they fit.
static uint32_t match_list(const starcal_identify_t *ctx, uint32_t skip,
                           uint16_t list[STARCAL_MAX_IDENTIFY_SPOTS])
{
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field && n < STARCAL_MAX_IDENTIFY_SPOTS; ++k) {
        if (k != skip && ctx->field[k].spot != NONE16) {
            list[n++] = (uint16_t)k;
        }
    }
    return n;
}

// Normal equations of the MAP fit (Gauss-Newton with Gaussian priors on the intrinsics
// about the nominal camera, Cauchy weights w = 1/(1 + |e|^2/c^2) against the outliers a
// loose gate lets in) in the first n parameters; the fixed ones get a unit diagonal and no
// coupling. Match `skip` (a field index, or n_field for none) is left out. Only the lower
// triangle of hm is written (all that starcal_mat_cholesky reads; the upper stays 0).
// Returns the number of matches used. The matches are the n_list field indices in list
// (match_list), in field order.
static uint32_t normal_eq_list(const starcal_identify_t *ctx, int n, double robust_px,
                               const uint16_t *list, uint32_t n_list, double hm[NPAR * NPAR],
                               double g[NPAR])
{
    const double inv_s2 = 1.0 / (ctx->sigma_eff_px * ctx->sigma_eff_px);
    fit_view_t m;
    fit_view(ctx, &m);
    for (int i = 0; i < NPAR * NPAR; ++i) {
        hm[i] = 0.0;
    }
    for (int i = 0; i < NPAR; ++i) {
        g[i] = 0.0;
    }
    uint32_t used = 0;
    for (uint32_t i = 0; i < n_list; ++i) {
        const uint32_t k = list[i];
        double e[2];
        double jac[2][NPAR];
        if (!residual_jac(ctx, &m, k, n, e, jac)) {
            continue;
        }
        double wgt = inv_s2;
        if (robust_px > 0.0) {
            wgt /= 1.0 + (e[0] * e[0] + e[1] * e[1]) / (robust_px * robust_px);
        }
        if (n == FIT_ALL) {
            normal_add(hm, g, (const double(*)[NPAR])jac, e, wgt, FIT_ALL);
        } else {
            normal_add(hm, g, (const double(*)[NPAR])jac, e, wgt, FIT_MID);
        }
        ++used;
    }
    double p[7];
    double p0[7];
    model_params(ctx, p);
    starcal_camera_params_to_array(&ctx->cfg.camera.p, p0);
    for (int i = 0; i < NPAR; ++i) {
        if (i >= n) {
            hm[i * NPAR + i] = 1.0;
            continue;
        }
        if (i >= 3) {
            const double ps = ctx->prior_sigma[i - 3];
            hm[i * NPAR + i] += 1.0 / (ps * ps);
            g[i] -= (p[i - 3] - p0[i - 3]) / (ps * ps);
        }
    }
    return used;
}

// normal_eq_list of the current matches except `skip`.
static uint32_t normal_eq(const starcal_identify_t *ctx, int n, double robust_px,
                          uint32_t skip, double hm[NPAR * NPAR], double g[NPAR])
{
    uint16_t list[STARCAL_MAX_IDENTIFY_SPOTS];
    const uint32_t n_list = match_list(ctx, skip, list);
    return normal_eq_list(ctx, n, robust_px, list, n_list, hm, g);
}

// starcal_mat_cholesky on the leading n x n block of the NPAR x NPAR normal matrix (n =
// FIT_MID or FIT_ALL): the same operations in the same order, so the factor is
// bit-identical; the rows of the fixed parameters (unit diagonal, no coupling, from
// normal_eq) are already their own factor, so the reduced fit skips them. With a constant
// n the loops have fixed lengths and are unrolled (the pragma: GCC's heuristics keep them
// loops, 5 % of verify). Returns 0 if the block is not positive definite.
static inline int chol_fit(double a[NPAR * NPAR], int n)
{
#pragma GCC unroll 10
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j <= i; ++j) {
            double s = a[i * NPAR + j];
            for (int k = 0; k < j; ++k) {
                s -= a[i * NPAR + k] * a[j * NPAR + k];
            }
            if (i == j) {
                if (!(s > 0.0) || !isfinite(s)) {
                    return 0;
                }
                a[i * NPAR + i] = sqrt(s);
            } else {
                a[i * NPAR + j] = s / a[j * NPAR + j];
            }
        }
    }
    return 1;
}

// L y = b for the lower-triangular factor l of chol_fit (starcal_mat_chol_solve's forward
// half, same operations), the first n components.
static inline void chol_forward(const double l[NPAR * NPAR], const double b[NPAR],
                                double y[NPAR], int n)
{
#pragma GCC unroll 10
    for (int i = 0; i < n; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k) {
            s -= l[i * NPAR + k] * y[k];
        }
        y[i] = s / l[i * NPAR + i];
    }
}

// H x = b through chol_fit's factor (starcal_mat_chol_solve's operations, bit-identical);
// the fixed parameters' components are 0 (their gradient is 0 and their rows the identity).
// Unrolled as chol_fit.
static inline void chol_fit_solve(const double l[NPAR * NPAR], const double b[NPAR],
                                  double x[NPAR], int n)
{
    chol_forward(l, b, x, n);
    for (int i = n; i < NPAR; ++i) {
        x[i] = 0.0;
    }
#pragma GCC unroll 10
    for (int i = n - 1; i >= 0; --i) {
        double s = x[i];
        for (int k = i + 1; k < n; ++k) {
            s -= l[k * NPAR + i] * x[k];
        }
        x[i] = s / l[i * NPAR + i];
    }
}

// Gauss-Newton on the local model in its first n parameters (FIT_MID or FIT_ALL), at most
// max_it (<= FIT_MAX_IT) steps, stopped (fit_converged) when a decrement is below dec_tol.
// Returns
// 1 on success (model updated), 0 if the normal matrix is not positive definite or the
// camera became non-physical (model then left at its last valid state).
static int fit_model_tol(starcal_identify_t *ctx, int n, double robust_px, uint32_t skip,
                         double dec_tol, int max_it)
{
    double hm[NPAR * NPAR];
    double g[NPAR];
    ctx->fit_converged = 0;
    // The matches do not change during the fit: listed once for all its iterations.
    uint16_t list[STARCAL_MAX_IDENTIFY_SPOTS];
    const uint32_t n_list = match_list(ctx, skip, list);
    for (int it = 0; it < FIT_MAX_IT && it < max_it; ++it) {
        if (normal_eq_list(ctx, n, robust_px, list, n_list, hm, g) < 2) {
            return 0;
        }
        double dx[NPAR];
        if (n == FIT_ALL) {
            if (!chol_fit(hm, FIT_ALL)) {
                return 0;
            }
            chol_fit_solve(hm, g, dx, FIT_ALL);
        } else {
            if (!chol_fit(hm, FIT_MID)) {
                return 0;
            }
            chol_fit_solve(hm, g, dx, FIT_MID);
        }
        // Gauss-Newton decrement sqrt(dx^T H dx) = sqrt(dx^T g): the step's length in the
        // fit's own covariance metric (units of the posterior sigma).
        double dec2 = 0.0;
        for (int i = 0; i < NPAR; ++i) {
            dec2 += dx[i] * g[i];
        }
        double dq[4];
        double qn[4];
        starcal_q_exp(dx, dq);
        starcal_q_mul(dq, ctx->fit_q_si, qn);
        double p[7];
        model_params(ctx, p);
        double step = sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
        for (int i = 0; i < 7; ++i) {
            p[i] += dx[3 + i];
            const double rel = fabs(dx[3 + i]) / ctx->prior_sigma[i];
            step = (rel > step) ? rel : step;
        }
        starcal_camera_params_t np;
        starcal_camera_params_from_array(p, &np);
        if (starcal_camera_params_check(&np) != STARCAL_OK ||
            starcal_q_normalize(qn, ctx->fit_q_si) != STARCAL_OK) {
            return 0;
        }
        ctx->fit_cam.p = np;
        if (step < FIT_STEP_TOL || dec2 < dec_tol * dec_tol) {
            ctx->fit_converged = 1;
            break;
        }
    }
    return 1;
}

static int fit_model(starcal_identify_t *ctx, int n, double robust_px, uint32_t skip)
{
    return fit_model_tol(ctx, n, robust_px, skip, FIT_DEC_TOL, FIT_MAX_IT);
}

static double match_rms_px(const starcal_identify_t *ctx)
{
    fit_view_t m;
    fit_view(ctx, &m);
    double s = 0.0;
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].spot == NONE16) {
            continue;
        }
        double sv[3];
        double uv[2];
        rotate_q(m.q, ctx->field[k].r_i, sv);
        if (view_project(&m, sv, uv)) {
            s += dist2_px(&ctx->spots[ctx->field[k].spot], uv);
            ++n;
        }
    }
    return (n > 0) ? sqrt(s / (2.0 * (double)n)) : 0.0;
}

// Leave-one-out check of every match: its residual is tested against the prediction
// covariance C = J H_{-k}^-1 J^T + sigma^2 E of the model fitted without it, with the
// chi-square gate gate_sigma^2. Returns the field index of the worst failing match, or
// n_field if all pass; *ok = 0 if the normal matrix is not positive definite or an exact
// refit fails.
// With width_bound, while the matches hold fewer residual components than twice the
// fit's parameters (n < NPAR), *wide is the match whose prediction is widest if that is
// wider than the ambiguity radius (largest eigenvalue of C above (ambiguity_factor
// gate_tight)^2), else n_field: the others cannot say where its star is (the distortion
// terms held only by their priors), so a false spot anywhere in the wider gate would pass.
// Lost in space applies it; tracking does not: its hypothesis is the predicted attitude,
// and there the shed stars would be corner stars that the calibration needs most
// (paper_sample: 10 of 5672 true spots), at the wrong-pair risk of docs/identify.md.
static uint32_t count_matches(const starcal_identify_t *ctx);

// Linear leave-one-out of match k from ONE factorisation at the full (converged, plain
// least-squares) solution. With hl the Cholesky factor of the prior-including normal
// matrix H, J_k the 2 x NPAR Jacobian of match k, W = E / s2 and A = J_k H^-1 J_k^T
// (2x2), deleting the match gives H_{-k} = H - J_k^T W J_k and by Woodbury
//   J_k H_{-k}^-1 J_k^T = s2 A (s2 E - A)^-1,
// so the prediction covariance and the deleted residual of the match are
//   C = J_k H_{-k}^-1 J_k^T + s2 E = s2^2 (s2 E - A)^-1,
//   e_(k) = (E + J_k H_{-k}^-1 J_k^T W) e_k = s2 (s2 E - A)^-1 e_k,
// and the chi-square value is m2 = e_(k)^T C^-1 e_(k) = e_k^T (s2 E - A)^-1 e_k: the
// classic deleted-residual identity of linear regression (Cook & Weisberg, "Residuals
// and Influence in Regression", 1982, sec. 2.2; Woodbury: Golub & Van Loan, "Matrix
// Computations", 4th ed., sec. 2.1.4). It replaces one Gauss-Newton refit per match; the
// model is linear to its curvature over the ~1 px a match moves it (test_identify checks
// m2 and lambda against the refits). *lam = largest eigenvalue of C. Returns 0 if the
// match cannot be projected or s2 E - A is not positive definite (H_{-k} singular).
static int loo_linear_one(const starcal_identify_t *ctx, const double hl[NPAR * NPAR],
                          uint32_t k, double *m2, double *lam)
{
    const double s2 = ctx->sigma_eff_px * ctx->sigma_eff_px;
    double e[2];
    double jac[2][NPAR];
    fit_view_t m;
    fit_view(ctx, &m);
    if (!residual_jac(ctx, &m, k, FIT_ALL, e, jac)) {
        return 0;
    }
    // A = J H^-1 J^T = Y^T Y with Y = L^-1 J^T (H = L L^T): the forward half of the solve.
    double y[2][NPAR];
    chol_forward(hl, jac[0], y[0], FIT_ALL);
    chol_forward(hl, jac[1], y[1], FIT_ALL);
    double a00 = 0.0;
    double a01 = 0.0;
    double a11 = 0.0;
    for (int i = 0; i < NPAR; ++i) {
        a00 += y[0][i] * y[0][i];
        a01 += y[0][i] * y[1][i];
        a11 += y[1][i] * y[1][i];
    }
    // S = s2 E - A.
    const double s00 = s2 - a00;
    const double s11 = s2 - a11;
    const double s01 = -a01;
    const double det = s00 * s11 - s01 * s01;
    if (!(det > 0.0) || !(s00 > 0.0)) {
        return 0;
    }
    *m2 = (s11 * e[0] * e[0] - 2.0 * s01 * e[0] * e[1] + s00 * e[1] * e[1]) / det;
    // Smallest eigenvalue of the symmetric 2x2 S: tr/2 - sqrt((tr/2)^2 - det), written
    // as det / (tr/2 + sqrt(...)) to avoid cancellation; lambda_max(C) = s2^2 / that.
    const double ht = 0.5 * (s00 + s11);
    const double disc = ht * ht - det;
    const double smin = det / (ht + sqrt(disc > 0.0 ? disc : 0.0));
    *lam = s2 * s2 / smin;
    return 1;
}

// Nonlinear leave-one-out of match k: refit the full local model without it from the full
// solution (Gauss-Newton, plain least squares), then C = J H_{-k}^-1 J^T + s2 E and
// m2 = e^T C^-1 e at the refit; the model is restored. Returns 0 if the refit fails.
static int loo_refit_one(starcal_identify_t *ctx, uint32_t k, double *m2, double *lam)
{
    const starcal_camera_t cam0 = ctx->fit_cam;
    double q0[4];
    memcpy(q0, ctx->fit_q_si, sizeof q0);
    const double s2 = ctx->sigma_eff_px * ctx->sigma_eff_px;
    int ok = 0;
    double hm[NPAR * NPAR];
    double g[NPAR];
    double e[2];
    double jac[2][NPAR];
    int projected = 0;
    if (fit_model(ctx, FIT_ALL, 0.0, k) && normal_eq(ctx, FIT_ALL, 0.0, k, hm, g) >= 2 &&
        chol_fit(hm, FIT_ALL)) {
        fit_view_t m;
        fit_view(ctx, &m);
        projected = residual_jac(ctx, &m, k, FIT_ALL, e, jac);
    }
    if (projected) {
        double hj[2][NPAR];
        chol_fit_solve(hm, jac[0], hj[0], FIT_ALL);
        chol_fit_solve(hm, jac[1], hj[1], FIT_ALL);
        double c[2][2];
        for (int a = 0; a < 2; ++a) {
            for (int b = 0; b < 2; ++b) {
                double v = 0.0;
                for (int i = 0; i < NPAR; ++i) {
                    v += jac[a][i] * hj[b][i];
                }
                c[a][b] = v + ((a == b) ? s2 : 0.0);
            }
        }
        const double det = c[0][0] * c[1][1] - c[0][1] * c[1][0];
        if (det > 0.0) {
            *m2 = (c[1][1] * e[0] * e[0] - 2.0 * c[0][1] * e[0] * e[1] + c[0][0] * e[1] * e[1]) /
                  det;
            const double ht = 0.5 * (c[0][0] + c[1][1]);
            const double disc = ht * ht - det;
            *lam = ht + sqrt(disc > 0.0 ? disc : 0.0);
            ok = 1;
        }
    }
    ctx->fit_cam = cam0;
    memcpy(ctx->fit_q_si, q0, sizeof q0);
    return ok;
}

static uint32_t loo_worst(starcal_identify_t *ctx, int width_bound, uint32_t *wide, int *ok)
{
    const double gate2 = ctx->cfg.gate_sigma * ctx->cfg.gate_sigma;
    const double amb_px = ctx->cfg.ambiguity_factor * ctx->gate_tight_px;
    const double lam_max = (width_bound && count_matches(ctx) < (uint32_t)NPAR)
                               ? amb_px * amb_px
                               : DBL_MAX;
    uint32_t worst = ctx->n_field;
    double worst_m2 = gate2;
    double wide_lam = lam_max;
    *wide = ctx->n_field;
    *ok = 0;
    double hm[NPAR * NPAR];
    double g[NPAR];
    if (normal_eq(ctx, FIT_ALL, 0.0, ctx->n_field, hm, g) < 2 || !chol_fit(hm, FIT_ALL)) {
        return worst;
    }
    *ok = 1;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].spot == NONE16) {
            continue;
        }
        double m2 = 0.0;
        double lam = 0.0;
        // Near a decision (within LOO_BAND of the chi-square gate or of the width bound)
        // the exact refit decides: the linearisation is least accurate for the most
        // influential matches (a corner star that alone holds the distortion terms: its
        // lambda off by up to 25 %), and those are the ones the thresholds judge. So does
        // it where the linear form is not positive definite (leverage near 1).
        const int lin = loo_linear_one(ctx, hm, k, &m2, &lam);
        if ((!lin || m2 > gate2 / LOO_BAND || lam > lam_max / LOO_BAND) &&
            !loo_refit_one(ctx, k, &m2, &lam)) {
            *ok = 0;
            break;
        }
        if (m2 > worst_m2) {
            worst_m2 = m2;
            worst = k;
        }
        if (lam > wide_lam) {
            wide_lam = lam;
            *wide = k;
        }
    }
    return worst;
}

static uint32_t count_matches(const starcal_identify_t *ctx)
{
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        n += (ctx->field[k].spot != NONE16) ? 1u : 0u;
    }
    return n;
}

// The fraction is of what the frame can explain: the spots, or the catalogue stars
// predicted on the detector when there are fewer (a real frame detects many stars fainter
// than the catalogue, which no attitude can explain).
static int enough(const starcal_identify_t *ctx, uint32_t n)
{
    uint32_t n_visible = 0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        n_visible += (ctx->field[k].visible != 0) ? 1u : 0u;
    }
    const uint32_t n_expl = (n_visible < ctx->n_work) ? n_visible : ctx->n_work;
    return n >= ctx->cfg.min_matches &&
           (double)n >= ctx->cfg.min_match_fraction * (double)n_expl;
}

// Load the catalogue stars of the field around the boresight of q_si.
static starcal_status_t load_field(starcal_identify_t *ctx, const double q_si[4],
                                   double extra_rad)
{
    double bore_i[3];
    const double z_s[3] = {0.0, 0.0, 1.0};
    const double q_is[4] = {q_si[0], -q_si[1], -q_si[2], -q_si[3]};
    starcal_q_rotate(q_is, z_s, bore_i);
    size_t n = 0;
    starcal_status_t st = ctx->sky.cone(ctx->sky.user, bore_i, ctx->field_radius_rad + extra_rad,
                                        ctx->field_idx, STARCAL_MAX_IDENTIFY_FIELD, &n);
    if (st == STARCAL_ERR_CAPACITY) {
        st = STARCAL_OK; // the first STARCAL_MAX_IDENTIFY_FIELD stars still verify
    }
    if (st != STARCAL_OK) {
        return st;
    }
    if (n > STARCAL_MAX_IDENTIFY_FIELD) {
        n = STARCAL_MAX_IDENTIFY_FIELD;
    }
    uint32_t m = 0;
    for (size_t i = 0; i < n; ++i) {
        starcal_identify_field_ws_t *f = &ctx->field[m];
        if (ctx->field_idx[i] >= ctx->sky.n_stars) {
            continue;
        }
        st = sky_unit(ctx, ctx->field_idx[i], f->r_i);
        if (st != STARCAL_OK) {
            return st;
        }
        f->star = ctx->field_idx[i];
        f->spot = NONE16;
        f->visible = 0;
        ++m;
    }
    ctx->n_field = m;
    return STARCAL_OK;
}

// Attitude (ESOQ-2) of the current matches with the nominal camera's spot vectors into
// q_si; 0 if it cannot be solved.
static int attitude_from_matches(starcal_identify_t *ctx, double q_si[4])
{
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field && n < STARCAL_MAX_IDENTIFY_SPOTS; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        if (sj == NONE16) {
            continue;
        }
        memcpy(ctx->obs[n].b_s, ctx->spots[sj].s_s, sizeof ctx->obs[n].b_s);
        memcpy(ctx->obs[n].r_i, ctx->field[k].r_i, sizeof ctx->obs[n].r_i);
        ctx->obs[n].sigma_rad = ctx->ifov_rad;
        ++n;
    }
    // The rotation alone (starcal_attitude_solve's, bit-identical): no covariance or loss.
    return starcal_attitude_solve_q(ctx->obs, n, STARCAL_ATTITUDE_ESOQ2, q_si) == STARCAL_OK;
}

// Two-sided tail P(|T| > t) of Student's t with nu >= 1 degrees of freedom, t >= 0, by
// the finite sums of Abramowitz & Stegun 26.7.3 (nu odd) and 26.7.4 (nu even) for
// A(t|nu) = P(|T| <= t) in theta = atan(t / sqrt(nu)); cos theta = sqrt(nu / (nu + t^2)),
// sin theta = t / sqrt(nu + t^2) (hypot: no overflow for any finite t). Bounded: nu / 2
// terms. +Inf t gives 0.
static double student_t_tail2(double t, uint32_t nu)
{
    if (!(t < HUGE_VAL)) {
        return 0.0;
    }
    const double r = starcal_hypot(sqrt((double)nu), t);
    const double c = sqrt((double)nu) / r;
    const double sn = t / r;
    double a;
    if (nu % 2u == 1u) {
        // (2/pi) (theta + sin theta (cos theta + (2/3) cos^3 theta + ...
        //                            + (2 4 ... (nu-3)) / (1 3 ... (nu-2)) cos^(nu-2) theta))
        double sum = 0.0;
        if (nu > 1u) {
            double term = c;
            sum = c;
            for (uint32_t j = 3u; j + 1u < nu; j += 2u) {
                term *= c * c * (double)(j - 1u) / (double)j;
                sum += term;
            }
        }
        a = (2.0 / STARCAL_PI) * (starcal_atan(t / sqrt((double)nu)) + sn * sum);
    } else {
        // sin theta (1 + (1/2) cos^2 theta + ... + (1 3 ... (nu-3)) / (2 4 ... (nu-2))
        //            cos^(nu-2) theta)
        double term = 1.0;
        double sum = 1.0;
        for (uint32_t j = 2u; j + 1u < nu; j += 2u) {
            term *= c * c * (double)(j - 1u) / (double)j;
            sum += term;
        }
        a = sn * sum;
    }
    const double p = 1.0 - a;
    return (p > 0.0) ? p : 0.0;
}

// Photometric consistency of the matches, in two steps (docs/identify.md, "Photometric
// check"). With the zero point of a match zp = log10 flux + 0.4 m (flux proportional to
// 10^(-0.4 m)):
// 1. the configured tolerance: a match more than photometric_tol_mag from the median zero
//    point of all matches is removed;
// 2. tightened by the frame's own scatter, never loosened: each surviving match k is
//    tested against the mean and sample standard deviation s of the OTHER survivors (m of
//    them; the magnitude residual r = 2.5 (zp_k - mean) has the Student-t statistic
//    T = r / (s sqrt(1 + 1/m)) with m - 1 degrees of freedom for Gaussian scatter). It is
//    removed when |r| > gate_sigma * photometric_floor_mag and P(|T| > |T_obs|) is below
//    erfc(gate_sigma / sqrt 2), the two-sided normal tail at gate_sigma: for many matches
//    the effective tolerance min(photometric_tol_mag, max(gate_sigma floor,
//    gate_sigma s)). A match outside its own frame's photometry but within the configured
//    tolerance (a false spot on an undetected star's position, lis10k frame 6433) goes; a
//    frame that scatters (real images, 0.7-1.7 mag) keeps the configured tolerance. An
//    outlier among the others only inflates s, so it can only keep a match.
// Off when the tolerance is 0, the sky has no magnitudes, or fewer than 5 matches have a
// positive flux (the median would not be robust); step 2 needs m >= 3. All decisions of a
// step use the statistics taken before it. Returns a catalogue query status.
static starcal_status_t photometric_filter(starcal_identify_t *ctx)
{
    if (!(ctx->cfg.photometric_tol_mag > 0.0) || ctx->sky.mag == NULL) {
        return STARCAL_OK;
    }
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        ctx->field[k].zp = (double)NAN;  // explicit: NAN is a float constant
        if (sj == NONE16 || !(ctx->spots[sj].flux > 0.0f)) {
            continue;
        }
        float mag = 0.0f;
        const starcal_status_t st = ctx->sky.mag(ctx->sky.user, ctx->field[k].star, &mag);
        if (st != STARCAL_OK) {
            return st;
        }
        if (!isfinite(mag)) {
            continue;
        }
        const double zp = starcal_log10((double)ctx->spots[sj].flux) + 0.4 * (double)mag;
        ctx->field[k].zp = zp;
        // Insertion into the sorted scratch (n <= STARCAL_MAX_IDENTIFY_SPOTS).
        uint32_t i = n;
        while (i > 0 && ctx->zp_sorted[i - 1] > zp) {
            ctx->zp_sorted[i] = ctx->zp_sorted[i - 1];
            --i;
        }
        ctx->zp_sorted[i] = zp;
        ++n;
    }
    if (n < 5) {
        return STARCAL_OK;
    }
    const double med = (n % 2) ? ctx->zp_sorted[n / 2]
                               : 0.5 * (ctx->zp_sorted[n / 2 - 1] + ctx->zp_sorted[n / 2]);
    const double tol = 0.4 * ctx->cfg.photometric_tol_mag;
    uint32_t n2 = 0;
    double sum = 0.0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        if (sj == NONE16 || !isfinite(ctx->field[k].zp)) {
            continue;
        }
        if (fabs(ctx->field[k].zp - med) > tol) {
            ctx->spot_match[sj] = NONE16;
            ctx->field[k].spot = NONE16;
        } else {
            sum += ctx->field[k].zp;
            ++n2;
        }
    }
    // Step 2: leave-one-out mean and sum of squares from the survivors' (two-pass) totals,
    // SS_-k = SS - n2 / (n2 - 1) (zp_k - mean)^2.
    const double floor_mag = ctx->cfg.gate_sigma * ctx->cfg.photometric_floor_mag;
    if (n2 < 4u || !(floor_mag < ctx->cfg.photometric_tol_mag)) {
        return STARCAL_OK; // too few, or the floor leaves nothing to tighten
    }
    const double mean = sum / (double)n2;
    double ss = 0.0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->field[k].spot != NONE16 && isfinite(ctx->field[k].zp)) {
            const double d = ctx->field[k].zp - mean;
            ss += d * d;
        }
    }
    const double m = (double)(n2 - 1u);
    const double alpha = 1.0 - starcal_erf(ctx->cfg.gate_sigma / SQRT2);
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        if (sj == NONE16 || !isfinite(ctx->field[k].zp)) {
            continue;
        }
        const double d = ctx->field[k].zp - mean;
        const double r_mag = 2.5 * fabs(d) * (double)n2 / m;  // zp_k - mean of the others
        if (!(r_mag > floor_mag)) {
            continue;
        }
        const double ss_k = ss - d * d * (double)n2 / m;
        const double s_mag = 2.5 * sqrt((ss_k > 0.0 ? ss_k : 0.0) / (m - 1.0));
        const double den = s_mag * sqrt(1.0 + 1.0 / m);
        const double t = (den > 0.0) ? r_mag / den : HUGE_VAL;
        if (student_t_tail2(t, n2 - 2u) < alpha) {
            ctx->spot_match[sj] = NONE16;
            ctx->field[k].spot = NONE16;
        }
    }
    return STARCAL_OK;
}

// Verification of a hypothesis attitude (step 3 of the outline). The local model starts
// at (q_si, nominal camera). gate0/grow/cu/cv/amb0 describe the first, loose matching;
// width_bound: apply the few-star width bound of loo_worst.
// Returns 1 if accepted (field[].spot hold the verified matches), else 0; *st carries a
// catalogue error.
// The current matches (field star -> spot) into prev_spot, and whether they are unchanged
// since (same_matches).
static void snapshot_matches(starcal_identify_t *ctx)
{
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        ctx->prev_spot[k] = ctx->field[k].spot;
    }
}

static int same_matches(const starcal_identify_t *ctx)
{
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        if (ctx->prev_spot[k] != ctx->field[k].spot) {
            return 0;
        }
    }
    return 1;
}

// The matches spot_of[k] for every field star k (spot_match rebuilt).
static void set_matches(starcal_identify_t *ctx, const uint16_t *spot_of)
{
    for (uint32_t j = 0; j < ctx->n_work; ++j) {
        ctx->spot_match[ctx->order[j]] = NONE16;
    }
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        ctx->field[k].spot = spot_of[k];
        if (spot_of[k] != NONE16) {
            ctx->spot_match[spot_of[k]] = (uint16_t)k;
        }
    }
}

// Unmatches the spots in removed[] (a verification's earlier removals); returns the
// number of matches left.
static uint32_t drop_removed(starcal_identify_t *ctx, const uint16_t *removed, uint32_t n_removed)
{
    uint32_t n = 0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        for (uint32_t r = 0; r < n_removed && ctx->field[k].spot != NONE16; ++r) {
            if (ctx->field[k].spot == removed[r]) {
                ctx->spot_match[ctx->field[k].spot] = NONE16;
                ctx->field[k].spot = NONE16;
            }
        }
        n += (ctx->field[k].spot != NONE16) ? 1u : 0u;
    }
    return n;
}

// The full local camera, then the tight gate with the ambiguity radius, three times
// (spots in removed[] never match). The first two rounds need only 4 matches (one beyond
// the triangle): a false spot let in at the mid gate can pull the first full fit of a
// few-star field so far that a true star falls outside the tight gate; the refit from the
// survivors brings it back (hard10k: 12 of its 60 unsolved frames). Acceptance still
// needs enough() at the last round and everything after it. From the second round on, a
// converged round that returns its own matches ends the stage (the first round changes
// the robust scale, so it does not count); its plain fit is then the final fit. Returns 1
// with the model the plain fit of the matches, 0 if the candidate fails.
static int tight_stage(starcal_identify_t *ctx, const uint16_t *removed, uint32_t n_removed)
{
    int final_fit = 0;
    for (int pass = 0; pass < 3; ++pass) {
        snapshot_matches(ctx);
        // The robust first round is an intermediate fit (FIT_DEC_TOL_INT), the plain later
        // rounds are final fits (FIT_DEC_TOL).
        const int ok = (pass == 0) ? fit_model_tol(ctx, FIT_ALL, ctx->gate_mid_px, ctx->n_field,
                                                   FIT_DEC_TOL_INT, FIT_MAX_IT)
                                   : fit_model(ctx, FIT_ALL, 0.0, ctx->n_field);
        if (!ok) {
            return 0;
        }
        predict_field(ctx, ctx->gate_tight_px);
        match_field(ctx, ctx->gate_tight_px, 0.0, 0.0, 0.0, ctx->cfg.ambiguity_factor);
        const uint32_t n = drop_removed(ctx, removed, n_removed);
        const int same = pass > 0 && ctx->fit_converged && same_matches(ctx);
        const int last = (pass == 2) || same;
        if (!last ? (n < 4u) : !enough(ctx, n)) {
            return 0;
        }
        if (last) {
            final_fit = same;
            break;
        }
    }
    return final_fit || fit_model(ctx, FIT_ALL, 0.0, ctx->n_field);
}

// Photometry and leave-one-out on the current matches and model (fitted to them, plain
// least squares). Returns 1 if the candidate is accepted, 0 if not (*st set on an error);
// every match it removes (photometric or leave-one-out) is appended to removed[] (at most
// VERIFY_MAX_REMOVED in all).
static int accept_stage(starcal_identify_t *ctx, int width_bound, uint16_t *removed,
                        uint32_t *n_removed, starcal_status_t *st)
{
    // Photometry: a spot much brighter or fainter than its star's magnitude predicts (a
    // false spot on an undetected star's position) is not kept.
    // Refitted unless it removed nothing and the fit above converged (then that is the
    // fit of these matches).
    const int converged = ctx->fit_converged;
    const uint32_t n_before = count_matches(ctx);
    snapshot_matches(ctx);
    *st = photometric_filter(ctx);
    const uint32_t n_after = count_matches(ctx);
    for (uint32_t k = 0; k < ctx->n_field && n_after != n_before; ++k) {
        if (ctx->prev_spot[k] != NONE16 && ctx->field[k].spot == NONE16 &&
            *n_removed < VERIFY_MAX_REMOVED) {
            removed[(*n_removed)++] = ctx->prev_spot[k];
        }
    }
    if (*st != STARCAL_OK || !enough(ctx, n_after) ||
        ((n_after != n_before || !converged) && !fit_model(ctx, FIT_ALL, 0.0, ctx->n_field))) {
        return 0;
    }
    // Every match on its own: leave-one-out prediction inside the chi-square gate. Once
    // all pass, a few-star candidate also sheds its least constrained match (the width
    // bound) while the others still suffice: a match only the priors place is not needed
    // to accept the frame, and it is where a false spot absorbed by the distortion terms
    // would sit. A match the acceptance needs is kept (the frame is not lost for it).
    // Bounded: at most VERIFY_MAX_ROUNDS chi-square removals, and width removals only
    // while fewer than NPAR matches remain, each one fewer.
    uint32_t rounds = 0;
    for (int it = 0; it <= VERIFY_MAX_ROUNDS + NPAR; ++it) {
        int ok = 0;
        uint32_t wide = ctx->n_field;
        uint32_t drop = loo_worst(ctx, width_bound, &wide, &ok);
        if (!ok) {
            return 0;
        }
        if (drop == ctx->n_field) {
            const uint32_t n_m = count_matches(ctx);
            if (wide == ctx->n_field || n_m == 0u || !enough(ctx, n_m - 1u)) {
                return enough(ctx, n_m);
            }
            drop = wide;
        } else if (rounds++ == VERIFY_MAX_ROUNDS) {
            return 0; // still failing matches: reject the candidate rather than guess
        }
        if (*n_removed < VERIFY_MAX_REMOVED) {
            removed[(*n_removed)++] = ctx->field[drop].spot;
        }
        ctx->spot_match[ctx->field[drop].spot] = NONE16;
        ctx->field[drop].spot = NONE16;
        if (!enough(ctx, count_matches(ctx)) || !fit_model(ctx, FIT_ALL, 0.0, ctx->n_field)) {
            return 0;
        }
    }
    return 0;
}

static int verify(starcal_identify_t *ctx, const double q_si[4], double extra_rad,
                  double gate0, double grow, double cu, double cv, double amb0,
                  int width_bound, starcal_status_t *st)
{
    *st = load_field(ctx, q_si, extra_rad);
    if (*st != STARCAL_OK || ctx->n_field < 3) {
        return 0;
    }
    ctx->fit_cam = ctx->cfg.camera;
    memcpy(ctx->fit_q_si, q_si, sizeof ctx->fit_q_si);
    predict_field(ctx, gate0);
    uint32_t n = match_field(ctx, gate0, grow, cu, cv, amb0);
    // A hypothesis must explain at least one spot beyond the three it was built from;
    // then the attitude alone is re-solved from all its matches (nominal camera, no
    // camera fit: cheap) and the field matched again with the gate of a full-field
    // prediction; it must then explain min_matches spots before the costlier fits run.
    if (n < 4) {
        return 0;
    }
    if (!attitude_from_matches(ctx, ctx->fit_q_si)) {
        return 0;
    }
    const double gate1 = ctx->gate_loose_px + ctx->cfg.focal_tol_rel * ctx->r_max_px;
    predict_field(ctx, gate1);
    n = match_field(ctx, gate1, 0.0, 0.0, 0.0, amb0);
    if (n < ctx->cfg.min_matches) {
        return 0;
    }
    // Attitude, focal length and principal point, robustly; then match at the mid gate
    // (distortion still unfitted), twice, each round FIT_MID_STEPS Gauss-Newton steps at
    // most. A round whose matching returns the matches it was fitted to ends the stage: a
    // further step would move the predictions by about a pixel against the mid gate, and
    // the tight stage's robust first round refits these matches at that gate anyway.
    for (int pass = 0; pass < 2; ++pass) {
        snapshot_matches(ctx);
        if (!fit_model_tol(ctx, FIT_MID, ctx->gate_mid_px, ctx->n_field, FIT_DEC_TOL_INT,
                           FIT_MID_STEPS)) {
            return 0;
        }
        predict_field(ctx, ctx->gate_mid_px);
        n = match_field(ctx, ctx->gate_mid_px, 0.0, 0.0, 0.0, 1.0);
        if (n < ctx->cfg.min_matches) {
            return 0;
        }
        if (same_matches(ctx)) {
            break;
        }
    }
    if (!tight_stage(ctx, NULL, 0)) {
        return 0;
    }
    // Photometry, then every match on its own (accept_stage). When that removed a match,
    // the model it had pulled is refitted without it; one recovery round then matches the
    // field again at the mid gate with that model (the removed spots excluded) and runs
    // the tight stage and the acceptance again, and its result is kept if it is accepted
    // with more matches. A false spot that bent a few-star fit otherwise leaves the true
    // stars it pushed out of the tight gate unmatched, and the attitude of the remaining
    // cluster carries the uncalibrated camera's error (hard10k frame 319: 6 of 11 stars,
    // 1.12 times the attitude bound).
    uint16_t *const removed = ctx->removed; // in the context: the stack bound is tight
    uint32_t n_removed = 0;
    if (!accept_stage(ctx, width_bound, removed, &n_removed, st)) {
        return 0;
    }
    if (n_removed == 0) {
        return 1;
    }
    const uint32_t n_kept = count_matches(ctx);
    const starcal_camera_t cam_kept = ctx->fit_cam;
    double q_kept[4];
    memcpy(q_kept, ctx->fit_q_si, sizeof q_kept);
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        ctx->kept_spot[k] = ctx->field[k].spot;
    }
    predict_field(ctx, ctx->gate_mid_px);
    match_field(ctx, ctx->gate_mid_px, 0.0, 0.0, 0.0, 1.0);
    drop_removed(ctx, removed, n_removed);
    int better = 0;
    if (count_matches(ctx) > n_kept && tight_stage(ctx, removed, n_removed)) {
        uint32_t n_removed2 = n_removed;
        better = accept_stage(ctx, width_bound, removed, &n_removed2, st) &&
                 count_matches(ctx) > n_kept;
    }
    if (*st != STARCAL_OK) {
        return 0; // a catalogue error is reported, as anywhere else in the search
    }
    if (!better) {
        set_matches(ctx, ctx->kept_spot);
        ctx->fit_cam = cam_kept;
        memcpy(ctx->fit_q_si, q_kept, sizeof q_kept);
    }
    return 1;
}

static void result_clear(starcal_identify_result_t *res, size_t n_spots)
{
    for (size_t i = 0; i < STARCAL_MAX_IDENTIFY_SPOTS; ++i) {
        res->star_of_spot[i] = NONE16;
    }
    res->n_spots = (uint32_t)n_spots;
    res->n_matched = 0;
    res->solved = 0;
    res->mode = STARCAL_IDENTIFY_MODE_NONE;
    starcal_q_identity(res->q_si);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            res->cov_rad2[i][j] = 0.0;
        }
    }
    res->residual_rms_px = 0.0;
    res->nominal_rms_px = 0.0;
    res->n_triangles = 0;
    res->n_candidates = 0;
    res->n_verified = 0;
}

// Final attitude of the verified pairs with the nominal camera (step 5), written to res.
static int finish(starcal_identify_t *ctx, starcal_identify_mode_t mode,
                  starcal_identify_result_t *res)
{
    static const uint32_t cap = STARCAL_MAX_IDENTIFY_SPOTS;
    starcal_attitude_obs_t *obs = ctx->obs;
    uint32_t n = 0;
    const double sig_rad = ctx->cfg.centroid_sigma_px * ctx->ifov_rad;
    for (uint32_t k = 0; k < ctx->n_field && n < cap; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        if (sj == NONE16) {
            continue;
        }
        memcpy(obs[n].b_s, ctx->spots[sj].s_s, sizeof obs[n].b_s);
        memcpy(obs[n].r_i, ctx->field[k].r_i, sizeof obs[n].r_i);
        obs[n].sigma_rad = sig_rad;
        ++n;
    }
    starcal_attitude_result_t att;
    if (starcal_attitude_solve(obs, n, STARCAL_ATTITUDE_ESOQ2, &att) != STARCAL_OK) {
        return 0;
    }
    res->residual_rms_px = match_rms_px(ctx);
    // Nominal-camera residuals at the final attitude.
    fit_view_t m;
    model_view(&ctx->cfg.camera, att.q_si, &m);
    double s2 = 0.0;
    for (uint32_t k = 0; k < ctx->n_field; ++k) {
        const uint16_t sj = ctx->field[k].spot;
        if (sj == NONE16) {
            continue;
        }
        double s[3];
        double uv[2];
        rotate_q(m.q, ctx->field[k].r_i, s);
        if (view_project(&m, s, uv)) {
            s2 += dist2_px(&ctx->spots[sj], uv);
        }
        res->star_of_spot[ctx->spots[sj].index] = ctx->field[k].star;
    }
    res->nominal_rms_px = sqrt(s2 / (2.0 * (double)n));
    memcpy(res->q_si, att.q_si, sizeof res->q_si);
    memcpy(res->cov_rad2, att.cov_rad2, sizeof res->cov_rad2);
    res->n_matched = n;
    res->solved = 1;
    res->mode = mode;
    return 1;
}

// ---- lost in space ----------------------------------------------------------------------

// Pair angle tolerance eps(theta) of two spots whose larger distortion scale is rho
// (docs/identify.md, "Tolerances"): the corner bound's distortion terms, 2 d for the
// difference of two displacements and 5 d / r_max for the largest gradient, each scaled by
// the lowest power of rho that a term of that size carries there: the difference by
// rho^2 (tangential terms grow as r^2), the gradient by max(3 rho, 5 rho^4) / 5
// (tangential and cubic terms at most 3 d rho / r_max, the quintic 5 d rho^4 / r_max);
// at rho = 1 the corner values. A tolerance model like the corner bound, not a bound for
// every combination of terms at their prior limits (docs).
static double eps_of(const starcal_identify_t *ctx, double theta, double rho)
{
    const double r4 = (rho * rho) * (rho * rho);
    const double g = (3.0 * rho > 5.0 * r4) ? 0.6 * rho : r4;
    const double dist = ctx->eps_dist_rel * g * theta;
    const double cap = ctx->eps_dist_cap_rad * (rho * rho);
    return ctx->eps_noise_rad + ((dist < cap) ? dist : cap) + ctx->eps_rel * theta;
}

static double lo_of(const starcal_identify_t *ctx, double theta, double rho)
{
    const double lo = theta - eps_of(ctx, theta, rho);
    return (lo > 0.0) ? lo : 0.0;
}

static double hi_of(const starcal_identify_t *ctx, double theta, double rho)
{
    return theta + eps_of(ctx, theta, rho);
}

static double pair_rho(const starcal_identify_spot_ws_t *a, const starcal_identify_spot_ws_t *b)
{
    return (a->rho > b->rho) ? a->rho : b->rho;
}

// A pair's separation theta, its window [lo, hi] = theta -+ eps(theta, rho) as the
// cosines (cos hi, cos lo) (cos hi = -1 beyond pi) and hi: the tables of rank_triangles
// and the fourth-star test. With c = a.b and s = |a x b| of the unit vectors, theta =
// atan(s / c) by its Taylor series while s / c <= SEP_T_MAX (PAIR_SERIES_TERMS terms:
// truncation below 3e-16 of theta), and cos(theta -+ eps) = c cos eps +- s sin eps with
// the series of cos eps and sin eps (eps <= PAIR_EPS_SERIES_MAX: truncation below 1e-17);
// otherwise starcal_v3_angle and starcal_cos. About a quarter of the instructions of the
// library atan2 and two cosines, which are correctly rounded and cost ~400 instructions
// a pair (66 pairs a frame).
#define SEP_T_MAX 0.364 // tan(20 deg)
#define PAIR_SERIES_TERMS 16
#define PAIR_EPS_SERIES_MAX 0.05
static void pair_window(const starcal_identify_t *ctx, const double a[3], const double b[3],
                        double rho, double *theta, double cwin[2], double *hi_out)
{
    double x[3];
    starcal_v3_cross(a, b, x);
    const double s = sqrt(dot3(x, x));
    const double c = dot3(a, b);
    if (c > 0.0 && s <= SEP_T_MAX * c) {
        const double t = s / c;
        const double z = t * t;
        double p = 1.0 / (2.0 * (double)(PAIR_SERIES_TERMS - 1) + 1.0);
        for (int k = PAIR_SERIES_TERMS - 2; k >= 0; --k) {
            p = 1.0 / (2.0 * (double)k + 1.0) - z * p;
        }
        const double th = t * p;
        const double e = eps_of(ctx, th, rho);
        if (e <= PAIR_EPS_SERIES_MAX) {
            const double e2 = e * e;
            const double ce = 1.0 - e2 * (0.5 - e2 * (1.0 / 24.0 - e2 * (1.0 / 720.0)));
            const double se = e * (1.0 - e2 * (1.0 / 6.0 - e2 * (1.0 / 120.0 - e2 * (1.0 / 5040.0))));
            *theta = th;
            *hi_out = th + e;
            cwin[0] = c * ce - s * se;
            cwin[1] = (th > e) ? c * ce + s * se : 1.0;
            return;
        }
    }
    const double th = starcal_v3_angle(a, b);
    const double hi = hi_of(ctx, th, rho);
    *theta = th;
    *hi_out = hi;
    cwin[0] = (hi < STARCAL_PI) ? starcal_cos(hi) : -1.0;
    cwin[1] = starcal_cos(lo_of(ctx, th, rho));
}

static double triple_product(const double a[3], const double b[3], const double c[3])
{
    double bc[3];
    starcal_v3_cross(b, c, bc);
    return starcal_v3_dot(a, bc);
}

// Expected number of random star triangles that match spot triangle (i, j, k) for a
// catalogue of N uniformly spread stars. With the pivot between sides a and b and the
// third side c: the pairs in the a window number N^2/2 p_a (p = (cos lo - cos hi)/2,
// the probability of a random pair angle falling in [lo, hi]), a star has N p_b partners
// in the b window, and a partner at a uniformly random position angle phi closes the third
// side within eps_c with probability eps_c c / (pi a b sin phi) (from c dc = a b sin phi
// dphi, one of the two solutions kept by the handedness); a b sin phi is the triple
// product. E = N^3 p_a p_b eps_c c / (pi |tp|). Skinny triangles (small |tp|) are
// therefore the least distinctive. Only the order and the skip test use E.
static double triangle_expect(const starcal_identify_t *ctx, uint32_t i, uint32_t j,
                              uint32_t k)
{
    const double n = (double)ctx->sky.n_stars;
    const starcal_identify_spot_ws_t *const si = &ctx->spots[ctx->order[i]];
    const starcal_identify_spot_ws_t *const sj = &ctx->spots[ctx->order[j]];
    const starcal_identify_spot_ws_t *const sk = &ctx->spots[ctx->order[k]];
    const double side[3] = {ctx->lis_ang[j][k], ctx->lis_ang[i][k], ctx->lis_ang[i][j]};
    const double rho[3] = {pair_rho(sj, sk), pair_rho(si, sk), pair_rho(si, sj)};
    const double pw[3] = {ctx->lis_pwin[j][k], ctx->lis_pwin[i][k], ctx->lis_pwin[i][j]};
    int longest = 0;
    for (int q = 1; q < 3; ++q) {
        if (side[q] > side[longest]) {
            longest = q;
        }
    }
    const double pa = pw[(longest + 1) % 3];
    const double pb = pw[(longest + 2) % 3];
    const double c = side[longest];
    const double tp = fabs(triple_product(si->s_s, sj->s_s, sk->s_s));
    const double pc =
        eps_of(ctx, c, rho[longest]) * c / (STARCAL_PI * ((tp > 1e-12) ? tp : 1e-12));
    return n * n * n * pa * pb * ((pc < 1.0) ? pc : 1.0);
}

// All triangles of the m brightest spots with their expectations, in generation order
// (i < j < k); next_triangle hands them out most distinctive first. Returns the count.
// The m (m - 1) / 2 separations and their window chances are computed once, not per
// triangle.
static uint32_t rank_triangles(starcal_identify_t *ctx, uint32_t m)
{
    for (uint32_t i = 0; i < m; ++i) {
        for (uint32_t j = i + 1; j < m; ++j) {
            const starcal_identify_spot_ws_t *const si = &ctx->spots[ctx->order[i]];
            const starcal_identify_spot_ws_t *const sj = &ctx->spots[ctx->order[j]];
            double t = 0.0;
            double hi = 0.0;
            pair_window(ctx, si->s_s, sj->s_s, pair_rho(si, sj), &t, ctx->lis_cwin[i][j], &hi);
            const double pw = 0.5 * (ctx->lis_cwin[i][j][1] - ctx->lis_cwin[i][j][0]);
            ctx->lis_ang[i][j] = t;
            ctx->lis_ang[j][i] = t;
            ctx->lis_pwin[i][j] = pw;
            ctx->lis_pwin[j][i] = pw;
            ctx->lis_cwin[j][i][0] = ctx->lis_cwin[i][j][0];
            ctx->lis_cwin[j][i][1] = ctx->lis_cwin[i][j][1];
            ctx->lis_hi[i][j] = hi;
            ctx->lis_hi[j][i] = hi;
        }
    }
    ctx->n_lis = m;
    for (uint32_t i = 0; i < m; ++i) {
        ctx->lis_fail[i] = 0;
    }
    uint32_t n = 0;
    for (uint32_t i = 0; i < m; ++i) {
        for (uint32_t j = i + 1; j < m; ++j) {
            for (uint32_t k = j + 1; k < m; ++k) {
                ctx->tri_expect[n] = triangle_expect(ctx, i, j, k);
                ctx->tri_used[n] = 0;
                ctx->tri_deferred[n] = 0;
                ctx->tri[n][0] = (uint8_t)i;
                ctx->tri[n][1] = (uint8_t)j;
                ctx->tri[n][2] = (uint8_t)k;
                ++n;
            }
        }
    }
    return n;
}

// The not yet used triangle of least expectation, ties by generation order (the order of
// a stable sort), marked used; n if none is left. Selection instead of a sort: most frames
// use one or two triangles of the 220 (O(n) each; all of them O(n^2), as the insertion
// sort it replaces).
static uint32_t next_triangle(starcal_identify_t *ctx, uint32_t n)
{
    double pen[3 * LIS_FAIL_CAP + 1];
    pen[0] = 1.0;
    for (int k = 1; k <= 3 * LIS_FAIL_CAP; ++k) {
        pen[k] = pen[k - 1] * LIS_FAIL_PENALTY;
    }
    uint32_t best = n;
    double best_w = 0.0;
    for (uint32_t t = 0; t < n; ++t) {
        if (ctx->tri_used[t]) {
            continue;
        }
        const double w = ctx->tri_expect[t] * pen[ctx->lis_fail[ctx->tri[t][0]] +
                                                 ctx->lis_fail[ctx->tri[t][1]] +
                                                 ctx->lis_fail[ctx->tri[t][2]]];
        if (best == n || w < best_w) {
            best = t;
            best_w = w;
        }
    }
    if (best < n) {
        ctx->tri_used[best] = 1;
    }
    return best;
}

// Keeps the pairs of stars inside the sky (order kept) and returns their number: the join
// below indexes by star without a test. The catalogue's own pairs are all inside (checked
// by starcal_catalog_init); another sky's may hold anything.
static size_t drop_foreign_pairs(const starcal_identify_t *ctx, starcal_identify_pair_t *p,
                                 size_t n)
{
    if (ctx->pairs_in_sky) {
        return n;
    }
    size_t m = 0;
    for (size_t i = 0; i < n; ++i) {
        if (p[i].a < ctx->sky.n_stars && p[i].b < ctx->sky.n_stars) {
            p[m++] = p[i];
        }
    }
    return m;
}

// The join's fixed terms: third-side window in cosine, handedness, candidate capacity.
typedef struct {
    double c_lo;
    double c_hi;
    int sign;
    uint32_t cap;
    uint32_t links;
    uint32_t nc;
} join_t;

// Star pair (x, y) of the P-A window against the chain of x's P-B partners z: every z
// whose separation from y lies in the A-B window with the triangle's handedness is a
// candidate (x, y, z). Returns 0, 1 at the candidate capacity (overflow), 2 with *st set
// on a catalogue error.
static inline int join_probe(starcal_identify_t *ctx, join_t *j, uint16_t x, uint16_t y,
                             starcal_status_t *st)
{
    const uint8_t *const units = ctx->units;
    const size_t stride = ctx->unit_stride;
    double ux[3];
    double uy[3];
    int have_ux = 0; // x's vector only for the handedness of a closing partner
    *st = sky_unit_at(ctx, units, stride, y, uy);
    if (*st != STARCAL_OK) {
        return 2;
    }
    // The chain of x has at most 2 * n2 links: bounded.
    uint16_t l = ctx->head[x];
    for (uint32_t guard = 0; l != NONE16 && guard < j->links; ++guard, l = ctx->next[l]) {
        const uint16_t z = ctx->partner[l];
        if (z == y) {
            continue;
        }
        double uz[3];
        *st = sky_unit_at(ctx, units, stride, z, uz);
        if (*st != STARCAL_OK) {
            return 2;
        }
        const double c = dot3(uy, uz);
        if (c < j->c_lo || c > j->c_hi) {
            continue;
        }
        if (!have_ux) {
            *st = sky_unit_at(ctx, units, stride, x, ux);
            if (*st != STARCAL_OK) {
                return 2;
            }
            have_ux = 1;
        }
        if (((triple_product(ux, uy, uz) > 0.0) ? 1 : -1) != j->sign) {
            continue;
        }
        if (j->nc >= j->cap) {
            return 1;
        }
        ctx->cand[j->nc][0] = x;
        ctx->cand[j->nc][1] = y;
        ctx->cand[j->nc][2] = z;
        j->nc++;
    }
    return 0;
}

// Candidate star triangles for spot triangle (P, A, B) with P the vertex between the two
// shorter sides. Returns the number of candidates written to ctx->cand, or -1 if the
// triangle is unusable (index window over capacity, too ambiguous), or -2 with *st set on
// a catalogue error.
static int triangle_candidates(starcal_identify_t *ctx,
                               const starcal_identify_spot_ws_t *const sv[3], starcal_status_t *st)
{
    const double *const sp = sv[0]->s_s;
    const double *const sa = sv[1]->s_s;
    const double *const sb = sv[2]->s_s;
    const double t_pa = starcal_v3_angle(sp, sa);
    const double t_pb = starcal_v3_angle(sp, sb);
    const double t_ab = starcal_v3_angle(sa, sb);
    const double r_pa = pair_rho(sv[0], sv[1]);
    const double r_pb = pair_rho(sv[0], sv[2]);
    const double r_ab = pair_rho(sv[1], sv[2]);
    if (hi_of(ctx, t_ab, r_ab) > ctx->sky.max_pair_rad || t_pa <= 2.0 * eps_of(ctx, t_pa, r_pa) ||
        t_pb <= 2.0 * eps_of(ctx, t_pb, r_pb)) {
        return -1;
    }
    // Handedness is only usable when the triple product (twice the triangle's area for
    // small triangles) cannot change sign within the tolerances: each vertex may move by
    // eps_abs/2, which changes the triple product by at most eps_abs/2 times the
    // perimeter; a scale error changes it by a factor only. Nearly collinear triangles
    // are not distinctive and are skipped.
    const double tp = triple_product(sp, sa, sb);
    const double tp_err =
        0.5 * eps_of(ctx, t_ab, (r_ab > r_pa) ? r_ab : r_pa) * (t_pa + t_pb + t_ab);
    if (fabs(tp) * (1.0 - 2.0 * ctx->eps_rel) < 2.0 * tp_err) {
        return -1;
    }
    // The callback writes n1 and n2 through its out-argument; cppcheck's value flow does not
    // follow that and keeps the initial 0, hence the knownConditionTrueFalse suppressions on
    // the loops over n1 and n2 below (a false positive).
    size_t n1 = 0;
    size_t n2 = 0;
    *st = ctx->sky.pairs(ctx->sky.user, lo_of(ctx, t_pa, r_pa), hi_of(ctx, t_pa, r_pa), ctx->pairs_ij,
                         STARCAL_MAX_IDENTIFY_PAIRS, &n1);
    if (*st == STARCAL_ERR_CAPACITY) {
        *st = STARCAL_OK;
        return -1;
    }
    if (*st != STARCAL_OK) {
        return -2;
    }
    *st = ctx->sky.pairs(ctx->sky.user, lo_of(ctx, t_pb, r_pb), hi_of(ctx, t_pb, r_pb), ctx->pairs_ik,
                         STARCAL_MAX_IDENTIFY_PAIRS, &n2);
    if (*st == STARCAL_ERR_CAPACITY) {
        *st = STARCAL_OK;
        return -1;
    }
    if (*st != STARCAL_OK) {
        return -2;
    }
    n1 = drop_foreign_pairs(ctx, ctx->pairs_ij,
                            (n1 > STARCAL_MAX_IDENTIFY_PAIRS) ? STARCAL_MAX_IDENTIFY_PAIRS : n1);
    n2 = drop_foreign_pairs(ctx, ctx->pairs_ik,
                            (n2 > STARCAL_MAX_IDENTIFY_PAIRS) ? STARCAL_MAX_IDENTIFY_PAIRS : n2);
    // Join links: star x -> partners z with |x z| in the P-B window (both orientations of
    // every pair; head insertion, so a chain lists the latest pair first and its indices
    // decrease).
    uint16_t *const head = ctx->head;
    uint16_t *const next = ctx->next;
    uint16_t *const partner = ctx->partner;
    const starcal_identify_pair_t *const pij = ctx->pairs_ij;
    const starcal_identify_pair_t *const pik = ctx->pairs_ik;
    uint32_t links = 0;
    // cppcheck-suppress knownConditionTrueFalse ; n1/n2 set by the sky.pairs callback
    for (size_t i = 0; i < n2; ++i) {
        const uint16_t a = pik[i].a;
        const uint16_t b = pik[i].b;
        partner[links] = b;
        next[links] = head[a];
        head[a] = (uint16_t)links;
        partner[links + 1u] = a;
        next[links + 1u] = head[b];
        head[b] = (uint16_t)(links + 1u);
        links += 2u;
    }
    join_t j;
    j.c_lo = starcal_cos(hi_of(ctx, t_ab, r_ab));
    j.c_hi = starcal_cos(lo_of(ctx, t_ab, r_ab));
    j.sign = (tp > 0.0) ? 1 : -1;
    j.cap = ctx->cfg.max_candidates_per_triangle;
    j.links = links;
    j.nc = 0;
    int stop = 0; // 1: candidate capacity reached (overflow), 2: catalogue error
    // cppcheck-suppress knownConditionTrueFalse ; n1/n2 set by the sky.pairs callback
    for (size_t i = 0; i < n1 && !stop; ++i) {
        const uint16_t a = pij[i].a;
        const uint16_t b = pij[i].b;
        if (head[a] != NONE16) {
            stop = join_probe(ctx, &j, a, b, st);
        }
        if (!stop && head[b] != NONE16) {
            stop = join_probe(ctx, &j, b, a, st);
        }
    }
    const int overflow = (stop == 1);
    const uint32_t nc = j.nc;
    // Reset the heads that were touched: every key is the partner of its twin link.
    for (uint32_t l = 0; l < links; ++l) {
        head[partner[l]] = NONE16;
    }
    if (*st != STARCAL_OK) {
        return -2;
    }
    return overflow ? -1 : (int)nc;
}

// ---- candidate order ---------------------------------------------------------------------
//
// A triangle's candidates are verified in the order of their photometric agreement with
// the spots: with the spot magnitudes M = -2.5 log10(flux) (zero point unknown) and the
// catalogue magnitudes m of the candidate (x, y, z), the key is
// |(m_y - m_x) - (M_A - M_P)| + |(m_z - m_x) - (M_B - M_P)| in 1/16 of photometric_tol_mag
// (counting sort, ties in candidate order). Only the order changes, every candidate is
// still verified until one is accepted: the correct candidate, whose magnitude
// differences agree to the photometric noise, comes first instead of after half of the
// random star triangles of its windows (40-300 on the reference sensor). Without
// photometry (photometric_tol_mag 0, no magnitude callback, a spot without a positive
// flux) the order is the candidates' own.

static int order_candidates(starcal_identify_t *ctx, const starcal_identify_spot_ws_t *const sv[3],
                            uint32_t nc, starcal_status_t *st)
{
    enum { NK = STARCAL_IDENTIFY_ORDER_KEYS };
    const int use = ctx->cfg.photometric_tol_mag > 0.0 && ctx->sky.mag != NULL &&
                    sv[0]->flux > 0.0f && sv[1]->flux > 0.0f && sv[2]->flux > 0.0f;
    if (!use) {
        for (uint32_t c = 0; c < nc; ++c) {
            ctx->cand_order[c] = (uint16_t)c;
        }
        return 0;
    }
    const double mp = -2.5 * starcal_log10((double)sv[0]->flux);
    const double da = -2.5 * starcal_log10((double)sv[1]->flux) - mp;
    const double db = -2.5 * starcal_log10((double)sv[2]->flux) - mp;
    const double scale = 16.0 / ctx->cfg.photometric_tol_mag;
    uint16_t *start = ctx->key_start;
    for (int k = 0; k <= NK; ++k) {
        start[k] = 0;
    }
    for (uint32_t c = 0; c < nc; ++c) {
        float m[3];
        for (int v = 0; v < 3; ++v) {
            *st = star_mag(ctx, ctx->cand[c][v], &m[v]);
            if (*st != STARCAL_OK) {
                return 0;
            }
        }
        const double d = fabs((double)m[1] - (double)m[0] - da) +
                         fabs((double)m[2] - (double)m[0] - db);
        const double kd = d * scale;
        const uint8_t key = (kd < (double)(NK - 1)) ? (uint8_t)kd : (uint8_t)(NK - 1);
        ctx->cand_key[c] = key;
        start[key + 1]++;
    }
    for (int k = 0; k < NK; ++k) {
        start[k + 1] = (uint16_t)(start[k + 1] + start[k]);
    }
    for (uint32_t c = 0; c < nc; ++c) {
        ctx->cand_order[start[ctx->cand_key[c]]++] = (uint16_t)c;
    }
    return 1;
}

// ---- fourth-star test --------------------------------------------------------------------
//
// Pyramid's idea (Mortari et al., "The Pyramid Star Identification Technique", Navigation
// 51(3), 2004) without an attitude: a candidate star triangle (x, y, z) for the spot
// triangle (P, A, B) is verified only if at least `need` other spots D each have a
// catalogue star w (not x, y, z) whose separations from x, y and z all lie in the pair
// windows [lo, hi] of D's separations from P, A and B. The test is conservative: an
// accepted identification has at least min_matches matches, so at least
// need = min_matches - 3 spots beyond the triangle are tied to their true stars, and the
// separations of true pairs lie in their windows (the tolerances bound them, the same
// bound the triangle's own sides passed); with the correct (x, y, z) each such spot is
// therefore a hit. For a wrong candidate a spot is a hit with the chance that a random
// star falls in the intersection of three annuli a window wide (a few 0.01 per spot on
// the reference sensor), while the loose matching it replaces as the first filter
// accepts any star within a gate that grows with the distance from the triangle.

// The other work spots' windows for the spot triangle (tri: work-order indices of P, A, B).
static void pyr_setup(starcal_identify_t *ctx, const uint32_t tri[3],
                      const starcal_identify_spot_ws_t *const v[3])
{
    uint32_t n = 0;
    double radius[3] = {0.0, 0.0, 0.0};
    for (uint32_t i = 0; i < ctx->n_work; ++i) {
        if (i == tri[0] || i == tri[1] || i == tri[2]) {
            continue;
        }
        const starcal_identify_spot_ws_t *const spd = &ctx->spots[ctx->order[i]];
        for (size_t k = 0; k < 3; ++k) {
            // Among the brightest spots the window is rank_triangles' (the same pair).
            double hi = 0.0;
            if (i < ctx->n_lis) {
                ctx->pyr_win[n][2 * k] = ctx->lis_cwin[tri[k]][i][0];
                ctx->pyr_win[n][2 * k + 1] = ctx->lis_cwin[tri[k]][i][1];
                hi = ctx->lis_hi[tri[k]][i];
            } else {
                double th = 0.0;
                pair_window(ctx, v[k]->s_s, spd->s_s, pair_rho(v[k], spd), &th,
                            &ctx->pyr_win[n][2 * k], &hi);
            }
            radius[k] = (hi > radius[k]) ? hi : radius[k];
        }
        ++n;
    }
    // The cone goes around the vertex whose farthest spot is nearest (fewest stars).
    int c = 0;
    for (int k = 1; k < 3; ++k) {
        if (radius[k] < radius[c]) {
            c = k;
        }
    }
    ctx->pyr_vtx[0] = (uint8_t)c;
    ctx->pyr_vtx[1] = (uint8_t)((c + 1) % 3);
    ctx->pyr_vtx[2] = (uint8_t)((c + 2) % 3);
    // Windows reordered to (centre, next, next), then by the centre window's lo
    // (insertion sort of at most STARCAL_MAX_IDENTIFY_SPOTS entries).
    double wmax = 0.0;
    for (uint32_t e = 0; e < n; ++e) {
        double w[6];
        for (size_t k = 0; k < 3; ++k) {
            const size_t src = 2u * (size_t)ctx->pyr_vtx[k];
            w[2 * k] = ctx->pyr_win[e][src];
            w[2 * k + 1] = ctx->pyr_win[e][src + 1];
        }
        wmax = (w[1] - w[0] > wmax) ? w[1] - w[0] : wmax;
        uint32_t p = e;
        while (p > 0 && ctx->pyr_win[p - 1][0] > w[0]) {
            memcpy(ctx->pyr_win[p], ctx->pyr_win[p - 1], sizeof ctx->pyr_win[p]);
            --p;
        }
        memcpy(ctx->pyr_win[p], w, sizeof w);
    }
    ctx->n_pyr = n;
    ctx->pyr_radius_rad = (radius[c] < STARCAL_PI) ? radius[c] : STARCAL_PI;
    ctx->pyr_wmax = wmax;
}

// 1 if candidate c has at least `need` hits (or cannot be judged: the cone around x is over
// capacity), 0 if not; -1 with *st set on a catalogue error.
static int pyr_pass(starcal_identify_t *ctx, const uint16_t c3[3], uint32_t need,
                    starcal_status_t *st)
{
    if (need == 0u) {
        return 1;
    }
    if (ctx->n_pyr < need) {
        return 0;
    }
    double u[3][3]; // the candidate's stars in pyr_win's order (centre first)
    for (int k = 0; k < 3; ++k) {
        *st = sky_unit(ctx, c3[ctx->pyr_vtx[k]], u[k]);
        if (*st != STARCAL_OK) {
            return -1;
        }
    }
    size_t n = 0;
    *st = ctx->sky.cone(ctx->sky.user, u[0], ctx->pyr_radius_rad, ctx->pyr_cone,
                        STARCAL_MAX_IDENTIFY_FIELD, &n);
    if (*st == STARCAL_ERR_CAPACITY) {
        *st = STARCAL_OK;
        return 1;
    }
    if (*st != STARCAL_OK) {
        return -1;
    }
    n = (n < STARCAL_MAX_IDENTIFY_FIELD) ? n : STARCAL_MAX_IDENTIFY_FIELD;
    memset(ctx->pyr_hit, 0, ctx->n_pyr);
    uint32_t hits = 0;
    double(*win)[6] = ctx->pyr_win;
    // cppcheck-suppress knownConditionTrueFalse ; n set by the sky.cone callback
    for (size_t i = 0; i < n; ++i) {
        const uint16_t w = ctx->pyr_cone[i];
        if (w == c3[0] || w == c3[1] || w == c3[2] || w >= ctx->sky.n_stars) {
            continue;
        }
        double uw[3];
        *st = sky_unit(ctx, w, uw);
        if (*st != STARCAL_OK) {
            return -1;
        }
        const double cx = dot3(u[0], uw);
        // First window whose lo reaches cx - wmax (binary search; lo is sorted): no
        // earlier window can hold cx.
        uint32_t lo = 0;
        uint32_t hi = ctx->n_pyr;
        while (lo < hi) {
            const uint32_t mid = lo + (hi - lo) / 2u;
            if (win[mid][0] < cx - ctx->pyr_wmax) {
                lo = mid + 1u;
            } else {
                hi = mid;
            }
        }
        for (uint32_t d = lo; d < ctx->n_pyr && win[d][0] <= cx; ++d) {
            if (ctx->pyr_hit[d] || cx > win[d][1]) {
                continue;
            }
            const double cy = dot3(u[1], uw);
            const double cz = dot3(u[2], uw);
            if (cy >= win[d][2] && cy <= win[d][3] && cz >= win[d][4] && cz <= win[d][5]) {
                ctx->pyr_hit[d] = 1;
                if (++hits >= need) {
                    return 1;
                }
            }
        }
    }
    return 0;
}

static starcal_status_t check_call(const starcal_identify_t *ctx, const starcal_spot_t *spots,
                                   size_t n, const starcal_identify_result_t *res)
{
    if (ctx == NULL || res == NULL || (spots == NULL && n > 0)) {
        return STARCAL_ERR_NULL;
    }
    if (ctx->magic != IDENTIFY_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (n > STARCAL_MAX_IDENTIFY_SPOTS) {
        return STARCAL_ERR_CAPACITY;
    }
    return STARCAL_OK;
}

// Candidate c3 of the spot triangle (P, A, B) = sv[0..2] through verification; 1 if it
// is accepted (res written), 0 if not, -1 with *st set on an error.
static int lis_candidate(starcal_identify_t *ctx, const starcal_identify_spot_ws_t *const sv[3],
                         const uint16_t c3[3], starcal_identify_result_t *res,
                         starcal_status_t *st)
{
    starcal_attitude_obs_t obs[3];
    for (int v = 0; v < 3; ++v) {
        memcpy(obs[v].b_s, sv[v]->s_s, sizeof obs[v].b_s);
        *st = sky_unit(ctx, c3[v], obs[v].r_i);
        if (*st != STARCAL_OK) {
            return -1;
        }
        obs[v].sigma_rad = ctx->ifov_rad;
    }
    double q_si[4]; // the rotation alone: the hypothesis needs no covariance or loss
    if (starcal_attitude_solve_q(obs, 3, STARCAL_ATTITUDE_ESOQ2, q_si) != STARCAL_OK) {
        return 0;
    }
    // Per-star loose gate: base + (focal error + rotation error of a triangle fit) times
    // the distance from the triangle's centroid.
    const double cu = (sv[0]->u_px + sv[1]->u_px + sv[2]->u_px) / 3.0;
    const double cv = (sv[0]->v_px + sv[1]->v_px + sv[2]->v_px) / 3.0;
    double l2 = 0.0;
    for (int v = 0; v < 3; ++v) {
        l2 += (sv[v]->u_px - cu) * (sv[v]->u_px - cu) + (sv[v]->v_px - cv) * (sv[v]->v_px - cv);
    }
    const double l_px = sqrt(l2 / 3.0);
    const double grow = ctx->cfg.focal_tol_rel + (2.0 * ctx->cfg.distortion_tol_px +
                                                  3.0 * SQRT2 * ctx->cfg.centroid_sigma_px) /
                                                     (l_px > 1.0 ? l_px : 1.0);
    if (verify(ctx, q_si, 0.0, ctx->gate_loose_px, grow, cu, cv, 1.0, 1, st)) {
        if (finish(ctx, STARCAL_IDENTIFY_MODE_LIS, res)) {
            return 1;
        }
    }
    return (*st != STARCAL_OK) ? -1 : 0;
}

// Triangle tri (work-order spot indices) was searched without a solution.
static void lis_failed(starcal_identify_t *ctx, const uint32_t tri[3])
{
    for (int v = 0; v < 3; ++v) {
        ctx->lis_fail[tri[v]] = (uint8_t)(ctx->lis_fail[tri[v]] +
                                          ((ctx->lis_fail[tri[v]] < LIS_FAIL_CAP) ? 1u : 0u));
    }
}

// Lost in space: the ranked spot triangles in two passes. Pass 0 verifies only the
// candidates whose photometric key is at most LIS_PASS0_KEY (magnitude differences within
// half the photometric tolerance of the spots'), pass 1 the others, so that a frame
// whose first triangles hold a false spot reaches its first triangle of true stars
// without pre-checking every random star triangle of the triangles before it. Without
// photometry (no keys) pass 0 verifies everything and there is no pass 1. Every
// candidate is verified once at most; bounded by max_triangles per pass and
// max_candidates pre-checked candidates in all.
static starcal_status_t run_lis(starcal_identify_t *ctx, starcal_identify_result_t *res)
{
    const uint32_t m =
        (ctx->n_work < ctx->cfg.max_lis_spots) ? ctx->n_work : ctx->cfg.max_lis_spots;
    if (m < 3) {
        return STARCAL_OK;
    }
    index_spots_u(ctx);
    // Fourth-star test threshold: the spots beyond the triangle an acceptance needs.
    const uint32_t need = (ctx->cfg.min_matches > 3u) ? ctx->cfg.min_matches - 3u : 0u;
    uint32_t total = 0;
    const uint32_t n_tri = rank_triangles(ctx, m);
    int deferred = 0; // pass 0 left keyed candidates for pass 1
    for (int pass = 0; pass < 2 && (pass == 0 || deferred); ++pass) {
        for (uint32_t t = 0; t < n_tri; ++t) {
            ctx->tri_used[t] = 0;
        }
        for (uint32_t it = 0; it < ctx->cfg.max_triangles && it < n_tri; ++it) {
            const uint32_t t = next_triangle(ctx, n_tri);
            if (pass == 1 && !ctx->tri_deferred[t]) {
                continue; // nothing left of it for pass 1 (done, skipped or overflowing)
            }
            ctx->tri_deferred[t] = 0;
            const uint32_t tri[3] = {ctx->tri[t][0], ctx->tri[t][1], ctx->tri[t][2]};
            res->n_triangles++;
            const starcal_identify_spot_ws_t *s[3] = {&ctx->spots[ctx->order[tri[0]]],
                                                      &ctx->spots[ctx->order[tri[1]]],
                                                      &ctx->spots[ctx->order[tri[2]]]};
            // Pivot: the vertex opposite the longest side (its two sides are the
            // shortest, so their pair windows are the smallest).
            const double side[3] = {ctx->lis_ang[tri[1]][tri[2]], ctx->lis_ang[tri[0]][tri[2]],
                                    ctx->lis_ang[tri[0]][tri[1]]};
            int pv = 0;
            for (int i = 1; i < 3; ++i) {
                if (side[i] > side[pv]) {
                    pv = i;
                }
            }
            const starcal_identify_spot_ws_t *const sv[3] = {s[pv], s[(pv + 1) % 3],
                                                             s[(pv + 2) % 3]};
            starcal_status_t st = STARCAL_OK;
            const int nc = triangle_candidates(ctx, sv, &st);
            if (nc == -2) {
                return st;
            }
            if (nc <= 0) {
                if (nc == 0) {
                    lis_failed(ctx, tri);
                }
                continue;
            }
            const uint32_t tri_pab[3] = {tri[pv], tri[(pv + 1) % 3], tri[(pv + 2) % 3]};
            pyr_setup(ctx, tri_pab, sv);
            const int keyed = order_candidates(ctx, sv, (uint32_t)nc, &st);
            if (st != STARCAL_OK) {
                return st;
            }
            if (pass == 1 && !keyed) {
                continue; // verified completely in pass 0
            }
            for (int r = 0; r < nc; ++r) {
                const uint16_t c = ctx->cand_order[r];
                res->n_candidates++;
                if (keyed && ((ctx->cand_key[c] <= LIS_PASS0_KEY) != (pass == 0))) {
                    if (pass == 0) {
                        deferred = 1;
                        ctx->tri_deferred[t] = 1;
                        break; // sorted by key: the rest is for pass 1
                    }
                    continue; // verified in pass 0
                }
                if (total >= ctx->cfg.max_candidates) {
                    return STARCAL_OK;
                }
                ++total;
                const int pre = pyr_pass(ctx, ctx->cand[c], need, &st);
                if (pre < 0) {
                    return st;
                }
                if (pre == 0) {
                    continue;
                }
                res->n_verified++;
                const int ok = lis_candidate(ctx, sv, ctx->cand[c], res, &st);
                if (ok != 0) {
                    return (ok > 0) ? STARCAL_OK : st;
                }
            }
            lis_failed(ctx, tri);
        }
    }
    return STARCAL_OK;
}

starcal_status_t starcal_identify_lost_in_space(starcal_identify_t *ctx,
                                                const starcal_spot_t *spots, size_t n,
                                                starcal_identify_result_t *res)
{
    starcal_status_t st = check_call(ctx, spots, n, res);
    if (st != STARCAL_OK) {
        return st;
    }
    st = prepare_spots(ctx, spots, n);
    if (st != STARCAL_OK) {
        return st;
    }
    result_clear(res, n);
    st = run_lis(ctx, res);
    if (st != STARCAL_OK) {
        result_clear(res, n);
    }
    return st;
}

starcal_status_t starcal_identify_track(starcal_identify_t *ctx, const starcal_spot_t *spots,
                                        size_t n, const double q_si_pred[4],
                                        const double cov_pred_rad2[3][3],
                                        starcal_identify_result_t *res)
{
    starcal_status_t st = check_call(ctx, spots, n, res);
    if (st != STARCAL_OK) {
        return st;
    }
    if (q_si_pred == NULL || cov_pred_rad2 == NULL) {
        return STARCAL_ERR_NULL;
    }
    double tr = 0.0;
    for (int i = 0; i < 4; ++i) {
        if (!isfinite(q_si_pred[i])) {
            return STARCAL_ERR_NONFINITE;
        }
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (!isfinite(cov_pred_rad2[i][j])) {
                return STARCAL_ERR_NONFINITE;
            }
        }
        if (cov_pred_rad2[i][i] < 0.0) {
            return STARCAL_ERR_RANGE;
        }
        tr += cov_pred_rad2[i][i];
    }
    const double qn = sqrt(q_si_pred[0] * q_si_pred[0] + q_si_pred[1] * q_si_pred[1] +
                           q_si_pred[2] * q_si_pred[2] + q_si_pred[3] * q_si_pred[3]);
    if (fabs(qn - 1.0) > 1e-6) {
        return STARCAL_ERR_RANGE;
    }
    st = prepare_spots(ctx, spots, n);
    if (st != STARCAL_OK) {
        return st;
    }
    result_clear(res, n);
    // Loose gate: the nominal-camera prediction error (focal length over the field,
    // distortion, principal point's perspective residual, noise) plus 3-sigma of the
    // prediction (the trace bounds the largest eigenvalue).
    const double sig_pred_rad = sqrt(tr);
    const double gate = ctx->gate_loose_px + ctx->cfg.focal_tol_rel * ctx->r_max_px +
                        3.0 * sig_pred_rad / ctx->ifov_rad;
    double q[4];
    const double q_unit[4] = {q_si_pred[0] / qn, q_si_pred[1] / qn, q_si_pred[2] / qn,
                              q_si_pred[3] / qn};
    memcpy(q, q_unit, sizeof q);
    const double cap = GATE_MAX_FRACTION * (double)((ctx->cfg.camera.width_px <
                                                     ctx->cfg.camera.height_px)
                                                        ? ctx->cfg.camera.width_px
                                                        : ctx->cfg.camera.height_px);
    if (ctx->n_work >= 3 && gate <= cap) {
        index_spots_u(ctx);
        if (verify(ctx, q, clampd(3.0 * sig_pred_rad, 0.0, 0.2), gate, 0.0, 0.0, 0.0, 1.0, 0,
                   &st)) {
            if (finish(ctx, STARCAL_IDENTIFY_MODE_TRACKING, res)) {
                return STARCAL_OK;
            }
        }
        if (st != STARCAL_OK) {
            result_clear(res, n);
            return st;
        }
    }
    result_clear(res, n);
    st = run_lis(ctx, res);
    if (st != STARCAL_OK) {
        result_clear(res, n);
    }
    return st;
}
