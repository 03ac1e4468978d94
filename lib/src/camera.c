// Camera model of CONVENTIONS §4 with analytic Jacobians and a Newton inverse.
#include "starcal_camera.h"

#include <math.h>
#include <stddef.h>

#define F_MAX_MM 10000.0
#define UNPROJECT_MAX_ITER 30
// Newton stops when the step is below this in mm (1e-9 px at a 1 um pitch).
#define UNPROJECT_TOL_MM 1e-12

starcal_status_t starcal_camera_params_check(const starcal_camera_params_t *p)
{
    if (p == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!isfinite(p->cx) || !isfinite(p->cy) || !isfinite(p->f_mm) || !isfinite(p->q1) ||
        !isfinite(p->q2) || !isfinite(p->p1) || !isfinite(p->p2)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (!(p->f_mm > 0.0) || p->f_mm > F_MAX_MM) {
        return STARCAL_ERR_CAMERA_PARAMS;
    }
    return STARCAL_OK;
}

starcal_status_t starcal_camera_init(starcal_camera_t *cam, uint32_t width_px,
                                     uint32_t height_px, double pu_mm, double pv_mm,
                                     const starcal_camera_params_t *params)
{
    if (cam == NULL || params == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (width_px < 1u || width_px > 65535u || height_px < 1u || height_px > 65535u) {
        return STARCAL_ERR_RANGE;
    }
    if (!isfinite(pu_mm) || !isfinite(pv_mm)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (!(pu_mm > 0.0) || pu_mm > 1.0 || !(pv_mm > 0.0) || pv_mm > 1.0) {
        return STARCAL_ERR_RANGE;
    }
    const starcal_status_t st = starcal_camera_params_check(params);
    if (st != STARCAL_OK) {
        return st;
    }
    cam->width_px = width_px;
    cam->height_px = height_px;
    cam->pu_mm = pu_mm;
    cam->pv_mm = pv_mm;
    cam->p = *params;
    return STARCAL_OK;
}

void starcal_camera_params_to_array(const starcal_camera_params_t *p, double a[7])
{
    a[0] = p->cx;
    a[1] = p->cy;
    a[2] = p->f_mm;
    a[3] = p->q1;
    a[4] = p->q2;
    a[5] = p->p1;
    a[6] = p->p2;
}

void starcal_camera_params_from_array(const double a[7], starcal_camera_params_t *p)
{
    p->cx = a[0];
    p->cy = a[1];
    p->f_mm = a[2];
    p->q1 = a[3];
    p->q2 = a[4];
    p->p1 = a[5];
    p->p2 = a[6];
}

// Distortion (dx, dy) at ideal focal-plane coordinates and its 2x2 Jacobian
// d(xb + dx, yb + dy)/d(xb, yb).
static void distort(const starcal_camera_params_t *p, double xb, double yb, double *xd,
                    double *yd, double jac[2][2])
{
    const double r2 = xb * xb + yb * yb;
    const double k = p->q1 * r2 + p->q2 * r2 * r2;
    const double dk = p->q1 + 2.0 * p->q2 * r2; // dk/d(r2)
    *xd = xb + xb * k + p->p1 * (r2 + 2.0 * xb * xb) + 2.0 * p->p2 * xb * yb;
    *yd = yb + yb * k + p->p2 * (r2 + 2.0 * yb * yb) + 2.0 * p->p1 * xb * yb;
    if (jac != NULL) {
        jac[0][0] = 1.0 + k + 2.0 * xb * xb * dk + 6.0 * p->p1 * xb + 2.0 * p->p2 * yb;
        jac[0][1] = 2.0 * xb * yb * dk + 2.0 * p->p1 * yb + 2.0 * p->p2 * xb;
        jac[1][0] = 2.0 * xb * yb * dk + 2.0 * p->p2 * xb + 2.0 * p->p1 * yb;
        jac[1][1] = 1.0 + k + 2.0 * yb * yb * dk + 6.0 * p->p2 * yb + 2.0 * p->p1 * xb;
    }
}

// The projection (CONVENTIONS §3: pinhole, then the Brown–Conrady terms q1, q2, p1, p2)
// with both Jacobians multiplied by w after their last factor, so (x * iu) * w is rounded
// exactly as a caller's later scaling of the stored value. With w = 1.0 the compiler drops
// the multiplications (x * 1.0 == x in IEEE 754), so starcal_camera_project is unchanged.
static inline starcal_status_t project_w(const starcal_camera_t *cam, const double s_s[3],
                                         double w, double uv_px[2],
                                         double d_uv_d_params[2][7], double d_uv_d_s[2][3])
{
    if (cam == NULL || s_s == NULL || uv_px == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!(s_s[2] > 0.0) || !isfinite(s_s[0]) || !isfinite(s_s[1]) || !isfinite(s_s[2])) {
        return STARCAL_ERR_CAMERA_BEHIND;
    }
    const starcal_camera_params_t *p = &cam->p;
    const double inv_z = 1.0 / s_s[2];
    const double xb = p->f_mm * s_s[0] * inv_z;
    const double yb = p->f_mm * s_s[1] * inv_z;
    const int want_jac = (d_uv_d_params != NULL || d_uv_d_s != NULL);
    double jd[2][2];
    double xd;
    double yd;
    distort(p, xb, yb, &xd, &yd, want_jac ? jd : NULL);
    const double iu = 1.0 / cam->pu_mm;
    const double iv = 1.0 / cam->pv_mm;
    uv_px[0] = p->cx + xd * iu;
    uv_px[1] = p->cy + yd * iv;
    if (d_uv_d_params != NULL) {
        const double r2 = xb * xb + yb * yb;
        // d(xb, yb)/df = (xb, yb)/f.
        const double dxdf = (jd[0][0] * xb + jd[0][1] * yb) / p->f_mm;
        const double dydf = (jd[1][0] * xb + jd[1][1] * yb) / p->f_mm;
        d_uv_d_params[0][0] = 1.0 * w;
        d_uv_d_params[0][1] = 0.0 * w;
        d_uv_d_params[0][2] = dxdf * iu * w;
        d_uv_d_params[0][3] = xb * r2 * iu * w;
        d_uv_d_params[0][4] = xb * r2 * r2 * iu * w;
        d_uv_d_params[0][5] = (r2 + 2.0 * xb * xb) * iu * w;
        d_uv_d_params[0][6] = 2.0 * xb * yb * iu * w;
        d_uv_d_params[1][0] = 0.0 * w;
        d_uv_d_params[1][1] = 1.0 * w;
        d_uv_d_params[1][2] = dydf * iv * w;
        d_uv_d_params[1][3] = yb * r2 * iv * w;
        d_uv_d_params[1][4] = yb * r2 * r2 * iv * w;
        d_uv_d_params[1][5] = 2.0 * xb * yb * iv * w;
        d_uv_d_params[1][6] = (r2 + 2.0 * yb * yb) * iv * w;
    }
    if (d_uv_d_s != NULL) {
        // d(xb)/d(s) = f (1/sz, 0, -sx/sz^2); d(yb)/d(s) = f (0, 1/sz, -sy/sz^2).
        const double fz = p->f_mm * inv_z;
        const double dxb[3] = {fz, 0.0, -xb * inv_z};
        const double dyb[3] = {0.0, fz, -yb * inv_z};
        for (int k = 0; k < 3; ++k) {
            d_uv_d_s[0][k] = (jd[0][0] * dxb[k] + jd[0][1] * dyb[k]) * iu * w;
            d_uv_d_s[1][k] = (jd[1][0] * dxb[k] + jd[1][1] * dyb[k]) * iv * w;
        }
    }
    return STARCAL_OK;
}

starcal_status_t starcal_camera_project(const starcal_camera_t *cam, const double s_s[3],
                                        double uv_px[2], double d_uv_d_params[2][7],
                                        double d_uv_d_s[2][3])
{
    return project_w(cam, s_s, 1.0, uv_px, d_uv_d_params, d_uv_d_s);
}

starcal_status_t starcal_camera_project_scaled(const starcal_camera_t *cam,
                                               const double s_s[3], double w,
                                               double uv_px[2], double d_uv_d_params[2][7],
                                               double d_uv_d_s[2][3])
{
    if (cam == NULL || s_s == NULL || uv_px == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!(w > 0.0) || !isfinite(w)) {
        return STARCAL_ERR_RANGE;
    }
    return project_w(cam, s_s, w, uv_px, d_uv_d_params, d_uv_d_s);
}

starcal_status_t starcal_camera_unproject(const starcal_camera_t *cam, double u_px,
                                          double v_px, double s_s[3])
{
    if (cam == NULL || s_s == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!isfinite(u_px) || !isfinite(v_px)) {
        return STARCAL_ERR_NONFINITE;
    }
    const starcal_camera_params_t *p = &cam->p;
    const double xt = (u_px - p->cx) * cam->pu_mm;
    const double yt = (v_px - p->cy) * cam->pv_mm;
    double xb = xt;
    double yb = yt;
    int converged = 0;
    for (int it = 0; it < UNPROJECT_MAX_ITER; ++it) {
        double xd;
        double yd;
        double j[2][2];
        distort(p, xb, yb, &xd, &yd, j);
        const double ex = xd - xt;
        const double ey = yd - yt;
        const double det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if (!(fabs(det) > 1e-12) || !isfinite(det)) {
            break;
        }
        const double sx = (j[1][1] * ex - j[0][1] * ey) / det;
        const double sy = (-j[1][0] * ex + j[0][0] * ey) / det;
        xb -= sx;
        yb -= sy;
        if (!isfinite(xb) || !isfinite(yb)) {
            break;
        }
        if (fabs(sx) < UNPROJECT_TOL_MM && fabs(sy) < UNPROJECT_TOL_MM) {
            converged = 1;
            break;
        }
    }
    if (!converged) {
        return STARCAL_ERR_CAMERA_NO_CONVERGE;
    }
    const double n = sqrt(xb * xb + yb * yb + p->f_mm * p->f_mm);
    s_s[0] = xb / n;
    s_s[1] = yb / n;
    s_s[2] = p->f_mm / n;
    return STARCAL_OK;
}

void starcal_camera_pp_to_offset(const starcal_camera_t *cam, double cx, double cy,
                                 double *x0_px, double *y0_px)
{
    *x0_px = cx - 0.5 * ((double)cam->width_px - 1.0);
    *y0_px = cy - 0.5 * ((double)cam->height_px - 1.0);
}

void starcal_camera_offset_to_pp(const starcal_camera_t *cam, double x0_px, double y0_px,
                                 double *cx, double *cy)
{
    *cx = x0_px + 0.5 * ((double)cam->width_px - 1.0);
    *cy = y0_px + 0.5 * ((double)cam->height_px - 1.0);
}
