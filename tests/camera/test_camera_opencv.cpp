// Cross-check of the camera model against OpenCV's projectPoints with the parameter
// conversion of CONVENTIONS §4: k1 = q1 f^2, k2 = q2 f^4, P1 = p2 f, P2 = p1 f,
// fx = f/pu, fy = f/pv. OpenCV is an independent implementation of the same model.
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

extern "C" {
#include "starcal_camera.h"
}

constexpr double kTolPx = 1e-9;

int main()
{
    const starcal_camera_params_t p = {516.5, 506.5, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    const double pitch = 0.00645;
    starcal_camera_t cam;
    if (starcal_camera_init(&cam, 1024u, 1024u, pitch, pitch, &p) != STARCAL_OK) return 1;
    const double f = p.f_mm;
    cv::Mat k = (cv::Mat_<double>(3, 3) << f / pitch, 0, p.cx, 0, f / pitch, p.cy, 0, 0, 1);
    cv::Mat dist = (cv::Mat_<double>(1, 5) << p.q1 * f * f, p.q2 * f * f * f * f, p.p2 * f,
                    p.p1 * f, 0.0);
    std::mt19937_64 gen(5);
    std::uniform_real_distribution<double> u(-0.18, 0.18);
    std::vector<cv::Point3d> obj;
    for (int i = 0; i < 5000; ++i) obj.emplace_back(u(gen), u(gen), 1.0);
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, img);
    int failed = 0;
    double worst = 0.0;
    for (size_t i = 0; i < obj.size(); ++i) {
        const double s[3] = {obj[i].x, obj[i].y, obj[i].z};
        double uv[2];
        if (starcal_camera_project(&cam, s, uv, nullptr, nullptr) != STARCAL_OK) ++failed;
        const double e = std::fmax(std::fabs(uv[0] - img[i].x), std::fabs(uv[1] - img[i].y));
        worst = std::fmax(worst, e);
        if (!(e < kTolPx)) ++failed;
    }
    std::printf("worst |starcal - OpenCV| = %.3g px\n", worst);
    std::printf("%d passed, %d failed\n", failed == 0 ? 1 : 0, failed == 0 ? 0 : 1);
    return failed == 0 ? 0 : 1;
}
