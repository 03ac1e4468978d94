// True rotation of the gyro frame G: the rate profile w_G(t) and the exact attitude
// C_GI(t) (CONVENTIONS §2: dC_GI/dt = -[w_G x] C_GI).
//
// Trajectory time tau = t_s - frame0_t_s. Constant-rate pieces use the closed form
// C_GI(tau) = exp(-[w (tau - tau_a) x]) C_GI(tau_a); blends and linear profile pieces are
// integrated by a 4th-order Magnus method (exact exponential, Gauss-Legendre quadrature)
// with steps of at most kStepS (independent of the library's integrator); the first and
// last pieces extend to -inf / +inf with their end rates.
#pragma once

#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "sim/scenario.h"

namespace starcal_sim {

class Trajectory {
public:
    // q_gi0: C_GI at tau = 0; blend_s: smootherstep blend centred on each joint between
    // two constant-rate segments (0 = instant switch). Throws ScenarioError when a
    // blend does not fit inside its neighbouring segments.
    Trajectory(const std::vector<Segment> &segments, double blend_s,
               const Eigen::Quaterniond &q_gi0);

    Eigen::Vector3d rate_g(double tau_s) const;       // true w_G [rad/s]
    Eigen::Quaterniond q_gi(double tau_s) const;      // true q_GI (unit, w >= 0 not forced)
    double end_s() const { return end_s_; }           // sum of segment durations

    static constexpr double kStepS = 2e-3;            // Magnus step in non-constant pieces

private:
    enum class Kind { Constant, Blend, Linear };
    struct Piece {
        Kind kind;
        double t0, t1;                  // [t0, t1); first/last extend beyond
        Eigen::Vector3d w_a, w_b;       // rate at t0 and t1 (equal for Constant)
        double t_anchor;                // attitude known at t_anchor
        Eigen::Quaterniond q_anchor;
        std::vector<Eigen::Quaterniond> knots;  // RK4 states at t0 + k*kStepS
    };
    Eigen::Vector3d piece_rate(const Piece &p, double tau) const;
    Eigen::Quaterniond integrate(const Piece &p, double ta, const Eigen::Quaterniond &qa,
                                 double tb) const;
    Eigen::Quaterniond piece_q(const Piece &p, double tau) const;
    const Piece &find(double tau) const;

    std::vector<Piece> pieces_;
    double end_s_ = 0.0;
};

// Smootherstep s(x) = 10x^3 - 15x^4 + 6x^5 on [0,1] (C2: s', s'' vanish at both ends).
double smootherstep(double x);

// Quaternion of exp(-[theta x]) (rotation by -|theta| about theta), exact.
Eigen::Quaterniond q_exp_neg(const Eigen::Vector3d &theta);

}  // namespace starcal_sim
