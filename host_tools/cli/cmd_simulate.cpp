// `starcal simulate`: write a simulated dataset (docs/scenario.md).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli.h"
#include "sim/scenario.h"
#include "sim/simulator.h"

namespace {

const char *kUsage =
    "usage: starcal simulate (--preset NAME | --scenario FILE) [--seed N] [--noise PX]\n"
    "                        [--images] [--frames N] --out DIR\n"
    "\n"
    "Simulates star frames, centroids (with the true hip), a gyro stream and the truth\n"
    "(truth.json, truth_attitude.csv) into the dataset directory DIR (CONVENTIONS §5).\n"
    "\n"
    "  --preset NAME    paper, paper-mems, lab or lis (docs/scenario.md)\n"
    "  --scenario FILE  a scenario JSON file (docs/scenario.md)\n"
    "  --seed N         random seed (non-negative integer); same seed, same bytes\n"
    "  --noise PX       centroid noise sigma [px] (paper default 0.1)\n"
    "  --images         also render 16-bit PNG frames into DIR/images/\n"
    "  --frames N       number of frames (trajectory and random modes)\n"
    "  --out DIR        output directory (created)\n"
    "\n"
    "example:\n"
    "  starcal simulate --preset paper --seed 7 --noise 0.1 --out out/paper\n"
    "\n"
    "exit codes: 0 ok, 2 bad input\n";

bool parse_u64(const std::string &s, uint64_t &out)
{
    if (s.empty() || s[0] == '-' || s[0] == '+') return false;
    errno = 0;
    char *end = nullptr;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (errno != 0 || *end != '\0') return false;
    out = v;
    return true;
}

bool parse_double(const std::string &s, double &out)
{
    char *end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return !s.empty() && *end == '\0' && out == out;
}

int bad(const std::string &msg)
{
    std::fprintf(stderr, "starcal simulate: %s\n(see starcal simulate --help)\n", msg.c_str());
    return starcal_cli::kExitBadInput;
}

int run(const std::vector<std::string> &args)
{
    if (starcal_cli::wants_help(args)) {
        std::fputs(kUsage, stdout);
        return starcal_cli::kExitOk;
    }
    std::string preset, scenario_file, out;
    bool have_seed = false, have_noise = false, images = false, have_frames = false;
    uint64_t seed = 0, frames = 0;
    double noise = 0.0;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string &a = args[i];
        auto value = [&](std::string &v) {
            if (i + 1 >= args.size()) return false;
            v = args[++i];
            return true;
        };
        std::string v;
        if (a == "--preset") {
            if (!value(preset)) return bad("--preset needs a name");
        } else if (a == "--scenario") {
            if (!value(scenario_file)) return bad("--scenario needs a file");
        } else if (a == "--out") {
            if (!value(out)) return bad("--out needs a directory");
        } else if (a == "--seed") {
            if (!value(v) || !parse_u64(v, seed)) return bad("--seed needs a non-negative integer");
            have_seed = true;
        } else if (a == "--noise") {
            if (!value(v) || !parse_double(v, noise) || noise < 0.0 || noise > 100.0)
                return bad("--noise needs a number of pixels in [0, 100]");
            have_noise = true;
        } else if (a == "--frames") {
            if (!value(v) || !parse_u64(v, frames) || frames == 0 || frames > 10000000)
                return bad("--frames needs an integer in [1, 10000000]");
            have_frames = true;
        } else if (a == "--images") {
            images = true;
        } else {
            return bad("unknown argument '" + a + "'");
        }
    }
    if (preset.empty() == scenario_file.empty()) return bad("give exactly one of --preset or --scenario");
    if (out.empty()) return bad("--out DIR is required");

    starcal_sim::Scenario sc;
    try {
        sc = preset.empty() ? starcal_sim::load_scenario_file(scenario_file)
                            : starcal_sim::preset_scenario(preset);
    } catch (const starcal_sim::ScenarioError &e) {
        return bad(e.what());
    }
    if (have_seed) sc.seed = seed;
    if (have_noise) sc.centroid_noise_px = noise;
    if (have_frames) sc.sensor.frames = static_cast<uint32_t>(frames);
    if (images) sc.images.enabled = true;

    const bool tty = isatty(fileno(stderr)) != 0;
    starcal_sim::ProgressFn progress;
    if (tty) {
        progress = [](size_t done, size_t total) {
            if (total < 50) return;
            const size_t step = total / 50;
            if (done % step != 0 && done != total) return;
            const int bar = static_cast<int>(40 * done / total);
            std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu frames", bar,
                         "########################################", 40 - bar, "", done, total);
            if (done == total) std::fputc('\n', stderr);
            std::fflush(stderr);
        };
    }
    starcal_sim::SimResult r;
    try {
        r = starcal_sim::simulate(sc, out, progress);
    } catch (const starcal_sim::ScenarioError &e) {
        return bad(e.what());
    }
    std::printf("simulated %zu frames: stars/frame mean %.2f min %u max %u, %zu observations, "
                "%zu gyro samples, FOV coverage %.1f%% (32x32 cells) -> %s\n",
                r.frames.size(), r.stars_mean, r.stars_min, r.stars_max, r.observations,
                r.gyro.size(), 100.0 * r.fov_coverage, out.c_str());
    return starcal_cli::kExitOk;
}

const starcal_cli::Registration reg({"simulate", "simulate a dataset (preset or scenario file)", run});

}  // namespace
