// Host benchmark of lib/identify: time per lost-in-space solve and per tracking update on
// a dataset's centroid lists (CONVENTIONS §5), with the work counters of each solve.
//
//   bench_identify DATASET CATALOG [--repeat N] [--csv FILE] [--track]
//
// Lost in space: every frame solved on its own, N times (the fastest of the N is the
// frame's time, to keep other processes' noise out). --track: tracking updates from the
// truth-free prediction of the previous frame's solution propagated by the frame-to-frame
// attitude change of the previous two solutions (constant-rate), covariance 0.05 deg.
// Times are the calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID), so that other
// processes on a shared machine do not inflate them. Prints median, 99th percentile and
// worst; the CSV has one row per frame.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "catgen.h"
#include "io/dataset.h"
#include "starcal_catalog.h"
#include "starcal_identify.h"
#include "starcal_math.h"

namespace {

double cpu_us()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

struct Row {
    int64_t frame;
    int solved;
    int mode;
    unsigned n_matched;
    unsigned n_triangles;
    unsigned n_candidates;
    unsigned n_verified;
    double us;
};

double pct(std::vector<double> v, double p)
{
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t i = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
    return v[std::min(i, v.size() - 1)];
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_identify DATASET CATALOG [--repeat N] [--csv FILE] "
                             "[--track]\n");
        return 2;
    }
    const std::string dir = argv[1];
    int repeat = 1;
    std::string csv;
    bool track = false;
    for (int i = 3; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
        else if (a == "--csv" && i + 1 < argc) csv = argv[++i];
        else if (a == "--track") track = true;
        else { std::fprintf(stderr, "bench_identify: unknown argument %s\n", a.c_str()); return 2; }
    }
    const auto sensor = starcal_io::read_sensor_json(dir + "/sensor.json");
    const auto frames = starcal_io::read_frames_csv(dir + "/frames.csv");
    const auto cents = starcal_io::read_centroids_csv(dir + "/centroids.csv", frames);
    const std::vector<uint8_t> blob = starcal_catgen::read_file(argv[2]);
    static starcal_catalog_t cat;
    if (starcal_catalog_init(&cat, blob.data(), blob.size()) != STARCAL_OK) return 3;
    const starcal_camera_params_t p{sensor.camera.cx, sensor.camera.cy, sensor.camera.f_mm,
                                    sensor.camera.q1, sensor.camera.q2, sensor.camera.p1,
                                    sensor.camera.p2};
    starcal_camera_t cam;
    if (starcal_camera_init(&cam, static_cast<uint32_t>(sensor.width),
                            static_cast<uint32_t>(sensor.height), sensor.pitch_mm[0],
                            sensor.pitch_mm[1], &p) != STARCAL_OK) return 3;
    starcal_identify_sky_t sky;
    if (starcal_identify_sky_from_catalog(&sky, &cat) != STARCAL_OK) return 3;
    starcal_identify_config_t cfg;
    if (starcal_identify_config_default(&cfg, &cam) != STARCAL_OK) return 3;
    if (sensor.centroid_sigma_px && *sensor.centroid_sigma_px > 0)
        cfg.centroid_sigma_px = *sensor.centroid_sigma_px;
    auto ctx = std::make_unique<starcal_identify_t>();
    if (starcal_identify_init(ctx.get(), &cfg, &sky) != STARCAL_OK) return 3;
    auto res = std::make_unique<starcal_identify_result_t>();

    std::map<int64_t, std::vector<starcal_spot_t>> spots;
    for (const auto &c : cents) {
        starcal_spot_t s{};
        s.u_px = c.u_px;
        s.v_px = c.v_px;
        s.flux = static_cast<float>(c.flux);
        auto &v = spots[c.frame];
        if (v.size() < STARCAL_MAX_IDENTIFY_SPOTS) v.push_back(s);
    }
    std::vector<Row> rows;
    double q_prev[4] = {1, 0, 0, 0}, q_prev2[4] = {1, 0, 0, 0};
    int have = 0;
    for (const auto &fr : frames) {
        auto &v = spots[fr.id];
        double best = 1e300;
        for (int r = 0; r < repeat; ++r) {
            const double t0 = cpu_us();
            starcal_status_t st;
            if (track && have >= 1) {
                // Constant-rate prediction q_k = (q_{k-1} q_{k-2}^-1) q_{k-1}.
                double c2[4], d[4], qp[4];
                starcal_q_conj(q_prev2, c2);
                starcal_q_mul(q_prev, c2, d);
                if (have < 2) starcal_q_identity(d);
                starcal_q_mul(d, q_prev, qp);
                const double s2 = std::pow(0.05 * STARCAL_PI / 180.0, 2);
                const double cov[3][3] = {{s2, 0, 0}, {0, s2, 0}, {0, 0, s2}};
                st = starcal_identify_track(ctx.get(), v.data(), v.size(), qp, cov, res.get());
            } else {
                st = starcal_identify_lost_in_space(ctx.get(), v.data(), v.size(), res.get());
            }
            const double t1 = cpu_us();
            if (st != STARCAL_OK) return 4;
            best = std::min(best, t1 - t0);
        }
        rows.push_back({fr.id, res->solved, static_cast<int>(res->mode), res->n_matched,
                        res->n_triangles, res->n_candidates, res->n_verified, best});
        if (res->solved) {
            for (int k = 0; k < 4; ++k) { q_prev2[k] = q_prev[k]; q_prev[k] = res->q_si[k]; }
            have = std::min(have + 1, 2);
        } else {
            have = 0;
        }
    }
    std::vector<double> all, ok, fail, trk;
    int n_ok = 0, n_trk = 0;
    for (const auto &r : rows) {
        all.push_back(r.us);
        (r.solved ? ok : fail).push_back(r.us);
        n_ok += r.solved;
        if (r.mode == STARCAL_IDENTIFY_MODE_TRACKING) { trk.push_back(r.us); ++n_trk; }
    }
    std::printf("%s: %zu frames, %d solved (%d tracking); time per frame [us]: median %.1f, "
                "p99 %.1f, worst %.1f; solved median %.1f; unsolved median %.1f worst %.1f; "
                "tracking median %.1f p99 %.1f\n",
                dir.c_str(), rows.size(), n_ok, n_trk, pct(all, 0.5), pct(all, 0.99),
                pct(all, 1.0), pct(ok, 0.5), pct(fail, 0.5), pct(fail, 1.0), pct(trk, 0.5),
                pct(trk, 0.99));
    if (!csv.empty()) {
        FILE *f = std::fopen(csv.c_str(), "w");
        if (!f) return 5;
        std::fprintf(f, "frame,solved,mode,n_matched,n_triangles,n_candidates,n_verified,time_us\n");
        for (const auto &r : rows)
            std::fprintf(f, "%lld,%d,%d,%u,%u,%u,%u,%.1f\n", static_cast<long long>(r.frame),
                         r.solved, r.mode, r.n_matched, r.n_triangles, r.n_candidates,
                         r.n_verified, r.us);
        std::fclose(f);
    }
    return 0;
}
