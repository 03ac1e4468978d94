// Calibration engine (see starcal_calib.h for the models, the parameter layout and the
// gates). Equations: the paper (acfcm-paper.txt) eqs. 4-7 (table), 8-17 (IAICM), 25-30
// (ACFCM); CONVENTIONS §2 for rotations; Horn (1987) "Closed-form solution of absolute
// orientation using unit quaternions" for the attitude and mounting initialisation;
// Barfoot, "State estimation for robotics" (2017) eq. 7.86 for the SO(3) left Jacobian.
#include "starcal_calib.h"

#include <math.h>
#include <string.h>

#include "starcal_math.h"
#include "starcal_port.h"

// Strict C11 does not convert double (*)[3] to const double (*)[3] implicitly.
#define CM3(m) ((const double(*)[3])(m))
#define CM27(m) ((const double(*)[7])(m))

#define CALIB_MAGIC 0x43414C31u /* "CAL1" */
#define BLOB_MAGIC 0x4C414353u  /* "SCAL" little-endian */
#define BLOB_VERSION 1u

enum { ST_IDLE = 1, ST_RUNNING = 2, ST_DONE = 3 };
enum { PH_INIT = 1, PH_LM = 2, PH_POST = 3, PH_MAP = 4 };

#define K_PI 3.14159265358979323846
#define DEG (K_PI / 180.0)
#define REFIT_ITERS 8
#define REFIT_TOL_RAD 1e-13       /* BA's per-frame attitudes (variable projection) */
#define REFIT_START_TOL_RAD 1e-7  /* init and statistics refits: 4e-4 px at f/pitch 4000 px; the
                                     reported SS is the Gauss-Newton prediction at the
                                     step, whose error is third order (< 1e-12 px² a star) */
#define IAICM_MAX_STARS STARCAL_CALIB_IAICM_MAX_STARS
#define HANDEYE_MIN_ANGLE_RAD (2.0 * DEG)

void starcal_calib_config_default(starcal_calib_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    memset(cfg, 0, sizeof *cfg);
    cfg->method = STARCAL_CALIB_ACFCM;
    cfg->mounting_mode = STARCAL_CALIB_MOUNT_ESTIMATE;
    cfg->mounting_prior_sigma_rad = 10.0 / 3600.0 * DEG;
    cfg->centroid_sigma_px = 0.1;
    cfg->gyro_bias_sigma_rad_s = 0.01 * DEG / 3600.0;
    cfg->gyro_arw_rad_rts = 0.003 * DEG / 60.0;
    cfg->gyro_cov = 1;
    starcal_lm_options_default(&cfg->lm);
    cfg->residual_factor = 2.0;
    cfg->residual_floor_px = 0.02;
    cfg->sigma_pp_max_px = 3.0;
    cfg->sigma_f_max_mm = 0.01;
    cfg->dist_corner_max_px = 1.0;
    cfg->f_ratio_limits[0] = 0.9;
    cfg->f_ratio_limits[1] = 1.1;
    cfg->dist_limit_px = 100.0;
    cfg->cond_max = 1e9;
    cfg->min_rotation_rad = 10.0 * DEG;
    cfg->prescreen_px = 20.0;
    cfg->gyro_map = 0;
    cfg->gyro_mismatch_ratio = 4.0;
    cfg->gyro_map_sigma2 = 0.0;
}

/* ---- small helpers ------------------------------------------------------------------ */

// Per-star-image kernels of the hot paths, the same expressions as starcal_m3_mulv and
// starcal_v3_cross (math.c; bit-identical) without the cross-unit call.
static inline void mulv3(const double m[3][3], const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i) {
        out[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
    }
}

static inline void cross3(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

static int finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static void m3_exp(const double th[3], double r[3][3])
{
    double q[4];
    starcal_q_exp(th, q);
    starcal_q_to_m3(q, r);
}

// SO(3) left Jacobian J_l(θ) = I + (1 - cos a)/a² [θx] + (a - sin a)/a³ [θx]² (Barfoot
// eq. 7.86); for a < 1e-4 the series 1/2 - a²/24 and 1/6 - a²/120 (error < 1e-18).
static void so3_jl(const double th[3], double j[3][3])
{
    const double a = starcal_v3_norm(th);
    double c1;
    double c2;
    if (a < 1e-4) {
        c1 = 0.5 - a * a / 24.0;
        c2 = 1.0 / 6.0 - a * a / 120.0;
    } else {
        c1 = (1.0 - starcal_cos(a)) / (a * a);
        c2 = (a - starcal_sin(a)) / (a * a * a);
    }
    double k[3][3];
    double k2[3][3];
    starcal_m3_skew(th, k);
    starcal_m3_mul(CM3(k), CM3(k), k2);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            j[r][c] = (r == c ? 1.0 : 0.0) + c1 * k[r][c] + c2 * k2[r][c];
        }
    }
}

// out (2x3) = a (2x3) * b (3x3)
static void m23_mul33(const double a[2][3], const double b[3][3], double out[2][3])
{
    for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 3; ++c) {
            out[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
}

static starcal_status_t star_dir(const starcal_calib_t *c, const starcal_calib_obs_t *o,
                                 double u[3])
{
    const uint16_t star = o->star;
    if (c->data.u_i != NULL) {
        if (star >= c->data.n_stars) {
            return STARCAL_ERR_RANGE;
        }
        u[0] = c->data.u_i[star][0];
        u[1] = c->data.u_i[star][1];
        u[2] = c->data.u_i[star][2];
        return STARCAL_OK;
    }
    return c->data.star_fn(c->data.star_user, star, o->frame, u);
}

// Horn (1987): unit quaternion q with b ≈ R(q) r maximising sum w bᵀ R r: eigenvector
// of the largest eigenvalue of the symmetric 4x4 matrix N built from S = sum w r bᵀ.
static starcal_status_t horn_quat(const double s[3][3], double q[4])
{
    double n[16];
    const double sxx = s[0][0], sxy = s[0][1], sxz = s[0][2];
    const double syx = s[1][0], syy = s[1][1], syz = s[1][2];
    const double szx = s[2][0], szy = s[2][1], szz = s[2][2];
    const double v[16] = {sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,
                          syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,
                          szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,
                          sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz};
    memcpy(n, v, sizeof v);
    double ev[4];
    double vec[16];
    const starcal_status_t st = starcal_mat_sym_eig(4, n, ev, vec);
    if (st != STARCAL_OK && st != STARCAL_ERR_MATH_NOT_CONVERGED) {
        return st;
    }
    const double qq[4] = {vec[0 * 4 + 3], vec[1 * 4 + 3], vec[2 * 4 + 3], vec[3 * 4 + 3]};
    return starcal_q_normalize(qq, q);
}

static void slot_values(const starcal_calib_t *c, const double *x, double *s)
{
    for (uint32_t i = 0; i < STARCAL_CALIB_NSLOTS; ++i) {
        s[i] = 0.0;
    }
    double p[7];
    starcal_camera_params_to_array(&c->init_model.camera.p, p);
    for (int i = 0; i < 7; ++i) {
        s[i] = p[i];
    }
    s[STARCAL_CALIB_SLOT_TIME] = c->cfg.time_offset_s;
    for (uint32_t i = 0; i < STARCAL_CALIB_NSLOTS; ++i) {
        if (c->slot_to_lm[i] >= 0 && x != NULL) {
            s[i] = x[c->slot_to_lm[i]];
        }
    }
}

static void camera_from_slots(const starcal_calib_t *c, const double *s, starcal_camera_t *cam)
{
    *cam = c->init_model.camera;
    starcal_camera_params_from_array(s, &cam->p);
}

static int obs_rejected(const starcal_calib_t *c, uint32_t i)
{
    if (((unsigned)c->prescreen_bad[i >> 3] >> (i & 7u)) & 1u) {
        return 1;
    }
    if (c->phase == PH_INIT) {
        return 0;
    }
    if (c->cfg.method == STARCAL_CALIB_IAICM) {
        return starcal_lm_block_rejected(&c->lm, c->data.obs[i].frame);
    }
    return starcal_lm_block_rejected(&c->lm, i);
}

/* ---- per-frame attitude refit (BA elimination, IAICM residual, no_improvement) ------ */

// Outputs of refit_frame (each optional).
typedef struct {
    double ss;       // += squared residuals [px²] at the refit attitude
    uint32_t n;      // += star images in ss
    double worst_px; // largest residual of the last evaluated pass [px] (1e300: a star
                     // image without a direction or not imaged)
    uint32_t worst;  // its star image
} refit_out_t;

// Gauss–Newton for C_SI of frame k on the pixel residuals of its usable star images:
// left perturbation C ← exp([δx]) C, ∂s/∂δ = -[s x]. Stops when the step is below `tol`
// [rad] or after REFIT_ITERS steps. With `out`, its sums get the squared residuals at the
// final attitude: after a converged step the Gauss–Newton prediction SS + gᵀδ (δ = -H⁻¹g,
// g = Σ Jᵀr, the minimum of the local quadratic model; its error is of higher order in
// |δ| < tol), after the iteration bound the SS of a last pass at the final attitude.
static void refit_frame(const starcal_calib_t *c, const starcal_camera_t *cam, uint32_t k,
                        double q[4], double tol, refit_out_t *out)
{
    const starcal_calib_frame_t *fr = &c->data.frames[k];
    for (int it = 0; it <= REFIT_ITERS; ++it) {
        double r3[3][3];
        starcal_q_to_m3(q, r3);
        double h[9] = {0};
        double g[3] = {0};
        double sum2 = 0.0;
        double worst2 = -1.0;
        uint32_t worst = 0;
        uint32_t used = 0;
        for (uint32_t i = fr->first_obs; i < fr->first_obs + fr->n_obs; ++i) {
            if (obs_rejected(c, i)) {
                continue;
            }
            const starcal_calib_obs_t *o = &c->data.obs[i];
            double u[3];
            double s[3];
            double uv[2];
            double js[2][3];
            int ok = (star_dir(c, o, u) == STARCAL_OK) ? 1 : 0;
            if (ok) {
                mulv3(CM3(r3), u, s);
                ok = (starcal_camera_project(cam, s, uv, NULL, js) == STARCAL_OK) ? 1 : 0;
            }
            if (!ok) {
                if (worst2 < 1e300) {
                    worst2 = 1e300;
                    worst = i;
                }
                continue;
            }
            const double res[2] = {uv[0] - (double)o->u_px, uv[1] - (double)o->v_px};
            const double e2 = res[0] * res[0] + res[1] * res[1];
            if (e2 > worst2) {
                worst2 = e2;
                worst = i;
            }
            // jr = -js [s x] (the zero entries of [s x] left out), then g += jrᵀ res and the
            // upper triangle of h += jrᵀ jr, row 0's term before row 1's in each entry.
            double jr[2][3];
            for (int a = 0; a < 2; ++a) {
                jr[a][0] = -(js[a][1] * s[2] + js[a][2] * (-s[1]));
                jr[a][1] = -(js[a][0] * (-s[2]) + js[a][2] * s[0]);
                jr[a][2] = -(js[a][0] * s[1] + js[a][1] * (-s[0]));
            }
            for (int b = 0; b < 3; ++b) {
                g[b] = g[b] + jr[0][b] * res[0] + jr[1][b] * res[1];
                for (int d = b; d < 3; ++d) {
                    h[b * 3 + d] = h[b * 3 + d] + jr[0][b] * jr[0][d] + jr[1][b] * jr[1][d];
                }
            }
            sum2 += e2;
            ++used;
        }
        if (out != NULL) {
            out->worst_px = (worst2 >= 1e300) ? 1e300 : sqrt(fmax(worst2, 0.0));
            out->worst = worst;
        }
        h[3] = h[1];
        h[6] = h[2];
        h[7] = h[5];
        if (used < 2) {
            return;
        }
        if (it == REFIT_ITERS) {
            if (out != NULL) {
                out->ss += sum2;
                out->n += used;
            }
            return;
        }
        if (starcal_mat_cholesky(3, h) != STARCAL_OK) {
            return;
        }
        double d[3];
        const double mg[3] = {-g[0], -g[1], -g[2]};
        starcal_mat_chol_solve(3, h, mg, d);
        if (!finite3(d)) {
            return;
        }
        double dq[4];
        double qn[4];
        starcal_q_exp(d, dq);
        starcal_q_mul(dq, q, qn);
        if (starcal_q_normalize(qn, q) != STARCAL_OK) {
            return;
        }
        if (starcal_v3_norm(d) < tol) {
            if (out != NULL) {
                out->ss += fmax(sum2 + g[0] * d[0] + g[1] * d[1] + g[2] * d[2], 0.0);
                out->n += used;
            }
            return;
        }
    }
}

/* ---- ACFCM model ------------------------------------------------------------------- */

typedef struct {
    double sl[STARCAL_CALIB_NSLOTS];
    starcal_camera_t cam;
    double c_sg[3][3];
    double jl_m[3][3];
    double c_sri[STARCAL_MAX_CALIB_SEGMENTS][3][3];
    double jl_a[STARCAL_MAX_CALIB_SEGMENTS][3][3];
    double bias[3];
    double dt;
} prep_t;

static void prepare(const starcal_calib_t *c, const double *x, prep_t *p)
{
    slot_values(c, x, p->sl);
    camera_from_slots(c, p->sl, &p->cam);
    const double *m = &p->sl[STARCAL_CALIB_SLOT_MOUNT];
    double e[3][3];
    double c0[3][3];
    m3_exp(m, e);
    starcal_q_to_m3(c->q_sg0, c0);
    starcal_m3_mul(CM3(e), CM3(c0), p->c_sg);
    so3_jl(m, p->jl_m);
    const uint32_t nseg = (c->cfg.method == STARCAL_CALIB_ACFCM) ? c->data.n_segments : 0u;
    for (uint32_t s = 0; s < nseg; ++s) {
        const double *a = &p->sl[STARCAL_CALIB_SLOT_ATT + 3u * s];
        double ea[3][3];
        double r0[3][3];
        m3_exp(a, ea);
        starcal_q_to_m3(c->q_si_ref0[s], r0);
        starcal_m3_mul(CM3(ea), CM3(r0), p->c_sri[s]);
        so3_jl(a, p->jl_a[s]);
    }
    for (int i = 0; i < 3; ++i) {
        p->bias[i] = p->sl[STARCAL_CALIB_SLOT_BIAS + i];
    }
    p->dt = p->sl[STARCAL_CALIB_SLOT_TIME];
}

// Project s (sensor frame) and whiten against star image o (shared by every pixel-residual
// model): r = (uv - uv_o) / σ_c, jp = ∂r/∂(cx, cy, f, q1, q2, p1, p2), jsw = ∂r/∂s (both
// whitened, skipped when NULL). Returns 0, or 1 when s is not imaged (block unusable).
static int obs_residual(const starcal_calib_t *c, const starcal_camera_t *cam,
                        const starcal_calib_obs_t *o, const double s[3], double r[2],
                        double jp[2][7], double jsw[2][3])
{
    double uv[2];
    // The Jacobians come whitened from the projection (same rounding as scaling them
    // afterwards; centroid_sigma_px > 0 is checked by init).
    const double isig = 1.0 / c->cfg.centroid_sigma_px;
    if (starcal_camera_project_scaled(cam, s, isig, uv, jp, jsw) != STARCAL_OK) {
        return 1;
    }
    r[0] = (uv[0] - (double)o->u_px) * isig;
    r[1] = (uv[1] - (double)o->v_px) * isig;
    return 0;
}

// jslot (2 x NSLOTS) = the intrinsic columns jp, every other slot 0.
static void jslot_intrinsics(const double jp[2][7], double jslot[2][STARCAL_CALIB_NSLOTS])
{
    for (int a = 0; a < 2; ++a) {
        for (uint32_t q = 0; q < STARCAL_CALIB_NSLOTS; ++q) {
            jslot[a][q] = (q < 7u) ? jp[a][q] : 0.0;
        }
    }
}

// Columns of the chain matrix B (chain_t.b).
enum { CH_ATT = 0, CH_MOUNT = 3, CH_BIAS = 6, CH_TIME = 9, CH_COLS = 10 };

// Column of chain_t's B for parameter slot sl of a star image in segment seg: that
// segment's reference attitude, the mounting, the bias or the time offset; -1 for a slot
// that does not enter the chain (intrinsics, other segments' attitudes).
static inline int chain_col(uint32_t sl, uint32_t seg)
{
    const uint32_t att = STARCAL_CALIB_SLOT_ATT + 3u * seg;
    if (sl >= att && sl < att + 3u) {
        return CH_ATT + (int)(sl - att);
    }
    if (sl >= STARCAL_CALIB_SLOT_MOUNT && sl < STARCAL_CALIB_SLOT_MOUNT + 3u) {
        return CH_MOUNT + (int)(sl - STARCAL_CALIB_SLOT_MOUNT);
    }
    if (sl >= STARCAL_CALIB_SLOT_BIAS && sl < STARCAL_CALIB_SLOT_BIAS + 3u) {
        return CH_BIAS + (int)(sl - STARCAL_CALIB_SLOT_BIAS);
    }
    return (sl == STARCAL_CALIB_SLOT_TIME) ? CH_TIME : -1;
}

// Rotation chain of one frame (of one star image when a rolling-shutter row time makes the
// shutter rotation R star-dependent): s = C u with
//   C = C_SG R ΔC exp([e x]) C_SGᵀ C_{S_r I},   R = exp(-[ω x] τ),
// and every rotation parameter ξ enters as ∂s/∂ξ = -[s x] B_ξ. With P = C_SG R ΔC exp(e)
// C_SGᵀ = C_{S_k S_r} and M = C_SG R ΔC, the left perturbations of CONVENTIONS §2 and the
// identity Q [z x] = [(Q z) x] Q for a rotation Q give
//   reference attitude  ∂s/∂a  = P (-[z x]) J_l(a)            = -[s x] P J_l(a),
//   mounting            ∂s/∂m  = (-[s x] + P [z x]) J_l(m)    = -[s x] (I - P) J_l(m),
//   gyro error e (G_r)  ∂s/∂e  = M (-[w' x])                  = -[s x] M,
//   bias                ∂s/∂b  = ∂s/∂e J_l(e) A               = -[s x] M J_l(e) A,
//   time offset         ∂s/∂dt = C_SG (ω x R y)               = -[s x] C_SG ω,
// (z = C_{S_r I} u, w' = exp(e) C_SGᵀ z, y = ΔC w'), so per star image only s = C u and
// the 2x3 product ∂r/∂s (-[s x]) remain (Barfoot 2017 eq. 7.86 for J_l).
typedef struct {
    double ck[3][3];           // C
    double mm[3][3];           // M
    double b[3][CH_COLS];      // B: attitude (3), mounting (3), bias (3), time offset (1)
} chain_t;

// Frame-level part of the ACFCM model (everything that does not depend on the star).
typedef struct {
    uint32_t k;        // frame
    uint32_t gen;      // prep generation it was computed for (0 = invalid)
    uint32_t per_frame; // 1: ch is the frame's chain (no row time: τ = -dt for all stars)
    uint32_t stamp;    // changes whenever the terms are recomputed
    double dc[3][3];   // ΔC = C_{G_k G_r}
    double ev[3];      // e = A b (+ δ_k), A = C_{G_r G_0} (A_k - A_r)
    double ee[3][3];   // exp([e x])
    double jla[3][3];  // J_l(e) A
    chain_t ch;        // valid when per_frame
} fcache_t;

_Static_assert(sizeof(prep_t) <= sizeof(((starcal_calib_t *)0)->prep_store), "prep_store too small");
_Static_assert(STARCAL_LM_FACT_CHAIN == 3, "acfcm_block writes jv[2][3] into starcal_lm_block_t.jv");
_Static_assert(sizeof(fcache_t) <= sizeof(((starcal_calib_t *)0)->fcache_store), "fcache too small");

// The chain of frame f->k (segment seg) at shutter time offset tau [s] (see chain_t).
static void chain_build(const starcal_calib_t *c, const prep_t *p, const fcache_t *f,
                        uint32_t seg, double tau, chain_t *ch)
{
    const double *wk = c->w_k[f->k];
    double rr[3][3];
    if (tau != 0.0) {
        const double rv[3] = {-wk[0] * tau, -wk[1] * tau, -wk[2] * tau};
        m3_exp(rv, rr);
    } else {
        starcal_m3_identity(rr);
    }
    double m1[3][3];
    double t[3][3];
    double pp[3][3];
    starcal_m3_mul(CM3(p->c_sg), CM3(rr), m1);
    starcal_m3_mul(CM3(m1), CM3(f->dc), ch->mm);
    starcal_m3_mul(CM3(ch->mm), CM3(f->ee), t);
    starcal_m3_mult(CM3(t), CM3(p->c_sg), pp);
    starcal_m3_mul(CM3(pp), CM3(p->c_sri[seg]), ch->ck);
    double ba[3][3];
    double ip[3][3];
    double bm[3][3];
    double bb[3][3];
    starcal_m3_mul(CM3(pp), CM3(p->jl_a[seg]), ba);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            ip[a][b] = (a == b ? 1.0 : 0.0) - pp[a][b];
        }
    }
    starcal_m3_mul(CM3(ip), CM3(p->jl_m), bm);
    starcal_m3_mul(CM3(ch->mm), CM3(f->jla), bb);
    double bt[3];
    starcal_m3_mulv(CM3(p->c_sg), wk, bt);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            ch->b[a][CH_ATT + b] = ba[a][b];
            ch->b[a][CH_MOUNT + b] = bm[a][b];
            ch->b[a][CH_BIAS + b] = bb[a][b];
        }
        ch->b[a][CH_TIME] = bt[a];
    }
}

static void acfcm_frame(const starcal_calib_t *c, const prep_t *p, uint32_t k, fcache_t *f)
{
    const starcal_calib_frame_t *fr = &c->data.frames[k];
    const uint32_t ref = c->seg_ref[fr->segment];
    double ck[3][3];
    double cr[3][3];
    starcal_q_to_m3(fr->q_gk_g0, ck);
    starcal_q_to_m3(c->data.frames[ref].q_gk_g0, cr);
    starcal_m3_mult(CM3(ck), CM3(cr), f->dc);
    double ad[3][3];
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            ad[a][b] = c->a_k[k][a][b] - c->a_k[ref][a][b];
        }
    }
    double arel[3][3];
    starcal_m3_mul(CM3(cr), CM3(ad), arel);
    starcal_m3_mulv(CM3(arel), p->bias, f->ev);
    if (c->cfg.gyro_map) {
        // Gyro-noise-aware mode: per-frame correction δ_k in G_r (starcal_acfn.h).
        const double *d = (c->map_d != NULL) ? c->map_d : starcal_acfn_delta(&c->acfn, k);
        if (d != NULL) {
            f->ev[0] += d[0];
            f->ev[1] += d[1];
            f->ev[2] += d[2];
        }
    }
    m3_exp(f->ev, f->ee);
    double jle[3][3];
    so3_jl(f->ev, jle);
    starcal_m3_mul(CM3(jle), CM3(arel), f->jla);
    f->k = k;
    ++f->stamp;
    f->per_frame = (c->cfg.row_time_s == 0.0) ? 1u : 0u;
    if (f->per_frame) {
        chain_build(c, p, f, fr->segment, -p->dt, &f->ch);
    }
}

// ACFCM star image i: whitened residual r, intrinsic Jacobian jp (2x7, whitened) and
// jv = ∂r/∂s (-[s x]) (2x3, whitened), with *ch the chain whose B maps the rotation
// parameters (see chain_t). jp/jv NULL: residual only. `fc` caches the frame-level terms
// (recomputed when its frame or generation differs); `local` holds a star's own chain
// when a row time is set. Returns STARCAL_OK, 1 (not imaged) or a star_dir status.
static starcal_status_t acfcm_star(const starcal_calib_t *c, const prep_t *p, uint32_t gen,
                                   fcache_t *fc, uint32_t i, double r[2], double jp[2][7],
                                   double jv[2][3], chain_t *local, const chain_t **ch)
{
    const starcal_calib_obs_t *o = &c->data.obs[i];
    const uint32_t k = o->frame;
    double u[3];
    const starcal_status_t st = star_dir(c, o, u);
    if (st != STARCAL_OK) {
        return st;
    }
    if (fc->gen != gen || fc->k != k || gen == 0) {
        acfcm_frame(c, p, k, fc);
        fc->gen = gen;
    }
    const chain_t *cp = &fc->ch;
    if (!fc->per_frame) {
        const double vc = 0.5 * ((double)c->init_model.camera.height_px - 1.0);
        const double tau = ((double)o->v_px - vc) * c->cfg.row_time_s - p->dt;
        chain_build(c, p, fc, c->data.frames[k].segment, tau, local);
        cp = local;
    }
    *ch = cp;
    double s[3];
    mulv3(CM3(cp->ck), u, s);
    // Written by obs_residual when jv is wanted and read only then (no zero fill: on the
    // M7 it was a 48-byte memset call per star image).
    double jsw[2][3];
    // cppcheck-suppress legacyUninitvar ; jsw is obs_residual's output, written before read
    if (obs_residual(c, &p->cam, o, s, r, jp, (jv != NULL) ? jsw : NULL) != 0) {
        return 1;
    }
    if (jv != NULL) {
        // jv = jsw (-[s x]): row a is s x jsw_a.
        for (int a = 0; a < 2; ++a) {
            cross3(s, jsw[a], jv[a]);
        }
    }
    return STARCAL_OK;
}

// Residual [σ units], Jacobian rows over slots (jslot[2][NSLOTS]) and the derivative
// wrt the gyro relative-attitude error e_k in G_r (je[2][3]) of ACFCM star image i
// (the dense form of acfcm_star: jslot = [jp | jv B], je = jv M).
static starcal_status_t acfcm_obs(const starcal_calib_t *c, const prep_t *p, uint32_t gen,
                                  fcache_t *fc, uint32_t i, double r[2],
                                  double jslot[2][STARCAL_CALIB_NSLOTS], double je[2][3])
{
    chain_t local;
    const chain_t *ch = NULL;
    double jp[2][7];
    double jv[2][3];
    const int want = (jslot != NULL || je != NULL);
    const starcal_status_t st =
        acfcm_star(c, p, gen, fc, i, r, want ? jp : NULL, want ? jv : NULL, &local, &ch);
    if (st != STARCAL_OK || !want) {
        return st;
    }
    const uint32_t seg = c->data.frames[c->data.obs[i].frame].segment;
    if (jslot != NULL) {
        jslot_intrinsics(CM27(jp), jslot);
    }
    for (int a = 0; a < 2; ++a) {
        double jb[CH_COLS];
        for (int q = 0; q < CH_COLS; ++q) {
            jb[q] = jv[a][0] * ch->b[0][q] + jv[a][1] * ch->b[1][q] + jv[a][2] * ch->b[2][q];
        }
        if (jslot != NULL) {
            for (uint32_t b = 0; b < 3; ++b) {
                jslot[a][STARCAL_CALIB_SLOT_ATT + 3u * seg + b] = jb[CH_ATT + b];
                jslot[a][STARCAL_CALIB_SLOT_MOUNT + b] = jb[CH_MOUNT + b];
                jslot[a][STARCAL_CALIB_SLOT_BIAS + b] = jb[CH_BIAS + b];
            }
            jslot[a][STARCAL_CALIB_SLOT_TIME] = jb[CH_TIME];
        }
        if (je != NULL) {
            for (int b = 0; b < 3; ++b) {
                je[a][b] = jv[a][0] * ch->mm[0][b] + jv[a][1] * ch->mm[1][b] +
                           jv[a][2] * ch->mm[2][b];
            }
        }
    }
    return STARCAL_OK;
}

/* ---- rotation-table model ---------------------------------------------------------- */

static starcal_status_t lab_obs(const starcal_calib_t *c, const prep_t *p, uint32_t i,
                                double r[2], double jslot[2][STARCAL_CALIB_NSLOTS])
{
    const starcal_calib_obs_t *o = &c->data.obs[i];
    const double *th = c->data.table_rad[o->frame];
    const double beta = p->sl[STARCAL_CALIB_SLOT_LAB_BETA];
    const double gam = p->sl[STARCAL_CALIB_SLOT_LAB_GAMMA];
    // Paper eq. 4: u_L(β, γ) = (cos β cos γ, sin β cos γ, sin γ); C_TL = Ry(θ2)ᵀ Rx(θ1)ᵀ.
    const double ul[3] = {starcal_cos(beta) * starcal_cos(gam), starcal_sin(beta) * starcal_cos(gam), starcal_sin(gam)};
    const double dub[3] = {-starcal_sin(beta) * starcal_cos(gam), starcal_cos(beta) * starcal_cos(gam), 0.0};
    const double dug[3] = {-starcal_cos(beta) * starcal_sin(gam), -starcal_sin(beta) * starcal_sin(gam), starcal_cos(gam)};
    const double ex[3] = {th[0], 0.0, 0.0};
    const double ey[3] = {0.0, th[1], 0.0};
    double rx[3][3];
    double ry[3][3];
    double ctl[3][3];
    double cst[3][3];
    m3_exp(ex, rx);
    m3_exp(ey, ry);
    double rxy[3][3];
    starcal_m3_mul(CM3(rx), CM3(ry), rxy);
    starcal_m3_transpose(CM3(rxy), ctl);
    starcal_m3_mul(CM3(p->c_sg), CM3(ctl), cst);
    double s[3];
    starcal_m3_mulv(CM3(cst), ul, s);
    double jp[2][7] = {{0.0}}; // written by obs_residual when wanted
    double jsw[2][3] = {{0.0}};
    const int want = (jslot != NULL);
    if (obs_residual(c, &p->cam, o, s, r, want ? jp : NULL, want ? jsw : NULL) != 0) {
        return 1;
    }
    if (!want) {
        return STARCAL_OK;
    }
    double sk[3][3];
    double dm[3][3];
    starcal_m3_skew(s, sk);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            sk[a][b] = -sk[a][b];
        }
    }
    starcal_m3_mul(CM3(sk), CM3(p->jl_m), dm);
    double jsm[2][3];
    m23_mul33(CM3(jsw), CM3(dm), jsm);
    double sb[3];
    double sg[3];
    starcal_m3_mulv(CM3(cst), dub, sb);
    starcal_m3_mulv(CM3(cst), dug, sg);
    jslot_intrinsics(CM27(jp), jslot);
    for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 3; ++b) {
            jslot[a][STARCAL_CALIB_SLOT_MOUNT + b] = jsm[a][b];
        }
        jslot[a][STARCAL_CALIB_SLOT_LAB_BETA] = starcal_v3_dot(jsw[a], sb);
        jslot[a][STARCAL_CALIB_SLOT_LAB_GAMMA] = starcal_v3_dot(jsw[a], sg);
    }
    return STARCAL_OK;
}

/* ---- bundle adjustment model ------------------------------------------------------- */

static starcal_status_t ba_obs(const starcal_calib_t *c, const prep_t *p, uint32_t i,
                               const double q_si[4], double r[2],
                               double jslot[2][STARCAL_CALIB_NSLOTS], double jl[2][3])
{
    const starcal_calib_obs_t *o = &c->data.obs[i];
    double u[3];
    const starcal_status_t st = star_dir(c, o, u);
    if (st != STARCAL_OK) {
        return st;
    }
    double r3[3][3];
    starcal_q_to_m3(q_si, r3);
    double s[3];
    starcal_m3_mulv(CM3(r3), u, s);
    double jp[2][7] = {{0.0}}; // written by obs_residual when wanted
    double jsw[2][3] = {{0.0}};
    const int want = (jslot != NULL);
    if (obs_residual(c, &p->cam, o, s, r, want ? jp : NULL, want ? jsw : NULL) != 0) {
        return 1;
    }
    if (!want) {
        return STARCAL_OK;
    }
    double sk[3][3];
    starcal_m3_skew(s, sk);
    double jss[2][3];
    m23_mul33(CM3(jsw), CM3(sk), jss);
    jslot_intrinsics(CM27(jp), jslot);
    for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 3; ++b) {
            jl[a][b] = -jss[a][b];
        }
    }
    return STARCAL_OK;
}

/* ---- IAICM model ------------------------------------------------------------------- */

// In-place Cholesky of an m x m matrix (stride m), m <= STARCAL_LM_MAX_BLOCK_ROWS
// (Golub & Van Loan alg. 4.2.1). Returns 0 if not positive definite.
static int chol_big(uint32_t m, double *a)
{
    for (uint32_t j = 0; j < m; ++j) {
        double d = a[j * m + j];
        for (uint32_t k = 0; k < j; ++k) {
            d -= a[j * m + k] * a[j * m + k];
        }
        if (!(d > 0.0)) {
            return 0;
        }
        const double l = sqrt(d);
        a[j * m + j] = l;
        for (uint32_t i = j + 1; i < m; ++i) {
            double s = a[i * m + j];
            for (uint32_t k = 0; k < j; ++k) {
                s -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = s / l;
        }
    }
    return 1;
}

// Forward substitution L y = b in place (L lower, stride m).
static void fwd_big(uint32_t m, const double *l, double *b, uint32_t stride, uint32_t ncol)
{
    for (uint32_t col = 0; col < ncol; ++col) {
        for (uint32_t i = 0; i < m; ++i) {
            double s = b[i * stride + col];
            for (uint32_t k = 0; k < i; ++k) {
                s -= l[i * m + k] * b[k * stride + col];
            }
            b[i * stride + col] = s / l[i * m + i];
        }
    }
}

// Unprojected unit direction s of pixel (u, v) and its derivatives: from
// P_s ds + P_θ dθ = duv with ds = T a (T a tangent basis at s), ∂s/∂θ = -T (P_s T)⁻¹ P_θ
// and ∂s/∂uv = T (P_s T)⁻¹. Returns 0 when not invertible there.
static int unproj_deriv(const starcal_camera_t *cam, double u, double v, double s[3],
                        double dsdt[3][7], double dsduv[3][2])
{
    if (starcal_camera_unproject(cam, u, v, s) != STARCAL_OK) {
        return 0;
    }
    double uv[2];
    double jp[2][7];
    double js[2][3];
    if (starcal_camera_project(cam, s, uv, jp, js) != STARCAL_OK) {
        return 0;
    }
    const double ax[3] = {1.0, 0.0, 0.0};
    double t1[3];
    double t2[3];
    double tt[3];
    starcal_v3_cross(s, ax, tt);
    if (starcal_v3_normalize(tt, t1) != STARCAL_OK) {
        return 0;
    }
    starcal_v3_cross(s, t1, t2);
    double m2[2][2];
    for (int rr = 0; rr < 2; ++rr) {
        m2[rr][0] = starcal_v3_dot(js[rr], t1);
        m2[rr][1] = starcal_v3_dot(js[rr], t2);
    }
    const double det = m2[0][0] * m2[1][1] - m2[0][1] * m2[1][0];
    if (!(fabs(det) > 0.0)) {
        return 0;
    }
    const double mi[2][2] = {{m2[1][1] / det, -m2[0][1] / det}, {-m2[1][0] / det, m2[0][0] / det}};
    for (int d = 0; d < 3; ++d) {
        for (int cc = 0; cc < 2; ++cc) {
            dsduv[d][cc] = t1[d] * mi[0][cc] + t2[d] * mi[1][cc];
        }
        for (int q = 0; q < 7; ++q) {
            dsdt[d][q] = -(dsduv[d][0] * jp[0][q] + dsduv[d][1] * jp[1][q]);
        }
    }
    return 1;
}

// Frame k's whitened interstar-cosine residuals (paper eq. 8/14, extended to the §4
// distortion model) and their Jacobian wrt the intrinsics. Unprojected direction s(θ,
// uv): from P_s ds + P_θ dθ = duv with ds = T a (T a tangent basis at s),
// ∂s/∂θ = -T (P_s T)⁻¹ P_θ and ∂s/∂uv = T (P_s T)⁻¹.
static starcal_status_t iaicm_frame(starcal_calib_t *c, const prep_t *p, uint32_t k,
                                    int want_j, starcal_lm_block_t *out)
{
    const starcal_calib_frame_t *fr = &c->data.frames[k];
    starcal_calib_iaicm_scratch_t *w = &c->iaicm;
    uint32_t *idx = w->idx;
    uint32_t n = 0;
    for (uint32_t i = fr->first_obs; i < fr->first_obs + fr->n_obs && n < IAICM_MAX_STARS; ++i) {
        if (!(((unsigned)c->prescreen_bad[i >> 3] >> (i & 7u)) & 1u)) {
            idx[n++] = i;
        }
    }
    out->rows = 0;
    if (n < 3) {
        return STARCAL_OK;
    }
    double(*sdir)[3] = w->sdir;
    double(*vdir)[3] = w->vdir;
    double(*dsdt)[3][7] = w->dsdt;
    double(*dsduv)[3][2] = w->dsduv;
    double(*sw)[3] = w->sw;
    double(*dsduvw)[3][2] = w->dsduvw;
    double dummy[3][7];
    for (uint32_t a = 0; a < n; ++a) {
        const starcal_calib_obs_t *o = &c->data.obs[idx[a]];
        const starcal_status_t st = star_dir(c, o, vdir[a]);
        if (st != STARCAL_OK) {
            return st;
        }
        if (!unproj_deriv(&p->cam, (double)o->u_px, (double)o->v_px, sdir[a], dsdt[a],
                          dsduv[a])) {
            return STARCAL_OK;
        }
        if (c->iaicm_freeze) {
            if (!unproj_deriv(&c->iaicm_wcam, (double)o->u_px, (double)o->v_px, sw[a], dummy,
                              dsduvw[a])) {
                return STARCAL_OK;
            }
        } else {
            memcpy(sw[a], sdir[a], sizeof sw[a]);
            memcpy(dsduvw[a], dsduv[a], sizeof dsduvw[a]);
        }
    }
    const uint32_t m = 2u * n - 3u;
    double *gm = &c->jwork[0][0]; // m x 2n, stride 2*STARCAL_LM_MAX_BLOCK_ROWS
    const uint32_t gs = 2u * STARCAL_LM_MAX_BLOCK_ROWS;
    double *sig = c->mwork;
    for (uint32_t row = 0; row < m; ++row) {
        uint32_t i;
        uint32_t j;
        if (row == 0) {
            i = 0;
            j = 1;
        } else {
            i = (row - 1u) % 2u;
            j = 2u + (row - 1u) / 2u;
        }
        out->r[row] = starcal_v3_dot(sdir[i], sdir[j]) - starcal_v3_dot(vdir[i], vdir[j]);
        for (uint32_t q = 0; q < STARCAL_LM_NMAX; ++q) {
            out->j[row][q] = 0.0;
        }
        for (int q = 0; q < 7; ++q) {
            double v = 0.0;
            for (int d = 0; d < 3; ++d) {
                v += sdir[j][d] * dsdt[i][d][q] + sdir[i][d] * dsdt[j][d][q];
            }
            if (c->slot_to_lm[q] >= 0) {
                out->j[row][c->slot_to_lm[q]] = v;
            }
        }
        for (uint32_t col = 0; col < 2u * n; ++col) {
            gm[row * gs + col] = 0.0;
        }
        for (int cc = 0; cc < 2; ++cc) {
            double gi = 0.0;
            double gj = 0.0;
            for (int d = 0; d < 3; ++d) {
                gi += sw[j][d] * dsduvw[i][d][cc];
                gj += sw[i][d] * dsduvw[j][d][cc];
            }
            gm[row * gs + 2u * i + (uint32_t)cc] = gi * c->cfg.centroid_sigma_px;
            gm[row * gs + 2u * j + (uint32_t)cc] = gj * c->cfg.centroid_sigma_px;
        }
    }
    // Σ = G Gᵀ (σ_c folded into G), then whiten r and J by L⁻¹.
    for (uint32_t a = 0; a < m; ++a) {
        for (uint32_t b = 0; b <= a; ++b) {
            double v = 0.0;
            for (uint32_t col = 0; col < 2u * n; ++col) {
                v += gm[a * gs + col] * gm[b * gs + col];
            }
            sig[a * m + b] = v;
            sig[b * m + a] = v;
        }
    }
    if (!chol_big(m, sig)) {
        return STARCAL_OK;
    }
    fwd_big(m, sig, out->r, 1u, 1u);
    if (want_j) {
        fwd_big(m, sig, &out->j[0][0], STARCAL_LM_NMAX, c->n_lm);
    }
    out->rows = m;
    out->group = k;
    return STARCAL_OK;
}

/* ---- LM callback ------------------------------------------------------------------- */

// 1 if a[0..n) and b[0..n) have the same bit patterns (the model-cache key: a -0.0/+0.0
// or NaN-payload difference only forces a recompute). Called once per block: two 64-bit
// compares per value instead of newlib-nano's byte-wise memcmp or a floating compare.
static int same_values(const double *a, const double *b, uint32_t n)
{
    for (uint32_t i = 0; i < n; ++i) {
        uint64_t ua;
        uint64_t ub;
        memcpy(&ua, &a[i], sizeof ua);
        memcpy(&ub, &b[i], sizeof ub);
        if (ua != ub) {
            return 0;
        }
    }
    return 1;
}

// ACFCM star image b as an LM block in factored form (starcal_lm_block_t): the free
// intrinsics are the direct columns, jv the chain part, and the frame's B in LM columns
// the chain matrix shared by the frame's star images. With a row time every star image
// has its own chain: the block is expanded to the dense form.
static starcal_status_t acfcm_block(starcal_calib_t *c, const prep_t *p, fcache_t *fc,
                                    uint32_t b, starcal_lm_block_t *out)
{
    chain_t local;
    const chain_t *ch = NULL;
    double jp[2][7];
    // r and jv are written in place (out->rows stays 0 unless the block is usable).
    const starcal_status_t st =
        acfcm_star(c, p, c->prep_gen, fc, b, out->r, jp, out->jv, &local, &ch);
    if (st != STARCAL_OK) {
        return (st < 0) ? st : STARCAL_OK;
    }
    const uint32_t seg = c->data.frames[fc->k].segment;
    if (!fc->per_frame || c->chain_stamp != fc->stamp) {
        // B in LM columns: slot q of the attitude (this segment), mounting, bias, time.
        for (uint32_t q = 0; q < c->n_lm; ++q) {
            const uint32_t sl = c->lm_to_slot[q];
            const int col = chain_col(sl, seg);
            for (uint32_t v = 0; v < 3; ++v) {
                c->chain_m[v * STARCAL_LM_NMAX + q] = (col >= 0) ? ch->b[v][col] : 0.0;
            }
        }
        c->chain_stamp = fc->per_frame ? fc->stamp : fc->stamp - 1u;
    }
    out->rows = 2;
    out->factored = 1;
    out->nv = 3;
    out->chain = fc->k;
    out->chain_m = c->chain_m;
    // The free intrinsics (slot and LM column of each, listed by build_problem).
    const uint32_t nd = c->n_jd;
    const uint8_t *slot = c->jd_slot;
    const uint32_t *col = c->jd_lm;
    uint32_t *ocol = out->jd_col;
    double *d0 = out->jd[0];
    double *d1 = out->jd[1];
    for (uint32_t a = 0; a < nd; ++a) {
        const uint32_t q = slot[a];
        ocol[a] = col[a];
        d0[a] = jp[0][q];
        d1[a] = jp[1][q];
    }
    out->nd = nd;
    return fc->per_frame ? STARCAL_OK : starcal_lm_block_densify(out, c->n_lm);
}

static starcal_status_t calib_eval(void *user, uint32_t b, const double *x, int want_j,
                                   starcal_lm_block_t *out)
{
    starcal_calib_t *c = (starcal_calib_t *)user;
    out->rows = 0;
    if (c->cfg.method != STARCAL_CALIB_IAICM &&
        (((unsigned)c->prescreen_bad[b >> 3] >> (b & 7u)) & 1u)) {
        return STARCAL_OK;
    }
    prep_t *pc = (prep_t *)(void *)c->prep_store;
    // Within one sweep of the solver x does not change (starcal_lm_block_t.sweep): the
    // values are compared once per sweep.
    if (c->prep_gen == 0 || out->sweep != c->prep_sweep) {
        if (c->prep_gen == 0 || !same_values(c->prep_x, x, c->n_lm)) {
            prepare(c, x, pc);
            memcpy(c->prep_x, x, sizeof(double) * c->n_lm);
            c->prep_gen = (c->prep_gen == UINT32_MAX) ? 1u : c->prep_gen + 1u;
        }
        c->prep_sweep = out->sweep;
    }
    const prep_t *pp = pc;
    fcache_t *fc = (fcache_t *)(void *)c->fcache_store;
    if (c->cfg.method == STARCAL_CALIB_IAICM) {
        return iaicm_frame(c, pp, b, want_j, out);
    }
    if (c->cfg.method == STARCAL_CALIB_ACFCM && want_j) {
        return acfcm_block(c, pp, fc, b, out);
    }
    double r[2];
    double js[2][STARCAL_CALIB_NSLOTS];
    double jl[2][3];
    starcal_status_t st;
    if (c->cfg.method == STARCAL_CALIB_ACFCM) {
        st = acfcm_obs(c, pp, c->prep_gen, fc, b, r, want_j ? js : NULL, NULL);
    } else if (c->cfg.method == STARCAL_CALIB_LAB) {
        st = lab_obs(c, pp, b, r, want_j ? js : NULL);
    } else {
        const uint32_t k = c->data.obs[b].frame;
        if ((int32_t)k != c->last_frame || b <= c->last_block) {
            refit_frame(c, &pp->cam, k, c->q_si[k], REFIT_TOL_RAD, NULL);
            c->last_frame = (int32_t)k;
        }
        c->last_block = b;
        st = ba_obs(c, pp, b, c->q_si[k], r, want_j ? js : NULL, jl);
        out->group = k;
    }
    if (st < 0) {
        return st;
    }
    if (st > 0) {
        return STARCAL_OK;
    }
    out->rows = 2;
    out->r[0] = r[0];
    out->r[1] = r[1];
    if (want_j) {
        for (int a = 0; a < 2; ++a) {
            for (uint32_t q = 0; q < c->n_lm; ++q) {
                out->j[a][q] = js[a][c->lm_to_slot[q]];
            }
            if (c->cfg.method == STARCAL_CALIB_BA) {
                for (int d = 0; d < 3; ++d) {
                    out->jl[a][d] = jl[a][d];
                }
            }
        }
    }
    return STARCAL_OK;
}

/* ---- init / start ------------------------------------------------------------------ */

static starcal_status_t check_model(const starcal_calib_model_t *m)
{
    const starcal_status_t st = starcal_camera_params_check(&m->camera.p);
    if (st != STARCAL_OK) {
        return st;
    }
    if (m->camera.width_px < 1 || m->camera.height_px < 1 || !(m->camera.pu_mm > 0.0) ||
        !(m->camera.pv_mm > 0.0) || !isfinite(m->camera.pu_mm) || !isfinite(m->camera.pv_mm)) {
        return STARCAL_ERR_RANGE;
    }
    for (int i = 0; i < 4; ++i) {
        if (!isfinite(m->q_sg[i])) {
            return STARCAL_ERR_NONFINITE;
        }
    }
    const double n = sqrt(m->q_sg[0] * m->q_sg[0] + m->q_sg[1] * m->q_sg[1] +
                          m->q_sg[2] * m->q_sg[2] + m->q_sg[3] * m->q_sg[3]);
    if (fabs(n - 1.0) > 1e-6) {
        return STARCAL_ERR_RANGE;
    }
    return STARCAL_OK;
}

starcal_status_t starcal_calib_init(starcal_calib_t *c, const starcal_calib_model_t *factory)
{
    if (c == NULL || factory == NULL) {
        return STARCAL_ERR_NULL;
    }
    const starcal_status_t st = check_model(factory);
    if (st != STARCAL_OK) {
        return st;
    }
    memset(c, 0, sizeof *c);
    c->factory = *factory;
    c->installed = *factory;
    c->state = ST_IDLE;
    c->magic = CALIB_MAGIC;
    return STARCAL_OK;
}

static int cfg_ok(const starcal_calib_config_t *g)
{
    if (g->method != STARCAL_CALIB_ACFCM && g->method != STARCAL_CALIB_IAICM &&
        g->method != STARCAL_CALIB_LAB && g->method != STARCAL_CALIB_BA) {
        return 0;
    }
    if (g->mounting_mode != STARCAL_CALIB_MOUNT_FIXED &&
        g->mounting_mode != STARCAL_CALIB_MOUNT_ESTIMATE &&
        g->mounting_mode != STARCAL_CALIB_MOUNT_PRIOR) {
        return 0;
    }
    const double v[] = {g->mounting_prior_sigma_rad, g->centroid_sigma_px, g->row_time_s,
                        g->gyro_bias_sigma_rad_s, g->gyro_arw_rad_rts, g->time_offset_s,
                        g->time_offset_sigma_s, g->residual_factor, g->residual_floor_px,
                        g->sigma_pp_max_px, g->sigma_f_max_mm, g->dist_corner_max_px,
                        g->f_ratio_limits[0], g->f_ratio_limits[1], g->dist_limit_px,
                        g->cond_max, g->min_rotation_rad, g->prescreen_px};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    if (!(g->centroid_sigma_px > 0.0) || g->centroid_sigma_px > 10.0 || g->row_time_s < 0.0 ||
        g->gyro_bias_sigma_rad_s < 0.0 || g->gyro_arw_rad_rts < 0.0 ||
        g->time_offset_sigma_s < 0.0 || fabs(g->time_offset_s) > 10.0) {
        return 0;
    }
    if (g->mounting_mode == STARCAL_CALIB_MOUNT_PRIOR && !(g->mounting_prior_sigma_rad > 0.0)) {
        return 0;
    }
    if (g->gyro_map && (g->method != STARCAL_CALIB_ACFCM || !(g->gyro_arw_rad_rts > 0.0) ||
                        !(g->gyro_bias_sigma_rad_s > 0.0) || !(g->gyro_mismatch_ratio > 1.0) ||
                        !(g->gyro_map_sigma2 >= 0.0) || !isfinite(g->gyro_map_sigma2) ||
                        !isfinite(g->gyro_mismatch_ratio) || !isfinite(g->gyro_arw_rad_rts))) {
        return 0;
    }
    if (g->estimate_bias && !(g->gyro_bias_sigma_rad_s > 0.0)) {
        return 0;
    }
    if (!(g->f_ratio_limits[0] > 0.0) || !(g->f_ratio_limits[1] > g->f_ratio_limits[0]) ||
        !(g->cond_max > 1.0) || g->min_rotation_rad < 0.0 || g->prescreen_px < 0.0) {
        return 0;
    }
    return 1;
}

// Lab: initial collimator direction from the star image of the frame with the smallest
// table angles, u_L = C_TL(θ)ᵀ C_ST0ᵀ s (s unprojected with the initial camera);
// β = atan2(y, x), γ = asin(z); γ is kept 1e-6 rad off ±90° where β is undefined.
static void lab_initial_direction(const starcal_calib_t *c, double bg[2])
{
    bg[0] = 0.0;
    bg[1] = 0.5 * K_PI - 1e-3;
    uint32_t best = 0;
    double bmin = 1e300;
    for (uint32_t k = 0; k < c->data.n_frames; ++k) {
        const double a = fabs(c->data.table_rad[k][0]) + fabs(c->data.table_rad[k][1]);
        if (a < bmin && c->data.frames[k].n_obs > 0) {
            bmin = a;
            best = k;
        }
    }
    const starcal_calib_obs_t *o = &c->data.obs[c->data.frames[best].first_obs];
    double s[3];
    if (starcal_camera_unproject(&c->init_model.camera, (double)o->u_px, (double)o->v_px, s) !=
        STARCAL_OK) {
        return;
    }
    const double ex[3] = {c->data.table_rad[best][0], 0.0, 0.0};
    const double ey[3] = {0.0, c->data.table_rad[best][1], 0.0};
    double rx[3][3];
    double ry[3][3];
    double rxy[3][3];
    double cst[3][3];
    m3_exp(ex, rx);
    m3_exp(ey, ry);
    starcal_m3_mul(CM3(rx), CM3(ry), rxy);
    starcal_q_to_m3(c->q_sg0, cst);
    double t[3];
    double ul[3];
    starcal_m3_tmulv(CM3(cst), s, t);
    starcal_m3_mulv(CM3(rxy), t, ul);
    bg[0] = starcal_atan2(ul[1], ul[0]);
    const double z = ul[2] > 1.0 ? 1.0 : (ul[2] < -1.0 ? -1.0 : ul[2]);
    bg[1] = starcal_asin(z);
    const double lim = 0.5 * K_PI - 1e-6;
    if (bg[1] > lim) {
        bg[1] = lim;
    } else if (bg[1] < -lim) {
        bg[1] = -lim;
    }
}

static uint32_t add_slot(starcal_calib_t *c, starcal_lm_problem_t *p, uint32_t slot, double x0,
                         double prior_mean, double prior_sigma)
{
    const uint32_t i = c->n_lm;
    if (i >= STARCAL_MAX_LM_PARAMS) {
        return 0;
    }
    c->slot_to_lm[slot] = (int32_t)i;
    c->lm_to_slot[i] = (uint8_t)slot;
    p->param[i].x0 = x0;
    p->param[i].prior_mean = prior_mean;
    p->param[i].prior_sigma = prior_sigma;
    p->param[i].fixed = 0;
    ++c->n_lm;
    return 1;
}

// Coarse stage of the LM (starcal_lm_problem_t.coarse): the star images of every S-th
// frame of each segment, counted from its reference frame, S = n_obs / COARSE_MIN_OBS
// capped at COARSE_MAX_STRIDE; none below S = 2. The frames spread over the whole window,
// so the subset sees every rotation axis the data see.
static uint32_t coarse_runs(starcal_calib_t *c)
{
    uint32_t stride = c->data.n_obs / STARCAL_CALIB_COARSE_MIN_OBS;
    if (stride > STARCAL_CALIB_COARSE_MAX_STRIDE) {
        stride = STARCAL_CALIB_COARSE_MAX_STRIDE;
    }
    uint32_t n = 0;
    if (stride < 2u) {
        return 0;
    }
    for (uint32_t k = 0; k < c->data.n_frames; ++k) {
        const starcal_calib_frame_t *fr = &c->data.frames[k];
        const uint32_t ref = c->seg_ref[fr->segment];
        if ((k - ref) % stride != 0u || fr->n_obs == 0u || n >= STARCAL_CALIB_COARSE_MAX_RUNS) {
            continue;
        }
        c->coarse[n].first = fr->first_obs;
        c->coarse[n].count = fr->n_obs;
        ++n;
    }
    return n;
}

// Builds the parameter map and the LM problem; called after the INIT sweep.
static starcal_status_t build_problem(starcal_calib_t *c)
{
    starcal_lm_problem_t p;
    memset(&p, 0, sizeof p);
    c->n_lm = 0;
    for (uint32_t s = 0; s < STARCAL_CALIB_NSLOTS; ++s) {
        c->slot_to_lm[s] = -1;
    }
    double a[7];
    starcal_camera_params_to_array(&c->init_model.camera.p, a);
    uint32_t ok = 1;
    for (uint32_t i = 0; i < 7; ++i) {
        if (!c->cfg.fix_intrinsic[i]) {
            ok &= add_slot(c, &p, i, a[i], 0.0, 0.0);
        }
    }
    const starcal_calib_method_t m = c->cfg.method;
    if ((m == STARCAL_CALIB_ACFCM || m == STARCAL_CALIB_LAB) &&
        c->cfg.mounting_mode != STARCAL_CALIB_MOUNT_FIXED) {
        const double ps = (c->cfg.mounting_mode == STARCAL_CALIB_MOUNT_PRIOR)
                              ? c->cfg.mounting_prior_sigma_rad
                              : 0.0;
        for (uint32_t i = 0; i < 3; ++i) {
            ok &= add_slot(c, &p, STARCAL_CALIB_SLOT_MOUNT + i, 0.0, 0.0, ps);
        }
    }
    if (m == STARCAL_CALIB_ACFCM) {
        if (c->cfg.estimate_bias) {
            for (uint32_t i = 0; i < 3; ++i) {
                ok &= add_slot(c, &p, STARCAL_CALIB_SLOT_BIAS + i, 0.0, 0.0,
                               c->cfg.gyro_bias_sigma_rad_s);
            }
        }
        if (c->cfg.estimate_time_offset) {
            ok &= add_slot(c, &p, STARCAL_CALIB_SLOT_TIME, c->cfg.time_offset_s,
                           c->cfg.time_offset_s, c->cfg.time_offset_sigma_s);
        }
        for (uint32_t s = 0; s < c->data.n_segments; ++s) {
            for (uint32_t i = 0; i < 3; ++i) {
                ok &= add_slot(c, &p, STARCAL_CALIB_SLOT_ATT + 3u * s + i, 0.0, 0.0, 0.0);
            }
        }
    }
    if (m == STARCAL_CALIB_LAB) {
        double bg[2];
        lab_initial_direction(c, bg);
        ok &= add_slot(c, &p, STARCAL_CALIB_SLOT_LAB_BETA, bg[0], 0.0, 0.0);
        ok &= add_slot(c, &p, STARCAL_CALIB_SLOT_LAB_GAMMA, bg[1], 0.0, 0.0);
    }
    if (!ok) {
        return STARCAL_ERR_CAPACITY;
    }
    if (c->n_lm == 0) {
        return STARCAL_ERR_LM_NO_PARAMS;
    }
    c->n_jd = 0;
    for (uint32_t q = 0; q < 7; ++q) {
        if (c->slot_to_lm[q] >= 0) {
            c->jd_slot[c->n_jd] = (uint8_t)q;
            c->jd_lm[c->n_jd] = (uint32_t)c->slot_to_lm[q];
            ++c->n_jd;
        }
    }
    p.n_params = c->n_lm;
    p.n_local = (m == STARCAL_CALIB_BA) ? 3u : 0u;
    p.n_blocks = (m == STARCAL_CALIB_IAICM) ? c->data.n_frames : c->data.n_obs;

    c->last_frame = -1;
    c->last_block = 0;
    c->prep_gen = 0;
    ((fcache_t *)(void *)c->fcache_store)->gen = 0;
    const starcal_status_t st = starcal_lm_init(&c->lm, &c->cfg.lm, &p);
    if (st != STARCAL_OK || m != STARCAL_CALIB_ACFCM || c->cfg.no_coarse) {
        return st;
    }
    // The runs are built from validated frames (ascending, inside n_obs): cannot fail.
    return starcal_lm_set_coarse(&c->lm, c->coarse, coarse_runs(c));
}

starcal_status_t starcal_calib_start(starcal_calib_t *c, const starcal_calib_config_t *cfg,
                                     const starcal_calib_data_t *data)
{
    if (c == NULL || cfg == NULL || data == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (c->state == ST_RUNNING) {
        return STARCAL_ERR_STATE;
    }
    if (!cfg_ok(cfg)) {
        return STARCAL_ERR_CONFIG;
    }
    if (cfg->use_initial && check_model(&cfg->initial) != STARCAL_OK) {
        return STARCAL_ERR_CONFIG;
    }
    if (data->frames == NULL || data->obs == NULL) {
        return STARCAL_ERR_NULL;
    }
    const int lab = (cfg->method == STARCAL_CALIB_LAB);
    if (lab && data->table_rad == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!lab && data->u_i == NULL && data->star_fn == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (data->n_frames > STARCAL_MAX_CALIB_FRAMES || data->n_obs > STARCAL_MAX_LM_BLOCKS) {
        return STARCAL_ERR_CAPACITY;
    }
    if (data->n_frames < 2 || data->n_obs < 1) {
        return STARCAL_ERR_RANGE;
    }
    const uint32_t nseg = (cfg->method == STARCAL_CALIB_ACFCM) ? data->n_segments : 1u;
    if (nseg < 1 || nseg > STARCAL_MAX_CALIB_SEGMENTS) {
        return STARCAL_ERR_RANGE;
    }
    // Frames: increasing time, contiguous observation ranges, valid indices, segments
    // non-decreasing.
    uint32_t expect = 0;
    for (uint32_t k = 0; k < data->n_frames; ++k) {
        const starcal_calib_frame_t *f = &data->frames[k];
        if (f->first_obs != expect || (uint64_t)f->first_obs + f->n_obs > data->n_obs) {
            return STARCAL_ERR_RANGE;
        }
        expect = f->first_obs + f->n_obs;
        if (k > 0 && f->t_us <= data->frames[k - 1].t_us) {
            return STARCAL_ERR_RANGE;
        }
        if (cfg->method == STARCAL_CALIB_ACFCM) {
            if (f->segment >= nseg || (k > 0 && f->segment < data->frames[k - 1].segment)) {
                return STARCAL_ERR_RANGE;
            }
            double qn = 0.0;
            for (int i = 0; i < 4; ++i) {
                if (!isfinite(f->q_gk_g0[i])) {
                    return STARCAL_ERR_NONFINITE;
                }
                qn += f->q_gk_g0[i] * f->q_gk_g0[i];
            }
            if (fabs(qn - 1.0) > 1e-6) {
                return STARCAL_ERR_RANGE;
            }
        }
        if (lab && (!isfinite(data->table_rad[k][0]) || !isfinite(data->table_rad[k][1]))) {
            return STARCAL_ERR_NONFINITE;
        }
        for (uint32_t i = f->first_obs; i < f->first_obs + f->n_obs; ++i) {
            const starcal_calib_obs_t *o = &data->obs[i];
            if (o->frame != k) {
                return STARCAL_ERR_RANGE;
            }
            if (!isfinite(o->u_px) || !isfinite(o->v_px)) {
                return STARCAL_ERR_NONFINITE;
            }
            if (!lab && data->u_i != NULL && o->star >= data->n_stars) {
                return STARCAL_ERR_RANGE;
            }
        }
    }
    if (expect != data->n_obs) {
        return STARCAL_ERR_RANGE;
    }
    c->cfg = *cfg;
    if (c->cfg.gyro_map) {
        c->cfg.estimate_bias = 1; // the MAP mode always carries the bias with its prior
    }
    c->map_d = NULL;
    c->data = *data;
    c->data.n_segments = nseg;
    c->init_model = cfg->use_initial ? cfg->initial : c->installed;
    // Detector geometry is never calibrated: keep the installed one.
    c->init_model.camera.width_px = c->installed.camera.width_px;
    c->init_model.camera.height_px = c->installed.camera.height_px;
    c->init_model.camera.pu_mm = c->installed.camera.pu_mm;
    c->init_model.camera.pv_mm = c->installed.camera.pv_mm;
    memcpy(c->q_sg0, c->init_model.q_sg, sizeof c->q_sg0);
    {
        double pa[7];
        double pb[7];
        starcal_camera_params_to_array(&c->init_model.camera.p, pa);
        starcal_camera_params_to_array(&c->installed.camera.p, pb);
        c->init_is_installed = same_values(pa, pb, 7u) ? 1u : 0u;
    }
    memset(&c->res, 0, sizeof c->res);
    for (uint32_t s = 0; s < STARCAL_CALIB_NSLOTS; ++s) {
        c->slot_to_lm[s] = -1;
    }
    c->n_lm = 0;
    // Segment reference frames, gyro rate per frame and the bias integral A_k.
    for (uint32_t s = 0; s < STARCAL_MAX_CALIB_SEGMENTS; ++s) {
        c->seg_ref[s] = 0;
    }
    for (uint32_t k = data->n_frames; k > 0; --k) {
        c->seg_ref[data->frames[k - 1].segment % STARCAL_MAX_CALIB_SEGMENTS] = k - 1;
    }
    for (uint32_t k = 0; k < data->n_frames; ++k) {
        c->w_k[k][0] = c->w_k[k][1] = c->w_k[k][2] = 0.0;
        if (cfg->method != STARCAL_CALIB_ACFCM) {
            continue;
        }
        double wsum[3] = {0.0, 0.0, 0.0};
        double nw = 0.0;
        for (int side = 0; side < 2; ++side) {
            const uint32_t a = (side == 0) ? (k > 0 ? k - 1 : k) : k;
            const uint32_t b = (side == 0) ? k : (k + 1 < data->n_frames ? k + 1 : k);
            if (a == b) {
                continue;
            }
            // C_{G_b G_a} = exp(-[ω Δt x]) in G (CONVENTIONS §2).
            double qa_c[4];
            double dq[4];
            double th[3];
            starcal_q_conj(data->frames[a].q_gk_g0, qa_c);
            starcal_q_mul(data->frames[b].q_gk_g0, qa_c, dq);
            starcal_q_log(dq, th);
            const double dt = (double)(data->frames[b].t_us - data->frames[a].t_us) * 1e-6;
            for (int i = 0; i < 3; ++i) {
                wsum[i] -= th[i] / dt;
            }
            nw += 1.0;
        }
        if (nw > 0.0) {
            for (int i = 0; i < 3; ++i) {
                c->w_k[k][i] = wsum[i] / nw;
            }
        }
        // A_k = A_{k-1} + (C_{G_0 G_{k-1}} + C_{G_0 G_k}) Δt / 2 (trapezoid).
        if (k == 0) {
            memset(c->a_k[0], 0, sizeof c->a_k[0]);
        } else {
            double m0[3][3];
            double m1[3][3];
            starcal_q_to_m3(data->frames[k - 1].q_gk_g0, m0);
            starcal_q_to_m3(data->frames[k].q_gk_g0, m1);
            const double dt = (double)(data->frames[k].t_us - data->frames[k - 1].t_us) * 1e-6;
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    c->a_k[k][i][j] = c->a_k[k - 1][i][j] + 0.5 * dt * (m0[j][i] + m1[j][i]);
                }
            }
        }
    }
    c->cursor = 0;
    c->cursor2 = 0;
    memset(c->post, 0, sizeof c->post);
    memset(c->prescreen_bad, 0, sizeof c->prescreen_bad);
    c->n_prescreen_bad = 0;
    c->phase = lab ? PH_LM : PH_INIT;
    if (lab) {
        const starcal_status_t st = build_problem(c);
        if (st != STARCAL_OK) {
            c->state = ST_IDLE;
            return st;
        }
    }
    c->state = ST_RUNNING;
    return STARCAL_OK;
}

/* ---- INIT sweep: per-frame attitude by Horn + Gauss–Newton, hand-eye mounting ------- */

enum { POST_SU = 0, POST_SV, POST_N, POST_REFIT_SS, POST_REFIT_N, POST_INST_SS, POST_INST_N,
       POST_FRAMES, POST_UNUSABLE, POST_HE0 };

static void init_frame(starcal_calib_t *c, uint32_t k)
{
    const starcal_calib_frame_t *fr = &c->data.frames[k];
    double s3[3][3] = {{0}};
    uint32_t used = 0;
    for (uint32_t i = fr->first_obs; i < fr->first_obs + fr->n_obs; ++i) {
        const starcal_calib_obs_t *o = &c->data.obs[i];
        double b[3];
        double r[3];
        if (starcal_camera_unproject(&c->init_model.camera, (double)o->u_px, (double)o->v_px,
                                     b) != STARCAL_OK ||
            star_dir(c, o, r) != STARCAL_OK) {
            continue;
        }
        for (int a = 0; a < 3; ++a) {
            for (int d = 0; d < 3; ++d) {
                s3[a][d] += r[a] * b[d];
            }
        }
        ++used;
    }
    double q[4] = {1.0, 0.0, 0.0, 0.0};
    c->inst_ss[k] = 0.0;
    c->inst_n[k] = 0;
    if (used >= 2 && horn_quat(CM3(s3), q) == STARCAL_OK) {
        refit_out_t ro;
        memset(&ro, 0, sizeof ro);
        refit_frame(c, &c->init_model.camera, k, q, REFIT_START_TOL_RAD, &ro);
        // Gross-outlier screen: drop the worst star image while it is further than
        // prescreen_px from the fit (its residual in the refit's last pass, within
        // REFIT_START_TOL_RAD of the final attitude) and refit (at most a third of the
        // frame).
        for (uint32_t round = 0; c->cfg.prescreen_px > 0.0 && round < used / 3u; ++round) {
            if (!(ro.worst_px > c->cfg.prescreen_px)) {
                break;
            }
            const uint32_t wi = ro.worst;
            c->prescreen_bad[wi >> 3] = (uint8_t)(c->prescreen_bad[wi >> 3] | (1u << (wi & 7u)));
            ++c->n_prescreen_bad;
            ro.ss = 0.0;
            ro.n = 0;
            refit_frame(c, &c->init_model.camera, k, q, REFIT_START_TOL_RAD, &ro);
        }
        // With the installed camera this is the post sweep's installed-camera refit of the
        // frame as long as the LM rejects none of its star images (post_frame).
        c->inst_ss[k] = ro.ss;
        c->inst_n[k] = ro.n;
    }
    memcpy(c->q_si[k], q, sizeof q);
}

// Hand-eye: log(C_{S_k S_r}) = C_SG log(C_{G_k G_r}); Horn on the axis pairs weighted
// by the rotation angle (sum of angle-weighted outer products kept in post[]).
static void handeye_add(starcal_calib_t *c, uint32_t k)
{
    const uint32_t ref = c->seg_ref[c->data.frames[k].segment];
    double qc[4];
    double dq_s[4];
    double dq_g[4];
    starcal_q_conj(c->q_si[ref], qc);
    starcal_q_mul(c->q_si[k], qc, dq_s);
    starcal_q_conj(c->data.frames[ref].q_gk_g0, qc);
    starcal_q_mul(c->data.frames[k].q_gk_g0, qc, dq_g);
    double ts[3];
    double tg[3];
    starcal_q_log(dq_s, ts);
    starcal_q_log(dq_g, tg);
    if (starcal_v3_norm(tg) < HANDEYE_MIN_ANGLE_RAD) {
        return;
    }
    for (int a = 0; a < 3; ++a) {
        for (int d = 0; d < 3; ++d) {
            c->post[POST_HE0 + 3 * a + d] += tg[a] * ts[d];
        }
    }
    c->post[POST_HE0 + 9] += 1.0;
}

static void handeye_solve(starcal_calib_t *c)
{
    if (c->post[POST_HE0 + 9] < 3.0) {
        return;
    }
    double s3[3][3];
    for (int a = 0; a < 3; ++a) {
        for (int d = 0; d < 3; ++d) {
            s3[a][d] = c->post[POST_HE0 + 3 * a + d];
        }
    }
    double q[4];
    if (horn_quat(CM3(s3), q) == STARCAL_OK) {
        starcal_q_canonical(q, c->q_sg0);
    }
}

/* ---- POST sweep: u/v RMS, refit RMS (new and installed), gyro-noise sandwich ------- */

static void post_frame(starcal_calib_t *c, uint32_t k, const prep_t *p)
{
    const starcal_calib_frame_t *fr = &c->data.frames[k];
    const starcal_calib_method_t m = c->cfg.method;
    const uint32_t n = c->n_lm;
    const int gyro = (m == STARCAL_CALIB_ACFCM && c->cfg.gyro_cov);
    double bk[STARCAL_MAX_LM_PARAMS][3];
    memset(bk, 0, sizeof bk);
    fcache_t fcl;
    fcl.gen = 0;
    fcl.stamp = 0;
    fcl.k = 0;
    fcl.per_frame = 0;
    uint32_t used = 0;
    // ACFCM with one chain per frame (no row time): the star images are evaluated in the
    // factored form; the gyro term and the refit's first Gauss–Newton step come from
    // per-frame sums (see post_fused_frame).
    const int fused = (m == STARCAL_CALIB_ACFCM && c->cfg.row_time_s == 0.0) ? 1 : 0;
    double s_pv[7][3] = {{0.0}}; // Σ jpᵀ jv (whitened)
    double s_vv[3][3] = {{0.0}}; // Σ jvᵀ jv
    double s_vr[3] = {0.0};      // Σ jvᵀ r
    double s_rr = 0.0;           // Σ |r|²
    for (uint32_t i = fr->first_obs; i < fr->first_obs + fr->n_obs; ++i) {
        if (obs_rejected(c, i)) {
            continue;
        }
        double r[2];
        double js[2][STARCAL_CALIB_NSLOTS];
        double je[2][3];
        double jl[2][3];
        starcal_status_t st = 1;
        if (fused) {
            chain_t local;
            const chain_t *ch = NULL;
            double jp[2][7];
            double jv[2][3];
            st = acfcm_star(c, p, 1u, &fcl, i, r, gyro ? jp : NULL, jv, &local, &ch);
            if (st == STARCAL_OK) {
                // Each sum takes row 0's term, then row 1's (both rows per entry in one
                // load/store); S_vv is symmetric: its upper triangle, mirrored below.
                for (int q = 0; gyro && q < 7; ++q) {
                    for (int e = 0; e < 3; ++e) {
                        s_pv[q][e] = s_pv[q][e] + jp[0][q] * jv[0][e] + jp[1][q] * jv[1][e];
                    }
                }
                for (int e = 0; e < 3; ++e) {
                    for (int f = e; f < 3; ++f) {
                        s_vv[e][f] = s_vv[e][f] + jv[0][e] * jv[0][f] + jv[1][e] * jv[1][f];
                    }
                    s_vr[e] = s_vr[e] + jv[0][e] * r[0] + jv[1][e] * r[1];
                }
                s_rr += r[0] * r[0] + r[1] * r[1];
            }
        } else if (m == STARCAL_CALIB_ACFCM) {
            st = acfcm_obs(c, p, 1u, &fcl, i, r, gyro ? js : NULL, gyro ? je : NULL);
        } else if (m == STARCAL_CALIB_LAB) {
            st = lab_obs(c, p, i, r, NULL);
        } else if (m == STARCAL_CALIB_BA) {
            st = ba_obs(c, p, i, c->q_si[k], r, NULL, jl);
        }
        if (st != STARCAL_OK) {
            // Not imaged at the solution (e.g. a misidentified star behind the sensor):
            // it never entered the fit; count it with the rejected outliers.
            c->post[POST_UNUSABLE] += 1.0;
            continue;
        }
        ++used;
        const double sg = c->cfg.centroid_sigma_px;
        c->post[POST_SU] += r[0] * r[0] * sg * sg;
        c->post[POST_SV] += r[1] * r[1] * sg * sg;
        c->post[POST_N] += 1.0;
        if (gyro && !fused) {
            for (uint32_t a = 0; a < n; ++a) {
                const uint32_t sl = c->lm_to_slot[a];
                for (int d = 0; d < 3; ++d) {
                    bk[a][d] += js[0][sl] * je[0][d] + js[1][sl] * je[1][d];
                }
            }
        }
    }
    if (used > 0 || m == STARCAL_CALIB_IAICM) {
        c->post[POST_FRAMES] += 1.0;
    }
    for (int e = 0; e < 3; ++e) {
        for (int f = 0; f < e; ++f) {
            s_vv[e][f] = s_vv[f][e];
        }
    }
    const int fused_ok = (fused && used > 0 && fcl.gen == 1u && fcl.k == k && fcl.per_frame) ? 1 : 0;
    if (fused_ok && gyro) {
        // Σ_i jsᵀ je with js = [jp | jv B] and je = jv M (acfcm_obs):
        // intrinsic column q: (S_pv M)[q], chain column b: (Bᵀ S_vv M)[b].
        const chain_t *ch = &fcl.ch;
        double t[3][3];
        starcal_m3_mul(CM3(s_vv), CM3(ch->mm), t);
        const uint32_t seg = fr->segment;
        for (uint32_t a = 0; a < n; ++a) {
            const uint32_t sl = c->lm_to_slot[a];
            const int col = chain_col(sl, seg);
            for (int d = 0; d < 3; ++d) {
                double v = 0.0;
                for (int e = 0; e < 3; ++e) {
                    if (sl < 7u) {
                        v += s_pv[sl][e] * ch->mm[e][d];
                    } else if (col >= 0) {
                        v += ch->b[e][col] * t[e][d];
                    }
                }
                bk[a][d] = v;
            }
        }
    }
    if (m != STARCAL_CALIB_LAB) {
        // Attitude refit with the new camera (BA: from its own attitude; ACFCM: from the
        // gyro-propagated one) and with the installed camera.
        double q[4];
        if (m == STARCAL_CALIB_ACFCM) {
            const uint32_t ref = c->seg_ref[fr->segment];
            double dq[4];
            double qc[4];
            double qsg[4];
            double qsgc[4];
            double t[4];
            double t2[4];
            starcal_q_conj(c->data.frames[ref].q_gk_g0, qc);
            starcal_q_mul(fr->q_gk_g0, qc, dq);
            starcal_q_from_m3(CM3(p->c_sg), qsg);
            starcal_q_conj(qsg, qsgc);
            double qri[4];
            starcal_q_from_m3(CM3(p->c_sri[fr->segment]), qri);
            starcal_q_mul(qsg, dq, t);
            starcal_q_mul(t, qsgc, t2);
            starcal_q_mul(t2, qri, q);
            if (fcl.gen == 1u && fcl.k == k && fcl.per_frame) {
                // The model's own attitude of the frame (bias and time offset applied):
                // the refit's minimum is the same, reached in fewer steps.
                starcal_q_from_m3(CM3(fcl.ch.ck), q);
            }
        } else {
            memcpy(q, c->q_si[k], sizeof q);
        }
        refit_out_t ro;
        memset(&ro, 0, sizeof ro);
        if (fused_ok && used >= 2) {
            // First Gauss–Newton step of the refit from the model's attitude C (q above):
            // its Jacobian -∂r/∂s [s x] is jv and its residual r (σ_c-whitened, so in px
            // H = σ² S_vv, g = σ² S_vr, SS = σ² S_rr), as in refit_frame.
            const double sg2 = c->cfg.centroid_sigma_px * c->cfg.centroid_sigma_px;
            double hh[9];
            for (int a = 0; a < 3; ++a) {
                for (int b = 0; b < 3; ++b) {
                    hh[a * 3 + b] = s_vv[a][b];
                }
            }
            double d[3] = {0.0, 0.0, 0.0};
            const double mg[3] = {-s_vr[0], -s_vr[1], -s_vr[2]};
            int ok = (starcal_mat_cholesky(3, hh) == STARCAL_OK) ? 1 : 0;
            if (ok) {
                starcal_mat_chol_solve(3, hh, mg, d);
                ok = finite3(d);
            }
            if (ok && starcal_v3_norm(d) < REFIT_START_TOL_RAD) {
                ro.ss = sg2 * fmax(s_rr + s_vr[0] * d[0] + s_vr[1] * d[1] + s_vr[2] * d[2], 0.0);
                ro.n = used;
            } else if (ok) {
                double dq[4];
                double qn[4];
                starcal_q_exp(d, dq);
                starcal_q_mul(dq, q, qn);
                if (starcal_q_normalize(qn, q) == STARCAL_OK) {
                    refit_frame(c, &p->cam, k, q, REFIT_START_TOL_RAD, &ro);
                }
            }
        } else {
            refit_frame(c, &p->cam, k, q, REFIT_START_TOL_RAD, &ro);
        }
        c->post[POST_REFIT_SS] += ro.ss;
        c->post[POST_REFIT_N] += (double)ro.n;
        memset(&ro, 0, sizeof ro);
        int reuse = (c->init_is_installed && c->inst_n[k] > 0u) ? 1 : 0;
        for (uint32_t i = fr->first_obs; reuse && i < fr->first_obs + fr->n_obs; ++i) {
            reuse = (m == STARCAL_CALIB_IAICM) ? !starcal_lm_block_rejected(&c->lm, k)
                                                : !starcal_lm_block_rejected(&c->lm, i);
        }
        if (reuse) {
            // Same camera, start and star images as the INIT sweep's refit: its result.
            ro.ss = c->inst_ss[k];
            ro.n = c->inst_n[k];
        } else {
            // From the frame's INIT attitude (BA: its final one; the refit's minimum does
            // not depend on the start).
            double qi[4];
            memcpy(qi, c->q_si[k], sizeof qi);
            refit_frame(c, &c->installed.camera, k, qi, REFIT_START_TOL_RAD, &ro);
        }
        c->post[POST_INST_SS] += ro.ss;
        c->post[POST_INST_N] += (double)ro.n;
    }
    if (!gyro) {
        return;
    }
    // Random walk of e_k within the segment (see header): with P the prefix sum of B,
    // accumulate S = Σ Δt, Q = Σ P_{k-1} Δt, R = Σ P_{k-1} P_{k-1}ᵀ Δt; at the segment's
    // end M += ARW² (T Tᵀ S − T Qᵀ − Q Tᵀ + R) with T = P_end. Bias: D += B_k A_k.
    const uint32_t ref = c->seg_ref[fr->segment];
    if (k != ref) {
        const double dt = (double)(fr->t_us - c->data.frames[k - 1].t_us) * 1e-6;
        c->gyro_sdt += dt;
        for (uint32_t a = 0; a < n; ++a) {
            for (int d = 0; d < 3; ++d) {
                c->gyro_q[a][d] += c->gyro_p[a][d] * dt;
            }
            for (uint32_t b = 0; b < n; ++b) {
                c->gyro_r[a][b] += dt * (c->gyro_p[a][0] * c->gyro_p[b][0] +
                                         c->gyro_p[a][1] * c->gyro_p[b][1] +
                                         c->gyro_p[a][2] * c->gyro_p[b][2]);
            }
        }
    }
    double cr[3][3];
    double ad[3][3];
    double arel[3][3];
    starcal_q_to_m3(c->data.frames[ref].q_gk_g0, cr);
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            ad[a][b] = c->a_k[k][a][b] - c->a_k[ref][a][b];
        }
    }
    starcal_m3_mul(CM3(cr), CM3(ad), arel);
    for (uint32_t a = 0; a < n; ++a) {
        for (int d = 0; d < 3; ++d) {
            c->gyro_p[a][d] += bk[a][d];
            c->gyro_d[a][d] += bk[a][0] * arel[0][d] + bk[a][1] * arel[1][d] + bk[a][2] * arel[2][d];
        }
    }
    const int seg_end = (k + 1 == c->data.n_frames) || (c->data.frames[k + 1].segment != fr->segment);
    if (seg_end) {
        const double arw2 = c->cfg.gyro_arw_rad_rts * c->cfg.gyro_arw_rad_rts;
        // Accumulated into gyro_b as an n x n matrix would not fit: keep M in mwork.
        double *mm = c->mwork;
        for (uint32_t a = 0; a < n; ++a) {
            for (uint32_t b = 0; b < n; ++b) {
                double tt = 0.0;
                double tq = 0.0;
                double qt = 0.0;
                for (int d = 0; d < 3; ++d) {
                    tt += c->gyro_p[a][d] * c->gyro_p[b][d];
                    tq += c->gyro_p[a][d] * c->gyro_q[b][d];
                    qt += c->gyro_q[a][d] * c->gyro_p[b][d];
                }
                mm[a * n + b] += arw2 * (tt * c->gyro_sdt - tq - qt + c->gyro_r[a][b]);
            }
        }
        memset(c->gyro_p, 0, sizeof c->gyro_p);
        memset(c->gyro_q, 0, sizeof c->gyro_q);
        memset(c->gyro_r, 0, sizeof c->gyro_r);
        c->gyro_sdt = 0.0;
    }
}

/* ---- result ------------------------------------------------------------------------ */

/* ---- gyro-noise-aware MAP mode (issue #11; solver in acfn.c) ------------------------ */

static starcal_status_t map_frame(void *user, uint32_t k, starcal_acfn_frame_t *out)
{
    const starcal_calib_t *c = (const starcal_calib_t *)user;
    const starcal_calib_frame_t *fr = &c->data.frames[k];
    out->first_obs = fr->first_obs;
    out->n_obs = fr->n_obs;
    out->anchor = (c->seg_ref[fr->segment] == k) ? 1u : 0u;
    out->linked = 0;
    out->q = 0.0;
    if (k > 0 && c->data.frames[k - 1u].segment == fr->segment) {
        // Random-walk variance per axis over the interval: q_k = ARW² Δt_k.
        const double dt = (double)(fr->t_us - c->data.frames[k - 1u].t_us) * 1e-6;
        out->linked = 1;
        out->q = c->cfg.gyro_arw_rad_rts * c->cfg.gyro_arw_rad_rts * dt;
    }
    return STARCAL_OK;
}

static starcal_status_t map_eval(void *user, uint32_t i, uint32_t k, const double *x,
                                 const double delta[3], int want_j, double r[2],
                                 double jx[2][STARCAL_LM_NMAX], double jd[2][3])
{
    starcal_calib_t *c = (starcal_calib_t *)user;
    (void)k;
    if ((((unsigned)c->prescreen_bad[i >> 3] >> (i & 7u)) & 1u) || starcal_lm_block_rejected(&c->lm, i)) {
        return 1;
    }
    prep_t *pc = (prep_t *)(void *)c->prep_store;
    if (c->prep_gen == 0 || !same_values(c->prep_x, x, c->n_lm)) {
        prepare(c, x, pc);
        memcpy(c->prep_x, x, sizeof(double) * c->n_lm);
        c->prep_gen = (c->prep_gen == UINT32_MAX) ? 1u : c->prep_gen + 1u;
    }
    fcache_t *fc = (fcache_t *)(void *)c->fcache_store;
    // Bitwise identity is the cache key on purpose: a -0.0/+0.0 or NaN-payload mismatch
    // only forces a recompute, never a stale value.
    // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c)
    if (memcmp(c->map_dcache, delta, sizeof c->map_dcache) != 0) {
        fc->gen = 0;
        memcpy(c->map_dcache, delta, sizeof c->map_dcache);
    }
    c->map_d = delta;
    double js[2][STARCAL_CALIB_NSLOTS];
    double je[2][3];
    const starcal_status_t st = acfcm_obs(c, pc, c->prep_gen, fc, i, r, want_j ? js : NULL, je);
    c->map_d = NULL;
    if (st != STARCAL_OK) {
        return st;
    }
    if (want_j) {
        // ∂r/∂δ = ∂r/∂e J_l(e), e = A b + δ (left Jacobian of SO(3)).
        double jl[3][3];
        so3_jl(fc->ev, jl);
        for (int a = 0; a < 2; ++a) {
            for (uint32_t q = 0; q < c->n_lm; ++q) {
                jx[a][q] = js[a][c->lm_to_slot[q]];
            }
            for (int b = 0; b < 3; ++b) {
                jd[a][b] = je[a][0] * jl[0][b] + je[a][1] * jl[1][b] + je[a][2] * jl[2][b];
            }
        }
    }
    return STARCAL_OK;
}

// The solve whose result the post phase and the result use.
static const starcal_lm_result_t *solve_result(const starcal_calib_t *c)
{
    return c->cfg.gyro_map ? starcal_acfn_result(&c->acfn) : starcal_lm_result(&c->lm);
}

static double slot_cov(const starcal_calib_t *c, const double cov[STARCAL_LM_NMAX][STARCAL_LM_NMAX],
                       uint32_t sa, uint32_t sb)
{
    const int32_t a = c->slot_to_lm[sa];
    const int32_t b = c->slot_to_lm[sb];
    if (a < 0 || b < 0) {
        return 0.0;
    }
    return cov[a][b];
}

// Distortion displacement at the detector corners: value (max |d|) and 1σ (max over
// corners of sqrt(var_u + var_v)) from the covariance of (q1, q2, p1, p2).
static void corner_distortion(const starcal_calib_t *c, const starcal_camera_t *cam,
                              const double cov[STARCAL_LM_NMAX][STARCAL_LM_NMAX], double *mag,
                              double *sig)
{
    const double w = (double)cam->width_px - 1.0;
    const double h = (double)cam->height_px - 1.0;
    const double cu[4] = {0.0, w, 0.0, w};
    const double cv[4] = {0.0, 0.0, h, h};
    *mag = 0.0;
    *sig = 0.0;
    for (int k = 0; k < 4; ++k) {
        const double xb = (cu[k] - cam->p.cx) * cam->pu_mm;
        const double yb = (cv[k] - cam->p.cy) * cam->pv_mm;
        const double r2 = xb * xb + yb * yb;
        const double au[4] = {xb * r2 / cam->pu_mm, xb * r2 * r2 / cam->pu_mm,
                              (r2 + 2.0 * xb * xb) / cam->pu_mm, 2.0 * xb * yb / cam->pu_mm};
        const double av[4] = {yb * r2 / cam->pv_mm, yb * r2 * r2 / cam->pv_mm,
                              2.0 * xb * yb / cam->pv_mm, (r2 + 2.0 * yb * yb) / cam->pv_mm};
        const double dv[4] = {cam->p.q1, cam->p.q2, cam->p.p1, cam->p.p2};
        double du = 0.0;
        double dvv = 0.0;
        double varu = 0.0;
        double varv = 0.0;
        for (uint32_t a = 0; a < 4; ++a) {
            du += au[a] * dv[a];
            dvv += av[a] * dv[a];
            for (uint32_t b = 0; b < 4; ++b) {
                const double cab = slot_cov(c, cov, 3u + a, 3u + b);
                varu += au[a] * cab * au[b];
                varv += av[a] * cab * av[b];
            }
        }
        const double m = sqrt(du * du + dvv * dvv);
        const double s = sqrt(fmax(varu, 0.0) + fmax(varv, 0.0));
        if (m > *mag) {
            *mag = m;
        }
        if (s > *sig) {
            *sig = s;
        }
    }
}

// Principal extents of the gyro-measured rotation vectors log(C_{G_k G_r}) (including
// the reference frame's zero vector), descending.
static void rotation_extent(const starcal_calib_t *c, double ext[3])
{
    double s[9] = {0};
    for (uint32_t k = 0; k < c->data.n_frames; ++k) {
        const uint32_t ref = c->seg_ref[c->data.frames[k].segment];
        double qc[4];
        double dq[4];
        double th[3];
        starcal_q_conj(c->data.frames[ref].q_gk_g0, qc);
        starcal_q_mul(c->data.frames[k].q_gk_g0, qc, dq);
        starcal_q_log(dq, th);
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
                s[a * 3 + b] += th[a] * th[b];
            }
        }
    }
    double ev[3];
    double vec[9];
    ext[0] = ext[1] = ext[2] = 0.0;
    const starcal_status_t st = starcal_mat_sym_eig(3, s, ev, vec);
    if (st != STARCAL_OK && st != STARCAL_ERR_MATH_NOT_CONVERGED) {
        return;
    }
    for (int e = 0; e < 3; ++e) {
        double lo = 0.0;
        double hi = 0.0;
        for (uint32_t k = 0; k < c->data.n_frames; ++k) {
            const uint32_t ref = c->seg_ref[c->data.frames[k].segment];
            double qc[4];
            double dq[4];
            double th[3];
            starcal_q_conj(c->data.frames[ref].q_gk_g0, qc);
            starcal_q_mul(c->data.frames[k].q_gk_g0, qc, dq);
            starcal_q_log(dq, th);
            const double pr = th[0] * vec[0 * 3 + e] + th[1] * vec[1 * 3 + e] + th[2] * vec[2 * 3 + e];
            lo = fmin(lo, pr);
            hi = fmax(hi, pr);
        }
        ext[2 - e] = hi - lo;
    }
}

static void build_result(starcal_calib_t *c)
{
    starcal_calib_result_t *r = &c->res;
    const starcal_lm_result_t *lr = solve_result(c);
    const starcal_lm_result_t *lr_plain = starcal_lm_result(&c->lm);
    const starcal_calib_config_t *g = &c->cfg;
    r->method = g->method;
    r->mounting_mode = (g->method == STARCAL_CALIB_ACFCM || g->method == STARCAL_CALIB_LAB)
                           ? g->mounting_mode
                           : STARCAL_CALIB_MOUNT_FIXED;
    if (lr == NULL) {
        r->status = STARCAL_CALIB_FAILED;
        r->flags = STARCAL_CALIB_F_NOT_CONVERGED;
        r->accepted = 0;
        return;
    }
    r->lm_stop = lr->stop;
    switch (lr->stop) {
    case STARCAL_LM_STOP_GRADIENT:
    case STARCAL_LM_STOP_STEP:
    case STARCAL_LM_STOP_COST:
        r->status = STARCAL_CALIB_CONVERGED;
        break;
    case STARCAL_LM_STOP_MAX_ITER:
        r->status = STARCAL_CALIB_MAX_ITERATIONS;
        break;
    case STARCAL_LM_STOP_DIVERGED:
        r->status = STARCAL_CALIB_DIVERGED;
        break;
    case STARCAL_LM_STOP_NONE:
    case STARCAL_LM_STOP_FAILED:
    default:
        r->status = STARCAL_CALIB_FAILED;
        break;
    }
    prep_t p;
    prepare(c, lr->x, &p);
    r->camera = p.cam;
    // Covariance: the LM's plus, for ACFCM, the gyro sandwich H⁻¹ M H⁻¹ (H unit-weight).
    double(*s_cov)[STARCAL_LM_NMAX] = c->scr_cov;
    const uint32_t n = c->n_lm;
    memcpy(s_cov, lr->cov, sizeof c->scr_cov);
    r->gyro_cov_included = 0;
    if (g->gyro_map) {
        // The MAP covariance is marginal over the corrections: gyro noise included.
        r->gyro_cov_included = 1;
        r->gyro_map = 1;
        const starcal_acfn_stats_t *gs = starcal_acfn_stats(&c->acfn);
        if (gs != NULL) {
            r->residual_chi2_dof = gs->residual_chi2_dof;
            r->increment_chi2_dof = gs->increment_chi2_dof;
            // Only the high side is a test: where the data cannot resolve the increments
            // the posterior shrinks them, so values far below 1 are normal (docs/methods.md).
            r->gyro_noise_mismatch =
                (gs->links > 0 && gs->increment_chi2_dof > g->gyro_mismatch_ratio) ? 1u : 0u;
        }
    } else if (g->method == STARCAL_CALIB_ACFCM && g->gyro_cov) {
        const double bs2 = g->estimate_bias ? 0.0 : g->gyro_bias_sigma_rad_s * g->gyro_bias_sigma_rad_s;
        double *mm = c->mwork;
        for (uint32_t a = 0; a < n; ++a) {
            for (uint32_t b = 0; b < n; ++b) {
                double v = 0.0;
                for (int d = 0; d < 3; ++d) {
                    v += c->gyro_d[a][d] * c->gyro_d[b][d];
                }
                mm[a * n + b] += bs2 * v;
            }
        }
        double *hl = c->scr_a;
        for (uint32_t a = 0; a < n; ++a) {
            for (uint32_t b = 0; b < n; ++b) {
                hl[a * n + b] = lr->h[a][b];
            }
        }
        if (starcal_mat_cholesky(n, hl) == STARCAL_OK) {
            double *hinv = c->scr_b;
            starcal_mat_chol_inverse(n, hl, hinv);
            for (uint32_t a = 0; a < n; ++a) {
                for (uint32_t b = 0; b < n; ++b) {
                    double v = 0.0;
                    for (uint32_t e = 0; e < n; ++e) {
                        double t = 0.0;
                        for (uint32_t f = 0; f < n; ++f) {
                            t += mm[e * n + f] * hinv[f * n + b];
                        }
                        v += hinv[a * n + e] * t;
                    }
                    s_cov[a][b] += v;
                }
            }
            r->gyro_cov_included = 1;
        }
    }
    if (g->method == STARCAL_CALIB_ACFCM && !r->gyro_cov_included) {
        r->flags |= STARCAL_CALIB_F_GYRO_COV_EXCLUDED;
    }
    for (uint32_t i = 0; i < 7; ++i) {
        const int32_t a = c->slot_to_lm[i];
        r->sigma[i] = (a >= 0) ? sqrt(fmax(s_cov[a][a], 0.0)) : 0.0;
        r->sigma_plain[i] = (a >= 0) ? sqrt(fmax(lr->cov[a][a], 0.0)) : 0.0;
    }
    starcal_q_from_m3(CM3(p.c_sg), r->q_sg);
    starcal_q_canonical(r->q_sg, r->q_sg);
    for (uint32_t i = 0; i < 3; ++i) {
        const int32_t a = c->slot_to_lm[STARCAL_CALIB_SLOT_MOUNT + i];
        r->mounting_sigma_rad[i] = (a >= 0) ? sqrt(fmax(s_cov[a][a], 0.0)) : 0.0;
        const int32_t b = c->slot_to_lm[STARCAL_CALIB_SLOT_BIAS + i];
        r->gyro_bias_rad_s[i] = p.bias[i];
        r->gyro_bias_sigma_rad_s[i] = (b >= 0) ? sqrt(fmax(s_cov[b][b], 0.0)) : 0.0;
    }
    r->time_offset_s = p.dt;
    {
        const int32_t a = c->slot_to_lm[STARCAL_CALIB_SLOT_TIME];
        r->time_offset_sigma_s = (a >= 0) ? sqrt(fmax(s_cov[a][a], 0.0)) : 0.0;
    }
    if (g->method == STARCAL_CALIB_ACFCM) {
        for (uint32_t s = 0; s < c->data.n_segments; ++s) {
            starcal_q_from_m3(CM3(p.c_sri[s]), r->q_si_ref[s]);
            starcal_q_canonical(r->q_si_ref[s], r->q_si_ref[s]);
        }
    }
    r->lab_beta_gamma_rad[0] = p.sl[STARCAL_CALIB_SLOT_LAB_BETA];
    r->lab_beta_gamma_rad[1] = p.sl[STARCAL_CALIB_SLOT_LAB_GAMMA];
    if (g->method != STARCAL_CALIB_LAB && g->method != STARCAL_CALIB_ACFCM) {
        r->lab_beta_gamma_rad[0] = r->lab_beta_gamma_rad[1] = 0.0;
    }
    if (g->method == STARCAL_CALIB_ACFCM) {
        r->lab_beta_gamma_rad[0] = r->lab_beta_gamma_rad[1] = 0.0;
    }
    const double npost = c->post[POST_N];
    r->refit_rms_px = (c->post[POST_REFIT_N] > 0.0)
                          ? sqrt(c->post[POST_REFIT_SS] / c->post[POST_REFIT_N])
                          : 0.0;
    r->refit_rms_installed_px = (c->post[POST_INST_N] > 0.0)
                                    ? sqrt(c->post[POST_INST_SS] / c->post[POST_INST_N])
                                    : 0.0;
    if (g->method == STARCAL_CALIB_IAICM) {
        // Refit residual: split evenly (the refit sums both components).
        r->residual_rms_px[0] = r->refit_rms_px / sqrt(2.0);
        r->residual_rms_px[1] = r->refit_rms_px / sqrt(2.0);
        r->stars_used = (uint32_t)(c->post[POST_REFIT_N] + 0.5);
    } else {
        r->residual_rms_px[0] = (npost > 0.0) ? sqrt(c->post[POST_SU] / npost) : 0.0;
        r->residual_rms_px[1] = (npost > 0.0) ? sqrt(c->post[POST_SV] / npost) : 0.0;
        r->stars_used = (uint32_t)(npost + 0.5);
    }
    r->frames_used = (uint32_t)(c->post[POST_FRAMES] + 0.5);
    r->iterations = lr->iterations + ((g->gyro_map && lr_plain != NULL) ? lr_plain->iterations : 0u);
    r->outliers_rejected =
        ((lr_plain != NULL) ? lr_plain->blocks_rejected : 0u) + c->n_prescreen_bad + (uint32_t)(c->post[POST_UNUSABLE] + 0.5);
    r->condition_number = lr->condition_number;
    r->n_est = n;
    for (uint32_t a = 0; a < n; ++a) {
        r->est_slot[a] = c->lm_to_slot[a];
        for (uint32_t b = 0; b < n; ++b) {
            const double den = sqrt(s_cov[a][a] * s_cov[b][b]);
            r->correlation[a][b] = (den > 0.0) ? s_cov[a][b] / den : 0.0;
        }
    }
    /* ---- gates ---- */
    uint32_t f = r->flags;
    if (r->status != STARCAL_CALIB_CONVERGED) {
        f |= STARCAL_CALIB_F_NOT_CONVERGED;
    }
    const double rbound = g->residual_factor * g->centroid_sigma_px + g->residual_floor_px;
    if (r->residual_rms_px[0] > rbound || r->residual_rms_px[1] > rbound) {
        f |= STARCAL_CALIB_F_RESIDUAL_TOO_HIGH;
    }
    const double smax[3] = {g->sigma_pp_max_px, g->sigma_pp_max_px, g->sigma_f_max_mm};
    for (uint32_t i = 0; i < 3; ++i) {
        if (r->sigma[i] > smax[i]) {
            r->sigma_too_high_mask |= 1u << i;
        }
    }
    double dmag;
    double dsig;
    corner_distortion(c, &r->camera, (const double(*)[STARCAL_LM_NMAX])s_cov, &dmag, &dsig);
    r->dist_corner_sigma_px = dsig;
    if (dsig > g->dist_corner_max_px) {
        r->sigma_too_high_mask |= 1u << STARCAL_CALIB_DETAIL_DISTORTION;
    }
    if (r->sigma_too_high_mask != 0) {
        f |= STARCAL_CALIB_F_SIGMA_TOO_HIGH;
    }
    const starcal_camera_t *cam = &r->camera;
    if (!(cam->p.cx >= 0.0 && cam->p.cx <= (double)cam->width_px - 1.0)) {
        r->outside_limits_mask |= 1u << STARCAL_CALIB_SLOT_CX;
    }
    if (!(cam->p.cy >= 0.0 && cam->p.cy <= (double)cam->height_px - 1.0)) {
        r->outside_limits_mask |= 1u << STARCAL_CALIB_SLOT_CY;
    }
    const double f0 = c->init_model.camera.p.f_mm;
    if (!(cam->p.f_mm >= g->f_ratio_limits[0] * f0 && cam->p.f_mm <= g->f_ratio_limits[1] * f0)) {
        r->outside_limits_mask |= 1u << STARCAL_CALIB_SLOT_F;
    }
    if (!(dmag <= g->dist_limit_px)) {
        r->outside_limits_mask |= 1u << STARCAL_CALIB_DETAIL_DISTORTION;
    }
    if (r->outside_limits_mask != 0) {
        f |= STARCAL_CALIB_F_OUTSIDE_LIMITS;
    }
    if (!(lr->condition_number <= g->cond_max)) {
        f |= STARCAL_CALIB_F_WEAKLY_OBSERVABLE;
        r->weak_slot = c->lm_to_slot[lr->weakest_param];
    }
    if (g->method == STARCAL_CALIB_ACFCM) {
        rotation_extent(c, r->rotation_extent_rad);
        if (r->rotation_extent_rad[1] < g->min_rotation_rad) {
            f |= STARCAL_CALIB_F_INSUFFICIENT_ROTATION;
            if (g->mounting_mode != STARCAL_CALIB_MOUNT_FIXED) {
                f |= STARCAL_CALIB_F_MOUNTING_UNOBSERVABLE;
            }
        }
    }
    // An improvement must exceed the numerical spread of two refits of one camera (the
    // refit RMS of a re-calibration on the same data differs from the installed camera's
    // by ~1e-8 relative, either way): STARCAL_CALIB_IMPROVEMENT_MIN_REL.
    if (g->method != STARCAL_CALIB_LAB &&
        !(r->refit_rms_px < r->refit_rms_installed_px * (1.0 - STARCAL_CALIB_IMPROVEMENT_MIN_REL))) {
        f |= STARCAL_CALIB_F_NO_IMPROVEMENT;
    }
    if (r->outliers_rejected > 0) {
        f |= STARCAL_CALIB_F_OUTLIERS_REJECTED;
    }
    r->flags = f;
    r->accepted = ((f & STARCAL_CALIB_GATING_FLAGS) == 0) ? 1u : 0u;
}

/* ---- step --------------------------------------------------------------------------- */

// The MAP start and the post phase stay out of starcal_calib_step's frame: their locals
// (a problem copy, the prepared camera, the result build) would otherwise sit under the
// MAP stage's deep call path (scripts/stack_bound.py, issue #10's 8 KiB bound).
#if defined(__GNUC__) || defined(__clang__)
#define CALIB_NOINLINE __attribute__((noinline))
#else
#define CALIB_NOINLINE
#endif

// Enter PH_POST: per-frame statistics and the gyro-consistency sums start from zero.
static void begin_post(starcal_calib_t *c)
{
    c->phase = PH_POST;
    c->cursor = 0;
    memset(c->post, 0, sizeof c->post);
    memset(c->gyro_p, 0, sizeof c->gyro_p);
    memset(c->gyro_q, 0, sizeof c->gyro_q);
    memset(c->gyro_r, 0, sizeof c->gyro_r);
    memset(c->gyro_d, 0, sizeof c->gyro_d);
    memset(c->mwork, 0, sizeof c->mwork);
    c->gyro_sdt = 0.0;
}

// MAP refinement from the plain solution, with its rejected star images.
static CALIB_NOINLINE starcal_status_t map_begin(starcal_calib_t *c)
{
    starcal_lm_problem_t mp = c->lm.prob;
    const starcal_lm_result_t *pl = starcal_lm_result(&c->lm);
    for (uint32_t q = 0; q < mp.n_params; ++q) {
        mp.param[q].x0 = pl->x[q];
    }
    starcal_acfn_options_t mo;
    starcal_acfn_options_default(&mo);
    mo.sigma2_fixed = c->cfg.gyro_map_sigma2;
    return starcal_acfn_init(&c->acfn, &mo, &mp, c->data.n_frames);
}

// PH_POST: per-frame residual statistics within the budget, then the result.
static CALIB_NOINLINE starcal_status_t post_step(starcal_calib_t *c, uint32_t budget)
{
    const starcal_lm_result_t *lr = solve_result(c);
    prep_t p;
    prepare(c, lr->x, &p);
    while (c->cursor < c->data.n_frames && budget > 0) {
        const uint32_t k = c->cursor++;
        post_frame(c, k, &p);
        const uint32_t cost = (uint32_t)c->data.frames[k].n_obs * (2u * REFIT_ITERS + 1u) + 1u;
        budget = (cost >= budget) ? 0u : budget - cost;
    }
    if (c->cursor < c->data.n_frames) {
        return STARCAL_IN_PROGRESS;
    }
    build_result(c);
    c->state = ST_DONE;
    c->cursor2 = 1; // result not yet consumed by accept
    return STARCAL_OK;
}

starcal_status_t starcal_calib_step(starcal_calib_t *c, uint32_t max_obs)
{
    if (c == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (max_obs == 0) {
        return STARCAL_ERR_RANGE;
    }
    if (c->state != ST_RUNNING) {
        return STARCAL_ERR_STATE;
    }
    uint32_t budget = max_obs;
    if (c->phase == PH_INIT) {
        while (c->cursor < c->data.n_frames && budget > 0) {
            const uint32_t k = c->cursor++;
            init_frame(c, k);
            const uint32_t cost = (uint32_t)c->data.frames[k].n_obs * REFIT_ITERS + 1u;
            budget = (cost >= budget) ? 0u : budget - cost;
        }
        if (c->cursor < c->data.n_frames) {
            return STARCAL_IN_PROGRESS;
        }
        if (c->cfg.method == STARCAL_CALIB_ACFCM) {
            for (uint32_t s = 0; s < c->data.n_segments; ++s) {
                memcpy(c->q_si_ref0[s], c->q_si[c->seg_ref[s]], sizeof c->q_si_ref0[s]);
            }
            if (c->cfg.mounting_mode == STARCAL_CALIB_MOUNT_ESTIMATE) {
                memset(c->post, 0, sizeof c->post);
                for (uint32_t k = 0; k < c->data.n_frames; ++k) {
                    handeye_add(c, k);
                }
                handeye_solve(c);
                memset(c->post, 0, sizeof c->post);
            }
        }
        const starcal_status_t st = build_problem(c);
        if (st != STARCAL_OK) {
            c->state = ST_IDLE;
            return st;
        }
        c->phase = PH_LM;
        if (budget == 0) {
            return STARCAL_IN_PROGRESS;
        }
    }
    if (c->phase == PH_LM) {
        const starcal_status_t st = starcal_lm_step(&c->lm, calib_eval, c, budget);
        if (st == STARCAL_IN_PROGRESS) {
            return st;
        }
        if (st < 0 && starcal_lm_result(&c->lm) == NULL) {
            c->state = ST_IDLE;
            return st;
        }
        if (c->cfg.gyro_map) {
            const starcal_status_t ms = map_begin(c);
            if (ms != STARCAL_OK) {
                c->state = ST_IDLE;
                return ms;
            }
            c->phase = PH_MAP;
            return STARCAL_IN_PROGRESS;
        }
        begin_post(c);
        return STARCAL_IN_PROGRESS;
    }
    if (c->phase == PH_MAP) {
        const starcal_status_t st = starcal_acfn_step(&c->acfn, map_frame, map_eval, c, budget);
        if (st == STARCAL_IN_PROGRESS) {
            return st;
        }
        if (st < 0 && starcal_acfn_result(&c->acfn) == NULL) {
            c->state = ST_IDLE;
            return st;
        }
        begin_post(c);
        c->prep_gen = 0;
        ((fcache_t *)(void *)c->fcache_store)->gen = 0;
        return STARCAL_IN_PROGRESS;
    }
    return post_step(c, budget);
}

starcal_status_t starcal_calib_abort(starcal_calib_t *c)
{
    if (c == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (c->state != ST_RUNNING) {
        return STARCAL_ERR_STATE;
    }
    c->state = ST_IDLE;
    return STARCAL_OK;
}

starcal_status_t starcal_calib_result(const starcal_calib_t *c, starcal_calib_result_t *out)
{
    if (c == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (c->state != ST_DONE) {
        return STARCAL_ERR_CALIB_NOT_READY;
    }
    *out = c->res;
    return STARCAL_OK;
}

starcal_status_t starcal_calib_accept(starcal_calib_t *c)
{
    if (c == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (c->state != ST_DONE || c->cursor2 != 1) {
        return STARCAL_ERR_CALIB_NOT_READY;
    }
    if (!c->res.accepted) {
        return STARCAL_ERR_CALIB_REJECTED;
    }
    c->previous = c->installed;
    c->has_previous = 1;
    c->installed.camera = c->res.camera;
    if (c->res.method == STARCAL_CALIB_ACFCM || c->res.method == STARCAL_CALIB_LAB) {
        memcpy(c->installed.q_sg, c->res.q_sg, sizeof c->installed.q_sg);
    }
    c->cursor2 = 2;
    return STARCAL_OK;
}

starcal_status_t starcal_calib_restore(starcal_calib_t *c, starcal_calib_restore_which_t which)
{
    if (c == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (c->state == ST_RUNNING) {
        return STARCAL_ERR_STATE;
    }
    if (which == STARCAL_CALIB_RESTORE_FACTORY) {
        c->installed = c->factory;
        return STARCAL_OK;
    }
    if (which != STARCAL_CALIB_RESTORE_PREVIOUS) {
        return STARCAL_ERR_RANGE;
    }
    if (!c->has_previous) {
        return STARCAL_ERR_CALIB_NOT_READY;
    }
    const starcal_calib_model_t t = c->installed;
    c->installed = c->previous;
    c->previous = t;
    return STARCAL_OK;
}

starcal_status_t starcal_calib_installed(const starcal_calib_t *c, starcal_calib_model_t *out)
{
    if (c == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    *out = c->installed;
    return STARCAL_OK;
}

/* ---- blob --------------------------------------------------------------------------- */

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), bitwise.
static uint32_t crc32_ieee(const uint8_t *p, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        crc ^= p[i];
        for (int b = 0; b < 8; ++b) {
            const uint32_t mask = (uint32_t)(-(int32_t)(crc & 1u));
            crc = (crc >> 1) ^ (0xEDB88320u & mask);
        }
    }
    return ~crc;
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

static uint32_t get_u32(const uint8_t *p)
{
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
        v |= (uint32_t)p[i] << (8 * i);
    }
    return v;
}

static void put_f64(uint8_t *p, double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    for (int i = 0; i < 8; ++i) {
        p[i] = (uint8_t)(u >> (8 * i));
    }
}

static double get_f64(const uint8_t *p)
{
    uint64_t u = 0;
    for (int i = 0; i < 8; ++i) {
        u |= (uint64_t)p[i] << (8 * i);
    }
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

starcal_status_t starcal_calib_save(const starcal_calib_t *c, uint8_t *buf, size_t cap,
                                    size_t *len)
{
    if (c == NULL || buf == NULL || len == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (cap < STARCAL_CALIB_BLOB_SIZE) {
        return STARCAL_ERR_CAPACITY;
    }
    const starcal_calib_model_t *m = &c->installed;
    uint8_t *p = buf;
    put_u32(p, BLOB_MAGIC);
    put_u32(p + 4, BLOB_VERSION);
    put_u32(p + 8, m->camera.width_px);
    put_u32(p + 12, m->camera.height_px);
    put_f64(p + 16, m->camera.pu_mm);
    put_f64(p + 24, m->camera.pv_mm);
    double a[7];
    starcal_camera_params_to_array(&m->camera.p, a);
    for (int i = 0; i < 7; ++i) {
        put_f64(p + 32 + 8 * (size_t)i, a[i]);
    }
    for (int i = 0; i < 4; ++i) {
        put_f64(p + 88 + 8 * (size_t)i, m->q_sg[i]);
    }
    put_u32(p + 120, crc32_ieee(p, 120));
    *len = STARCAL_CALIB_BLOB_SIZE;
    return STARCAL_OK;
}

starcal_status_t starcal_calib_load(starcal_calib_t *c, const uint8_t *buf, size_t len)
{
    if (c == NULL || buf == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (c->state == ST_RUNNING) {
        return STARCAL_ERR_STATE;
    }
    if (len != STARCAL_CALIB_BLOB_SIZE || get_u32(buf) != BLOB_MAGIC ||
        get_u32(buf + 4) != BLOB_VERSION || get_u32(buf + 120) != crc32_ieee(buf, 120)) {
        return STARCAL_ERR_CALIB_BLOB;
    }
    starcal_calib_model_t m;
    m.camera.width_px = get_u32(buf + 8);
    m.camera.height_px = get_u32(buf + 12);
    m.camera.pu_mm = get_f64(buf + 16);
    m.camera.pv_mm = get_f64(buf + 24);
    double a[7];
    for (int i = 0; i < 7; ++i) {
        a[i] = get_f64(buf + 32 + 8 * (size_t)i);
    }
    starcal_camera_params_from_array(a, &m.camera.p);
    for (int i = 0; i < 4; ++i) {
        m.q_sg[i] = get_f64(buf + 88 + 8 * (size_t)i);
    }
    if (check_model(&m) != STARCAL_OK) {
        return STARCAL_ERR_CALIB_BLOB;
    }
    c->installed = m;
    return STARCAL_OK;
}

/* ---- test hooks -------------------------------------------------------------------- */

starcal_status_t starcal_calib_debug_eval(starcal_calib_t *c, uint32_t b, const double *x,
                                          int want_j, starcal_lm_block_t *out, uint32_t *n_lm)
{
    if (c == NULL || x == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if ((c->state != ST_RUNNING && c->state != ST_DONE) || c->phase == PH_INIT) {
        return STARCAL_ERR_STATE;
    }
    const uint32_t nb = (c->cfg.method == STARCAL_CALIB_IAICM) ? c->data.n_frames : c->data.n_obs;
    if (b >= nb) {
        return STARCAL_ERR_RANGE;
    }
    if (n_lm != NULL) {
        *n_lm = c->n_lm;
    }
    // Mark the frame as already refitted so bundle adjustment keeps the stored attitude.
    const int32_t saved_frame = c->last_frame;
    const uint32_t saved_block = c->last_block;
    if (c->cfg.method == STARCAL_CALIB_BA) {
        c->last_frame = (int32_t)c->data.obs[b].frame;
        c->last_block = (b > 0) ? b - 1u : 0u;
        if (b == 0) {
            c->last_frame = (int32_t)c->data.obs[b].frame;
        }
    }
    if (c->cfg.method == STARCAL_CALIB_IAICM) {
        if (want_j) {
            double sl[STARCAL_CALIB_NSLOTS];
            slot_values(c, x, sl);
            camera_from_slots(c, sl, &c->iaicm_wcam);
        }
        c->iaicm_freeze = 1;
    }
    starcal_status_t st;
    if (c->cfg.method == STARCAL_CALIB_BA && b == 0) {
        // b <= last_block would force a refit: evaluate directly.
        prep_t p;
        prepare(c, x, &p);
        double r[2];
        double js[2][STARCAL_CALIB_NSLOTS];
        double jl[2][3];
        out->rows = 0;
        st = ba_obs(c, &p, 0, c->q_si[c->data.obs[0].frame], r, js, jl);
        if (st == STARCAL_OK) {
            out->rows = 2;
            out->group = c->data.obs[0].frame;
            for (int a = 0; a < 2; ++a) {
                out->r[a] = r[a];
                for (uint32_t q = 0; q < c->n_lm; ++q) {
                    out->j[a][q] = js[a][c->lm_to_slot[q]];
                }
                for (int d = 0; d < 3; ++d) {
                    out->jl[a][d] = jl[a][d];
                }
            }
        }
        st = (st > 0) ? STARCAL_OK : st;
    } else {
        out->sweep = c->prep_sweep + 1u; // not the solver's: x is compared with the cache
        st = calib_eval(c, b, x, want_j, out);
        if (st == STARCAL_OK) {
            st = starcal_lm_block_densify(out, c->n_lm);
        }
    }
    c->last_frame = saved_frame;
    c->last_block = saved_block;
    c->iaicm_freeze = 0;
    return st;
}

starcal_status_t starcal_calib_debug_x0(const starcal_calib_t *c, double *x, uint8_t *slots,
                                        uint32_t *n_lm)
{
    if (c == NULL || x == NULL || slots == NULL || n_lm == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (c->magic != CALIB_MAGIC) {
        return STARCAL_ERR_NOT_INIT;
    }
    if ((c->state != ST_RUNNING && c->state != ST_DONE) || c->phase == PH_INIT) {
        return STARCAL_ERR_STATE;
    }
    *n_lm = c->n_lm;
    for (uint32_t i = 0; i < c->n_lm; ++i) {
        x[i] = c->lm.prob.param[i].x0;
        slots[i] = c->lm_to_slot[i];
    }
    return STARCAL_OK;
}

/* ---- names -------------------------------------------------------------------------- */

const char *starcal_calib_flag_name(uint32_t bit)
{
    static const char *const k_names[STARCAL_CALIB_NFLAGS] = {
        "insufficient_rotation", "mounting_unobservable", "weakly_observable",
        "not_converged",         "residual_too_high",     "sigma_too_high",
        "outside_limits",        "no_improvement",        "outliers_rejected",
        "gyro_covariance_excluded"};
    for (uint32_t i = 0; i < STARCAL_CALIB_NFLAGS; ++i) {
        if (bit == (1u << i)) {
            return k_names[i];
        }
    }
    return "";
}

const char *starcal_calib_flag_reason(uint32_t bit)
{
    static const char *const k_reasons[STARCAL_CALIB_NFLAGS] = {
        "gyro-measured rotation spans less than the minimum about two independent axes",
        "mounting estimated but the rotation does not make it observable",
        "normal matrix near-singular (condition number above the bound)",
        "solver did not converge",
        "residual RMS above the bound derived from the centroid noise",
        "a parameter's 1-sigma uncertainty is above its bound",
        "a parameter is outside its physical limits",
        "residuals not lower than the installed model's on the same data",
        "gross outliers were rejected",
        "sigma treats the gyro as exact"};
    for (uint32_t i = 0; i < STARCAL_CALIB_NFLAGS; ++i) {
        if (bit == (1u << i)) {
            return k_reasons[i];
        }
    }
    return "";
}

const char *starcal_calib_slot_name(starcal_calib_method_t method, uint32_t slot)
{
    if (method == STARCAL_CALIB_LAB && slot == STARCAL_CALIB_SLOT_LAB_BETA) {
        return "beta";
    }
    if (method == STARCAL_CALIB_LAB && slot == STARCAL_CALIB_SLOT_LAB_GAMMA) {
        return "gamma";
    }
    static const char *const k_fixed[14] = {"cx",      "cy",      "f_mm",    "q1",     "q2",
                                            "p1",      "p2",      "mount_x", "mount_y", "mount_z",
                                            "bias_x",  "bias_y",  "bias_z",  "time_offset"};
    static const char *const k_att[3 * 16] = {
        "att0_x",  "att0_y",  "att0_z",  "att1_x",  "att1_y",  "att1_z",  "att2_x",  "att2_y",
        "att2_z",  "att3_x",  "att3_y",  "att3_z",  "att4_x",  "att4_y",  "att4_z",  "att5_x",
        "att5_y",  "att5_z",  "att6_x",  "att6_y",  "att6_z",  "att7_x",  "att7_y",  "att7_z",
        "att8_x",  "att8_y",  "att8_z",  "att9_x",  "att9_y",  "att9_z",  "att10_x", "att10_y",
        "att10_z", "att11_x", "att11_y", "att11_z", "att12_x", "att12_y", "att12_z", "att13_x",
        "att13_y", "att13_z", "att14_x", "att14_y", "att14_z", "att15_x", "att15_y", "att15_z"};
    if (slot == STARCAL_CALIB_DETAIL_DISTORTION) {
        return "distortion";
    }
    if (slot < 14u) {
        return k_fixed[slot];
    }
    if (slot < STARCAL_CALIB_NSLOTS) {
        return k_att[slot - 14u];
    }
    return "";
}

const char *starcal_calib_method_name(starcal_calib_method_t m)
{
    switch (m) {
    case STARCAL_CALIB_ACFCM:
        return "acfcm";
    case STARCAL_CALIB_IAICM:
        return "iaicm";
    case STARCAL_CALIB_LAB:
        return "lab";
    case STARCAL_CALIB_BA:
        return "ba";
    default:
        return "";
    }
}

const char *starcal_calib_mounting_mode_name(starcal_calib_mounting_mode_t m)
{
    switch (m) {
    case STARCAL_CALIB_MOUNT_FIXED:
        return "fixed";
    case STARCAL_CALIB_MOUNT_ESTIMATE:
        return "estimate";
    case STARCAL_CALIB_MOUNT_PRIOR:
        return "prior";
    default:
        return "";
    }
}
