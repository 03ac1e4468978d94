// `starcal propagate DATASET [--out DIR]`: integrate the dataset's gyro stream with the
// flight gyro module and write gyro_attitude.csv (CONVENTIONS §5):
//   R(q_k) = C_{S_k I} C_{S_0 I}^T = C_SG dC_G(0->k) C_SG^T, frame 0 the first frame.
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli.h"
#include "io/dataset.h"
#include "io/fs_util.h"

#include "starcal_gyro.h"
#include "starcal_math.h"
#include "starcal_status.h"

namespace {

constexpr double kDefaultMaxGapSamples = 5.0;  // gap = 5 sample intervals of gyro.rate_hz

void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: starcal propagate DATASET [--out DIR] [--max-gap S] [--saturation R]\n"
                 "\n"
                 "Integrates DATASET/gyro.csv (rates) or gyro_inc.csv (increments) with the\n"
                 "flight gyro module (6-sample polynomial model, Bortz rotation vector) and\n"
                 "writes gyro_attitude.csv into DATASET (or DIR): frame,qw,qx,qy,qz with\n"
                 "R(q) = C_SG dC_G(0->k) C_SG^T, frame 0 the first frame, C_SG from\n"
                 "sensor.json; gyro.time_offset_s is applied. No bias is subtracted\n"
                 "(sensor.json's bias_deg_h is a prior sigma).\n"
                 "\n"
                 "  --out DIR        write there instead of DATASET (created if missing)\n"
                 "  --max-gap S      longest gyro interval bridged [s] (default 5/rate_hz)\n"
                 "  --saturation R   per-axis rate limit [rad/s] (default 10)\n"
                 "\n"
                 "A gap or saturated sample breaks the integration: the frames before it are\n"
                 "written and the command exits 1.\n"
                 "exit codes: 0 ok, 1 gyro break (partial file), 2 bad input\n"
                 "example: starcal propagate samples/paper_sample --out /tmp/out\n");
}

int bad(const std::string &msg)
{
    std::fprintf(stderr, "starcal propagate: %s\n", msg.c_str());
    return starcal_cli::kExitBadInput;
}

bool parse_double(const std::string &s, double *out)
{
    try {
        size_t pos = 0;
        const double v = std::stod(s, &pos);
        if (pos != s.size() || !std::isfinite(v)) return false;
        *out = v;
        return true;
    } catch (const std::exception &) {
        return false;
    }
}

int64_t to_us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

int run(const std::vector<std::string> &args)
{
    if (starcal_cli::wants_help(args)) {
        usage(stdout);
        return starcal_cli::kExitOk;
    }
    std::string dataset_dir;
    std::string out_dir;
    double max_gap_s = -1.0;
    double saturation_rad_s = -1.0;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string &a = args[i];
        if (a == "--out" || a == "--max-gap" || a == "--saturation") {
            if (i + 1 >= args.size()) return bad(a + " needs a value");
            const std::string &v = args[++i];
            if (a == "--out") {
                out_dir = v;
            } else if (!parse_double(v, a == "--max-gap" ? &max_gap_s : &saturation_rad_s)) {
                return bad(a + ": not a number: '" + v + "'");
            }
        } else if (!a.empty() && a[0] == '-') {
            return bad("unknown option '" + a + "' (see --help)");
        } else if (dataset_dir.empty()) {
            dataset_dir = a;
        } else {
            return bad("more than one DATASET given ('" + a + "')");
        }
    }
    if (dataset_dir.empty()) {
        usage(stderr);
        return starcal_cli::kExitBadInput;
    }
    if (out_dir.empty()) out_dir = dataset_dir;

    starcal_io::Dataset ds;
    try {
        ds = starcal_io::read_dataset(dataset_dir);
    } catch (const starcal_io::BadInput &e) {
        return bad(e.what());
    } catch (const std::exception &e) {
        return bad(dataset_dir + ": " + e.what());
    }
    const std::string sensor_path = starcal_io::join_path(dataset_dir, "sensor.json");
    if (!ds.sensor.gyro) return bad(sensor_path + ": no gyro block (data without a gyro)");
    if (!ds.sensor.mounting_q_sg) return bad(sensor_path + ": mounting_q_sg is null or absent");
    const bool inc = ds.gyro_inc.has_value();
    if (!ds.gyro && !inc) return bad(dataset_dir + ": neither gyro.csv nor gyro_inc.csv");
    const std::string gyro_path =
        starcal_io::join_path(dataset_dir, inc ? "gyro_inc.csv" : "gyro.csv");

    starcal_gyro_config_t cfg;
    if (starcal_gyro_config_default(&cfg) != STARCAL_OK) return bad("internal: gyro defaults");
    cfg.input = inc ? STARCAL_GYRO_INCREMENT : STARCAL_GYRO_RATE;
    cfg.time_offset_s = ds.sensor.gyro->time_offset_s;
    cfg.max_gap_s = max_gap_s > 0.0 ? max_gap_s : kDefaultMaxGapSamples / ds.sensor.gyro->rate_hz;
    if (saturation_rad_s > 0.0) cfg.saturation_rad_s = saturation_rad_s;
    const double deg = STARCAL_PI / 180.0;
    cfg.arw_rad_rt_s = ds.sensor.gyro->arw_deg_rth * deg / 60.0;
    cfg.bias_sigma_rad_s = ds.sensor.gyro->bias_deg_h * deg / 3600.0;
    static starcal_gyro_t gyro;  // 8 KiB: keep it off the stack
    const starcal_status_t st_init = starcal_gyro_init(&gyro, &cfg);
    if (st_init != STARCAL_OK) {
        return bad(sensor_path + ": gyro configuration rejected (" +
                   starcal_status_str(st_init) + "): time_offset_s, rate_hz or options");
    }

    const size_t n_samples = inc ? ds.gyro_inc->size() : ds.gyro->size();
    const std::array<double, 4> q_sg_arr = *ds.sensor.mounting_q_sg;
    double q_sg[4] = {q_sg_arr[0], q_sg_arr[1], q_sg_arr[2], q_sg_arr[3]};
    double q_sg_unit[4];
    if (starcal_q_normalize(q_sg, q_sg_unit) != STARCAL_OK) {
        return bad(sensor_path + ": mounting_q_sg is not a rotation");
    }
    double q_gs[4];
    starcal_q_conj(q_sg_unit, q_gs);

    std::vector<starcal_io::GyroAttitude> rows;
    rows.reserve(ds.frames.size());
    double q_g0_gref[4] = {1.0, 0.0, 0.0, 0.0};
    size_t next_frame = 0;
    std::string break_msg;

    // Query every frame whose time is at most t_limit (camera us).
    auto query_until = [&](int64_t t_limit_us) -> int {
        while (next_frame < ds.frames.size() && to_us(ds.frames[next_frame].t_s) <= t_limit_us) {
            const starcal_io::Frame &fr = ds.frames[next_frame];
            double q_g_gref[4];
            // Whole microseconds plus the sub-microsecond rest of the file's t_s.
            const int64_t t_us = to_us(fr.t_s);
            const double rest_s = fr.t_s - static_cast<double>(t_us) * 1e-6;
            const starcal_status_t st =
                starcal_gyro_attitude_at(&gyro, t_us, rest_s, q_g_gref, nullptr);
            if (st != STARCAL_OK) {
                return bad(starcal_io::join_path(dataset_dir, "frames.csv") + ": frame " +
                           std::to_string(fr.id) + " at t_s " + starcal_io::format_time(fr.t_s) +
                           " not covered by " + gyro_path + " (" + starcal_status_str(st) + ")");
            }
            if (next_frame == 0) {
                for (int i = 0; i < 4; ++i) q_g0_gref[i] = q_g_gref[i];
            }
            // q_{G_k G_0} = q_{G_k G_ref} (x) q_{G_0 G_ref}*; q = q_SG (x) that (x) q_SG*.
            double q_ref_c[4];
            double q_rel[4];
            double tmp[4];
            double q_s[4];
            starcal_q_conj(q_g0_gref, q_ref_c);
            starcal_q_mul(q_g_gref, q_ref_c, q_rel);
            starcal_q_mul(q_sg_unit, q_rel, tmp);
            starcal_q_mul(tmp, q_gs, q_s);
            double q_n[4];
            double q_c[4];
            if (starcal_q_normalize(q_s, q_n) != STARCAL_OK) return bad("internal: attitude");
            starcal_q_canonical(q_n, q_c);
            starcal_io::GyroAttitude row;
            row.frame = fr.id;
            row.q = {q_c[0], q_c[1], q_c[2], q_c[3]};
            rows.push_back(row);
            ++next_frame;
        }
        return starcal_cli::kExitOk;
    };

    for (size_t i = 0; i < n_samples && next_frame < ds.frames.size(); ++i) {
        const double t_s = inc ? (*ds.gyro_inc)[i].t_s : (*ds.gyro)[i].t_s;
        const std::array<double, 3> v3 = inc ? (*ds.gyro_inc)[i].d : (*ds.gyro)[i].w;
        const double v[3] = {v3[0], v3[1], v3[2]};
        const starcal_status_t st = starcal_gyro_add(&gyro, to_us(t_s), v);
        if (st != STARCAL_OK) {
            // Every refusal that ends the segment: finish the frames it still covers.
            const std::string where = gyro_path + ":" + std::to_string(i + 2) + ": ";
            if (st == STARCAL_ERR_GYRO_GAP || st == STARCAL_ERR_GYRO_SATURATED ||
                (inc && (st == STARCAL_ERR_GYRO_TIME || st == STARCAL_ERR_NONFINITE))) {
                break_msg = where + starcal_status_str(st) + " at t_s " +
                            starcal_io::format_time(t_s);
                break;
            }
            std::fprintf(stderr, "starcal propagate: %ssample skipped (%s)\n", where.c_str(),
                         starcal_status_str(st));
            continue;
        }
        int64_t t_final = 0;
        if (starcal_gyro_span(&gyro, nullptr, &t_final, nullptr) == STARCAL_OK) {
            const int rc = query_until(t_final);
            if (rc != starcal_cli::kExitOk) return rc;
        }
    }
    // End of stream (or an ended segment): the remaining covered frames.
    int64_t t_last = 0;
    if (starcal_gyro_span(&gyro, nullptr, nullptr, &t_last) == STARCAL_OK) {
        const int rc = query_until(t_last);
        if (rc != starcal_cli::kExitOk) return rc;
    }
    if (rows.empty() && break_msg.empty()) {
        return bad(gyro_path + ": does not cover the first frame");
    }

    const std::string out_path = starcal_io::join_path(out_dir, "gyro_attitude.csv");
    try {
        starcal_io::ensure_dir(out_dir);
        starcal_io::write_gyro_attitude_csv(out_path, rows);
    } catch (const std::exception &e) {
        return bad(out_path + ": " + e.what());
    }
    if (!break_msg.empty() || rows.size() < ds.frames.size()) {
        std::fprintf(stderr,
                     "starcal propagate: %s: gyro integration broken; %zu of %zu frames "
                     "written to %s\n",
                     break_msg.empty() ? gyro_path.c_str() : break_msg.c_str(), rows.size(),
                     ds.frames.size(), out_path.c_str());
        return starcal_cli::kExitNoResult;
    }
    std::printf("wrote %s (%zu frames, %s, %s input)\n", out_path.c_str(), rows.size(),
                "6-sample stencil", inc ? "increment" : "rate");
    return starcal_cli::kExitOk;
}

const starcal_cli::Registration reg({"propagate",
                                     "integrate the gyro: write gyro_attitude.csv (relative "
                                     "sensor attitude per frame)",
                                     run});

}  // namespace
