// The simulator: frames, centroids, gyro stream and truth from a scenario.
#include "sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>
#include <tuple>

#include <opencv2/imgcodecs.hpp>

#include "sim/render.h"
#include "sim/trajectory.h"
#include "sim/write.h"
#include "catgen.h"
#include "starcal_camera.h"
#include "starcal_catalog.h"

namespace starcal_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Random stream ids (one generator per purpose, so e.g. the gyro bias of a seed does
// not change when the centroid noise changes).
enum Stream : uint64_t {
    kStreamBias = 1,
    kStreamGyroNoise = 2,
    kStreamCentroid = 3,
    kStreamFalse = 4,
    kStreamMissed = 5,
    kStreamImage = 6,
    kStreamAttitude = 7,
    kStreamHot = 8,
    kStreamFlux = 9,
};

starcal_camera_t make_camera(const SensorSpec &s, const CameraParams &c)
{
    starcal_camera_params_t p{c.cx, c.cy, c.f_mm, c.q1, c.q2, c.p1, c.p2};
    starcal_camera_t cam;
    if (starcal_camera_init(&cam, s.width, s.height, s.pu_mm, s.pv_mm, &p) != STARCAL_OK) {
        throw ScenarioError("sensor: invalid true camera or detector");
    }
    return cam;
}

// Attitude C_SI as a function of camera time t_s.
using AttitudeFn = std::function<Eigen::Quaterniond(double)>;

// Projects the ICRS direction u_i at the frame's time, solving the rolling-shutter row
// time by fixed-point iteration (converges at |d v/d t| row_time << 1).
bool project_at(const starcal_camera_t &cam, const AttitudeFn &att, double t_frame,
                double row_time_s, const Eigen::Vector3d &u_i, Eigen::Vector2d &uv)
{
    const double vc = 0.5 * (static_cast<double>(cam.height_px) - 1.0);
    double t = t_frame;
    for (int it = 0; it < 20; ++it) {
        const Eigen::Vector3d s = att(t).toRotationMatrix() * u_i;
        if (!(s.z() > 0.0)) return false;
        const double sv[3] = {s.x(), s.y(), s.z()};
        double px[2];
        if (starcal_camera_project(&cam, sv, px, nullptr, nullptr) != STARCAL_OK) return false;
        uv = Eigen::Vector2d(px[0], px[1]);
        if (row_time_s == 0.0) return true;
        const double t_new = t_frame + (px[1] - vc) * row_time_s;
        if (std::fabs(t_new - t) < 1e-13) return true;
        t = t_new;
    }
    return true;
}

bool inside(const SensorSpec &s, const Eigen::Vector2d &uv)
{
    // The detector's light-sensitive area: pixel centres 0..W-1, edges half a pixel out.
    return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() <= static_cast<double>(s.width) - 0.5 &&
           uv.y() <= static_cast<double>(s.height) - 0.5;
}

// Half-angle of a cone around +Z_S that contains the whole detector, with margin.
double fov_cone_rad(const SensorSpec &s)
{
    const double hw = 0.5 * s.width * s.pu_mm, hh = 0.5 * s.height * s.pv_mm;
    const double r = std::hypot(hw, hh) + std::hypot(s.camera_true.cx - 0.5 * s.width,
                                                     s.camera_true.cy - 0.5 * s.height) *
                                              s.pu_mm;
    return std::atan(r / s.camera_true.f_mm) * 1.1 + 2.0 * kPi / 180.0;
}

struct Spot {
    Eigen::Vector2d uv;
    double flux;
    uint32_t hip;
};

}  // namespace

const std::vector<Star> &scenario_stars(const Scenario &sc, bool merged)
{
    static std::map<std::tuple<std::string, double, double, double>,
                    std::unique_ptr<std::vector<Star>>>
        cache;
    const auto key = std::make_tuple(sc.hip2_path, sc.catalog_epoch_jyear, sc.sensor.mag_limit,
                                     merged ? sc.merge_radius_rad : -1.0);
    auto it = cache.find(key);
    if (it != cache.end()) return *it->second;
    std::vector<Star> stars = sky_stars(sc.hip2_path, sc.catalog_epoch_jyear,
                                        sc.sensor.mag_limit, sc.merge_radius_rad, merged);
    auto ins = cache.emplace(key, std::make_unique<std::vector<Star>>(std::move(stars)));
    return *ins.first->second;
}

Eigen::Vector3d velocity_at(const std::vector<SimVelocity> &rows, double t)
{
    if (rows.empty()) throw std::invalid_argument("velocity_at: no rows");
    if (t <= rows.front().t_s) return rows.front().v_km_s;
    if (t >= rows.back().t_s) return rows.back().v_km_s;
    const auto hi = std::upper_bound(rows.begin(), rows.end(), t,
                                     [](double x, const SimVelocity &r) { return x < r.t_s; });
    const auto lo = hi - 1;
    const double a = (t - lo->t_s) / (hi->t_s - lo->t_s);
    return lo->v_km_s + a * (hi->v_km_s - lo->v_km_s);
}

namespace {

// velocity.csv rows of a scenario's `velocity` for frames in [t_first, t_last].
std::vector<SimVelocity> velocity_rows(const VelocitySpec &v, double t_first, double t_last)
{
    std::vector<SimVelocity> rows;
    if (!v.profile.empty()) {
        for (const auto &k : v.profile) rows.push_back({k.first, k.second});
        if (rows.size() > 1 && (rows.front().t_s > t_first || rows.back().t_s < t_last))
            throw ScenarioError("velocity.profile must cover every frame's t_s (first row <= " +
                                std::to_string(t_first) + ", last >= " +
                                std::to_string(t_last) + ")");
        return rows;
    }
    // Circular orbit: node direction e1, e2 90 deg ahead in the orbit plane; the velocity
    // at argument of latitude a is V (-sin a e1 + cos a e2), a = a0 + 2 pi t / P.
    const Eigen::Vector3d e1(std::cos(v.raan_rad), std::sin(v.raan_rad), 0.0);
    const Eigen::Vector3d e2(-std::sin(v.raan_rad) * std::cos(v.inclination_rad),
                             std::cos(v.raan_rad) * std::cos(v.inclination_rad),
                             std::sin(v.inclination_rad));
    // Rows at integer multiples of step_s, one step beyond the frames on each side.
    const double k0 = std::floor(t_first / v.step_s) - 1.0;
    const double k1 = std::ceil(t_last / v.step_s) + 1.0;
    if (k1 - k0 > 1e7) throw ScenarioError("velocity.orbit.step_s: more than 1e7 rows");
    for (double k = k0; k <= k1; k += 1.0) {
        const double t = k * v.step_s;
        const double a = v.arg_lat0_rad + 2.0 * kPi * t / v.period_s;
        rows.push_back({t, v.base_km_s + v.speed_km_s * (-std::sin(a) * e1 + std::cos(a) * e2)});
    }
    return rows;
}

}  // namespace

SimResult simulate(const Scenario &sc, const std::string &out_dir, const ProgressFn &progress)
{
    const SensorSpec &ss = sc.sensor;
    if (ss.frames == 0) throw ScenarioError("sensor.frames must be >= 1");
    if (!(ss.frame_rate_hz > 0.0)) throw ScenarioError("sensor.frame_rate_hz must be > 0");
    if (sc.images.enabled && out_dir.empty())
        throw ScenarioError("images need an output directory");
    const starcal_camera_t cam = make_camera(ss, ss.camera_true);
    SimResult res;

    // ---- attitude -------------------------------------------------------------------
    std::unique_ptr<Trajectory> traj;
    std::vector<Eigen::Quaterniond> fixed_q;  // per frame, for random / table modes
    const Eigen::Quaterniond q_sg = ss.q_sg_true.normalized();
    Eigen::Vector3d l_b(0, 0, 1);  // table mode: collimated beam in the base frame
    if (sc.mode == AttitudeMode::Trajectory) {
        traj = std::make_unique<Trajectory>(sc.segments, sc.blend_s,
                                            (q_sg.conjugate() * sc.q_si0).normalized());
    } else if (sc.mode == AttitudeMode::RandomUniform) {
        Rng rng(sc.seed, kStreamAttitude);
        for (uint32_t k = 0; k < ss.frames; ++k) {
            // Uniform on SO(3): a normalised 4-D Gaussian vector (Shoemake/Marsaglia).
            Eigen::Vector4d g(rng.normal(), rng.normal(), rng.normal(), rng.normal());
            g.normalize();
            fixed_q.emplace_back(g[0], g[1], g[2], g[3]);
        }
    } else {
        // Rotation table, eq. (4): s_S = R_RS(phi) R_rot(theta1, theta2) l_B with
        // R_rot = R2(theta2) R1(theta1) = Ry(-theta2) Rx(-theta1), R_RS = C_SR.
        const TableSpec &tb = sc.table;
        l_b = Eigen::Vector3d(std::cos(tb.beta_rad) * std::cos(tb.gamma_rad),
                              std::sin(tb.beta_rad) * std::cos(tb.gamma_rad),
                              std::sin(tb.gamma_rad));
        const uint32_t g = std::max<uint32_t>(tb.grid, 1);
        for (uint32_t i = 0; i < g; ++i) {
            for (uint32_t j = 0; j < g; ++j) {
                const double step = g > 1 ? 2.0 * tb.theta_max_rad / (g - 1) : 0.0;
                const double th1 = -tb.theta_max_rad + step * i;
                // Serpentine order, as a table steps: reverse theta2 on odd rows.
                const uint32_t jj = (i % 2 == 0) ? j : g - 1 - j;
                const double th2 = -tb.theta_max_rad + step * jj;
                const Eigen::Quaterniond q_rot =
                    Eigen::Quaterniond(Eigen::AngleAxisd(-th2, Eigen::Vector3d::UnitY())) *
                    Eigen::Quaterniond(Eigen::AngleAxisd(-th1, Eigen::Vector3d::UnitX()));
                const Eigen::Quaterniond q_sb = (tb.q_sr_true * q_rot).normalized();
                Eigen::Vector2d uv;
                const AttitudeFn a = [q_sb](double) { return q_sb; };
                if (!project_at(cam, a, 0.0, 0.0, l_b, uv) || !inside(ss, uv)) continue;
                for (uint32_t r = 0; r < std::max<uint32_t>(tb.repeats, 1); ++r) {
                    res.table.push_back({static_cast<uint32_t>(fixed_q.size()), th1, th2});
                    fixed_q.push_back(q_sb);
                }
            }
        }
        if (fixed_q.empty()) throw ScenarioError("table: no grid position images the star");
    }
    const uint32_t nframes =
        sc.mode == AttitudeMode::Table ? static_cast<uint32_t>(fixed_q.size()) : ss.frames;

    // ---- stars --------------------------------------------------------------------------
    std::vector<Star> lab_star;
    if (sc.mode == AttitudeMode::Table) {
        Star s;
        s.hip = 0;
        s.hp_mag = sc.table.spot_hp;
        s.u_i = l_b;
        lab_star.push_back(s);
    }
    const std::vector<Star> &stars =
        sc.mode == AttitudeMode::Table ? lab_star : scenario_stars(sc, true);
    const std::vector<Star> &render_stars =
        sc.mode == AttitudeMode::Table ? lab_star : scenario_stars(sc, false);
    const double cos_cone = std::cos(fov_cone_rad(ss));

    // ---- apparent directions (CONVENTIONS §5), through the library's
    // starcal_catalog_apparent: exact stellar aberration with the observer velocity at the
    // frame's t_s (velocity.csv interpolated linearly, or the constant one), then
    // Saemundsson refraction towards the site's zenith at the frame's UTC.
    const double t_first = ss.frame0_t_s;
    const double t_last = ss.frame0_t_s + static_cast<double>(nframes - 1) / ss.frame_rate_hz;
    const bool apparent = sc.velocity || sc.observer_velocity_km_s || sc.site;
    if (apparent && sc.mode == AttitudeMode::Table)
        throw ScenarioError("table mode: a collimated star has no aberration or refraction "
                            "(remove velocity, observer_velocity_km_s and site)");
    if (sc.velocity) res.velocity = velocity_rows(*sc.velocity, t_first, t_last);
    double jd_utc0 = 0.0;
    starcal_site_t site{};
    if (sc.site) {
        if (sc.utc_t0.empty()) throw ScenarioError("site requires utc_t0");
        jd_utc0 = starcal_catgen::utc_iso8601_to_jd(sc.utc_t0);
        site.lat_rad = sc.site->lat_deg * kDeg;
        site.lon_rad = sc.site->lon_deg * kDeg;
        site.height_m = sc.site->height_m;
        site.pressure_hpa = sc.site->pressure_hpa;
        site.temperature_c = sc.site->temperature_c;
        site.dut1_s = 0.0;  // sensor.json has no UT1 - UTC
    }
    // The apparent-direction corrections of the frame at t_s.
    auto apparent_cfg = [&](double t_s) {
        starcal_apparent_t a{};
        const bool vel = sc.velocity || sc.observer_velocity_km_s;
        if (vel) {
            const Eigen::Vector3d v = sc.velocity ? velocity_at(res.velocity, t_s)
                                                  : *sc.observer_velocity_km_s;
            a.flags |= STARCAL_APPARENT_ABERRATION;
            for (int i = 0; i < 3; ++i) a.v_obs_km_s[i] = v[i];
        }
        if (sc.site) {
            a.flags |= STARCAL_APPARENT_REFRACTION;
            a.site = site;
            if (starcal_catalog_zenith(&site, jd_utc0 + t_s / 86400.0, a.zenith_i) != STARCAL_OK)
                throw ScenarioError("site: zenith out of range (utc_t0 or latitude)");
        }
        return a;
    };
    // Apparent direction of u_i; false when the star is not observable (true elevation
    // below -1 deg, outside the refraction formula).
    auto apparent_dir = [](const starcal_apparent_t &a, const Eigen::Vector3d &u_i,
                           Eigen::Vector3d &out) {
        if (a.flags == 0u) {
            out = u_i;
            return true;
        }
        const double in[3] = {u_i.x(), u_i.y(), u_i.z()};
        double o[3];
        const starcal_status_t st = starcal_catalog_apparent(&a, in, o);
        if (st == STARCAL_ERR_RANGE && (a.flags & STARCAL_APPARENT_REFRACTION)) return false;
        if (st != STARCAL_OK) throw ScenarioError("observer velocity or site out of range");
        out = Eigen::Vector3d(o[0], o[1], o[2]);
        return true;
    };

    Rng rng_noise(sc.seed, kStreamCentroid), rng_false(sc.seed, kStreamFalse),
        rng_missed(sc.seed, kStreamMissed), rng_img(sc.seed, kStreamImage),
        rng_flux(sc.seed, kStreamFlux);
    std::vector<std::pair<int, int>> hot;
    if (sc.images.enabled) {
        Rng rh(sc.seed, kStreamHot);
        for (uint32_t i = 0; i < sc.images.hot_pixels; ++i) {
            const int u = static_cast<int>(rh.next() % ss.width);
            const int v = static_cast<int>(rh.next() % ss.height);
            hot.emplace_back(u, v);
        }
        write_mkdir(out_dir + "/images");
    }

    constexpr int kCells = 32;
    std::vector<uint8_t> cells(kCells * kCells, 0);
    double stars_sum = 0.0;
    res.stars_min = UINT32_MAX;
    for (uint32_t k = 0; k < nframes; ++k) {
        SimFrame fr;
        fr.id = k;
        fr.t_s = ss.frame0_t_s + static_cast<double>(k) / ss.frame_rate_hz;
        AttitudeFn att;
        if (traj) {
            const Trajectory *tp = traj.get();
            const double t0 = ss.frame0_t_s;
            att = [tp, q_sg, t0](double t) { return q_sg * tp->q_gi(t - t0); };
        } else {
            const Eigen::Quaterniond q = fixed_q[k];
            att = [q](double) { return q; };
        }
        fr.q_si = att(fr.t_s).normalized();
        const starcal_apparent_t app = apparent_cfg(fr.t_s);
        const Eigen::Vector3d z_i = fr.q_si.toRotationMatrix().row(2).transpose();
        const bool smear = sc.images.enabled;

        // Position of a source at this frame: instantaneous at mid-exposure (centroid
        // lists) or, with images, the mean of the smeared track.
        auto track_of = [&](const Eigen::Vector3d &u_i, std::vector<Eigen::Vector2d> &track) {
            track.clear();
            Eigen::Vector2d uv;
            if (!project_at(cam, att, fr.t_s, ss.row_time_s, u_i, uv)) return false;
            if (!smear || !traj) {
                track.push_back(uv);
                return true;
            }
            // Track length from the end points, then equal-time sub-positions.
            Eigen::Vector2d a, b;
            const double te = ss.exposure_s;
            if (!project_at(cam, att, fr.t_s - 0.5 * te, ss.row_time_s, u_i, a) ||
                !project_at(cam, att, fr.t_s + 0.5 * te, ss.row_time_s, u_i, b))
                return false;
            const size_t n = render_substeps((b - a).norm(), sc.images.psf_sigma_px);
            for (size_t j = 0; j < n; ++j) {
                const double t = fr.t_s + te * ((static_cast<double>(j) + 0.5) /
                                                    static_cast<double>(n) - 0.5);
                if (!project_at(cam, att, t, ss.row_time_s, u_i, uv)) return false;
                track.push_back(uv);
            }
            return true;
        };

        std::vector<Spot> spots;
        std::vector<Eigen::Vector2d> track;
        Eigen::Vector3d u_app;
        for (const Star &st : stars) {
            if (st.u_i.dot(z_i) < cos_cone && sc.mode != AttitudeMode::Table) continue;
            if (!apparent_dir(app, st.u_i, u_app)) continue;
            if (!track_of(u_app, track)) continue;
            Eigen::Vector2d mean = Eigen::Vector2d::Zero();
            for (const auto &p : track) mean += p;
            mean /= static_cast<double>(track.size());
            if (!inside(ss, mean)) continue;
            // Missed detections draw one uniform per visible star (deterministic order).
            const bool missed = rng_missed.uniform() < sc.p_missed;
            if (missed) continue;
            const double flux = sc.flux0_e_s * ss.exposure_s * std::pow(10.0, -0.4 * st.hp_mag);
            spots.push_back({mean, flux, st.hip});
        }
        fr.n_stars = static_cast<uint32_t>(spots.size());
        for (const Spot &s : spots) {
            const int cu = std::min(kCells - 1, static_cast<int>(s.uv.x() * kCells / ss.width));
            const int cv = std::min(kCells - 1, static_cast<int>(s.uv.y() * kCells / ss.height));
            cells[static_cast<size_t>(cv * kCells + cu)] = 1;
        }
        // False spots: an exact count when integral, else a Poisson count.
        uint32_t nf = 0;
        if (sc.false_stars_per_frame > 0.0) {
            const double m = sc.false_stars_per_frame;
            nf = (m == std::floor(m)) ? static_cast<uint32_t>(m)
                                      : static_cast<uint32_t>(rng_false.poisson(m));
        }
        for (uint32_t i = 0; i < nf; ++i) {
            const double u = rng_false.uniform() * (ss.width - 1.0);
            const double v = rng_false.uniform() * (ss.height - 1.0);
            // Magnitude uniform in [limit - 2, limit].
            const double mag = ss.mag_limit - 2.0 * rng_false.uniform();
            spots.push_back({Eigen::Vector2d(u, v),
                             sc.flux0_e_s * ss.exposure_s * std::pow(10.0, -0.4 * mag), 0u});
        }
        fr.n_false = nf;
        std::stable_sort(spots.begin(), spots.end(), [](const Spot &a, const Spot &b) {
            if (a.flux != b.flux) return a.flux > b.flux;
            return a.hip < b.hip;
        });
        for (const Spot &s : spots) {
            SimCentroid c;
            c.frame = k;
            c.u_px = s.uv.x();
            c.v_px = s.uv.y();
            if (sc.centroid_noise_px > 0.0) {
                c.u_px += sc.centroid_noise_px * rng_noise.normal();
                c.v_px += sc.centroid_noise_px * rng_noise.normal();
            }
            c.flux = s.flux;
            if (sc.flux_photon_noise) {
                // Aperture photometry of n_ap pixels with the background subtracted:
                // star and sky photons Poisson, read noise per pixel.
                const double b = sc.flux_aperture_px * sc.images.sky_e_px_s * ss.exposure_s;
                c.flux = static_cast<double>(rng_flux.poisson(s.flux)) +
                         (static_cast<double>(rng_flux.poisson(b)) - b) +
                         std::sqrt(sc.flux_aperture_px) * sc.images.read_noise_e *
                             rng_flux.normal();
            }
            if (sc.flux_rel_sigma > 0.0) c.flux *= 1.0 + sc.flux_rel_sigma * rng_flux.normal();
            c.hip = s.hip;
            res.centroids.push_back(c);
        }
        if (sc.flux_photon_noise || sc.flux_rel_sigma > 0.0) {
            // Brightest first by the measured flux, as a detector lists its spots.
            std::stable_sort(res.centroids.end() - static_cast<std::ptrdiff_t>(spots.size()),
                             res.centroids.end(), [](const SimCentroid &a, const SimCentroid &b) {
                                 return a.flux > b.flux;
                             });
        }
        res.observations += fr.n_stars;
        stars_sum += fr.n_stars;
        res.stars_min = std::min(res.stars_min, fr.n_stars);
        res.stars_max = std::max(res.stars_max, fr.n_stars);

        if (sc.images.enabled) {
            std::vector<RenderStar> rs;
            for (const Star &st : render_stars) {
                if (st.u_i.dot(z_i) < cos_cone && sc.mode != AttitudeMode::Table) continue;
                RenderStar r;
                if (!apparent_dir(app, st.u_i, u_app)) continue;
                if (!track_of(u_app, r.track)) continue;
                r.electrons = sc.flux0_e_s * ss.exposure_s *
                              std::pow(10.0, -0.4 * st.hp_mag);
                rs.push_back(std::move(r));
            }
            const cv::Mat img =
                render_frame(sc.images, ss.width, ss.height, ss.exposure_s, rs, hot, rng_img);
            char name[64];
            std::snprintf(name, sizeof name, "images/frame_%06u.png", k);
            fr.image = name;
            if (!cv::imwrite(out_dir + "/" + fr.image, img))
                throw std::runtime_error(out_dir + "/" + fr.image + ": cannot write image");
        }
        res.frames.push_back(fr);
        if (progress) progress(k + 1, nframes);
    }
    res.stars_mean = stars_sum / nframes;
    size_t hit = 0;
    for (uint8_t c : cells) hit += c;
    res.fov_coverage = static_cast<double>(hit) / (kCells * kCells);

    // ---- gyro ---------------------------------------------------------------------------
    if (traj && sc.gyro.enabled) {
        const GyroSpec &g = sc.gyro;
        if (!(g.rate_hz > 0.0)) throw ScenarioError("gyro.rate_hz must be > 0");
        Rng rb(sc.seed, kStreamBias), rn(sc.seed, kStreamGyroNoise);
        if (g.bias_fixed_rad_s) {
            res.gyro_bias_rad_s = *g.bias_fixed_rad_s;
        } else {
            res.gyro_bias_rad_s = g.bias_sigma_rad_s * Eigen::Vector3d(rb.normal(), rb.normal(),
                                                                       rb.normal());
        }
        const Eigen::Matrix3d m =
            Eigen::Matrix3d::Identity() + Eigen::Matrix3d(g.scale_factor.asDiagonal()) +
            g.misalignment;
        const double dt = 1.0 / g.rate_hz;
        // Stamps are integer multiples of dt (k / rate_hz), so they line up with frame
        // times that are multiples too (e.g. 100.0 s at 100 Hz).
        const double k_first =
            std::floor((res.frames.front().t_s - g.margin_s) * g.rate_hz + 1e-6);
        const double k_last = std::ceil((res.frames.back().t_s + g.margin_s) * g.rate_hz - 1e-6);
        const size_t n = static_cast<size_t>(k_last - k_first) + 1;
        const double t0 = ss.frame0_t_s;
        res.gyro_increments = g.increments;
        res.gyro.reserve(n);
        for (size_t j = 0; j < n; ++j) {
            SimGyro s;
            s.t_s = (k_first + static_cast<double>(j)) / g.rate_hz;
            const double tc = s.t_s + g.time_offset_s - t0;  // trajectory time sampled
            if (!g.increments) {
                // Instantaneous rate at the stamp; white noise sigma = ARW / sqrt(dt).
                const Eigen::Vector3d noise(rn.normal(), rn.normal(), rn.normal());
                s.w = m * traj->rate_g(tc) + res.gyro_bias_rad_s +
                      (g.arw_rad_rts / std::sqrt(dt)) * noise;
            } else {
                // Increment over (t - dt, t]: rotation vector phi of
                // C_G(t)I C_G(t-dt)I^T = exp(-[phi x]); noise sigma = ARW sqrt(dt).
                const Eigen::Quaterniond dq = traj->q_gi(tc) * traj->q_gi(tc - dt).conjugate();
                const Eigen::AngleAxisd aa(dq.w() >= 0 ? dq : Eigen::Quaterniond(-dq.coeffs()));
                const Eigen::Vector3d phi = -aa.angle() * aa.axis();
                const Eigen::Vector3d noise(rn.normal(), rn.normal(), rn.normal());
                s.w = m * phi + res.gyro_bias_rad_s * dt + (g.arw_rad_rts * std::sqrt(dt)) * noise;
            }
            res.gyro.push_back(s);
        }
    }

    if (!out_dir.empty()) write_result(sc, res, out_dir);
    return res;
}

}  // namespace starcal_sim
