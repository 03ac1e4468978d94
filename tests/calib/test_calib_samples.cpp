// Host test on the independent simulator's paper_sample (/work/shared/samples): the hip
// column is used only as the truth identification (catalogue index of each star image),
// the gyro rates are integrated here to q_{G_k G_0}, and ACFCM (mounting estimated from
// the sensor.json initial value, and fixed at truth.json's), and bundle adjustment must
// land within K_SIGMA reported sigmas of truth.json's camera.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <vector>

#include "io/dataset.h"
#include "starcal_calib.h"
#include "starcal_catalog.h"
#include "starcal_math.h"

static constexpr double K_SIGMA = 4.0; // |estimate - truth| <= 4 reported sigma
static const char *k_dir = "/work/shared/samples/paper_sample";

static starcal_calib_t g_cal;
static starcal_catalog_t g_cat;

int main()
{
    starcal_io::Dataset ds;
    try {
        ds = starcal_io::read_dataset(k_dir);
    } catch (const std::exception &e) {
        std::printf("FAIL reading %s: %s\n", k_dir, e.what());
        return 1;
    }
    std::ifstream bf(STARCAL_DEFAULT_CATALOG, std::ios::binary);
    std::vector<uint8_t> blob((std::istreambuf_iterator<char>(bf)), std::istreambuf_iterator<char>());
    if (starcal_catalog_init(&g_cat, blob.data(), blob.size()) != STARCAL_OK) {
        std::printf("FAIL catalogue\n");
        return 1;
    }
    // Gyro: instantaneous rates; C_{G(t+dt)G} = exp(-[θ x]) with θ the trapezoid of the
    // rates over the interval (split at frame times, rate linearly interpolated).
    const auto &gy = *ds.gyro;
    std::vector<std::array<double, 4>> q_frames;
    double q[4] = {1, 0, 0, 0};
    size_t gi = 0;
    double t_cur = ds.frames[0].t_s;
    while (gi + 1 < gy.size() && gy[gi + 1].t_s <= t_cur) {
        ++gi;
    }
    auto rate_at = [&](double t, size_t i, double w[3]) {
        const double a = (t - gy[i].t_s) / (gy[i + 1].t_s - gy[i].t_s);
        for (int j = 0; j < 3; ++j) {
            w[j] = (1 - a) * gy[i].w[j] + a * gy[i + 1].w[j];
        }
    };
    for (size_t k = 0; k < ds.frames.size(); ++k) {
        const double t_end = ds.frames[k].t_s;
        while (t_cur < t_end - 1e-12) {
            const double t_next = std::fmin(t_end, gy[gi + 1].t_s);
            double w0[3], w1[3];
            rate_at(t_cur, gi, w0);
            rate_at(t_next, gi, w1);
            double th[3];
            for (int j = 0; j < 3; ++j) {
                th[j] = -0.5 * (w0[j] + w1[j]) * (t_next - t_cur);
            }
            double dq[4], qn[4];
            starcal_q_exp(th, dq);
            starcal_q_mul(dq, q, qn);
            if (starcal_q_normalize(qn, q) != STARCAL_OK) {
                std::printf("FAIL gyro integration\n");
                return 1;
            }
            t_cur = t_next;
            if (t_cur >= gy[gi + 1].t_s && gi + 2 < gy.size()) {
                ++gi;
            }
        }
        q_frames.push_back({q[0], q[1], q[2], q[3]});
    }
    std::map<int64_t, uint32_t> frame_index;
    for (size_t k = 0; k < ds.frames.size(); ++k) {
        frame_index[ds.frames[k].id] = (uint32_t)k;
    }
    std::vector<starcal_calib_frame_t> frames(ds.frames.size());
    std::vector<starcal_calib_obs_t> obs;
    std::vector<std::vector<starcal_calib_obs_t>> per(ds.frames.size());
    uint32_t not_found = 0;
    for (const auto &c : *ds.centroids) {
        uint16_t idx = 0;
        if (!c.hip || *c.hip == 0 || starcal_catalog_find_hip(&g_cat, *c.hip, &idx) != STARCAL_OK) {
            ++not_found;
            continue;
        }
        const uint32_t k = frame_index.at(c.frame);
        per[k].push_back({(float)c.u_px, (float)c.v_px, idx, (uint16_t)k});
    }
    for (size_t k = 0; k < frames.size(); ++k) {
        starcal_calib_frame_t &f = frames[k];
        f = {};
        f.t_us = (int64_t)std::llround(ds.frames[k].t_s * 1e6);
        for (int j = 0; j < 4; ++j) {
            f.q_gk_g0[j] = q_frames[k][j];
        }
        f.first_obs = (uint32_t)obs.size();
        f.n_obs = (uint16_t)per[k].size();
        obs.insert(obs.end(), per[k].begin(), per[k].end());
    }
    std::printf("paper_sample: %zu frames, %zu star images (%u without a catalogue star)\n",
                frames.size(), obs.size(), not_found);
    starcal_calib_data_t d{};
    d.frames = frames.data();
    d.n_frames = (uint32_t)frames.size();
    d.obs = obs.data();
    d.n_obs = (uint32_t)obs.size();
    d.star_fn = [](void *user, uint16_t star, uint32_t, double u[3]) -> starcal_status_t {
        return starcal_catalog_unit(static_cast<const starcal_catalog_t *>(user), star, u);
    };
    d.star_user = &g_cat;
    d.n_segments = 1;
    const auto &s = ds.sensor;
    const starcal_camera_params_t p0 = {s.camera.cx, s.camera.cy, s.camera.f_mm, s.camera.q1,
                                        s.camera.q2, s.camera.p1, s.camera.p2};
    const auto &tc = ds.truth->camera;
    const double truth[7] = {tc.cx, tc.cy, tc.f_mm, tc.q1, tc.q2, tc.p1, tc.p2};
    int fail = 0;
    struct Case {
        const char *name;
        starcal_calib_method_t m;
        starcal_calib_mounting_mode_t mode;
    } cases[] = {{"acfcm mounting estimated", STARCAL_CALIB_ACFCM, STARCAL_CALIB_MOUNT_ESTIMATE},
                 {"acfcm mounting fixed at truth", STARCAL_CALIB_ACFCM, STARCAL_CALIB_MOUNT_FIXED},
                 {"bundle adjustment", STARCAL_CALIB_BA, STARCAL_CALIB_MOUNT_FIXED}};
    for (const Case &cs : cases) {
        starcal_calib_model_t f{};
        if (starcal_camera_init(&f.camera, (uint32_t)s.width, (uint32_t)s.height, s.pitch_mm[0],
                                s.pitch_mm[1], &p0) != STARCAL_OK) {
            return 1;
        }
        const auto &qm = (cs.mode == STARCAL_CALIB_MOUNT_FIXED) ? *ds.truth->mounting_q_sg : *s.mounting_q_sg;
        for (int j = 0; j < 4; ++j) {
            f.q_sg[j] = qm[j];
        }
        if (starcal_calib_init(&g_cal, &f) != STARCAL_OK) {
            return 1;
        }
        starcal_calib_config_t cfg;
        starcal_calib_config_default(&cfg);
        cfg.method = cs.m;
        cfg.mounting_mode = cs.mode;
        cfg.centroid_sigma_px = *s.centroid_sigma_px;
        cfg.gyro_arw_rad_rts = s.gyro->arw_deg_rth * M_PI / 180.0 / 60.0;
        cfg.gyro_bias_sigma_rad_s = s.gyro->bias_deg_h * M_PI / 180.0 / 3600.0;
        starcal_status_t st = starcal_calib_start(&g_cal, &cfg, &d);
        while (st == STARCAL_OK || st == STARCAL_IN_PROGRESS) {
            st = starcal_calib_step(&g_cal, 1u << 30);
            if (st == STARCAL_OK) {
                break;
            }
        }
        starcal_calib_result_t r;
        if (st != STARCAL_OK || starcal_calib_result(&g_cal, &r) != STARCAL_OK) {
            std::printf("FAIL %s: run %d\n", cs.name, (int)st);
            fail = 1;
            continue;
        }
        const double est[7] = {r.camera.p.cx, r.camera.p.cy, r.camera.p.f_mm, r.camera.p.q1,
                               r.camera.p.q2, r.camera.p.p1, r.camera.p.p2};
        std::printf("%s: status %d, accepted %d, flags 0x%x, rms %.4f/%.4f px, %u stars, %u iterations, cond %.3g\n",
                    cs.name, (int)r.status, (int)r.accepted, (unsigned)r.flags, r.residual_rms_px[0],
                    r.residual_rms_px[1], r.stars_used, r.iterations, r.condition_number);
        for (int j = 0; j < 7; ++j) {
            const double z = (est[j] - truth[j]) / r.sigma[j];
            std::printf("  %-5s est %.9g truth %.9g sigma %.3g (plain %.3g) z %.2f\n",
                        starcal_calib_slot_name(cs.m, (uint32_t)j), est[j], truth[j], r.sigma[j],
                        r.sigma_plain[j], z);
            if (!(std::fabs(z) <= K_SIGMA)) {
                fail = 1;
            }
        }
        if (r.status != STARCAL_CALIB_CONVERGED) {
            fail = 1;
        }
    }
    std::printf(fail ? "FAIL\n" : "PASS\n");
    return fail;
}
