// An independent ACFCM model for Ceres (host only): the CONVENTIONS §4 camera and the
// ACFCM star model of starcal_calib.h written again with Ceres' templated rotations and
// automatic derivatives, so neither the lib's camera code nor its analytic Jacobians are
// shared. Parameter blocks: intrinsics (cx, cy, f, q1, q2, p1, p2), mounting correction m
// (C_SG = exp([m x]) C_SG0), reference-attitude correction a (C_S0I = exp([a x]) C_S0I0)
// and gyro bias b (rad/s, e_k = A_k b).
#ifndef CERES_ACFCM_H
#define CERES_ACFCM_H

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <array>
#include <vector>

namespace ceres_acfcm {

struct Geometry {
    double pu_mm = 0.00645, pv_mm = 0.00645;
    std::array<double, 9> c_sg0{}; // row-major
};

struct StarData {
    double u_px, v_px, isig;
    std::array<double, 3> z0;   // C_S0I0 u_I
    std::array<double, 9> dc;   // C_{G_k G_0}, row-major
    std::array<double, 9> a;    // A_k (bias integral), row-major
};

template <typename T>
inline void mat_vec(const std::array<double, 9> &m, const T v[3], T out[3])
{
    for (int r = 0; r < 3; ++r) {
        out[r] = T(m[3 * r]) * v[0] + T(m[3 * r + 1]) * v[1] + T(m[3 * r + 2]) * v[2];
    }
}

template <typename T>
inline void mat_t_vec(const std::array<double, 9> &m, const T v[3], T out[3])
{
    for (int r = 0; r < 3; ++r) {
        out[r] = T(m[r]) * v[0] + T(m[3 + r]) * v[1] + T(m[6 + r]) * v[2];
    }
}

template <typename T>
inline bool star_residual(const Geometry &g, const StarData &d, const T *in, const T *m,
                          const T *att, const T *bias, T *res)
{
    T z0[3] = {T(d.z0[0]), T(d.z0[1]), T(d.z0[2])};
    T z[3];
    ceres::AngleAxisRotatePoint(att, z0, z);
    const T mneg[3] = {-m[0], -m[1], -m[2]};
    T t[3];
    ceres::AngleAxisRotatePoint(mneg, z, t);
    T w[3];
    mat_t_vec(g.c_sg0, t, w);
    T e[3] = {T(0), T(0), T(0)};
    if (bias != nullptr) {
        mat_vec(d.a, bias, e);
    }
    T wp[3];
    ceres::AngleAxisRotatePoint(e, w, wp);
    T y[3];
    mat_vec(d.dc, wp, y);
    T y2[3];
    mat_vec(g.c_sg0, y, y2);
    T s[3];
    ceres::AngleAxisRotatePoint(m, y2, s);
    // CONVENTIONS §4
    const T xb = in[2] * s[0] / s[2];
    const T yb = in[2] * s[1] / s[2];
    const T r2 = xb * xb + yb * yb;
    const T rad = in[3] * r2 + in[4] * r2 * r2;
    const T dx = xb * rad + in[5] * (r2 + T(2) * xb * xb) + T(2) * in[6] * xb * yb;
    const T dy = yb * rad + in[6] * (r2 + T(2) * yb * yb) + T(2) * in[5] * xb * yb;
    res[0] = (in[0] + (xb + dx) / T(g.pu_mm) - T(d.u_px)) * T(d.isig);
    res[1] = (in[1] + (yb + dy) / T(g.pv_mm) - T(d.v_px)) * T(d.isig);
    return true;
}

struct StarCost {
    const Geometry *g;
    StarData d;
    template <typename T>
    bool operator()(const T *in, const T *m, const T *att, T *res) const
    {
        return star_residual<T>(*g, d, in, m, att, nullptr, res);
    }
};

struct StarCostBias {
    const Geometry *g;
    StarData d;
    template <typename T>
    bool operator()(const T *in, const T *m, const T *att, const T *b, T *res) const
    {
        return star_residual<T>(*g, d, in, m, att, b, res);
    }
};

// One residual block per frame (2 n residuals), parameter blocks as StarCostBias.
struct FrameCost {
    const Geometry *g;
    std::vector<StarData> stars;
    bool with_bias;
    template <typename T>
    bool operator()(T const *const *p, T *res) const
    {
        for (size_t i = 0; i < stars.size(); ++i) {
            star_residual<T>(*g, stars[i], p[0], p[1], p[2], with_bias ? p[3] : nullptr,
                             res + 2 * i);
        }
        return true;
    }
};

} // namespace ceres_acfcm

#endif
