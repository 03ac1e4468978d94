// `starcal identify`: per-frame star identification and attitude (docs/identify.md).
//
// With a gyro stream the first frame is solved lost-in-space and every later frame is
// tracked from the last solved attitude propagated by the gyro through the sensor.json
// mounting (C_{S_k I} = C_SG dC_G(j->k) C_SG^T C_{S_j I}, CONVENTIONS §2); without one,
// every frame is solved lost-in-space on its own. The gyro is integrated by lib/gyro
// (starcal_gyro_*, the on-board path; as `starcal propagate`). The hip column of
// centroids.csv and truth.json are never read.
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "catgen.h"
#include "cli.h"
#include "io/dataset.h"
#include "io/fs_util.h"
#include "starcal_catalog.h"
#include "starcal_gyro.h"
#include "starcal_identify.h"
#include "starcal_math.h"

namespace {

const char *kUsage =
    "usage: starcal identify DATASET [--out DIR] [--catalog FILE] [--lis]\n"
    "                        [--mounting-tol-deg DEG] [--photometric-tol-mag MAG]\n"
    "\n"
    "Identifies the stars of every frame of DATASET (sensor.json, frames.csv,\n"
    "centroids.csv; gyro.csv or gyro_inc.csv optional) and writes\n"
    "  attitudes.csv  frame,qw,qx,qy,qz,n_matched,status   (q_SI, CONVENTIONS §2)\n"
    "  matches.csv    frame,u_px,v_px,hip                  (u, v as in centroids.csv)\n"
    "into DATASET, or DIR when given. status is `ok` (quaternion written) or\n"
    "`no_solution` (quaternion empty, n_matched 0). With a gyro stream the first\n"
    "frame is solved lost-in-space and later frames are tracked from the gyro\n"
    "prediction (falling back to lost-in-space); without one, or with --lis, every\n"
    "frame is solved lost-in-space on its own.\n"
    "\n"
    "  --out DIR             output directory (created), default DATASET\n"
    "  --catalog FILE        catalogue blob (catalog_gen); default: the catalogue built\n"
    "                        for DATASET's sensor.json (cached, see catalog_gen)\n"
    "  --lis                 lost-in-space on every frame even when a gyro is present\n"
    "  --mounting-tol-deg X  1-sigma uncertainty of the sensor.json mounting used to\n"
    "                        widen the tracking gate [deg], default 10\n"
    "  --photometric-tol-mag X  a match whose flux is more than X mag off the frame's\n"
    "                        flux-magnitude relation is dropped, default 1; 0 turns the\n"
    "                        check off (images whose fluxes do not follow magnitudes:\n"
    "                        background-subtracted and clipped, saturated)\n"
    "\n"
    "example:\n"
    "  starcal identify /work/shared/samples/paper_sample --out out/paper_id\n"
    "\n"
    "exit codes: 0 at least one frame solved, 1 no frame solved, 2 bad input\n";

int bad(const std::string &msg)
{
    std::fprintf(stderr, "starcal identify: %s\n(see starcal identify --help)\n", msg.c_str());
    return starcal_cli::kExitBadInput;
}

bool parse_double(const std::string &s, double &out)
{
    char *end = nullptr;
    errno = 0;
    out = std::strtod(s.c_str(), &end);
    return !s.empty() && *end == '\0' && errno == 0 && std::isfinite(out);
}

// Gyro stream as rates (gyro.csv) or increments (gyro_inc.csv), stamps on the gyro clock.
struct Gyro {
    std::vector<double> t_s;               // gyro-clock stamp of each sample [s]
    std::vector<std::array<double, 3>> v;  // rate [rad/s] or increment [rad]
    bool increments = false;
};

// Gyro attitude of a frame: q_{G(t) G_ref} of the lib/gyro segment that covers the frame.
struct FrameGyro {
    bool valid = false;
    uint32_t segment = 0;
    double q_g_gref[4] = {1.0, 0.0, 0.0, 0.0};
};

constexpr double kMaxGapSamples = 5.0;  // a segment breaks after 5 sample intervals

int64_t to_us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

// Feeds the stream to lib/gyro and reads q_{G(t_k) G_ref} at every frame time once it is
// final (the loop of `starcal propagate`). A frame outside every segment stays invalid;
// frames are read in time order (ties by file order).
std::vector<FrameGyro> frame_gyro(const Gyro &g, const std::vector<starcal_io::Frame> &frames,
                                  const starcal_gyro_config_t &cfg, std::string &err)
{
    std::vector<FrameGyro> out(frames.size());
    static starcal_gyro_t gyro;  // 8 KiB: keep it off the stack
    if (starcal_gyro_init(&gyro, &cfg) != STARCAL_OK) {
        err = "gyro configuration rejected (time_offset_s, rate_hz)";
        return out;
    }
    std::vector<size_t> order(frames.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return frames[a].t_s < frames[b].t_s; });
    size_t next = 0;
    auto query_until = [&](int64_t t_limit_us) {
        int64_t t_first = 0;
        if (starcal_gyro_span(&gyro, &t_first, nullptr, nullptr) != STARCAL_OK) return;
        while (next < order.size() && to_us(frames[order[next]].t_s) <= t_limit_us) {
            const starcal_io::Frame &fr = frames[order[next]];
            const int64_t t_us = to_us(fr.t_s);
            const double rest_s = fr.t_s - static_cast<double>(t_us) * 1e-6;
            FrameGyro &fg = out[order[next]];
            if (t_us >= t_first &&
                starcal_gyro_attitude_at(&gyro, t_us, rest_s, fg.q_g_gref, nullptr) ==
                    STARCAL_OK) {
                fg.valid = true;
                fg.segment = starcal_gyro_segment(&gyro);
            }
            ++next;
        }
    };
    for (size_t i = 0; i < g.t_s.size() && next < order.size(); ++i) {
        const double v[3] = {g.v[i][0], g.v[i][1], g.v[i][2]};
        starcal_status_t st = starcal_gyro_add(&gyro, to_us(g.t_s[i]), v);
        if (st != STARCAL_OK) {
            // A refusal that ends the segment: read the frames it still covers, then start
            // the next segment with this sample (a gap sample is re-submitted).
            int64_t t_last = 0;
            if (starcal_gyro_span(&gyro, nullptr, nullptr, &t_last) == STARCAL_OK) {
                query_until(t_last);
            }
            if (st == STARCAL_ERR_GYRO_GAP) st = starcal_gyro_add(&gyro, to_us(g.t_s[i]), v);
            if (st != STARCAL_OK) continue;
        }
        int64_t t_final = 0;
        if (starcal_gyro_span(&gyro, nullptr, &t_final, nullptr) == STARCAL_OK) {
            query_until(t_final);
        }
    }
    int64_t t_last = 0;
    if (starcal_gyro_span(&gyro, nullptr, nullptr, &t_last) == STARCAL_OK) query_until(t_last);
    return out;
}

// q_{G(t_k) G(t_j)} = q_{G_k G_ref} (x) q_{G_j G_ref}*: false unless both frames are in the
// same segment.
bool gyro_delta(const FrameGyro &j, const FrameGyro &k, double q_out[4])
{
    starcal_q_identity(q_out);
    if (!j.valid || !k.valid || j.segment != k.segment) return false;
    double qj_c[4];
    starcal_q_conj(j.q_g_gref, qj_c);
    starcal_q_mul(k.q_g_gref, qj_c, q_out);
    return true;
}

double rotation_angle(const double q[4])
{
    const double v = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    return 2.0 * std::atan2(v, std::fabs(q[0]));
}

int run(const std::vector<std::string> &args)
{
    if (starcal_cli::wants_help(args)) {
        std::fputs(kUsage, stdout);
        return starcal_cli::kExitOk;
    }
    std::string dir, out_dir, catalog_path;
    bool force_lis = false;
    double mount_tol_deg = 10.0;
    double phot_tol_mag = -1.0;  // < 0: the library's default
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string &a = args[i];
        if (a == "--out" || a == "--catalog" || a == "--mounting-tol-deg" ||
            a == "--photometric-tol-mag") {
            if (i + 1 >= args.size()) return bad(a + " needs a value");
            const std::string &v = args[++i];
            if (a == "--out") {
                out_dir = v;
            } else if (a == "--catalog") {
                catalog_path = v;
            } else if (a == "--photometric-tol-mag") {
                if (!parse_double(v, phot_tol_mag) || phot_tol_mag < 0.0 || phot_tol_mag > 10.0) {
                    return bad("--photometric-tol-mag: '" + v + "' is not a magnitude in 0..10");
                }
            } else if (!parse_double(v, mount_tol_deg) || mount_tol_deg < 0.0 ||
                       mount_tol_deg > 90.0) {
                return bad("--mounting-tol-deg: '" + v + "' is not an angle in 0..90");
            }
        } else if (a == "--lis") {
            force_lis = true;
        } else if (!a.empty() && a[0] == '-') {
            return bad("unknown option '" + a + "'");
        } else if (dir.empty()) {
            dir = a;
        } else {
            return bad("more than one DATASET given ('" + dir + "', '" + a + "')");
        }
    }
    if (dir.empty()) return bad("no DATASET given");
    if (out_dir.empty()) out_dir = dir;

    using starcal_io::join_path;
    const std::string sensor_path = join_path(dir, "sensor.json");
    const starcal_io::SensorJson sensor = starcal_io::read_sensor_json(sensor_path);
    const std::vector<starcal_io::Frame> frames =
        starcal_io::read_frames_csv(join_path(dir, "frames.csv"));
    std::vector<starcal_io::Centroid> cents =
        starcal_io::read_centroids_csv(join_path(dir, "centroids.csv"), frames);
    for (auto &c : cents) c.hip.reset();  // truth: identification never looks at it

    Gyro gyro;
    if (starcal_io::file_exists(join_path(dir, "gyro.csv"))) {
        for (const auto &s : starcal_io::read_gyro_csv(join_path(dir, "gyro.csv"))) {
            gyro.t_s.push_back(s.t_s);
            gyro.v.push_back(s.w);
        }
    } else if (starcal_io::file_exists(join_path(dir, "gyro_inc.csv"))) {
        gyro.increments = true;
        for (const auto &s : starcal_io::read_gyro_inc_csv(join_path(dir, "gyro_inc.csv"))) {
            gyro.t_s.push_back(s.t_s);
            gyro.v.push_back(s.d);
        }
    }
    const bool tracking = !force_lis && gyro.t_s.size() >= 2;
    double q_sg[4] = {1.0, 0.0, 0.0, 0.0};
    if (tracking) {
        if (!sensor.mounting_q_sg) {
            return bad(sensor_path + ": a gyro stream needs mounting_q_sg");
        }
        for (int k = 0; k < 4; ++k) q_sg[k] = (*sensor.mounting_q_sg)[k];
    }
    std::vector<FrameGyro> fgyro;
    if (tracking) {
        starcal_gyro_config_t gcfg;
        if (starcal_gyro_config_default(&gcfg) != STARCAL_OK) return bad("internal: gyro defaults");
        gcfg.input = gyro.increments ? STARCAL_GYRO_INCREMENT : STARCAL_GYRO_RATE;
        gcfg.time_offset_s = sensor.gyro ? sensor.gyro->time_offset_s : 0.0;
        // Segment break after kMaxGapSamples intervals of the nominal rate (or, without a
        // gyro block, of the stream's median interval).
        double h_s = 0.0;
        if (sensor.gyro && sensor.gyro->rate_hz > 0.0) {
            h_s = 1.0 / sensor.gyro->rate_hz;
        } else {
            std::vector<double> d;
            for (size_t i = 1; i < gyro.t_s.size(); ++i) d.push_back(gyro.t_s[i] - gyro.t_s[i - 1]);
            std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2),
                             d.end());
            h_s = d[d.size() / 2];
        }
        gcfg.max_gap_s = std::min(100.0, kMaxGapSamples * h_s);
        std::string gerr;
        fgyro = frame_gyro(gyro, frames, gcfg, gerr);
        if (!gerr.empty()) return bad(sensor_path + ": " + gerr);
    }

    starcal_camera_params_t params{sensor.camera.cx, sensor.camera.cy, sensor.camera.f_mm,
                                   sensor.camera.q1, sensor.camera.q2, sensor.camera.p1,
                                   sensor.camera.p2};
    starcal_camera_t cam;
    if (starcal_camera_init(&cam, static_cast<uint32_t>(sensor.width),
                            static_cast<uint32_t>(sensor.height), sensor.pitch_mm[0],
                            sensor.pitch_mm[1], &params) != STARCAL_OK) {
        return bad(sensor_path + ": camera not valid (size, pitch or intrinsics)");
    }

    if (catalog_path.empty()) {
        catalog_path = starcal_catgen::cached_catalog_for(
            starcal_catgen::options_from_sensor_json(sensor_path));
    }
    const std::vector<uint8_t> blob = starcal_catgen::read_file(catalog_path);
    starcal_catalog_t cat;
    starcal_status_t st = starcal_catalog_init(&cat, blob.data(), blob.size());
    if (st != STARCAL_OK) {
        return bad(catalog_path + ": " + starcal_status_str(st));
    }
    starcal_identify_sky_t sky;
    st = starcal_identify_sky_from_catalog(&sky, &cat);
    if (st != STARCAL_OK) return bad(catalog_path + ": " + starcal_status_str(st));
    starcal_identify_config_t cfg;
    if (starcal_identify_config_default(&cfg, &cam) != STARCAL_OK) return bad("config");
    if (sensor.centroid_sigma_px && *sensor.centroid_sigma_px > 0.0) {
        cfg.centroid_sigma_px = *sensor.centroid_sigma_px;
    }
    if (phot_tol_mag >= 0.0) cfg.photometric_tol_mag = phot_tol_mag;
    auto ctx = std::make_unique<starcal_identify_t>();
    st = starcal_identify_init(ctx.get(), &cfg, &sky);
    if (st != STARCAL_OK) {
        return bad(sensor_path + ": identification cannot be configured for this sensor and "
                   "catalogue (" + std::string(starcal_status_str(st)) + ")");
    }

    // Spots of each frame, in file order.
    std::map<int64_t, std::vector<size_t>> by_frame;
    for (size_t i = 0; i < cents.size(); ++i) by_frame[cents[i].frame].push_back(i);

    const double arw_rad_rts =
        sensor.gyro ? sensor.gyro->arw_deg_rth * STARCAL_PI / 180.0 / 60.0 : 0.0;
    const double bias_rad_s =
        sensor.gyro ? sensor.gyro->bias_deg_h * STARCAL_PI / 180.0 / 3600.0 : 0.0;
    const double mount_tol_rad = mount_tol_deg * STARCAL_PI / 180.0;

    std::vector<starcal_io::Attitude> atts;
    std::vector<starcal_io::Match> matches;
    std::vector<starcal_spot_t> spots;
    std::vector<size_t> spot_src;
    auto res = std::make_unique<starcal_identify_result_t>();
    bool have_prev = false;
    double q_prev[4] = {1, 0, 0, 0};
    double cov_prev[3][3] = {{0}};
    double t_prev = 0.0;
    size_t i_prev = 0;
    int n_ok = 0, n_track = 0, n_lis = 0;
    std::vector<double> times_ms;
    for (size_t fi = 0; fi < frames.size(); ++fi) {
        const starcal_io::Frame &fr = frames[fi];
        spots.clear();
        spot_src.clear();
        auto it = by_frame.find(fr.id);
        if (it != by_frame.end()) {
            std::vector<size_t> idx = it->second;
            // Keep the brightest when a frame has more spots than the capacity.
            if (idx.size() > STARCAL_MAX_IDENTIFY_SPOTS) {
                std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
                    return cents[a].flux > cents[b].flux;
                });
                idx.resize(STARCAL_MAX_IDENTIFY_SPOTS);
            }
            for (size_t i : idx) {
                starcal_spot_t s{};
                s.u_px = cents[i].u_px;
                s.v_px = cents[i].v_px;
                s.flux = static_cast<float>(cents[i].flux);
                spots.push_back(s);
                spot_src.push_back(i);
            }
        }
        const auto t0 = std::chrono::steady_clock::now();
        double q_pred[4];
        bool predicted = false;
        double cov_pred[3][3];
        if (tracking && have_prev) {
            double dq_g[4];
            if (fr.t_s >= t_prev && gyro_delta(fgyro[i_prev], fgyro[fi], dq_g)) {
                // q_{S_k S_j} = q_SG dq_G q_SG^-1;  q_{S_k I} = q_{S_k S_j} q_{S_j I}.
                double q_gs[4], tmp[4], dq_s[4];
                starcal_q_conj(q_sg, q_gs);
                starcal_q_mul(q_sg, dq_g, tmp);
                starcal_q_mul(tmp, q_gs, dq_s);
                starcal_q_mul(dq_s, q_prev, tmp);
                if (starcal_q_normalize(tmp, q_pred) == STARCAL_OK) {
                    // A mounting error m tilts the rotation axis: error ~ m * angle.
                    // Gyro: angle random walk and the turn-on bias over the interval.
                    const double dt = fr.t_s - t_prev;
                    const double ang = rotation_angle(dq_s);
                    const double var = std::pow(mount_tol_rad * ang, 2) +
                                       arw_rad_rts * arw_rad_rts * dt +
                                       std::pow(bias_rad_s * dt, 2);
                    for (int a = 0; a < 3; ++a)
                        for (int b = 0; b < 3; ++b)
                            cov_pred[a][b] = cov_prev[a][b] + ((a == b) ? var : 0.0);
                    predicted = true;
                }
            }
        }
        if (predicted) {
            st = starcal_identify_track(ctx.get(), spots.data(), spots.size(), q_pred,
                                        cov_pred, res.get());
        } else {
            st = starcal_identify_lost_in_space(ctx.get(), spots.data(), spots.size(),
                                                res.get());
        }
        const auto t1 = std::chrono::steady_clock::now();
        times_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        if (st != STARCAL_OK) {
            std::fprintf(stderr, "starcal identify: frame %lld: %s\n",
                         static_cast<long long>(fr.id), starcal_status_str(st));
            return starcal_cli::kExitBadInput;
        }
        starcal_io::Attitude row;
        row.frame = fr.id;
        if (res->solved) {
            std::array<double, 4> q{};
            for (int k = 0; k < 4; ++k) q[k] = res->q_si[k];
            row.q_si = q;
            row.n_matched = res->n_matched;
            row.status = "ok";
            ++n_ok;
            (res->mode == STARCAL_IDENTIFY_MODE_TRACKING ? n_track : n_lis)++;
            for (size_t j = 0; j < spots.size(); ++j) {
                const uint16_t star = res->star_of_spot[j];
                if (star == STARCAL_IDENTIFY_NONE) continue;
                starcal_catalog_star_t cs;
                if (starcal_catalog_star(&cat, star, &cs) != STARCAL_OK) continue;
                const auto &c = cents[spot_src[j]];
                matches.push_back({fr.id, c.u_px, c.v_px, cs.hip});
            }
            have_prev = true;
            for (int k = 0; k < 4; ++k) q_prev[k] = res->q_si[k];
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) cov_prev[a][b] = res->cov_rad2[a][b];
            t_prev = fr.t_s;
            i_prev = fi;
        } else {
            row.n_matched = 0;
            row.status = "no_solution";
        }
        atts.push_back(row);
    }
    starcal_io::ensure_dir(out_dir);
    starcal_io::write_attitudes_csv(join_path(out_dir, "attitudes.csv"), atts);
    starcal_io::write_matches_csv(join_path(out_dir, "matches.csv"), matches);
    std::vector<double> sorted = times_ms;
    std::sort(sorted.begin(), sorted.end());
    const double med = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
    const double worst = sorted.empty() ? 0.0 : sorted.back();
    std::printf("identify: %zu frames, %d solved (%d tracking, %d lost-in-space), %zu matches; "
                "time per frame median %.3f ms, worst %.3f ms -> %s\n",
                frames.size(), n_ok, n_track, n_lis, matches.size(), med, worst,
                out_dir.c_str());
    return n_ok > 0 ? starcal_cli::kExitOk : starcal_cli::kExitNoResult;
}

const starcal_cli::Registration reg({"identify", "identify stars and solve attitude per frame",
                                     run});

}  // namespace
