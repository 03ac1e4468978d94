// Strapdown gyro integration with a polynomial rate model and the Bortz rotation vector.
// See starcal_gyro.h for the algorithm, its order and the statuses.
#include "starcal_gyro.h"

#include <math.h>
#include <stddef.h>

#include "starcal_math.h"
#include "starcal_port.h"

#define GYRO_MAGIC 0x4759524fu // "GYRO"
#define MAX_STENCIL 6
#define US_TO_S 1e-6
#define MAX_QUERY_DT_S 1.0
#define MAX_EXTRAPOLATION_S 10.0

static int is_init(const starcal_gyro_t *g)
{
    return g != NULL && g->magic == GYRO_MAGIC;
}

// Times within +-2^62 us keep every difference of two of them inside int64.
static int time_ok(int64_t t_us)
{
    return t_us > -STARCAL_GYRO_MAX_ABS_TIME_US && t_us < STARCAL_GYRO_MAX_ABS_TIME_US;
}

starcal_status_t starcal_gyro_config_default(starcal_gyro_config_t *cfg)
{
    if (cfg == NULL) {
        return STARCAL_ERR_NULL;
    }
    cfg->input = STARCAL_GYRO_RATE;
    cfg->stencil = 6u;
    cfg->time_offset_s = 0.0;
    cfg->max_gap_s = 0.05;
    cfg->saturation_rad_s = 10.0;
    cfg->bias_rad_s[0] = 0.0;
    cfg->bias_rad_s[1] = 0.0;
    cfg->bias_rad_s[2] = 0.0;
    cfg->arw_rad_rt_s = 0.0;
    cfg->bias_sigma_rad_s = 0.0;
    cfg->renorm_every = 16u;
    return STARCAL_OK;
}

static starcal_status_t check_config(const starcal_gyro_config_t *cfg)
{
    const double vals[] = {cfg->time_offset_s, cfg->max_gap_s,     cfg->saturation_rad_s,
                           cfg->bias_rad_s[0], cfg->bias_rad_s[1], cfg->bias_rad_s[2],
                           cfg->arw_rad_rt_s,  cfg->bias_sigma_rad_s};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; ++i) {
        if (!isfinite(vals[i])) {
            return STARCAL_ERR_NONFINITE;
        }
    }
    if (cfg->input != STARCAL_GYRO_RATE && cfg->input != STARCAL_GYRO_INCREMENT) {
        return STARCAL_ERR_CONFIG;
    }
    if (cfg->stencil != 2u && cfg->stencil != 4u && cfg->stencil != 6u) {
        return STARCAL_ERR_CONFIG;
    }
    if (fabs(cfg->time_offset_s) > 100.0) {
        return STARCAL_ERR_CONFIG;
    }
    if (!(cfg->max_gap_s > 0.0) || cfg->max_gap_s > 100.0) {
        return STARCAL_ERR_CONFIG;
    }
    if (!(cfg->saturation_rad_s > 0.0) || cfg->saturation_rad_s > 1000.0) {
        return STARCAL_ERR_CONFIG;
    }
    for (int i = 0; i < 3; ++i) {
        if (fabs(cfg->bias_rad_s[i]) > 1.0) {
            return STARCAL_ERR_CONFIG;
        }
    }
    if (cfg->arw_rad_rt_s < 0.0 || cfg->arw_rad_rt_s >= 1.0 || cfg->bias_sigma_rad_s < 0.0 ||
        cfg->bias_sigma_rad_s >= 1.0) {
        return STARCAL_ERR_CONFIG;
    }
    if (cfg->renorm_every < 1u || cfg->renorm_every > 1000000u) {
        return STARCAL_ERR_CONFIG;
    }
    return STARCAL_OK;
}

static void start_segment(starcal_gyro_t *g)
{
    g->n_total = 0u;
    g->n_final = 0u;
    g->steps = 0u;
    g->broken = 0;
}

starcal_status_t starcal_gyro_init(starcal_gyro_t *g, const starcal_gyro_config_t *cfg)
{
    if (g == NULL || cfg == NULL) {
        return STARCAL_ERR_NULL;
    }
    const starcal_status_t st = check_config(cfg);
    if (st != STARCAL_OK) {
        return st;
    }
    g->cfg = *cfg;
    start_segment(g);
    g->segment = 0u;
    g->n_refused = 0u;
    g->magic = GYRO_MAGIC;
    return STARCAL_OK;
}

static const starcal_gyro_node_t *node(const starcal_gyro_t *g, uint64_t j)
{
    return &g->ring[j % (uint64_t)STARCAL_GYRO_HISTORY];
}

static starcal_gyro_node_t *node_mut(starcal_gyro_t *g, uint64_t j)
{
    return &g->ring[j % (uint64_t)STARCAL_GYRO_HISTORY];
}

static uint64_t lookahead(const starcal_gyro_t *g)
{
    return (uint64_t)(g->cfg.stencil / 2u - 1u);
}

// Oldest segment node still held in the ring.
static uint64_t oldest_held(const starcal_gyro_t *g)
{
    return g->n_total > (uint64_t)STARCAL_GYRO_HISTORY
               ? g->n_total - (uint64_t)STARCAL_GYRO_HISTORY
               : 0u;
}

// Stencil of interval n (nodes n, n+1) within segment nodes 0..last: `stencil`
// consecutive nodes centred on the interval, shifted inside [0, last], fewer if the
// segment is shorter. A deterministic function of (n, last), so a final step (done when
// last >= n+1+L) and any later query of that interval use the same nodes.
static void stencil_of(const starcal_gyro_t *g, uint64_t n, uint64_t last, uint64_t *lo,
                       uint64_t *hi)
{
    const uint64_t l = lookahead(g);
    uint64_t a = n >= l ? n - l : 0u;
    uint64_t b = a + (uint64_t)g->cfg.stencil - 1u;
    if (b > last) {
        const uint64_t over = b - last;
        b = last;
        a = a >= over ? a - over : 0u;
    }
    *lo = a;
    *hi = b;
}

// Polynomial rate model of interval n in s = (t - t_n)/h: w(s) = sum_i a[i] s^i,
// i < *n_coef. Rates: Lagrange polynomial of the samples. Increments: Lagrange
// polynomial p(s) of the cumulative angle (0 at node n), w = p'(s)/h; p's coefficients
// are returned in p_out (p_out[0] = 0) so that the angle term can use them directly.
// Newton divided differences, converted to monomial form (Horner expansion).
static void rate_model(const starcal_gyro_t *g, uint64_t n, uint64_t lo, uint64_t hi,
                       double *h_s, double a[MAX_STENCIL][3], double p_out[MAX_STENCIL][3],
                       uint32_t *n_coef)
{
    const uint32_t m = (uint32_t)(hi - lo + 1u);
    STARCAL_ASSERT(m >= 2u && m <= MAX_STENCIL && n >= lo && n < hi);
    const int64_t tn = node(g, n)->t_us;
    const double h = (double)(node(g, n + 1u)->t_us - tn) * US_TO_S;
    double s[MAX_STENCIL] = {0.0};
    double c[MAX_STENCIL][3] = {{0.0}};
    for (uint32_t k = 0; k < m; ++k) {
        const starcal_gyro_node_t *nd = node(g, lo + k);
        s[k] = (double)(nd->t_us - tn) * US_TO_S / h;
        for (int ax = 0; ax < 3; ++ax) {
            c[k][ax] = (g->cfg.input == STARCAL_GYRO_RATE) ? nd->v[ax] : 0.0;
        }
    }
    if (g->cfg.input == STARCAL_GYRO_INCREMENT) {
        // Cumulative angle relative to node n: increment j covers (t_{j-1}, t_j].
        const uint32_t kn = (uint32_t)(n - lo);
        for (uint32_t k = kn + 1u; k < m; ++k) {
            const starcal_gyro_node_t *nd = node(g, lo + k);
            for (int ax = 0; ax < 3; ++ax) {
                c[k][ax] = c[k - 1u][ax] + nd->v[ax];
            }
        }
        for (uint32_t k = kn; k > 0u; --k) {
            const starcal_gyro_node_t *nd = node(g, lo + k);
            for (int ax = 0; ax < 3; ++ax) {
                c[k - 1u][ax] = c[k][ax] - nd->v[ax];
            }
        }
    }
    // Divided differences in place: c[k] = f[s_0..s_k].
    for (uint32_t j = 1; j < m; ++j) {
        for (uint32_t k = m - 1u; k >= j; --k) {
            const double inv = 1.0 / (s[k] - s[k - j]);
            for (int ax = 0; ax < 3; ++ax) {
                c[k][ax] = (c[k][ax] - c[k - 1u][ax]) * inv;
            }
        }
    }
    // Monomial coefficients: p = c_{m-1}; p = p (s - s_j) + c_j for j = m-2 .. 0.
    double p[MAX_STENCIL][3];
    for (uint32_t i = 0; i < MAX_STENCIL; ++i) {
        for (int ax = 0; ax < 3; ++ax) {
            p[i][ax] = 0.0;
        }
    }
    for (int ax = 0; ax < 3; ++ax) {
        p[0][ax] = c[m - 1u][ax];
    }
    for (uint32_t jj = m - 1u; jj > 0u; --jj) {
        const uint32_t j = jj - 1u;
        const uint32_t deg = m - 1u - jj; // current degree of p
        for (int ax = 0; ax < 3; ++ax) {
            // p(s) (s - s_j): shift up, subtract s_j p.
            for (uint32_t i = deg + 1u; i > 0u; --i) {
                p[i][ax] = p[i - 1u][ax] - s[j] * p[i][ax];
            }
            p[0][ax] = -s[j] * p[0][ax] + c[j][ax];
        }
    }
    *h_s = h;
    if (g->cfg.input == STARCAL_GYRO_RATE) {
        for (uint32_t i = 0; i < m; ++i) {
            for (int ax = 0; ax < 3; ++ax) {
                a[i][ax] = p[i][ax];
                p_out[i][ax] = 0.0;
            }
        }
        *n_coef = m;
    } else {
        for (uint32_t i = 0; i < m; ++i) {
            for (int ax = 0; ax < 3; ++ax) {
                p_out[i][ax] = p[i][ax];
            }
        }
        for (uint32_t i = 1; i < m; ++i) {
            for (int ax = 0; ax < 3; ++ax) {
                a[i - 1u][ax] = (double)i * p[i][ax] / h;
            }
        }
        *n_coef = m - 1u;
    }
}

// Rotation vector over [t_n, t_n + sigma h] (Bortz equation to second Picard order):
//   phi(sigma) = alpha(sigma) + (h^2/2) sum_{i<j} (a_i x a_j)(1/(i+1) - 1/(j+1))
//                sigma^(i+j+2)/(i+j+2),
// alpha = h sum_i a_i sigma^(i+1)/(i+1) (rates) or the cumulative-angle polynomial
// (increments). Also the model rate w(sigma) = sum_i a_i sigma^i.
static void interval_phi(const starcal_gyro_t *g, uint64_t n, uint64_t last, double sigma,
                         double phi[3], double w[3])
{
    uint64_t lo;
    uint64_t hi;
    stencil_of(g, n, last, &lo, &hi);
    double h;
    double a[MAX_STENCIL][3];
    double p[MAX_STENCIL][3];
    uint32_t nc;
    rate_model(g, n, lo, hi, &h, a, p, &nc);
    double spow[2 * MAX_STENCIL + 1];
    spow[0] = 1.0;
    for (uint32_t i = 1; i < 2u * MAX_STENCIL + 1u; ++i) {
        spow[i] = spow[i - 1u] * sigma;
    }
    for (int ax = 0; ax < 3; ++ax) {
        double al = 0.0;
        double wv = 0.0;
        if (g->cfg.input == STARCAL_GYRO_RATE) {
            for (uint32_t i = 0; i < nc; ++i) {
                al += a[i][ax] * spow[i + 1u] / (double)(i + 1u);
            }
            al *= h;
        } else {
            for (uint32_t i = 1; i <= nc; ++i) {
                al += p[i][ax] * spow[i];
            }
        }
        for (uint32_t i = 0; i < nc; ++i) {
            wv += a[i][ax] * spow[i];
        }
        phi[ax] = al;
        w[ax] = wv;
    }
    double cr[3] = {0.0, 0.0, 0.0};
    for (uint32_t i = 0; i < nc; ++i) {
        for (uint32_t j = i + 1u; j < nc; ++j) {
            const double k = (1.0 / (double)(i + 1u) - 1.0 / (double)(j + 1u)) *
                             spow[i + j + 2u] / (double)(i + j + 2u);
            double x[3];
            starcal_v3_cross(a[i], a[j], x);
            for (int ax = 0; ax < 3; ++ax) {
                cr[ax] += k * x[ax];
            }
        }
    }
    for (int ax = 0; ax < 3; ++ax) {
        phi[ax] += 0.5 * h * h * cr[ax];
    }
}

// q_{G(t_n + sigma h) G_ref} = exp(-phi) (x) q_{G(t_n) G_ref}.
static void step_q(const double q_n[4], const double phi[3], double q_out[4])
{
    const double mphi[3] = {-phi[0], -phi[1], -phi[2]};
    double dq[4];
    starcal_q_exp(mphi, dq);
    starcal_q_mul(dq, q_n, q_out);
}

// Finalise interval n (node n final, enough nodes for its stencil): node n+1 becomes final.
static void finalise(starcal_gyro_t *g, uint64_t n)
{
    double phi[3];
    double w[3];
    interval_phi(g, n, g->n_total - 1u, 1.0, phi, w);
    double q[4];
    step_q(node(g, n)->q_g_gref, phi, q);
    g->steps += 1u;
    if (g->steps >= (uint64_t)g->cfg.renorm_every) {
        double qn[4];
        if (starcal_q_normalize(q, qn) == STARCAL_OK) {
            for (int i = 0; i < 4; ++i) {
                q[i] = qn[i];
            }
        }
        g->steps = 0u;
    }
    starcal_gyro_node_t *nd = node_mut(g, n + 1u);
    for (int i = 0; i < 4; ++i) {
        nd->q_g_gref[i] = q[i];
    }
    g->n_final = n + 2u;
}

static starcal_status_t refuse(starcal_gyro_t *g, starcal_status_t st, int end_segment)
{
    g->n_refused += 1u;
    if (end_segment) {
        g->broken = 1;
    }
    return st;
}

starcal_status_t starcal_gyro_add(starcal_gyro_t *g, int64_t t_us, const double v[3])
{
    if (g == NULL || v == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(g)) {
        return STARCAL_ERR_NOT_INIT;
    }
    const int inc = g->cfg.input == STARCAL_GYRO_INCREMENT;
    const int in_segment = !g->broken && g->n_total > 0u;
    if (!time_ok(t_us)) {
        return refuse(g, STARCAL_ERR_RANGE, inc && in_segment);
    }
    for (int ax = 0; ax < 3; ++ax) {
        if (!isfinite(v[ax])) {
            return refuse(g, STARCAL_ERR_NONFINITE, inc && in_segment);
        }
    }
    double h = 0.0;
    if (in_segment) {
        const int64_t t_prev = node(g, g->n_total - 1u)->t_us;
        if (t_us <= t_prev) {
            return refuse(g, STARCAL_ERR_GYRO_TIME, inc);
        }
        h = (double)(t_us - t_prev) * US_TO_S; // both within +-2^62: no overflow
        if (!(h <= g->cfg.max_gap_s)) {
            return refuse(g, STARCAL_ERR_GYRO_GAP, 1);
        }
    }
    for (int ax = 0; ax < 3; ++ax) {
        const double limit = inc ? g->cfg.saturation_rad_s * h : g->cfg.saturation_rad_s;
        if ((!inc || in_segment) && fabs(v[ax]) > limit) {
            return refuse(g, STARCAL_ERR_GYRO_SATURATED, 1);
        }
    }
    if (!in_segment) {
        if (g->broken) {
            g->segment += 1u;
        }
        start_segment(g);
    }
    const uint64_t j = g->n_total;
    starcal_gyro_node_t *nd = node_mut(g, j);
    nd->t_us = t_us;
    for (int ax = 0; ax < 3; ++ax) {
        nd->v[ax] = inc ? v[ax] - g->cfg.bias_rad_s[ax] * h : v[ax] - g->cfg.bias_rad_s[ax];
    }
    g->n_total = j + 1u;
    if (j == 0u) {
        starcal_q_identity(nd->q_g_gref);
        g->n_final = 1u;
        return STARCAL_OK;
    }
    // Interval n is final once the last node of its unclamped stencil exists:
    // max(n + 1 + L, stencil - 1). Near the segment start several become final at once.
    const uint64_t l = lookahead(g);
    for (uint32_t guard = 0; guard < MAX_STENCIL && g->n_final - 1u < j; ++guard) {
        const uint64_t n = g->n_final - 1u;
        const uint64_t need = n + 1u + l > (uint64_t)g->cfg.stencil - 1u
                                  ? n + 1u + l
                                  : (uint64_t)g->cfg.stencil - 1u;
        if (need > j) {
            break;
        }
        finalise(g, n);
    }
    return STARCAL_OK;
}

// Camera time (us + extra seconds) minus the stamp of node j, in gyro seconds.
static double since_node_s(const starcal_gyro_t *g, uint64_t j, int64_t t_cam_us, double dt_s)
{
    return (double)(t_cam_us - node(g, j)->t_us) * US_TO_S - g->cfg.time_offset_s + dt_s;
}

// Oldest node index whose interval can be evaluated with the nodes held.
static uint64_t first_queryable(const starcal_gyro_t *g)
{
    const uint64_t old = oldest_held(g);
    if (old == 0u) {
        return 0u;
    }
    // Interval n needs its stencil (from n - L) held.
    return old + lookahead(g);
}

// Attitude at node n (final, or provisional from the newest final node), q_{G_n G_ref}.
static void node_attitude(const starcal_gyro_t *g, uint64_t n, double q[4])
{
    const uint64_t last = g->n_total - 1u;
    uint64_t k = n < g->n_final ? n : g->n_final - 1u;
    for (int i = 0; i < 4; ++i) {
        q[i] = node(g, k)->q_g_gref[i];
    }
    while (k < n) { // at most L provisional steps
        double phi[3];
        double w[3];
        double qn[4];
        interval_phi(g, k, last, 1.0, phi, w);
        step_q(q, phi, qn);
        for (int i = 0; i < 4; ++i) {
            q[i] = qn[i];
        }
        k += 1u;
    }
}

starcal_status_t starcal_gyro_attitude_at(const starcal_gyro_t *g, int64_t t_cam_us, double dt_s,
                                          double q_g_gref[4], double w_g_rad_s[3])
{
    if (g == NULL || q_g_gref == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(g)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (!isfinite(dt_s)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (fabs(dt_s) > MAX_QUERY_DT_S || !time_ok(t_cam_us)) {
        return STARCAL_ERR_RANGE;
    }
    if (g->n_total < 2u) {
        return STARCAL_ERR_GYRO_OUT_OF_SPAN;
    }
    const uint64_t last = g->n_total - 1u;
    const uint64_t first = first_queryable(g);
    if (first >= last || since_node_s(g, first, t_cam_us, dt_s) < 0.0 ||
        since_node_s(g, last, t_cam_us, dt_s) > 0.0) {
        return STARCAL_ERR_GYRO_OUT_OF_SPAN;
    }
    // Largest n in [first, last-1] with t_n <= t (binary search, bounded by log2 history).
    uint64_t lo = first;
    uint64_t hi = last - 1u;
    while (lo < hi) {
        const uint64_t mid = lo + (hi - lo + 1u) / 2u;
        if (since_node_s(g, mid, t_cam_us, dt_s) >= 0.0) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    const uint64_t n = lo;
    const double h = (double)(node(g, n + 1u)->t_us - node(g, n)->t_us) * US_TO_S;
    double sigma = since_node_s(g, n, t_cam_us, dt_s) / h;
    sigma = sigma < 0.0 ? 0.0 : (sigma > 1.0 ? 1.0 : sigma);
    double qn[4];
    node_attitude(g, n, qn);
    double phi[3];
    double w[3];
    interval_phi(g, n, last, sigma, phi, w);
    double q[4];
    step_q(qn, phi, q);
    if (starcal_q_normalize(q, q_g_gref) != STARCAL_OK) {
        return STARCAL_ERR_NONFINITE;
    }
    if (w_g_rad_s != NULL) {
        for (int ax = 0; ax < 3; ++ax) {
            w_g_rad_s[ax] = w[ax];
        }
    }
    return STARCAL_OK;
}

starcal_status_t starcal_gyro_predict(const starcal_gyro_t *g, int64_t t_from_cam_us,
                                      int64_t t_to_cam_us, starcal_gyro_prediction_t *out)
{
    if (g == NULL || out == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(g)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (t_to_cam_us < t_from_cam_us || !time_ok(t_to_cam_us)) {
        return STARCAL_ERR_RANGE;
    }
    double q_from[4];
    starcal_status_t st = starcal_gyro_attitude_at(g, t_from_cam_us, 0.0, q_from, NULL);
    if (st != STARCAL_OK) {
        return st;
    }
    const uint64_t last = g->n_total - 1u;
    const double tau = since_node_s(g, last, t_to_cam_us, 0.0);
    double q_to[4];
    if (tau <= 0.0) {
        st = starcal_gyro_attitude_at(g, t_to_cam_us, 0.0, q_to, NULL);
        if (st != STARCAL_OK) {
            return st;
        }
        out->extrapolated_s = 0.0;
    } else {
        if (tau > MAX_EXTRAPOLATION_S) {
            return STARCAL_ERR_RANGE;
        }
        // Hold the newest model rate: q(t) = exp(-w_N tau) (x) q(t_N).
        double q_last[4];
        double w_last[3];
        double phi[3];
        interval_phi(g, last - 1u, last, 1.0, phi, w_last);
        node_attitude(g, last, q_last);
        const double th[3] = {w_last[0] * tau, w_last[1] * tau, w_last[2] * tau};
        double q_tmp[4];
        step_q(q_last, th, q_tmp);
        if (starcal_q_normalize(q_tmp, q_to) != STARCAL_OK) {
            return STARCAL_ERR_NONFINITE;
        }
        out->extrapolated_s = tau;
    }
    double q_from_c[4];
    starcal_q_conj(q_from, q_from_c);
    starcal_q_mul(q_to, q_from_c, out->q_to_from);
    for (int i = 0; i < 4; ++i) {
        out->q_g_gref[i] = q_to[i];
    }
    // sigma^2 = ARW^2 dt + (sigma_b dt)^2 + (ARW/sqrt(h) tau)^2 (see the header).
    const double dt = (double)(t_to_cam_us - t_from_cam_us) * US_TO_S;
    const double arw = g->cfg.arw_rad_rt_s;
    const double sb = g->cfg.bias_sigma_rad_s;
    const double h_last = (double)(node(g, last)->t_us - node(g, last - 1u)->t_us) * US_TO_S;
    const double tx = out->extrapolated_s;
    out->sigma_rad = sqrt(arw * arw * dt + sb * sb * dt * dt + arw * arw / h_last * tx * tx);
    return STARCAL_OK;
}

starcal_status_t starcal_gyro_span(const starcal_gyro_t *g, int64_t *t_first_cam_us,
                                   int64_t *t_final_cam_us, int64_t *t_last_cam_us)
{
    if (g == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!is_init(g)) {
        return STARCAL_ERR_NOT_INIT;
    }
    if (g->n_total < 2u) {
        return STARCAL_ERR_GYRO_OUT_OF_SPAN;
    }
    const uint64_t last = g->n_total - 1u;
    const uint64_t first = first_queryable(g);
    if (first >= last) {
        return STARCAL_ERR_GYRO_OUT_OF_SPAN;
    }
    // Ended segments are final everywhere (no more samples will change them).
    const uint64_t fin = g->broken ? last : g->n_final - 1u;
    const int64_t off_us = (int64_t)floor(g->cfg.time_offset_s * 1e6 + 0.5);
    if (t_first_cam_us != NULL) {
        *t_first_cam_us = node(g, first)->t_us + off_us;
    }
    if (t_final_cam_us != NULL) {
        *t_final_cam_us = node(g, fin < first ? first : fin)->t_us + off_us;
    }
    if (t_last_cam_us != NULL) {
        *t_last_cam_us = node(g, last)->t_us + off_us;
    }
    return STARCAL_OK;
}

uint32_t starcal_gyro_segment(const starcal_gyro_t *g)
{
    return is_init(g) ? g->segment : 0u;
}
