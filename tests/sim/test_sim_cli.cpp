// `starcal simulate`: --help exits 0 with an example, bad input exits 2 with a message
// naming the problem, a short run exits 0 with the one-line summary and a readable
// dataset, and no progress bar is printed when stderr is not a terminal.
#include <array>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>

#include "sim_test_util.h"

using simtest::check;

namespace {

struct Run {
    int code;
    std::string out, err;
};

Run run(const std::string &args, const std::string &scratch)
{
    const std::string errf = scratch + "/stderr.txt";
    const std::string cmd = std::string(STARCAL_CLI_PATH) + " simulate " + args + " 2>" + errf;
    Run r{-1, "", ""};
    FILE *p = popen(cmd.c_str(), "r");
    if (p == nullptr) return r;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.out += buf.data();
    const int st = pclose(p);
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.err = simtest::read_text(errf);
    return r;
}

}  // namespace

int main()
{
    const std::string d = simtest::scratch_dir("cli");
    Run r = run("--help", d);
    check(r.code == 0 && r.out.find("example:") != std::string::npos &&
              r.out.find("--preset paper") != std::string::npos,
          "--help exits 0 with an example");

    struct Bad {
        std::string args, expect;
    } bad[] = {
        {"--out " + d + "/x", "exactly one of --preset or --scenario"},
        {"--preset paper", "--out DIR is required"},
        {"--preset nosuch --out " + d + "/x", "unknown preset 'nosuch'"},
        {"--preset paper --seed -4 --out " + d + "/x", "--seed needs a non-negative integer"},
        {"--preset paper --noise abc --out " + d + "/x", "--noise needs a number"},
        {"--preset paper --frames 0 --out " + d + "/x", "--frames needs an integer"},
        {"--preset paper --bogus --out " + d + "/x", "unknown argument '--bogus'"},
        {"--scenario " + d + "/missing.json --out " + d + "/x", "missing.json: cannot open"},
        {"--scenario " + d + "/bad.json --out " + d + "/x", "bad.json: $.sensor: missing"},
    };
    std::ofstream(d + "/bad.json") << R"({"attitude": {"mode": "random"}})";
    for (const Bad &b : bad) {
        r = run(b.args, d);
        check(r.code == 2 && r.err.find(b.expect) != std::string::npos,
              "'" + b.args + "' -> exit " + std::to_string(r.code) + ", stderr: " + r.err);
    }

    r = run("--preset paper --frames 12 --seed 3 --noise 0.2 --out " + d + "/ok", d);
    check(r.code == 0, "short paper run exits 0: " + r.err);
    check(r.out.rfind("simulated 12 frames: stars/frame mean ", 0) == 0 &&
              r.out.find("observations") != std::string::npos &&
              r.out.find("FOV coverage") != std::string::npos &&
              r.out.find('\n') == r.out.size() - 1,
          "one-line summary: " + r.out);
    check(r.err.empty(), "no progress bar when stderr is not a terminal: " + r.err);
    const starcal_io::Dataset ds = starcal_io::read_dataset(d + "/ok");
    check(ds.frames.size() == 12 && ds.sensor.centroid_sigma_px == 0.2 &&
              ds.truth->extra_json.find("\"seed\":3") != std::string::npos,
          "--frames, --noise and --seed reach the dataset");
    simtest::remove_dir(d);
    if (simtest::g_failures == 0) std::printf("PASS test_sim_cli\n");
    return simtest::g_failures == 0 ? 0 : 1;
}
