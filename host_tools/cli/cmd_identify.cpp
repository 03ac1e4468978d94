// `starcal identify`: per-frame star identification and attitude (docs/identify.md).
//
// With a gyro stream the first frame is solved lost-in-space and every later frame is
// tracked from the last solved attitude propagated by the gyro through the sensor.json
// mounting (C_{S_k I} = C_SG dC_G(j->k) C_SG^T C_{S_j I}, CONVENTIONS §2); without one,
// every frame is solved lost-in-space on its own. The hip column of centroids.csv and
// truth.json are never read.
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

// Gyro stream as rates (gyro.csv) or increments (gyro_inc.csv), on the camera clock.
struct Gyro {
    std::vector<double> t_s;               // camera time of each sample [s]
    std::vector<std::array<double, 3>> v;  // rate [rad/s] or increment [rad]
    bool increments = false;
};

// Rate at time t in [t_s[i], t_s[i+1]] by linear interpolation of the instantaneous
// samples.
std::array<double, 3> rate_at(const Gyro &g, size_t i, double t)
{
    const double a = (t - g.t_s[i]) / (g.t_s[i + 1] - g.t_s[i]);
    std::array<double, 3> w{};
    for (int k = 0; k < 3; ++k) w[k] = g.v[i][k] + a * (g.v[i + 1][k] - g.v[i][k]);
    return w;
}

// q_{G(t1) G(t0)}: the gyro frame's rotation from t0 to t1. dC_GI/dt = -[w x] C_GI, so a
// step of rotation vector th (= integral of w) gives C_{G(t+h) G(t)} = exp(-[th x]).
// Rates: trapezoid on each piece between sample knots (second order). Increments: each
// increment i covers (t_s[i-1], t_s[i]]; the part inside [t0, t1] is taken in proportion.
// Returns false if [t0, t1] is not covered by the stream.
bool gyro_delta(const Gyro &g, double t0, double t1, double q_out[4])
{
    starcal_q_identity(q_out);
    const size_t n = g.t_s.size();
    if (n < 2 || t0 < g.t_s.front() || t1 > g.t_s.back() || t1 < t0) return false;
    // Segment [t_s[i], t_s[i+1]] containing t0.
    size_t i = static_cast<size_t>(
        std::upper_bound(g.t_s.begin(), g.t_s.end(), t0) - g.t_s.begin());
    i = (i == 0) ? 0 : i - 1;
    if (i + 1 >= n) i = n - 2;
    for (; i + 1 < n && g.t_s[i] < t1; ++i) {
        const double a = std::max(t0, g.t_s[i]);
        const double b = std::min(t1, g.t_s[i + 1]);
        if (b <= a) continue;
        double th[3];
        if (!g.increments) {
            const std::array<double, 3> wa = rate_at(g, i, a);
            const std::array<double, 3> wb = rate_at(g, i, b);
            for (int k = 0; k < 3; ++k) th[k] = -0.5 * (wa[k] + wb[k]) * (b - a);
        } else {
            const double share = (b - a) / (g.t_s[i + 1] - g.t_s[i]);
            for (int k = 0; k < 3; ++k) th[k] = -g.v[i + 1][k] * share;
        }
        double dq[4], qn[4];
        starcal_q_exp(th, dq);
        starcal_q_mul(dq, q_out, qn);
        for (int k = 0; k < 4; ++k) q_out[k] = qn[k];
    }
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
    const double t_off = sensor.gyro ? sensor.gyro->time_offset_s : 0.0;
    if (starcal_io::file_exists(join_path(dir, "gyro.csv"))) {
        for (const auto &s : starcal_io::read_gyro_csv(join_path(dir, "gyro.csv"))) {
            gyro.t_s.push_back(s.t_s + t_off);
            gyro.v.push_back(s.w);
        }
    } else if (starcal_io::file_exists(join_path(dir, "gyro_inc.csv"))) {
        gyro.increments = true;
        for (const auto &s : starcal_io::read_gyro_inc_csv(join_path(dir, "gyro_inc.csv"))) {
            gyro.t_s.push_back(s.t_s + t_off);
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
    int n_ok = 0, n_track = 0, n_lis = 0;
    std::vector<double> times_ms;
    for (const auto &fr : frames) {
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
            if (gyro_delta(gyro, t_prev, fr.t_s, dq_g)) {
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
