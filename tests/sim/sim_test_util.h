// Helpers for the simulator's host tests: an independent implementation of the
// CONVENTIONS §2/§4 formulas (nothing here calls the simulator or lib/camera), a check
// counter and a scratch directory.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>

#include "io/dataset.h"

namespace simtest {

inline int g_failures = 0;

inline void check(bool ok, const std::string &what)
{
    if (!ok) {
        if (g_failures < 30) std::fprintf(stderr, "FAIL %s\n", what.c_str());
        ++g_failures;
    }
}

inline std::string fmt(const char *f, double a, double b = 0.0)
{
    char buf[256];
    std::snprintf(buf, sizeof buf, f, a, b);
    return buf;
}

// A fresh directory under the build tree's temp area, removed by the caller if wanted.
inline std::string scratch_dir(const std::string &name)
{
    const std::string d = std::filesystem::temp_directory_path().string() + "/starcal_simtest_" +
                          std::to_string(getpid()) + "_" + name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

inline void remove_dir(const std::string &d) { std::filesystem::remove_all(d); }

// R(q) = (w^2 - |r|^2) E + 2 r r^T + 2 w [r x]  (CONVENTIONS §2), written out.
inline Eigen::Matrix3d rot(const std::array<double, 4> &q)
{
    const double w = q[0];
    const Eigen::Vector3d r(q[1], q[2], q[3]);
    Eigen::Matrix3d sk;
    sk << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    return (w * w - r.squaredNorm()) * Eigen::Matrix3d::Identity() + 2.0 * r * r.transpose() +
           2.0 * w * sk;
}

// exp([theta x]) by Rodrigues' formula.
inline Eigen::Matrix3d rodrigues(const Eigen::Vector3d &th)
{
    const double a = th.norm();
    Eigen::Matrix3d k;
    k << 0, -th.z(), th.y(), th.z(), 0, -th.x(), -th.y(), th.x(), 0;
    if (a < 1e-12) return Eigen::Matrix3d::Identity() + k;
    return Eigen::Matrix3d::Identity() + std::sin(a) / a * k + (1.0 - std::cos(a)) / (a * a) * k * k;
}

// Rotation angle of a rotation matrix [rad], accurate at small angles.
inline double rot_angle(const Eigen::Matrix3d &m)
{
    const Eigen::Vector3d v(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
    return std::atan2(0.5 * v.norm(), 0.5 * (m.trace() - 1.0));
}

// CONVENTIONS §4 forward model.
inline Eigen::Vector2d project(const starcal_io::CameraJson &c, double pu, double pv,
                               const Eigen::Vector3d &s)
{
    const double xb = c.f_mm * s.x() / s.z(), yb = c.f_mm * s.y() / s.z();
    const double r2 = xb * xb + yb * yb;
    const double dx = xb * (c.q1 * r2 + c.q2 * r2 * r2) + c.p1 * (r2 + 2 * xb * xb) + 2 * c.p2 * xb * yb;
    const double dy = yb * (c.q1 * r2 + c.q2 * r2 * r2) + c.p2 * (r2 + 2 * yb * yb) + 2 * c.p1 * xb * yb;
    return Eigen::Vector2d(c.cx + (xb + dx) / pu, c.cy + (yb + dy) / pv);
}

inline std::string read_text(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

}  // namespace simtest
