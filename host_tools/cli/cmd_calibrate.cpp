// `starcal calibrate DATASET --out DIR`: the library's on-board path on recorded or
// simulated data (centroiding when the dataset has images, lost-in-space on the first
// frame, tracking with gyro prediction, the correlation window, the calibration, the
// acceptance gates), then report.json (CONVENTIONS §6), sensor_calibrated.json, plots
// and a human summary.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "catgen.h"
#include "cli.h"
#include "io/dataset.h"
#include "io/fs_util.h"
#include "io/image.h"
#include "report/plots.h"
#include "report/report_json.h"

extern "C" {
#include "starcal.h"
}

namespace {

const double kDeg = STARCAL_PI / 180.0;

const char *kHelp =
    "usage: starcal calibrate DATASET --out DIR [options]\n\n"
    "Runs starcal's on-board pipeline on DATASET (CONVENTIONS §5): centroiding when\n"
    "frames.csv names images and there is no centroids.csv, lost-in-space on the first\n"
    "frame, tracking with the gyro prediction, one correlation window over all frames\n"
    "(unless a documented limit closes it: then frames_used and a flag say why), the\n"
    "chosen calibration and the acceptance gates. Never reads the hip column or\n"
    "truth.json; never writes into DATASET.\n\n"
    "options:\n"
    "  --out DIR               output folder (created with its parents): report.json,\n"
    "                          sensor_calibrated.json, plots\n"
    "  --method M              acfcm (default), acfcm-plain, iaicm, lab, ba; acfcm is the\n"
    "                          gyro-noise-aware MAP mode when the ARW and bias sigma are\n"
    "                          stated (> 0), else plain ACFCM (flag gyro_noise_unstated)\n"
    "  --mounting MODE         fixed | estimate (default) | prior=ARCSEC (ACFCM only)\n"
    "  --catalog FILE          catalogue blob (default: the one built for DATASET's sensor)\n"
    "  --arw DEG_RTH           override sensor.json gyro.arw_deg_rth\n"
    "  --bias-sigma DEG_H      override sensor.json gyro.bias_deg_h\n"
    "  --estimate-bias         ACFCM: estimate the gyro bias (prior σ bias-sigma)\n"
    "  --photometric-tol-mag X identification drops a match more than X mag off the\n"
    "                          frame's flux-magnitude relation (default 1; 0: off, for\n"
    "                          images whose fluxes do not follow magnitudes)\n"
    "  --join-gap PX           centroiding images: join detected regions at most PX px\n"
    "                          apart into one spot (as `starcal centroid --join-gap`;\n"
    "                          default floor(3 centroid_sigma_px) of sensor.json; 0: off)\n"
    "  --no-plots              skip the PNG plots\n"
    "  --quiet                 no progress, no summary\n"
    "  --json                  print report.json on stdout instead of the summary\n\n"
    "example:\n"
    "  starcal simulate --preset paper --out /tmp/paper\n"
    "  starcal calibrate /tmp/paper --out /tmp/paper-cal --mounting estimate\n\n"
    "exit codes: 0 accepted, 1 ran but the result was not accepted, 2 bad input\n";

struct Args {
    std::string dataset, out, method = "acfcm", mounting = "estimate", catalog;
    double prior_arcsec = 10.0;
    double arw_deg_rth = -1.0, bias_deg_h = -1.0;
    double photometric_tol_mag = -1.0;  // < 0: the library's default
    int join_gap_px = -1;               // < 0: default_join_gap_px of sensor.json
    bool estimate_bias = false, plots = true, quiet = false, json = false;
};

[[noreturn]] void usage_error(const std::string &msg)
{
    throw std::invalid_argument(msg);
}

double parse_number(const std::string &opt, const std::string &v)
{
    try {
        size_t pos = 0;
        const double d = std::stod(v, &pos);
        if (pos != v.size() || !std::isfinite(d)) throw std::invalid_argument(v);
        return d;
    } catch (const std::exception &) {
        usage_error(opt + ": not a number: '" + v + "'");
    }
}

Args parse_args(const std::vector<std::string> &args)
{
    Args a;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string &s = args[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= args.size()) usage_error(s + " needs a value");
            return args[++i];
        };
        if (s == "--out") {
            a.out = value();
        } else if (s == "--method") {
            a.method = value();
        } else if (s == "--mounting") {
            a.mounting = value();
        } else if (s == "--catalog") {
            a.catalog = value();
        } else if (s == "--arw") {
            a.arw_deg_rth = parse_number(s, value());
        } else if (s == "--bias-sigma") {
            a.bias_deg_h = parse_number(s, value());
        } else if (s == "--join-gap") {
            const double g = parse_number(s, value());
            if (!(g >= 0.0 && g <= STARCAL_CENTROID_MAX_JOIN_GAP) || g != std::floor(g)) {
                usage_error("--join-gap: expected a whole number of pixels in 0.." +
                            std::to_string(STARCAL_CENTROID_MAX_JOIN_GAP));
            }
            a.join_gap_px = static_cast<int>(g);
        } else if (s == "--photometric-tol-mag") {
            a.photometric_tol_mag = parse_number(s, value());
            if (!(a.photometric_tol_mag >= 0.0 && a.photometric_tol_mag <= 10.0)) {
                usage_error("--photometric-tol-mag: expected a magnitude in 0..10");
            }
        } else if (s == "--estimate-bias") {
            a.estimate_bias = true;
        } else if (s == "--no-plots") {
            a.plots = false;
        } else if (s == "--quiet") {
            a.quiet = true;
        } else if (s == "--json") {
            a.json = true;
        } else if (!s.empty() && s[0] == '-') {
            usage_error("unknown option " + s);
        } else if (a.dataset.empty()) {
            a.dataset = s;
        } else {
            usage_error("unexpected argument " + s);
        }
    }
    if (a.dataset.empty()) usage_error("missing DATASET");
    if (a.out.empty()) usage_error("missing --out DIR");
    const std::vector<std::string> methods = {"acfcm", "acfcm-plain", "iaicm", "lab", "ba"};
    if (std::find(methods.begin(), methods.end(), a.method) == methods.end()) {
        usage_error("--method: unknown method '" + a.method + "'");
    }
    if (a.mounting.rfind("prior=", 0) == 0) {
        a.prior_arcsec = parse_number("--mounting prior", a.mounting.substr(6));
        if (!(a.prior_arcsec > 0.0)) usage_error("--mounting prior=ARCSEC must be > 0");
        a.mounting = "prior";
    } else if (a.mounting != "fixed" && a.mounting != "estimate") {
        usage_error("--mounting: expected fixed, estimate or prior=ARCSEC");
    }
    if (a.arw_deg_rth != -1.0 && a.arw_deg_rth < 0.0) usage_error("--arw must be >= 0");
    if (a.bias_deg_h != -1.0 && a.bias_deg_h < 0.0) usage_error("--bias-sigma must be >= 0");
    return a;
}

struct Progress {
    bool on;
    explicit Progress(bool quiet) : on(!quiet && isatty(STDERR_FILENO)) {}
    void show(const char *what, size_t k, size_t n) const
    {
        if (!on || n == 0) return;
        if (k % 10 != 0 && k + 1 != n) return;
        std::fprintf(stderr, "\r%s %zu/%zu", what, k + 1, n);
        if (k + 1 == n) std::fprintf(stderr, "\n");
    }
};

starcal_camera_t camera_from(const starcal_io::SensorJson &s, const std::string &where)
{
    const starcal_camera_params_t p{s.camera.cx, s.camera.cy, s.camera.f_mm, s.camera.q1,
                                    s.camera.q2, s.camera.p1, s.camera.p2};
    starcal_camera_t cam;
    const starcal_status_t st =
        starcal_camera_init(&cam, static_cast<uint32_t>(s.width), static_cast<uint32_t>(s.height),
                            s.pitch_mm[0], s.pitch_mm[1], &p);
    if (st != STARCAL_OK) {
        throw starcal_io::BadInput(where, 1, 1,
                                   std::string("camera not usable: ") + starcal_status_str(st));
    }
    return cam;
}

// Catalogue directions as the solver saw them: made apparent (aberration with the
// constant or interpolated observer velocity, refraction at a ground site) at the frame's
// time, through the same configuration and lib function the solver uses.
struct Sky {
    const starcal_catalog_t *cat;
    starcal_sensor_config_t app;  // only its apparent-direction fields are set and used
    bool unit(uint16_t star, int64_t t_us, double u[3]) const
    {
        if (starcal_catalog_unit(cat, star, u) != STARCAL_OK) return false;
        if (!app.has_velocity && !app.has_site) return true;
        starcal_apparent_t a;
        return starcal_sensor_apparent(&app, t_us, &a) == STARCAL_OK &&
               starcal_catalog_apparent(&a, u, u) == STARCAL_OK;
    }
};

struct FrameObs {
    int64_t t_us = 0;
    std::vector<starcal_obs_t> obs;
};

// Per-frame attitude refit (q-method) with `cam`, then pixel residuals measured -
// predicted: what an attitude cannot absorb (the paper's Fig. 5 quantity).
std::vector<starcal_report::ResidualVector> refit_residuals(const starcal_camera_t &cam,
                                                            const Sky &sky,
                                                            const std::vector<FrameObs> &frames,
                                                            double sigma_px)
{
    std::vector<starcal_report::ResidualVector> out;
    const double sig_rad = sigma_px * cam.pu_mm / cam.p.f_mm;
    for (const FrameObs &f : frames) {
        if (f.obs.size() < 3) continue;
        std::vector<starcal_attitude_obs_t> ao;
        std::vector<size_t> idx;
        for (size_t i = 0; i < f.obs.size(); ++i) {
            starcal_attitude_obs_t o{};
            if (starcal_camera_unproject(&cam, f.obs[i].u_px, f.obs[i].v_px, o.b_s) != STARCAL_OK)
                continue;
            if (!sky.unit(f.obs[i].star, f.t_us, o.r_i)) continue;
            o.sigma_rad = sig_rad;
            ao.push_back(o);
            idx.push_back(i);
        }
        if (ao.size() < 3) continue;
        starcal_attitude_result_t ar;
        if (starcal_attitude_solve(ao.data(), ao.size(), STARCAL_ATTITUDE_DAVENPORT, &ar) != STARCAL_OK)
            continue;
        for (size_t j = 0; j < ao.size(); ++j) {
            double s_s[3], uv[2];
            starcal_q_rotate(ar.q_si, ao[j].r_i, s_s);
            if (starcal_camera_project(&cam, s_s, uv, nullptr, nullptr) != STARCAL_OK) continue;
            const starcal_obs_t &o = f.obs[idx[j]];
            out.push_back({o.u_px, o.v_px, o.u_px - uv[0], o.v_px - uv[1]});
        }
    }
    return out;
}

std::array<double, 2> rms_uv(const std::vector<starcal_report::ResidualVector> &r)
{
    double su = 0, sv = 0;
    for (const auto &e : r) {
        su += e.du_px * e.du_px;
        sv += e.dv_px * e.dv_px;
    }
    const double n = std::max<double>(1.0, static_cast<double>(r.size()));
    return {std::sqrt(su / n), std::sqrt(sv / n)};
}

const char *outcome_name(starcal_calib_outcome_t o)
{
    switch (o) {
    case STARCAL_CALIB_CONVERGED: return "converged";
    case STARCAL_CALIB_MAX_ITERATIONS: return "max_iterations";
    case STARCAL_CALIB_DIVERGED: return "diverged";
    case STARCAL_CALIB_FAILED: return "failed";
    }
    return "failed";
}

const char *close_reason_name(starcal_window_close_t r)
{
    switch (r) {
    case STARCAL_WINDOW_OPEN: return "open";
    case STARCAL_WINDOW_CLOSED_FRAMES: return "frame_capacity";
    case STARCAL_WINDOW_CLOSED_OBS: return "star_image_capacity";
    case STARCAL_WINDOW_CLOSED_DURATION: return "max_duration";
    case STARCAL_WINDOW_CLOSED_GYRO_GAP: return "gyro_gap";
    case STARCAL_WINDOW_CLOSED_CALLER: return "end_of_data";
    }
    return "unknown";
}

// Everything a run produces, for the report and the plots.
struct Run {
    starcal_calib_result_t res{};
    starcal_sensor_summary_t sum{};
    std::vector<FrameObs> frames;  // the window's star images, per frame
    int frames_total = 0;
    int frames_identified = 0;
};

void add_spots_sorted(std::vector<starcal_spot_t> &spots)
{
    std::stable_sort(spots.begin(), spots.end(),
                     [](const starcal_spot_t &a, const starcal_spot_t &b) { return a.flux > b.flux; });
}

int64_t to_us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

// The dataset's apparent-direction corrections (CONVENTIONS §5) as sensor configuration:
// velocity.csv (overrides observer_velocity_km_s), the constant velocity, a ground site.
void apparent_config(const starcal_io::Dataset &ds, starcal_sensor_config_t &c)
{
    c.has_velocity = 0u;
    c.n_velocity_rows = 0u;
    c.has_site = 0u;
    const starcal_io::SensorJson &sj = ds.sensor;
    if (ds.velocity && !ds.velocity->empty()) {
        // The rows that bracket the frames, thinned uniformly (the last kept) when more
        // than the sensor's table holds: at 1 s rows thinned to 2-4 s the interpolation
        // error of a low-orbit velocity is < 20 m/s (< 0.015" of aberration).
        const std::vector<starcal_io::Velocity> &all = *ds.velocity;
        size_t lo = 0, hi = all.size() - 1;
        if (!ds.frames.empty()) {
            const double t0 = ds.frames.front().t_s, t1 = ds.frames.back().t_s;
            while (lo + 1 < all.size() && all[lo + 1].t_s <= t0) ++lo;
            while (hi > lo + 1 && all[hi - 1].t_s >= t1) --hi;
        }
        const size_t n = hi - lo + 1, cap = STARCAL_SENSOR_MAX_VELOCITY_ROWS;
        const size_t step = (n + cap - 2) / (cap - 1);  // ceil((n - 1) / (cap - 1))
        std::vector<starcal_io::Velocity> rows;
        for (size_t k = lo; k < hi; k += std::max<size_t>(step, 1)) rows.push_back(all[k]);
        rows.push_back(all[hi]);
        c.has_velocity = 1u;
        c.n_velocity_rows = static_cast<uint32_t>(rows.size());
        for (size_t k = 0; k < rows.size(); ++k) {
            c.velocity_rows[k].t_us = to_us(rows[k].t_s);
            for (size_t i = 0; i < 3; ++i) c.velocity_rows[k].v_km_s[i] = rows[k].v_km_s[i];
        }
    } else if (sj.observer_velocity_km_s) {
        c.has_velocity = 1u;
        for (size_t i = 0; i < 3; ++i) c.observer_velocity_km_s[i] = (*sj.observer_velocity_km_s)[i];
    }
    if (sj.site) {
        if (!sj.utc_t0)
            throw starcal_io::BadInput(ds.dir + "/sensor.json", 0, 0, "site requires utc_t0");
        c.has_site = 1u;
        c.site.lat_rad = sj.site->lat_deg * kDeg;
        c.site.lon_rad = sj.site->lon_deg * kDeg;
        c.site.height_m = sj.site->height_m;
        c.site.pressure_hpa = sj.site->pressure_hpa;
        c.site.temperature_c = sj.site->temperature_c;
        c.site.dut1_s = 0.0;  // sensor.json has no UT1 - UTC
        try {
            c.jd_utc_t0 = starcal_catgen::utc_iso8601_to_jd(*sj.utc_t0);
        } catch (const std::invalid_argument &e) {
            throw starcal_io::BadInput(ds.dir + "/sensor.json", 0, 0, e.what());
        }
        starcal_apparent_t a;
        if (starcal_sensor_apparent(&c, 0, &a) != STARCAL_OK)
            throw starcal_io::BadInput(ds.dir + "/sensor.json", 0, 0,
                                       "site or utc_t0 outside the refraction model's range");
    }
}

Run run_sky(const Args &a, const starcal_io::Dataset &ds, const starcal_camera_t &cam,
            const double q_sg[4], const starcal_catalog_t &cat, const Sky &sky)
{
    const starcal_io::SensorJson &sj = ds.sensor;
    const bool has_gyro = ds.gyro.has_value() || ds.gyro_inc.has_value();
    const bool gyro_method = a.method == "acfcm" || a.method == "acfcm-plain";
    if (gyro_method && !has_gyro) {
        throw starcal_io::BadInput(ds.dir + "/gyro.csv", 0, 0,
                                   "method " + a.method + " needs gyro.csv or gyro_inc.csv");
    }
    auto s = std::make_unique<starcal_sensor_t>();
    starcal_sensor_config_t cfg;
    if (starcal_sensor_config_default(&cfg, &cam, q_sg) != STARCAL_OK)
        throw std::runtime_error("sensor configuration failed");
    cfg.has_gyro = has_gyro ? 1u : 0u;
    const double sigma_c = sj.centroid_sigma_px.value_or(0.1);
    cfg.identify.centroid_sigma_px = std::clamp(sigma_c, 0.05, 5.0);
    if (a.photometric_tol_mag >= 0.0) cfg.identify.photometric_tol_mag = a.photometric_tol_mag;
    cfg.centroid.join_gap_px = static_cast<uint16_t>(
        a.join_gap_px >= 0 ? a.join_gap_px : starcal_cli::default_join_gap_px(sj.centroid_sigma_px));
    double arw_rad_rts = 0.0, bias_sig_rad_s = 0.0;
    if (sj.gyro) {
        const double arw = a.arw_deg_rth >= 0 ? a.arw_deg_rth : sj.gyro->arw_deg_rth;
        const double bias = a.bias_deg_h >= 0 ? a.bias_deg_h : sj.gyro->bias_deg_h;
        arw_rad_rts = arw * kDeg / 60.0;
        bias_sig_rad_s = bias * kDeg / 3600.0;
        cfg.gyro.input = ds.gyro_inc ? STARCAL_GYRO_INCREMENT : STARCAL_GYRO_RATE;
        cfg.gyro.time_offset_s = sj.gyro->time_offset_s;
        cfg.gyro.arw_rad_rt_s = std::min(arw_rad_rts, 0.99);
        cfg.gyro.bias_sigma_rad_s = std::min(bias_sig_rad_s, 0.99);
        // A gap is several missing samples, never one late sample.
        cfg.gyro.max_gap_s = std::clamp(5.0 / std::max(sj.gyro->rate_hz, 1e-3), 0.05, 100.0);
    }
    cfg.window.row_time_s = sj.row_time_s;
    cfg.window.height_px = static_cast<uint32_t>(sj.height);
    cfg.has_velocity = sky.app.has_velocity;
    std::memcpy(cfg.observer_velocity_km_s, sky.app.observer_velocity_km_s,
                sizeof cfg.observer_velocity_km_s);
    cfg.n_velocity_rows = sky.app.n_velocity_rows;
    std::memcpy(cfg.velocity_rows, sky.app.velocity_rows, sizeof cfg.velocity_rows);
    cfg.has_site = sky.app.has_site;
    cfg.site = sky.app.site;
    cfg.jd_utc_t0 = sky.app.jd_utc_t0;
    starcal_status_t st = starcal_sensor_init(s.get(), &cfg, &cat);
    if (st != STARCAL_OK)
        throw std::runtime_error(std::string("sensor init: ") + starcal_status_str(st));

    starcal_calib_config_t cc;
    starcal_calib_config_default(&cc);
    cc.method = a.method == "iaicm" ? STARCAL_CALIB_IAICM
                : a.method == "ba"  ? STARCAL_CALIB_BA
                                    : STARCAL_CALIB_ACFCM;
    cc.mounting_mode = a.mounting == "fixed"   ? STARCAL_CALIB_MOUNT_FIXED
                       : a.mounting == "prior" ? STARCAL_CALIB_MOUNT_PRIOR
                                               : STARCAL_CALIB_MOUNT_ESTIMATE;
    cc.mounting_prior_sigma_rad = a.prior_arcsec * STARCAL_RAD_PER_ARCSEC;
    cc.centroid_sigma_px = std::clamp(sigma_c, 1e-3, 10.0);
    cc.gyro_arw_rad_rts = arw_rad_rts;
    cc.gyro_bias_sigma_rad_s = bias_sig_rad_s;
    cc.estimate_bias = a.estimate_bias ? 1u : 0u;
    // --method acfcm: gyro-noise-aware MAP mode whenever the gyro noise is stated
    // (sensor.json gyro.arw_deg_rth and gyro.bias_deg_h, or --arw/--bias-sigma).
    if (a.method == "acfcm" && arw_rad_rts > 0.0 && bias_sig_rad_s > 0.0) cc.gyro_map = 1u;
    st = starcal_sensor_start(s.get(), &cc);
    if (st != STARCAL_OK)
        throw std::runtime_error(std::string("start: ") + starcal_status_str(st));

    // Spots per frame from centroids.csv (preferred) or from the images.
    std::map<int64_t, std::vector<starcal_spot_t>> spots_of;
    const bool use_images = !ds.centroids && ds.frames_have_image;
    if (ds.centroids) {
        for (const auto &c : *ds.centroids) {
            starcal_spot_t sp{};
            sp.u_px = c.u_px;
            sp.v_px = c.v_px;
            sp.flux = static_cast<float>(c.flux);
            spots_of[c.frame].push_back(sp);
        }
        for (auto &kv : spots_of) add_spots_sorted(kv.second);
    }

    Run run;
    run.frames_total = static_cast<int>(ds.frames.size());
    const Progress prog(a.quiet);
    size_t gi = 0;
    size_t gyro_not_ok = 0;
    const size_t n_gyro = ds.gyro ? ds.gyro->size() : (ds.gyro_inc ? ds.gyro_inc->size() : 0);
    const double toff = sj.gyro ? sj.gyro->time_offset_s : 0.0;
    auto gyro_t = [&](size_t i) { return ds.gyro ? (*ds.gyro)[i].t_s : (*ds.gyro_inc)[i].t_s; };
    auto feed_gyro_until = [&](double t_cam_s) {
        for (; gi < n_gyro && gyro_t(gi) + toff <= t_cam_s; ++gi) {
            const double *v = ds.gyro ? (*ds.gyro)[gi].w.data() : (*ds.gyro_inc)[gi].d.data();
            // Refused samples are counted in the summary; the stream goes on.
            const starcal_status_t gst = starcal_sensor_feed_gyro(s.get(), to_us(gyro_t(gi)), v);
            if (gst != STARCAL_OK) ++gyro_not_ok;
        }
    };
    std::vector<uint8_t> buf8;
    for (size_t k = 0; k < ds.frames.size(); ++k) {
        const starcal_io::Frame &fr = ds.frames[k];
        if (has_gyro) feed_gyro_until(fr.t_s + 0.1);
        starcal_sensor_frame_info_t info{};
        const int64_t t_us = to_us(fr.t_s);
        if (use_images) {
            const starcal_io::Image16 img = starcal_io::load_image(starcal_io::image_path(ds, fr));
            starcal_frame_view_t view{};
            view.width_px = static_cast<uint32_t>(img.width);
            view.height_px = static_cast<uint32_t>(img.height);
            view.stride_px = view.width_px;
            view.bit_depth = static_cast<uint8_t>(img.bit_depth);
            if (img.bit_depth == 8) {
                buf8.assign(img.data.begin(), img.data.end());
                view.data8 = buf8.data();
            } else {
                view.data16 = img.data.data();
            }
            st = starcal_sensor_feed_image(s.get(), t_us, &view, &info);
        } else {
            const auto it = spots_of.find(fr.id);
            const std::vector<starcal_spot_t> none;
            const std::vector<starcal_spot_t> &sp = it == spots_of.end() ? none : it->second;
            st = starcal_sensor_feed_spots(s.get(), t_us, sp.data(), sp.size(), &info);
        }
        if (st == STARCAL_OK && info.solved) ++run.frames_identified;
        prog.show("identifying frame", k, ds.frames.size());
    }
    if (has_gyro) feed_gyro_until(1e300);
    if (gyro_not_ok > 0 && !a.quiet) {
        std::fprintf(stderr, "starcal calibrate: %zu gyro samples refused or breaking the stream\n",
                     gyro_not_ok);
    }

    st = starcal_sensor_close(s.get());
    if (st != STARCAL_OK && st != STARCAL_ERR_STATE) {
        throw std::runtime_error(std::string("no calibration possible: ") + starcal_status_str(st) +
                                 " (" + std::to_string(run.frames_identified) + " of " +
                                 std::to_string(run.frames_total) + " frames identified)");
    }
    size_t steps = 0;
    do {
        st = starcal_sensor_step(s.get(), 20000);
        if (prog.on && ++steps % 20 == 0) std::fprintf(stderr, "\rsolving... %zu", steps);
    } while (st == STARCAL_IN_PROGRESS);
    if (prog.on) std::fprintf(stderr, "\r                 \r");
    if (st != STARCAL_OK) throw std::runtime_error(std::string("solver: ") + starcal_status_str(st));
    if (starcal_sensor_result(s.get(), &run.res) != STARCAL_OK ||
        starcal_sensor_summary(s.get(), &run.sum) != STARCAL_OK) {
        throw std::runtime_error("no result");
    }
    // The window's star images, per frame, for plots and the refit residuals.
    const starcal_window_t *w = starcal_sensor_window(s.get());
    const uint32_t nf = std::min<uint32_t>(starcal_window_n_frames(w), run.sum.frames_used);
    run.frames.resize(nf);
    for (uint32_t k = 0; k < nf; ++k) {
        starcal_window_frame_t f;
        if (starcal_window_frame(w, k, &f) != STARCAL_OK) continue;
        run.frames[k].t_us = f.t_us;
        for (uint32_t i = 0; i < f.n_obs; ++i) {
            starcal_obs_t o;
            if (starcal_window_obs(w, f.first_obs + i, &o) == STARCAL_OK) run.frames[k].obs.push_back(o);
        }
    }
    return run;
}

// The rotation-table lab method: one collimated star per frame, table angles per frame.
Run run_lab(const Args &a, const starcal_io::Dataset &ds, const starcal_camera_t &cam,
            const double q_sg[4])
{
    if (!ds.table) throw starcal_io::BadInput(ds.dir + "/table.csv", 0, 0, "method lab needs table.csv");
    if (!ds.centroids) throw starcal_io::BadInput(ds.dir + "/centroids.csv", 0, 0, "method lab needs centroids.csv");
    std::map<int64_t, std::array<double, 2>> table;
    for (const auto &t : *ds.table) table[t.frame] = {t.theta1_rad, t.theta2_rad};
    std::map<int64_t, starcal_io::Centroid> brightest;
    for (const auto &c : *ds.centroids) {
        auto it = brightest.find(c.frame);
        if (it == brightest.end() || c.flux > it->second.flux) brightest[c.frame] = c;
    }
    std::vector<starcal_calib_frame_t> frames;
    std::vector<starcal_obs_t> obs;
    std::vector<std::array<double, 2>> tab;
    Run run;
    run.frames_total = static_cast<int>(ds.frames.size());
    for (const auto &fr : ds.frames) {
        const auto bt = brightest.find(fr.id);
        const auto tt = table.find(fr.id);
        if (bt == brightest.end() || tt == table.end()) continue;
        starcal_calib_frame_t f{};
        f.t_us = to_us(fr.t_s);
        f.q_gk_g0[0] = 1.0;
        f.first_obs = static_cast<uint32_t>(obs.size());
        f.n_obs = 1;
        obs.push_back({static_cast<float>(bt->second.u_px), static_cast<float>(bt->second.v_px), 0,
                       static_cast<uint16_t>(frames.size())});
        frames.push_back(f);
        tab.push_back(tt->second);
        FrameObs fo;
        fo.obs.push_back(obs.back());
        run.frames.push_back(fo);
    }
    run.frames_identified = static_cast<int>(frames.size());
    auto c = std::make_unique<starcal_calib_t>();
    starcal_calib_model_t factory{};
    factory.camera = cam;
    for (int i = 0; i < 4; ++i) factory.q_sg[i] = q_sg[i];
    starcal_status_t st = starcal_calib_init(c.get(), &factory);
    if (st != STARCAL_OK) throw std::runtime_error(std::string("calib init: ") + starcal_status_str(st));
    starcal_calib_config_t cc;
    starcal_calib_config_default(&cc);
    cc.method = STARCAL_CALIB_LAB;
    cc.mounting_mode = STARCAL_CALIB_MOUNT_ESTIMATE;
    cc.centroid_sigma_px = std::clamp(ds.sensor.centroid_sigma_px.value_or(0.05), 1e-3, 10.0);
    starcal_calib_data_t data{};
    data.frames = frames.data();
    data.n_frames = static_cast<uint32_t>(frames.size());
    data.obs = obs.data();
    data.n_obs = static_cast<uint32_t>(obs.size());
    data.table_rad = reinterpret_cast<const double(*)[2]>(tab.data());
    data.n_segments = 1;
    st = starcal_calib_start(c.get(), &cc, &data);
    if (st != STARCAL_OK) throw std::runtime_error(std::string("lab calibration: ") + starcal_status_str(st));
    do {
        st = starcal_calib_step(c.get(), 20000);
    } while (st == STARCAL_IN_PROGRESS);
    if (st != STARCAL_OK) throw std::runtime_error(std::string("solver: ") + starcal_status_str(st));
    if (starcal_calib_result(c.get(), &run.res) != STARCAL_OK) throw std::runtime_error("no result");
    run.sum.frames_used = data.n_frames;
    run.sum.obs_in_window = data.n_obs;
    run.sum.close_reason = STARCAL_WINDOW_CLOSED_CALLER;
    (void)a;
    return run;
}

starcal_report::CameraBlock camera_block(const starcal_camera_t &c)
{
    starcal_report::CameraBlock b;
    b.cx = c.p.cx;
    b.cy = c.p.cy;
    starcal_camera_pp_to_offset(&c, c.p.cx, c.p.cy, &b.x0_px, &b.y0_px);
    b.f_mm = c.p.f_mm;
    b.q1 = c.p.q1;
    b.q2 = c.p.q2;
    b.p1 = c.p.p1;
    b.p2 = c.p.p2;
    return b;
}

std::string flag_detail_slots(uint32_t mask, starcal_calib_method_t m, const char *flag,
                              std::vector<std::string> &flags)
{
    std::string first;
    for (uint32_t b = 0; b < 32; ++b) {
        if (mask & (1u << b)) {
            const char *n = starcal_calib_slot_name(m, b);
            flags.push_back(std::string(flag) + ":" + (n[0] ? n : std::to_string(b)));
            if (first.empty()) first = n;
        }
    }
    return first;
}

starcal_report::CalibReport make_report(const Args &a, const Run &run, const starcal_camera_t &cam0,
                                        const double q_sg0[4])
{
    const starcal_calib_result_t &r = run.res;
    starcal_report::CalibReport rep;
    rep.method = a.method;
    rep.status = outcome_name(r.status);
    rep.camera = camera_block(r.camera);
    rep.initial_camera = camera_block(cam0);
    rep.sigma = {r.sigma[0], r.sigma[1], r.sigma[2], r.sigma[3], r.sigma[4], r.sigma[5], r.sigma[6]};
    const bool sky_gyro = (a.method == "acfcm" || a.method == "acfcm-plain" || a.method == "lab");
    double q[4];
    if (sky_gyro) {
        starcal_q_canonical(r.q_sg, q);
    } else {
        starcal_q_canonical(q_sg0, q);  // gyro-free methods do not touch the mounting
    }
    for (int i = 0; i < 4; ++i) rep.mounting_q_sg[static_cast<size_t>(i)] = q[i];
    for (int i = 0; i < 3; ++i)
        rep.mounting_sigma_rad[static_cast<size_t>(i)] = sky_gyro ? r.mounting_sigma_rad[i] : 0.0;
    rep.mounting_mode = sky_gyro ? starcal_calib_mounting_mode_name(r.mounting_mode) : "fixed";
    double mq[3][3], eul[3];
    starcal_q_to_m3(q, mq);
    starcal_m3_to_euler_zyx(mq, eul);
    for (int i = 0; i < 3; ++i) rep.mounting_euler_deg[static_cast<size_t>(i)] = eul[i] / kDeg;
    rep.residual_rms_px = {r.residual_rms_px[0], r.residual_rms_px[1]};
    rep.stars_used = r.stars_used;
    rep.frames_used = r.frames_used;
    rep.iterations = r.iterations;
    rep.condition_number = r.condition_number;
    // Flags of the solver, with their details, then the pipeline's own.
    for (uint32_t b = 0; b < STARCAL_CALIB_NFLAGS; ++b) {
        const uint32_t bit = 1u << b;
        if (!(r.flags & bit)) continue;
        const std::string name = starcal_calib_flag_name(bit);
        if (bit == STARCAL_CALIB_F_SIGMA_TOO_HIGH) {
            flag_detail_slots(r.sigma_too_high_mask, r.method, "sigma_too_high", rep.flags);
        } else if (bit == STARCAL_CALIB_F_OUTSIDE_LIMITS) {
            flag_detail_slots(r.outside_limits_mask, r.method, "outside_limits", rep.flags);
        } else if (bit == STARCAL_CALIB_F_WEAKLY_OBSERVABLE) {
            rep.flags.push_back("weakly_observable:" +
                                std::string(starcal_calib_slot_name(r.method, r.weak_slot)));
        } else if (bit == STARCAL_CALIB_F_OUTLIERS_REJECTED) {
            rep.flags.push_back("outliers_rejected:" + std::to_string(r.outliers_rejected));
        } else if (bit == STARCAL_CALIB_F_GYRO_COV_EXCLUDED) {
            rep.flags.push_back("sigma_excludes_gyro_noise");
        } else {
            rep.flags.push_back(name);
        }
        if (bit & STARCAL_CALIB_GATING_FLAGS) rep.reasons.push_back(starcal_calib_flag_reason(bit));
    }
    if (r.gyro_map) {
        rep.has_gyro_consistency = true;
        rep.residual_chi2_dof = r.residual_chi2_dof;
        rep.increment_chi2_dof = r.increment_chi2_dof;
        rep.gyro_noise_mismatch = r.gyro_noise_mismatch != 0;
        if (r.gyro_noise_mismatch) rep.flags.push_back("gyro_noise_mismatch");
    } else if (a.method == "acfcm") {
        rep.flags.push_back("gyro_noise_unstated:plain_acfcm");
    }
    if (run.sum.gyro_breaks > 0 || run.sum.close_reason == STARCAL_WINDOW_CLOSED_GYRO_GAP)
        rep.flags.push_back("gyro_gap");
    const starcal_window_close_t cr = run.sum.close_reason;
    if (cr == STARCAL_WINDOW_CLOSED_FRAMES || cr == STARCAL_WINDOW_CLOSED_OBS ||
        cr == STARCAL_WINDOW_CLOSED_DURATION || cr == STARCAL_WINDOW_CLOSED_GYRO_GAP) {
        if (static_cast<int>(r.frames_used) < run.frames_identified)
            rep.flags.push_back(std::string("window_truncated:") + close_reason_name(cr));
    }
    if (run.sum.frames_truncated > 0) rep.flags.push_back("window_truncated:solver_capacity");
    rep.accepted = r.accepted != 0;
    if (!r.correlation[0][0] && r.n_est == 0) return rep;
    for (uint32_t i = 0; i < r.n_est; ++i) {
        rep.correlation_names.push_back(starcal_calib_slot_name(r.method, r.est_slot[i]));
        std::vector<double> row;
        for (uint32_t j = 0; j < r.n_est; ++j) row.push_back(r.correlation[i][j]);
        rep.correlation.push_back(row);
    }
    return rep;
}

void print_summary(const starcal_report::CalibReport &rep, const Run &run, const std::string &out,
                   bool plots)
{
    auto line = [](const char *n, double v, double s, const char *u, double v0) {
        std::printf("  %-3s %14.6g ± %-10.3g %-6s (was %.6g)\n", n, v, s, u, v0);
    };
    std::printf("starcal calibrate: method %s, status %s, %d of %d frames identified\n",
                rep.method.c_str(), rep.status.c_str(), run.frames_identified, run.frames_total);
    line("x0", rep.camera.x0_px, rep.sigma.cx, "px", rep.initial_camera.x0_px);
    line("y0", rep.camera.y0_px, rep.sigma.cy, "px", rep.initial_camera.y0_px);
    line("f", rep.camera.f_mm, rep.sigma.f_mm, "mm", rep.initial_camera.f_mm);
    line("q1", rep.camera.q1, rep.sigma.q1, "mm^-2", rep.initial_camera.q1);
    line("q2", rep.camera.q2, rep.sigma.q2, "mm^-4", rep.initial_camera.q2);
    line("p1", rep.camera.p1, rep.sigma.p1, "mm^-1", rep.initial_camera.p1);
    line("p2", rep.camera.p2, rep.sigma.p2, "mm^-1", rep.initial_camera.p2);
    std::printf("  mounting (%s): Euler p = (%.4f, %.4f, %.4f) deg\n", rep.mounting_mode.c_str(),
                rep.mounting_euler_deg[0], rep.mounting_euler_deg[1], rep.mounting_euler_deg[2]);
    std::printf("  residual RMS (u, v): %.4f, %.4f px", rep.residual_rms_px[0], rep.residual_rms_px[1]);
    if (rep.method != "lab") {
        std::printf(" (initial camera, per-frame attitude refit: %.4f, %.4f px)",
                    rep.initial_residual_rms_px[0], rep.initial_residual_rms_px[1]);
    }
    std::printf("\n");
    std::printf("  stars used %ld, frames used %ld, iterations %ld, condition number %.3g\n",
                rep.stars_used, rep.frames_used, rep.iterations, rep.condition_number);
    std::string fl;
    for (const auto &f : rep.flags) fl += (fl.empty() ? "" : ", ") + f;
    std::printf("  flags: %s\n", fl.empty() ? "none" : fl.c_str());
    if (rep.accepted) {
        std::printf("  ACCEPTED: every gate passed\n");
    } else {
        std::printf("  NOT ACCEPTED:\n");
        for (const auto &r : rep.reasons) std::printf("    - %s\n", r.c_str());
    }
    std::printf("  wrote %s/report.json, %s/sensor_calibrated.json%s\n", out.c_str(), out.c_str(),
                plots ? (", plots in " + out + "/").c_str() : "");
}

int run(const std::vector<std::string> &argv)
{
    if (starcal_cli::wants_help(argv)) {
        std::fputs(kHelp, stdout);
        return starcal_cli::kExitOk;
    }
    Args a;
    try {
        a = parse_args(argv);
    } catch (const std::invalid_argument &e) {
        std::fprintf(stderr, "starcal calibrate: %s\n\n%s", e.what(), kHelp);
        return starcal_cli::kExitBadInput;
    }
    starcal_io::Dataset ds;
    try {
        ds = starcal_io::read_dataset(a.dataset);
        if (!ds.centroids && !ds.frames_have_image) {
            throw starcal_io::BadInput(a.dataset + "/centroids.csv", 0, 0,
                                       "no centroids.csv and no image column in frames.csv");
        }
    } catch (const starcal_io::BadInput &e) {
        std::fprintf(stderr, "starcal calibrate: %s\n", e.what());
        return starcal_cli::kExitBadInput;
    }
    const starcal_camera_t cam0 = camera_from(ds.sensor, a.dataset + "/sensor.json");
    double q_sg0[4] = {1, 0, 0, 0};
    if (ds.sensor.mounting_q_sg) {
        for (int i = 0; i < 4; ++i) q_sg0[i] = (*ds.sensor.mounting_q_sg)[static_cast<size_t>(i)];
    }

    std::string cat_path = a.catalog;
    if (cat_path.empty() && a.method != "lab") {
        cat_path = starcal_catgen::cached_catalog_for(
            starcal_catgen::options_from_sensor_json(a.dataset + "/sensor.json"));
    }
    std::vector<uint8_t> blob;
    starcal_catalog_t cat{};
    Sky sky{&cat, {}};
    if (a.method != "lab") {
        blob = starcal_catgen::read_file(cat_path);
        const starcal_status_t st = starcal_catalog_init(&cat, blob.data(), blob.size());
        if (st != STARCAL_OK) {
            std::fprintf(stderr, "starcal calibrate: %s: %s\n", cat_path.c_str(), starcal_status_str(st));
            return starcal_cli::kExitBadInput;
        }
        try {
            apparent_config(ds, sky.app);
        } catch (const starcal_io::BadInput &e) {
            std::fprintf(stderr, "starcal calibrate: %s\n", e.what());
            return starcal_cli::kExitBadInput;
        }
    }

    Run r;
    try {
        r = a.method == "lab" ? run_lab(a, ds, cam0, q_sg0) : run_sky(a, ds, cam0, q_sg0, cat, sky);
    } catch (const starcal_io::BadInput &e) {
        std::fprintf(stderr, "starcal calibrate: %s\n", e.what());
        return starcal_cli::kExitBadInput;
    } catch (const std::runtime_error &e) {
        std::fprintf(stderr, "starcal calibrate: %s\n", e.what());
        return starcal_cli::kExitNoResult;
    }

    starcal_report::CalibReport rep = make_report(a, r, cam0, q_sg0);
    const double sigma_c = ds.sensor.centroid_sigma_px.value_or(0.1);
    std::vector<starcal_report::ResidualVector> before, after;
    if (a.method != "lab") {
        before = refit_residuals(cam0, sky, r.frames, sigma_c);
        after = refit_residuals(r.res.camera, sky, r.frames, sigma_c);
        rep.initial_residual_rms_px = rms_uv(before);
    }
    starcal_io::ensure_dir(a.out);
    starcal_report::write_report(a.out + "/report.json", rep);
    starcal_io::SensorJson cal = ds.sensor;
    cal.camera = {r.res.camera.p.cx, r.res.camera.p.cy, r.res.camera.p.f_mm, r.res.camera.p.q1,
                  r.res.camera.p.q2, r.res.camera.p.p1, r.res.camera.p.p2};
    cal.mounting_q_sg = rep.mounting_q_sg;
    starcal_io::write_sensor_json(a.out + "/sensor_calibrated.json", cal);
    const bool plots = a.plots && a.method != "lab";  // lab data: one star per frame
    if (plots) {
        starcal_report::plot_residual_maps(a.out + "/residuals_map.png", before, after, ds.sensor.width,
                                           ds.sensor.height);
        std::vector<starcal_report::Point2> single, all;
        size_t best = 0;
        for (size_t k = 0; k < r.frames.size(); ++k)
            if (r.frames[k].obs.size() > r.frames[best].obs.size()) best = k;
        for (size_t k = 0; k < r.frames.size(); ++k) {
            for (const auto &o : r.frames[k].obs) {
                all.push_back({o.u_px, o.v_px});
                if (k == best) single.push_back({o.u_px, o.v_px});
            }
        }
        starcal_report::plot_coverage(a.out + "/coverage.png", single, all, ds.sensor.width,
                                      ds.sensor.height);
        std::vector<double> du, dv;
        for (const auto &e : after) {
            du.push_back(e.du_px);
            dv.push_back(e.dv_px);
        }
        starcal_report::plot_residual_histograms(a.out + "/residual_histograms.png", du, dv);
        if (!rep.correlation_names.empty())
            starcal_report::plot_correlation(a.out + "/correlation.png", rep.correlation_names,
                                             rep.correlation);
    }
    if (a.json) {
        std::FILE *f = std::fopen((a.out + "/report.json").c_str(), "r");
        if (f) {
            char b[4096];
            size_t n;
            while ((n = std::fread(b, 1, sizeof b, f)) > 0) std::fwrite(b, 1, n, stdout);
            std::fclose(f);
        }
    } else if (!a.quiet) {
        print_summary(rep, r, a.out, plots);
    }
    return rep.accepted ? starcal_cli::kExitOk : starcal_cli::kExitNoResult;
}

const starcal_cli::Registration reg({"calibrate", "calibrate the camera model from a dataset", run});

}  // namespace
