// Synthetic calibration data generated from a known truth, for the calibration tests and
// benchmarks (firmware-clean: no I/O, no allocation; the caller owns the static sim_t).
// Paper scenario (acfcm-paper.txt §4.1, Table 1): 1024 x 1024 detector, 6.45 um pixels,
// true camera x0 = 5, y0 = -5 px, f = 25.6 mm, q1 = 2e-4, q2 = -4e-7, p1 = p2 = 2e-4;
// gyro turns at 1 deg/s about its x, y, z axes for 30 s each; frames at 5 Hz; true
// mounting p = (-3, -29, -170) deg (CONVENTIONS §2 Euler zyx). Stars are uniform on the
// sphere (an independent stand-in for a catalogue with ~12 stars per frame).
#ifndef CALIB_SIM_H
#define CALIB_SIM_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "starcal_calib.h"
#include "starcal_camera.h"
#include "starcal_math.h"

#ifndef SIM_MAX_STARS
#define SIM_MAX_STARS 2400
#endif
#ifndef SIM_MAX_FRAMES
#define SIM_MAX_FRAMES 460
#endif
#ifndef SIM_MAX_OBS
#define SIM_MAX_OBS 8000
#endif

#define SIM_PI 3.14159265358979323846
#define SIM_DEG (SIM_PI / 180.0)

typedef struct {
    uint64_t s;
} sim_rng_t;

static inline double sim_uniform(sim_rng_t *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    const uint64_t x = r->s * 2685821657736338717ull;
    return ((double)(x >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static inline double sim_gauss(sim_rng_t *r)
{
    const double u1 = sim_uniform(r);
    const double u2 = sim_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * SIM_PI * u2);
}

typedef struct {
    uint32_t n_stars;
    double u_i[SIM_MAX_STARS][3];
    uint32_t n_frames;
    starcal_calib_frame_t frames[SIM_MAX_FRAMES];
    uint32_t n_obs;
    starcal_calib_obs_t obs[SIM_MAX_OBS];
    uint16_t true_star[SIM_MAX_OBS];
    double u_true[SIM_MAX_OBS]; /* noise-free positions */
    double v_true[SIM_MAX_OBS];
    double q_si_true[SIM_MAX_FRAMES][4];
    double table_rad[SIM_MAX_FRAMES][2];
    starcal_camera_t cam_true;
    starcal_camera_t cam_init;
    double q_sg_true[4];
    double q_sg_init[4];
} sim_t;

typedef struct {
    uint32_t n_frames;    /* <= SIM_MAX_FRAMES; paper: 450 */
    uint64_t seed;
    double noise_px;      /* centroid noise 1 sigma */
    double arw_rad_rts;   /* gyro angle random walk */
    double bias_rad_s[3]; /* gyro bias */
    double rate_rad_s;    /* 1 deg/s */
    uint32_t axes;        /* 3: x, y, z in turn; 1: x only */
    double frame_dt_s;    /* 0.2 */
    double seg_t_s;       /* time per rotation axis: 30 s (paper) */
    uint32_t n_stars;     /* sky density: stars on the sphere, <= SIM_MAX_STARS (0 = max) */
} sim_paper_opts_t;

static inline void sim_paper_defaults(sim_paper_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->n_frames = 450;
    o->seed = 1;
    o->rate_rad_s = 1.0 * SIM_DEG;
    o->axes = 3;
    o->frame_dt_s = 0.2;
    o->seg_t_s = 30.0;
}

static inline void sim_cameras(sim_t *s)
{
    const starcal_camera_params_t pt = {516.5, 506.5, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    const starcal_camera_params_t p0 = {511.5, 511.5, 25.5, 0.0, 0.0, 0.0, 0.0};
    if (starcal_camera_init(&s->cam_true, 1024u, 1024u, 0.00645, 0.00645, &pt) != STARCAL_OK ||
        starcal_camera_init(&s->cam_init, 1024u, 1024u, 0.00645, 0.00645, &p0) != STARCAL_OK) {
        s->n_frames = 0;
    }
    const double pe_t[3] = {-3.0 * SIM_DEG, -29.0 * SIM_DEG, -170.0 * SIM_DEG};
    const double pe_0[3] = {0.0, -30.0 * SIM_DEG, -160.0 * SIM_DEG};
    double m[3][3];
    starcal_m3_from_euler_zyx(pe_t, m);
    starcal_q_from_m3((const double(*)[3])m, s->q_sg_true);
    starcal_m3_from_euler_zyx(pe_0, m);
    starcal_q_from_m3((const double(*)[3])m, s->q_sg_init);
}

static inline void sim_stars(sim_t *s, sim_rng_t *rng, uint32_t n)
{
    s->n_stars = (n == 0 || n > SIM_MAX_STARS) ? SIM_MAX_STARS : n;
    for (uint32_t i = 0; i < s->n_stars; ++i) {
        const double z = 2.0 * sim_uniform(rng) - 1.0;
        const double ph = 2.0 * SIM_PI * sim_uniform(rng);
        const double rr = sqrt(1.0 - z * z);
        s->u_i[i][0] = rr * cos(ph);
        s->u_i[i][1] = rr * sin(ph);
        s->u_i[i][2] = z;
    }
}

// Star images of attitude c_si with the true camera; appends to obs. Returns count.
static inline uint32_t sim_image(sim_t *s, uint32_t k, const double c_si[3][3], double noise,
                                 sim_rng_t *rng)
{
    uint32_t n = 0;
    for (uint32_t j = 0; j < s->n_stars && s->n_obs < SIM_MAX_OBS && n < 60; ++j) {
        double v[3];
        starcal_m3_mulv(c_si, s->u_i[j], v);
        if (v[2] < 0.95) {
            continue;
        }
        double uv[2];
        if (starcal_camera_project(&s->cam_true, v, uv, NULL, NULL) != STARCAL_OK) {
            continue;
        }
        if (uv[0] < 2.0 || uv[0] > 1021.0 || uv[1] < 2.0 || uv[1] > 1021.0) {
            continue;
        }
        starcal_calib_obs_t *o = &s->obs[s->n_obs];
        s->u_true[s->n_obs] = uv[0];
        s->v_true[s->n_obs] = uv[1];
        o->u_px = (float)(uv[0] + noise * sim_gauss(rng));
        o->v_px = (float)(uv[1] + noise * sim_gauss(rng));
        o->star = (uint16_t)j;
        o->frame = (uint16_t)k;
        s->true_star[s->n_obs] = (uint16_t)j;
        ++s->n_obs;
        ++n;
    }
    return n;
}

// Paper scenario. The gyro-measured relative attitude is C_true exp(-[e_k x]) with e_k
// the random walk of the ARW (per axis ARW^2 dt per interval, in G_0) plus A_k b.
static inline void sim_paper(sim_t *s, const sim_paper_opts_t *o)
{
    sim_rng_t rng = {0x9E3779B97F4A7C15ull ^ (o->seed * 0x2545F4914F6CDD1Dull)};
    sim_rng_t star_rng = {12345u};
    sim_cameras(s);
    sim_stars(s, &star_rng, o->n_stars);
    s->n_obs = 0;
    s->n_frames = o->n_frames;
    double c_g0i[3][3];
    const double a0[3] = {0.3, -1.2, 0.5};
    double q0[4];
    starcal_q_exp(a0, q0);
    starcal_q_to_m3(q0, c_g0i);
    double c_sg[3][3];
    starcal_q_to_m3(s->q_sg_true, c_sg);
    double c_true[3][3]; /* C_{G_k G_0} */
    starcal_m3_identity(c_true);
    double e_rw[3] = {0.0, 0.0, 0.0};
    double a_int[3][3] = {{0}};
    const double seg_t = o->seg_t_s;
    for (uint32_t k = 0; k < o->n_frames; ++k) {
        const double t = (double)k * o->frame_dt_s;
        if (k > 0) {
            // Advance the true attitude over (t - dt, t] with the piecewise-constant rate,
            // splitting at the axis switch times.
            double t0 = t - o->frame_dt_s;
            double c_prev_t[3][3];
            starcal_m3_transpose((const double(*)[3])c_true, c_prev_t);
            while (t0 < t - 1e-12) {
                const uint32_t ax = (o->axes == 1) ? 0u : ((uint32_t)(t0 / seg_t + 1e-9) % 3u);
                double t1 = (floor(t0 / seg_t + 1e-9) + 1.0) * seg_t;
                if (t1 > t) {
                    t1 = t;
                }
                double w[3] = {0.0, 0.0, 0.0};
                w[ax] = -o->rate_rad_s * (t1 - t0);
                double r[3][3];
                double cn[3][3];
                double qe[4];
                starcal_q_exp(w, qe);
                starcal_q_to_m3(qe, r);
                starcal_m3_mul((const double(*)[3])r, (const double(*)[3])c_true, cn);
                memcpy(c_true, cn, sizeof cn);
                t0 = t1;
            }
            // Trapezoid of C_{G_0 G}: A_k.
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    a_int[i][j] += 0.5 * o->frame_dt_s * (c_prev_t[i][j] + c_true[j][i]);
                }
            }
            for (int i = 0; i < 3; ++i) {
                e_rw[i] += o->arw_rad_rts * sqrt(o->frame_dt_s) * sim_gauss(&rng);
            }
        }
        double e[3];
        starcal_m3_mulv((const double(*)[3])a_int, o->bias_rad_s, e);
        for (int i = 0; i < 3; ++i) {
            e[i] = -(e[i] + e_rw[i]);
        }
        double qe[4];
        double re[3][3];
        double c_meas[3][3];
        starcal_q_exp(e, qe);
        starcal_q_to_m3(qe, re);
        starcal_m3_mul((const double(*)[3])c_true, (const double(*)[3])re, c_meas);
        starcal_calib_frame_t *f = &s->frames[k];
        memset(f, 0, sizeof *f);
        f->t_us = (int64_t)k * (int64_t)(o->frame_dt_s * 1e6 + 0.5);
        starcal_q_from_m3((const double(*)[3])c_meas, f->q_gk_g0);
        starcal_q_canonical(f->q_gk_g0, f->q_gk_g0);
        // C_SkI = C_SG C_{G_k G_0} C_{G_0 I}
        double c_gki[3][3];
        double c_ski[3][3];
        starcal_m3_mul((const double(*)[3])c_true, (const double(*)[3])c_g0i, c_gki);
        starcal_m3_mul((const double(*)[3])c_sg, (const double(*)[3])c_gki, c_ski);
        starcal_q_from_m3((const double(*)[3])c_ski, s->q_si_true[k]);
        f->first_obs = s->n_obs;
        f->n_obs = (uint16_t)sim_image(s, k, (const double(*)[3])c_ski, o->noise_px, &rng);
    }
}

// Rotation-table scenario (paper §2.2): a collimated star at u_L(beta, gamma), table
// angles on a grid that sweeps the field; one star image per frame.
static inline void sim_lab(sim_t *s, uint32_t grid, double noise, uint64_t seed,
                           const double beta_gamma[2], const double q_st[4])
{
    sim_rng_t rng = {0x51A7u ^ seed};
    sim_cameras(s);
    s->n_stars = 0;
    s->n_obs = 0;
    s->n_frames = 0;
    memcpy(s->q_sg_true, q_st, 4 * sizeof(double));
    double c_st[3][3];
    starcal_q_to_m3(q_st, c_st);
    const double b = beta_gamma[0];
    const double g = beta_gamma[1];
    const double ul[3] = {cos(b) * cos(g), sin(b) * cos(g), sin(g)}; /* paper eq. 4 */
    const double half = 6.5 * SIM_DEG;
    for (uint32_t i = 0; i < grid; ++i) {
        for (uint32_t j = 0; j < grid; ++j) {
            const uint32_t k = s->n_frames;
            if (k >= SIM_MAX_FRAMES) {
                return;
            }
            const double th1 = -half + 2.0 * half * (double)i / (double)(grid - 1);
            const double th2 = -half + 2.0 * half * (double)j / (double)(grid - 1);
            s->table_rad[k][0] = th1;
            s->table_rad[k][1] = th2;
            const double ex[3] = {th1, 0.0, 0.0};
            const double ey[3] = {0.0, th2, 0.0};
            double qx[4];
            double qy[4];
            double rx[3][3];
            double ry[3][3];
            double rxy[3][3];
            double ctl[3][3];
            double cst_l[3][3];
            starcal_q_exp(ex, qx);
            starcal_q_exp(ey, qy);
            starcal_q_to_m3(qx, rx);
            starcal_q_to_m3(qy, ry);
            starcal_m3_mul((const double(*)[3])rx, (const double(*)[3])ry, rxy);
            starcal_m3_transpose((const double(*)[3])rxy, ctl);
            starcal_m3_mul((const double(*)[3])c_st, (const double(*)[3])ctl, cst_l);
            double sv[3];
            starcal_m3_mulv((const double(*)[3])cst_l, ul, sv);
            double uv[2];
            if (starcal_camera_project(&s->cam_true, sv, uv, NULL, NULL) != STARCAL_OK ||
                uv[0] < 0.0 || uv[0] > 1023.0 || uv[1] < 0.0 || uv[1] > 1023.0) {
                continue;
            }
            starcal_calib_frame_t *f = &s->frames[k];
            memset(f, 0, sizeof *f);
            f->t_us = (int64_t)k * 1000000;
            f->q_gk_g0[0] = 1.0;
            f->first_obs = s->n_obs;
            f->n_obs = 1;
            starcal_calib_obs_t *o = &s->obs[s->n_obs];
            s->u_true[s->n_obs] = uv[0];
            s->v_true[s->n_obs] = uv[1];
            o->u_px = (float)(uv[0] + noise * sim_gauss(&rng));
            o->v_px = (float)(uv[1] + noise * sim_gauss(&rng));
            o->star = 0;
            o->frame = (uint16_t)k;
            ++s->n_obs;
            ++s->n_frames;
        }
    }
}

static inline void sim_data(const sim_t *s, starcal_calib_data_t *d)
{
    memset(d, 0, sizeof *d);
    d->frames = s->frames;
    d->n_frames = s->n_frames;
    d->obs = s->obs;
    d->n_obs = s->n_obs;
    d->u_i = (const double(*)[3])s->u_i;
    d->n_stars = s->n_stars;
    d->table_rad = (const double(*)[2])s->table_rad;
    d->n_segments = 1;
}

#endif
