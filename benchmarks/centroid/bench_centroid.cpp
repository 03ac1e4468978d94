// Host timing of lib/centroid, one thread: a 1024 x 1024 16-bit frame with 50 stars
// (SNR 50-200, sigma 0.8-1.5 px) and 50 hot pixels. In the same run and on the same
// frame: OpenCV threshold + connectedComponentsWithStats (the peer), and the floor, a
// plain loop reading every pixel once. Medians of interleaved repetitions, in thread CPU
// time.
//   bench_centroid [repetitions]
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "../../tests/centroid/centroid_sim.hpp"

namespace {

volatile uint64_t g_sink;

// Thread CPU time: on a shared, loaded machine wall time counts other processes'
// time slices; the CPU time of this thread does not.
double now_s()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char **argv)
{
    const int reps = argc > 1 ? std::max(3, std::atoi(argv[1])) : 31;
    cv::setNumThreads(1);
    const int W = 1024, H = 1024;
    const csim::Noise noise;
    std::mt19937_64 gen(424242);
    std::uniform_real_distribution<double> uu(20, W - 20), lsnr(std::log(50.0), std::log(200.0)),
        usg(0.8, 1.5), lamp(std::log(300.0), std::log(30000.0));
    std::vector<csim::Star> stars;
    for (int i = 0; i < 50; ++i) {
        const double sg = usg(gen);
        stars.push_back({uu(gen), uu(gen), csim::flux_for_snr(std::exp(lsnr(gen)), sg, noise), sg});
    }
    std::vector<uint16_t> img = csim::render(W, H, stars, noise, gen);
    std::uniform_int_distribution<int> pix(0, W * H - 1);
    for (int i = 0; i < 50; ++i) {
        const size_t p = static_cast<size_t>(pix(gen));
        img[p] = static_cast<uint16_t>(std::min(65535.0, img[p] + std::exp(lamp(gen))));
    }
    const cv::Mat m(H, W, CV_16U, img.data());
    double med, sig;
    csim::median_mad(m, &med, &sig);
    const double thr = med + 5.0 * sig;

    auto ctx_fit = std::make_unique<starcal_centroid_ctx_t>();
    auto ctx_mean = std::make_unique<starcal_centroid_ctx_t>();
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    if (starcal_centroid_init(ctx_fit.get(), &cfg) != STARCAL_OK) return 1;
    cfg.method = STARCAL_CENTROID_MEAN;
    if (starcal_centroid_init(ctx_mean.get(), &cfg) != STARCAL_OK) return 1;
    starcal_frame_view_t f{};
    f.data16 = img.data();
    f.width_px = W;
    f.height_px = H;
    f.stride_px = W;
    f.bit_depth = 16;

    std::vector<double> t_floor, t_fit, t_mean, t_cv;
    uint32_t n_fit = 0, n_mean = 0;
    int n_cv = 0;
    for (int r = 0; r < reps; ++r) {
        double t0 = now_s();
        uint64_t s = 0;
        for (size_t i = 0; i < img.size(); ++i) s += img[i];
        g_sink = s;
        t_floor.push_back(now_s() - t0);

        starcal_centroid_result_t res{};
        t0 = now_s();
        if (starcal_centroid_run(ctx_fit.get(), &f, &res) != STARCAL_OK) return 1;
        t_fit.push_back(now_s() - t0);
        n_fit = res.n_spots;

        t0 = now_s();
        if (starcal_centroid_run(ctx_mean.get(), &f, &res) != STARCAL_OK) return 1;
        t_mean.push_back(now_s() - t0);
        n_mean = res.n_spots;

        t0 = now_s();
        cv::Mat bin16, bin8, labels, st, cents;
        cv::threshold(m, bin16, thr, 255.0, cv::THRESH_BINARY);
        bin16.convertTo(bin8, CV_8U);
        n_cv = cv::connectedComponentsWithStats(bin8, labels, st, cents, 8, CV_32S) - 1;
        t_cv.push_back(now_s() - t0);
    }
    const double px = static_cast<double>(W) * H;
    const double mf = median(t_floor), mfit = median(t_fit), mmean = median(t_mean),
                 mcv = median(t_cv);
    std::printf("1024x1024 16-bit, 50 stars + 50 hot pixels, %d interleaved repetitions, "
                "one thread, medians of thread CPU time\n", reps);
    std::printf("floor (read every pixel once): %8.3f ms  %6.3f ns/px\n", mf * 1e3, mf / px * 1e9);
    std::printf("starcal centroid (fit, default): %8.3f ms  %6.3f ns/px  %5.2fx floor  %u spots\n",
                mfit * 1e3, mfit / px * 1e9, mfit / mf, n_fit);
    std::printf("starcal centroid (mean):       %8.3f ms  %6.3f ns/px  %5.2fx floor  %u spots\n",
                mmean * 1e3, mmean / px * 1e9, mmean / mf, n_mean);
    std::printf("OpenCV threshold+CCwithStats:  %8.3f ms  %6.3f ns/px  %5.2fx floor  %d components\n",
                mcv * 1e3, mcv / px * 1e9, mcv / mf, n_cv);
    std::printf("speed-up vs OpenCV: fit %.2fx, mean %.2fx\n", mcv / mfit, mcv / mmean);
    std::printf("context RAM at default capacities: %u bytes\n", starcal_centroid_context_bytes());
    return 0;
}
