/**
 * @file starcal_camera.h
 * @brief The camera model of CONVENTIONS §4 (the paper's eqs. 25-26 in explicit form).
 *
 * Direction `s` in the sensor frame S (+Z optical axis, +X along u, +Y along v), s_z > 0:
 * ```
 * xb = f sx/sz, yb = f sy/sz                         ideal focal-plane coordinates [mm]
 * r2 = xb^2 + yb^2
 * dx = xb (q1 r2 + q2 r2^2) + p1 (r2 + 2 xb^2) + 2 p2 xb yb
 * dy = yb (q1 r2 + q2 r2^2) + p2 (r2 + 2 yb^2) + 2 p1 xb yb
 * u = cx + (xb + dx)/pu,  v = cy + (yb + dy)/pv       [px]
 * ```
 * Pixel (0,0) is the centre of the top-left pixel; the detector centre is
 * ((W-1)/2, (H-1)/2) and the paper's principal-point offset is x0 = cx - (W-1)/2.
 * All functions are re-entrant and allocation-free.
 */
#ifndef STARCAL_CAMERA_H
#define STARCAL_CAMERA_H

#include <stdint.h>

#include "starcal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Number of intrinsic parameters, in the order of starcal_camera_params_t. */
#define STARCAL_CAMERA_NPARAMS 7

/** Intrinsic parameters. Order (cx, cy, f_mm, q1, q2, p1, p2) is also the array order. */
typedef struct starcal_camera_params {
    double cx;   /**< principal point column [px] */
    double cy;   /**< principal point row [px] */
    double f_mm; /**< focal length [mm], > 0 */
    double q1;   /**< radial distortion [mm^-2] */
    double q2;   /**< radial distortion [mm^-4] */
    double p1;   /**< tangential distortion [mm^-1] */
    double p2;   /**< tangential distortion [mm^-1] */
} starcal_camera_params_t;

/** A camera: detector geometry (never calibrated) plus intrinsics. */
typedef struct starcal_camera {
    uint32_t width_px;  /**< detector columns W, >= 1 */
    uint32_t height_px; /**< detector rows H, >= 1 */
    double pu_mm;       /**< pixel pitch along u [mm/px], > 0 */
    double pv_mm;       /**< pixel pitch along v [mm/px], > 0 */
    starcal_camera_params_t p; /**< intrinsics */
} starcal_camera_t;

/**
 * @brief Validate and fill a camera.
 * @param cam output, non-NULL. Unchanged on failure.
 * @param width_px, height_px detector size [px], 1..65535.
 * @param pu_mm, pv_mm pixel pitch [mm/px], finite, in (0, 1].
 * @param params intrinsics, non-NULL; all finite, f_mm in (0, 10000].
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_RANGE, STARCAL_ERR_NONFINITE,
 *         STARCAL_ERR_CAMERA_PARAMS.
 */
STARCAL_WUR starcal_status_t starcal_camera_init(starcal_camera_t *cam, uint32_t width_px,
                                                uint32_t height_px, double pu_mm,
                                                double pv_mm,
                                                const starcal_camera_params_t *params);

/** @brief Check that an intrinsics set is finite and physical (f_mm in (0, 10000]).
 * @return STARCAL_OK, STARCAL_ERR_NULL, STARCAL_ERR_NONFINITE, STARCAL_ERR_CAMERA_PARAMS. */
STARCAL_WUR starcal_status_t starcal_camera_params_check(const starcal_camera_params_t *p);

/** Copy params into a[7] in the order (cx, cy, f_mm, q1, q2, p1, p2). */
void starcal_camera_params_to_array(const starcal_camera_params_t *p, double a[7]);
/** Inverse of starcal_camera_params_to_array. */
void starcal_camera_params_from_array(const double a[7], starcal_camera_params_t *p);

/**
 * @brief Project a direction in S to pixel coordinates, optionally with Jacobians.
 * @param cam initialised camera.
 * @param s_s direction in S (any length > 0), s_s[2] > 0.
 * @param uv_px output (u, v) [px].
 * @param d_uv_d_params NULL or output: d(u,v)/d(cx, cy, f, q1, q2, p1, p2), [2][7].
 * @param d_uv_d_s NULL or output: d(u,v)/d(sx, sy, sz), [2][3] [px per unit of s].
 * @return STARCAL_OK; STARCAL_ERR_CAMERA_BEHIND if s_z <= 0 or not finite (outputs
 *         untouched); STARCAL_ERR_NULL.
 */
STARCAL_WUR starcal_status_t starcal_camera_project(const starcal_camera_t *cam,
                                                   const double s_s[3], double uv_px[2],
                                                   double d_uv_d_params[2][7],
                                                   double d_uv_d_s[2][3]);

/**
 * @brief starcal_camera_project with both Jacobians multiplied by w (e.g. a whitening
 *        1/σ [1/px]): each entry is rounded exactly as multiplying the unscaled entry by w
 *        afterwards, without the extra pass over the stored values.
 * @param cam initialised camera.
 * @param s_s direction in S (any length > 0), s_s[2] > 0.
 * @param w scale of the Jacobians, finite and > 0; uv_px is not scaled.
 * @param uv_px output (u, v) [px].
 * @param d_uv_d_params NULL or output: w d(u,v)/d(cx, cy, f, q1, q2, p1, p2), [2][7].
 * @param d_uv_d_s NULL or output: w d(u,v)/d(sx, sy, sz), [2][3].
 * @return STARCAL_OK; STARCAL_ERR_CAMERA_BEHIND if s_z <= 0 or not finite (outputs
 *         untouched); STARCAL_ERR_NULL; STARCAL_ERR_RANGE if w is not finite and > 0.
 */
STARCAL_WUR starcal_status_t starcal_camera_project_scaled(const starcal_camera_t *cam,
                                                           const double s_s[3], double w,
                                                           double uv_px[2],
                                                           double d_uv_d_params[2][7],
                                                           double d_uv_d_s[2][3]);

/**
 * @brief Pixel to unit direction in S: inverts the distortion by Newton iteration to
 * better than 1e-9 px (at most 30 iterations) and returns normalize(xb, yb, f).
 * @return STARCAL_OK; STARCAL_ERR_NONFINITE; STARCAL_ERR_NULL;
 *         STARCAL_ERR_CAMERA_NO_CONVERGE if the distortion is not invertible there
 *         (far outside the detector for strong distortion); s_s untouched then.
 */
STARCAL_WUR starcal_status_t starcal_camera_unproject(const starcal_camera_t *cam,
                                                     double u_px, double v_px,
                                                     double s_s[3]);

/** (cx, cy) -> paper offsets x0 = cx - (W-1)/2, y0 = cy - (H-1)/2 [px]. */
void starcal_camera_pp_to_offset(const starcal_camera_t *cam, double cx, double cy,
                                 double *x0_px, double *y0_px);
/** Paper offsets (x0, y0) -> (cx, cy) [px]. */
void starcal_camera_offset_to_pp(const starcal_camera_t *cam, double x0_px, double y0_px,
                                 double *cx, double *cy);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_CAMERA_H */
