// True gyro-frame rotation: closed form in constant-rate pieces, RK4 elsewhere.
#include "sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace starcal_sim {

double smootherstep(double x)
{
    if (x <= 0.0) return 0.0;
    if (x >= 1.0) return 1.0;
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}

Eigen::Quaterniond q_exp_neg(const Eigen::Vector3d &theta)
{
    // exp(-[theta x]) is the rotation by angle |theta| about -theta/|theta|:
    // q = (cos(|theta|/2), -sin(|theta|/2) theta/|theta|). Small angles: sin(a/2)/a series
    // 1/2 - a^2/48, error < 1e-20 for a < 1e-5.
    const double a = theta.norm();
    double k;  // sin(a/2)/a
    if (a < 1e-5) {
        k = 0.5 - a * a / 48.0;
    } else {
        k = std::sin(0.5 * a) / a;
    }
    return Eigen::Quaterniond(std::cos(0.5 * a), -k * theta.x(), -k * theta.y(),
                              -k * theta.z());
}

Trajectory::Trajectory(const std::vector<Segment> &segments, double blend_s,
                       const Eigen::Quaterniond &q_gi0)
{
    if (segments.empty()) throw ScenarioError("trajectory: no segments");
    if (!(blend_s >= 0.0) || !std::isfinite(blend_s))
        throw ScenarioError("trajectory: blend_s must be >= 0");
    const double half = 0.5 * blend_s;
    double t = 0.0;
    for (size_t i = 0; i < segments.size(); ++i) {
        const Segment &s = segments[i];
        if (!(s.duration_s > 0.0) || !std::isfinite(s.duration_s))
            throw ScenarioError("trajectory: segment " + std::to_string(i) +
                                " needs a positive duration_s");
        const double t_end = t + s.duration_s;
        if (s.profile.empty()) {
            const bool blend_in = half > 0.0 && i > 0 && segments[i - 1].profile.empty();
            const bool blend_out =
                half > 0.0 && i + 1 < segments.size() && segments[i + 1].profile.empty();
            const double a = t + (blend_in ? half : 0.0);
            const double b = t_end - (blend_out ? half : 0.0);
            if (b < a - 1e-12)
                throw ScenarioError("trajectory: blend_s " + std::to_string(blend_s) +
                                    " does not fit in segment " + std::to_string(i));
            if (b > a) {
                pieces_.push_back({Kind::Constant, a, b, s.rate_g_rad_s, s.rate_g_rad_s, a,
                                   Eigen::Quaterniond::Identity(), {}});
            }
            if (blend_out) {
                const Eigen::Vector3d &wn = segments[i + 1].rate_g_rad_s;
                pieces_.push_back({Kind::Blend, t_end - half, t_end + half, s.rate_g_rad_s,
                                   wn, t_end - half, Eigen::Quaterniond::Identity(), {}});
            }
        } else {
            double prev_t = 0.0;
            for (size_t k = 0; k < s.profile.size(); ++k) {
                const double tk = s.profile[k].first;
                if (!std::isfinite(tk) || tk < prev_t || tk > s.duration_s)
                    throw ScenarioError("trajectory: segment " + std::to_string(i) +
                                        " profile times must increase within the duration");
                if (k == 0 && tk > 0.0) {
                    pieces_.push_back({Kind::Constant, t, t + tk, s.profile[0].second,
                                       s.profile[0].second, t, Eigen::Quaterniond::Identity(),
                                       {}});
                } else if (k > 0 && tk > prev_t) {
                    pieces_.push_back({Kind::Linear, t + prev_t, t + tk,
                                       s.profile[k - 1].second, s.profile[k].second,
                                       t + prev_t, Eigen::Quaterniond::Identity(), {}});
                }
                prev_t = tk;
            }
            if (prev_t < s.duration_s) {
                const Eigen::Vector3d &wl = s.profile.back().second;
                pieces_.push_back({Kind::Constant, t + prev_t, t_end, wl, wl, t + prev_t,
                                   Eigen::Quaterniond::Identity(), {}});
            }
        }
        t = t_end;
    }
    end_s_ = t;
    // Extend to +-inf with the end rates.
    if (pieces_.front().kind != Kind::Constant) {
        const Eigen::Vector3d w = pieces_.front().w_a;
        const double t0 = pieces_.front().t0;
        pieces_.insert(pieces_.begin(), {Kind::Constant, t0 - 1.0, t0, w, w, t0,
                                         Eigen::Quaterniond::Identity(), {}});
    }
    if (pieces_.back().kind != Kind::Constant) {
        const Eigen::Vector3d w = pieces_.back().w_b;
        const double t1 = pieces_.back().t1;
        pieces_.push_back({Kind::Constant, t1, t1 + 1.0, w, w, t1,
                           Eigen::Quaterniond::Identity(), {}});
    }
    pieces_.front().t0 = -std::numeric_limits<double>::infinity();
    pieces_.back().t1 = std::numeric_limits<double>::infinity();

    // Anchor every piece: tau = 0 is the start of the first segment. The first piece is
    // constant, so its anchor may sit anywhere in it: put it at 0 when 0 lies inside,
    // otherwise at its end (tau = 0 then lies in a later piece: propagate from there).
    size_t k0 = 0;
    while (k0 + 1 < pieces_.size() && pieces_[k0].t1 <= 0.0) ++k0;
    // Anchor k0 at tau = 0 (k0 is constant, or a non-constant piece starting at 0).
    Piece &p0 = pieces_[k0];
    p0.t_anchor = (p0.kind == Kind::Constant) ? 0.0 : p0.t0;
    p0.q_anchor = q_gi0;
    auto fill_knots = [this](Piece &p) {
        if (p.kind == Kind::Constant) return;
        const double len = p.t1 - p.t0;
        const size_t n = static_cast<size_t>(std::max(1.0, std::ceil(len / kStepS - 1e-9)));
        const double h = len / static_cast<double>(n);
        p.knots.resize(n + 1);
        p.knots[0] = p.q_anchor;
        for (size_t j = 0; j < n; ++j) {
            const double ta = p.t0 + h * static_cast<double>(j);
            p.knots[j + 1] = integrate(p, ta, p.knots[j], ta + h);
        }
    };
    fill_knots(p0);
    for (size_t k = k0 + 1; k < pieces_.size(); ++k) {
        Piece &p = pieces_[k];
        p.t_anchor = p.t0;
        p.q_anchor = piece_q(pieces_[k - 1], p.t0);
        fill_knots(p);
    }
    for (size_t k = k0; k-- > 0;) {
        Piece &p = pieces_[k];  // before tau = 0: propagate backwards (constant only)
        if (p.kind != Kind::Constant)
            throw ScenarioError("trajectory: a profile must not start before tau = 0");
        p.t_anchor = p.t1;
        p.q_anchor = piece_q(pieces_[k + 1], p.t1);
    }
}

Eigen::Vector3d Trajectory::piece_rate(const Piece &p, double tau) const
{
    switch (p.kind) {
    case Kind::Constant:
        return p.w_a;
    case Kind::Blend: {
        const double s = smootherstep((tau - p.t0) / (p.t1 - p.t0));
        return (1.0 - s) * p.w_a + s * p.w_b;
    }
    case Kind::Linear: {
        const double x = std::clamp((tau - p.t0) / (p.t1 - p.t0), 0.0, 1.0);
        return (1.0 - x) * p.w_a + x * p.w_b;
    }
    }
    return p.w_a;
}

Eigen::Quaterniond Trajectory::integrate(const Piece &p, double ta,
                                         const Eigen::Quaterniond &qa, double tb) const
{
    // One 4th-order Magnus step for dC/dt = A(t) C, A = -[w x] (Iserles & Norsett 1999;
    // Blanes, Casas, Oteo & Ros 2009, eq. 4.2): C(tb) = exp(Omega) C(ta) with
    //   Omega = int A + 1/2 int int_{t2<t1} [A(t1), A(t2)]
    //         ~ -[theta x],  theta = int_ta^tb w dt - (sqrt(3)/12) h^2 (w_late x w_early),
    // w_early/late at the 2-point Gauss-Legendre nodes. int w uses 3-point Gauss-Legendre,
    // exact for the quintic smootherstep blend and for linear profiles. exp is exact
    // (q_exp_neg), so the quaternion stays unit and few steps accumulate little rounding.
    const double h = tb - ta;
    const double g3 = 0.5 * std::sqrt(0.6), g2 = 0.5 / std::sqrt(3.0);
    const Eigen::Vector3d int_w =
        (h / 18.0) * (5.0 * piece_rate(p, ta + (0.5 - g3) * h) + 8.0 * piece_rate(p, ta + 0.5 * h) +
                      5.0 * piece_rate(p, ta + (0.5 + g3) * h));
    const Eigen::Vector3d w_early = piece_rate(p, ta + (0.5 - g2) * h);
    const Eigen::Vector3d w_late = piece_rate(p, ta + (0.5 + g2) * h);
    const Eigen::Vector3d theta = int_w - (std::sqrt(3.0) / 12.0) * h * h * w_late.cross(w_early);
    return q_exp_neg(theta) * qa;
}

Eigen::Quaterniond Trajectory::piece_q(const Piece &p, double tau) const
{
    if (p.kind == Kind::Constant) {
        return q_exp_neg(p.w_a * (tau - p.t_anchor)) * p.q_anchor;
    }
    const size_t n = p.knots.size() - 1;
    const double h = (p.t1 - p.t0) / static_cast<double>(n);
    double fj = std::floor((tau - p.t0) / h);
    fj = std::clamp(fj, 0.0, static_cast<double>(n - 1));
    const size_t j = static_cast<size_t>(fj);
    const double tj = p.t0 + h * static_cast<double>(j);
    if (tau == tj) return p.knots[j];
    return integrate(p, tj, p.knots[j], tau);
}

const Trajectory::Piece &Trajectory::find(double tau) const
{
    auto it = std::upper_bound(pieces_.begin(), pieces_.end(), tau,
                               [](double t, const Piece &p) { return t < p.t1; });
    if (it == pieces_.end()) return pieces_.back();
    return *it;
}

Eigen::Vector3d Trajectory::rate_g(double tau_s) const { return piece_rate(find(tau_s), tau_s); }

Eigen::Quaterniond Trajectory::q_gi(double tau_s) const { return piece_q(find(tau_s), tau_s); }

}  // namespace starcal_sim
