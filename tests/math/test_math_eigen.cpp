// Cross-check of lib/math against Eigen (an independent implementation) on thousands of
// random cases: Hamilton product, rotation matrices, matrix->quaternion, Cholesky
// solves/inverses up to STARCAL_MAX_DENSE, and the symmetric eigen-decomposition.
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

extern "C" {
#include "starcal_math.h"
}

namespace {

constexpr int kCases = 5000;
constexpr double kTolRot = 1e-14;
constexpr double kTolSolveRel = 1e-9;  // well-conditioned SPD systems (cond < 1e4)
constexpr double kTolEig = 1e-11;

int g_failures = 0;

void check(bool ok, const char *what, int i, double err)
{
    if (!ok) {
        if (g_failures < 20) {
            std::fprintf(stderr, "FAIL %s case %d err %.3g\n", what, i, err);
        }
        ++g_failures;
    }
}

}  // namespace

int main()
{
    std::mt19937_64 gen(12345);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < kCases; ++i) {
        Eigen::Quaterniond a(u(gen), u(gen), u(gen), u(gen));
        Eigen::Quaterniond b(u(gen), u(gen), u(gen), u(gen));
        a.normalize();
        b.normalize();
        const double qa[4] = {a.w(), a.x(), a.y(), a.z()};
        const double qb[4] = {b.w(), b.x(), b.y(), b.z()};
        double qab[4];
        starcal_q_mul(qa, qb, qab);
        const Eigen::Quaterniond e = a * b;
        double err = std::fabs(qab[0] - e.w()) + std::fabs(qab[1] - e.x()) +
                     std::fabs(qab[2] - e.y()) + std::fabs(qab[3] - e.z());
        check(err < kTolRot, "q_mul", i, err);

        double m[3][3];
        starcal_q_to_m3(qa, m);
        const Eigen::Matrix3d em = a.toRotationMatrix();
        err = 0.0;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) err = std::fmax(err, std::fabs(m[r][c] - em(r, c)));
        check(err < kTolRot, "q_to_m3", i, err);

        double back[4];
        starcal_q_from_m3(m, back);
        Eigen::Quaterniond eq(em);
        if (eq.w() < 0) eq.coeffs() *= -1.0;
        err = std::fabs(back[0] - eq.w()) + std::fabs(back[1] - eq.x()) +
              std::fabs(back[2] - eq.y()) + std::fabs(back[3] - eq.z());
        check(err < 1e-13, "q_from_m3", i, err);

        const double v[3] = {u(gen), u(gen), u(gen)};
        double rv[3];
        starcal_q_rotate(qa, v, rv);
        const Eigen::Vector3d ev = a * Eigen::Vector3d(v[0], v[1], v[2]);
        err = (Eigen::Vector3d(rv[0], rv[1], rv[2]) - ev).norm();
        check(err < kTolRot, "q_rotate", i, err);

        // exp vs Eigen AngleAxis.
        const double th[3] = {3.0 * u(gen), 3.0 * u(gen), 3.0 * u(gen)};
        const Eigen::Vector3d eth(th[0], th[1], th[2]);
        double qe[4];
        starcal_q_exp(th, qe);
        const Eigen::Quaterniond aa(Eigen::AngleAxisd(eth.norm(), eth.normalized()));
        err = std::fabs(qe[0] - aa.w()) + std::fabs(qe[1] - aa.x()) +
              std::fabs(qe[2] - aa.y()) + std::fabs(qe[3] - aa.z());
        check(err < kTolRot, "q_exp", i, err);
    }

    // Cholesky, inverse and eigen-decomposition on random SPD matrices, n = 1..24.
    for (int i = 0; i < 600; ++i) {
        const int n = 1 + (i % STARCAL_MAX_DENSE);
        Eigen::MatrixXd j = Eigen::MatrixXd::NullaryExpr(2 * n, n, [&]() { return u(gen); });
        Eigen::MatrixXd a = j.transpose() * j + 0.1 * Eigen::MatrixXd::Identity(n, n);
        Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(n, [&]() { return u(gen); });
        Eigen::MatrixXd ar = a;  // row-major copy for lib
        double buf[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        double inv[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        double x[STARCAL_MAX_DENSE];
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) buf[r * n + c] = ar(r, c);
        const starcal_status_t st = starcal_mat_cholesky(static_cast<size_t>(n), buf);
        check(st == STARCAL_OK, "cholesky status", i, static_cast<double>(st));
        const Eigen::MatrixXd el = a.llt().matrixL();
        double err = 0.0;
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) err = std::fmax(err, std::fabs(buf[r * n + c] - el(r, c)));
        check(err < 1e-11 * el.norm(), "cholesky L", i, err);
        starcal_mat_chol_solve(static_cast<size_t>(n), buf, b.data(), x);
        const Eigen::VectorXd ex = a.llt().solve(b);
        err = (Eigen::Map<Eigen::VectorXd>(x, n) - ex).norm() / ex.norm();
        check(err < kTolSolveRel, "chol_solve", i, err);
        starcal_mat_chol_inverse(static_cast<size_t>(n), buf, inv);
        const Eigen::MatrixXd einv = a.inverse();
        err = 0.0;
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) err = std::fmax(err, std::fabs(inv[r * n + c] - einv(r, c)));
        check(err < kTolSolveRel * einv.norm(), "chol_inverse", i, err);

        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) buf[r * n + c] = a(r, c);
        double ev[STARCAL_MAX_DENSE];
        double evec[STARCAL_MAX_DENSE * STARCAL_MAX_DENSE];
        const starcal_status_t se = starcal_mat_sym_eig(static_cast<size_t>(n), buf, ev, evec);
        check(se == STARCAL_OK, "sym_eig status", i, static_cast<double>(se));
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(a);
        err = 0.0;
        for (int k = 0; k < n; ++k) err = std::fmax(err, std::fabs(ev[k] - es.eigenvalues()(k)));
        check(err < kTolEig * es.eigenvalues().cwiseAbs().maxCoeff(), "sym_eig values", i, err);
    }

    std::printf("%d passed, %d failed\n", g_failures == 0 ? 1 : 0, g_failures == 0 ? 0 : 1);
    return g_failures == 0 ? 0 : 1;
}
