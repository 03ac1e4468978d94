// `starcal evaluate DATASET REPORT`: errors of a calibration report against the
// simulation truth (truth.json), in physical units and in units of the reported σ.
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.h"
#include "report/report_json.h"

extern "C" {
#include "starcal_math.h"
}

namespace {

const char *kHelp =
    "usage: starcal evaluate DATASET REPORT [--json]\n\n"
    "Compares REPORT (a report.json written by `starcal calibrate`) with DATASET's\n"
    "truth.json (simulated data only) and prints each parameter's error, its reported 1σ\n"
    "and the error in σ units. The mounting error is the rotation vector δθ in S with\n"
    "C_SG,est = exp([δθ×]) C_SG,true.\n\n"
    "example:\n"
    "  starcal simulate --preset paper --out /tmp/paper\n"
    "  starcal calibrate /tmp/paper --out /tmp/paper-cal\n"
    "  starcal evaluate /tmp/paper /tmp/paper-cal/report.json\n\n"
    "exit codes: 0 ok, 2 bad input (missing truth.json or malformed report)\n";

struct Row {
    const char *name;
    const char *unit;
    double est, truth, sigma;
};

double jnum(const nlohmann::json &j, const char *key, const std::string &file)
{
    if (!j.contains(key) || !j.at(key).is_number()) {
        throw std::runtime_error(file + ": field '" + key + "' missing or not a number");
    }
    return j.at(key).get<double>();
}

int run(const std::vector<std::string> &args)
{
    if (starcal_cli::wants_help(args)) {
        std::fputs(kHelp, stdout);
        return starcal_cli::kExitOk;
    }
    bool as_json = false;
    std::vector<std::string> pos;
    for (const auto &a : args) {
        if (a == "--json") {
            as_json = true;
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "starcal evaluate: unknown option %s\n%s", a.c_str(), kHelp);
            return starcal_cli::kExitBadInput;
        } else {
            pos.push_back(a);
        }
    }
    if (pos.size() != 2) {
        std::fputs(kHelp, stderr);
        return starcal_cli::kExitBadInput;
    }
    const std::string truth_path = pos[0] + "/truth.json";
    std::ifstream in(truth_path);
    if (!in) {
        std::fprintf(stderr, "starcal evaluate: %s: no such file (evaluate needs simulated data)\n",
                     truth_path.c_str());
        return starcal_cli::kExitBadInput;
    }
    nlohmann::json truth;
    try {
        in >> truth;
    } catch (const nlohmann::json::exception &e) {
        std::fprintf(stderr, "starcal evaluate: %s: %s\n", truth_path.c_str(), e.what());
        return starcal_cli::kExitBadInput;
    }
    const starcal_report::CalibReport rep = starcal_report::read_report(pos[1]);
    if (!truth.contains("camera") || !truth["camera"].is_object()) {
        throw std::runtime_error(truth_path + ": field 'camera' missing");
    }
    const nlohmann::json &tc = truth["camera"];
    const double tcx = jnum(tc, "cx", truth_path), tcy = jnum(tc, "cy", truth_path);
    const std::vector<Row> rows = {
        {"cx", "px", rep.camera.cx, tcx, rep.sigma.cx},
        {"cy", "px", rep.camera.cy, tcy, rep.sigma.cy},
        {"f", "mm", rep.camera.f_mm, jnum(tc, "f_mm", truth_path), rep.sigma.f_mm},
        {"q1", "mm^-2", rep.camera.q1, jnum(tc, "q1", truth_path), rep.sigma.q1},
        {"q2", "mm^-4", rep.camera.q2, jnum(tc, "q2", truth_path), rep.sigma.q2},
        {"p1", "mm^-1", rep.camera.p1, jnum(tc, "p1", truth_path), rep.sigma.p1},
        {"p2", "mm^-1", rep.camera.p2, jnum(tc, "p2", truth_path), rep.sigma.p2},
    };
    // Mounting error as a rotation vector in S: exp([dθ×]) = C_est C_trueᵀ.
    std::array<double, 3> dth{0, 0, 0};
    bool have_mount = truth.contains("mounting_q_sg") && truth["mounting_q_sg"].is_array() &&
                      truth["mounting_q_sg"].size() == 4;
    if (have_mount) {
        double qt[4], qe[4], qtc[4], d[4];
        for (int i = 0; i < 4; ++i) {
            qt[i] = truth["mounting_q_sg"][static_cast<size_t>(i)].get<double>();
            qe[i] = rep.mounting_q_sg[static_cast<size_t>(i)];
        }
        starcal_q_conj(qt, qtc);
        starcal_q_mul(qe, qtc, d);
        starcal_q_log(d, dth.data());
    }
    if (as_json) {
        nlohmann::json out;
        for (const auto &r : rows) {
            out[r.name] = {{"estimate", r.est}, {"truth", r.truth}, {"error", r.est - r.truth},
                           {"sigma", r.sigma},
                           {"error_sigma", r.sigma > 0 ? (r.est - r.truth) / r.sigma : 0.0}};
        }
        if (have_mount) {
            out["mounting_error_rad"] = dth;
            out["mounting_mode"] = rep.mounting_mode;
        }
        std::printf("%s\n", out.dump(2).c_str());
        return starcal_cli::kExitOk;
    }
    std::printf("%-4s %22s %22s %12s %11s %9s\n", "", "estimate", "truth", "error", "1σ", "err/σ");
    for (const auto &r : rows) {
        const double e = r.est - r.truth;
        std::printf("%-4s %22.12g %22.12g %12.4g %11.4g %9s  [%s]\n", r.name, r.est, r.truth, e,
                    r.sigma, r.sigma > 0 ? std::to_string(e / r.sigma).substr(0, 7).c_str() : "-",
                    r.unit);
    }
    if (have_mount) {
        const double as = 1.0 / STARCAL_RAD_PER_ARCSEC;
        std::printf("mounting (%s): error δθ = (%.2f, %.2f, %.2f)″", rep.mounting_mode.c_str(),
                    dth[0] * as, dth[1] * as, dth[2] * as);
        if (rep.mounting_sigma_rad[0] > 0) {
            std::printf(", in σ (%.2f, %.2f, %.2f)", dth[0] / rep.mounting_sigma_rad[0],
                        dth[1] / rep.mounting_sigma_rad[1], dth[2] / rep.mounting_sigma_rad[2]);
        }
        std::printf("\n");
    }
    return starcal_cli::kExitOk;
}

const starcal_cli::Registration reg({"evaluate", "compare a calibration report with truth.json", run});

}  // namespace
