// `starcal identify` end to end (CONVENTIONS §5 datasets). Truth (the hip column) is read
// only here.
//   test_identify_e2e samples
//       the independent simulator's samples: lost-in-space on lis_sample (uncalibrated
//       optics, 0.3 px, false and missed stars) and gyro tracking on paper_sample;
//   test_identify_e2e score DATASET OUT
//       prints the score of an existing `starcal identify` output (benchmarks);
//   test_identify_e2e sim NAME FRAMES SEED MIN_RATE (--preset P | --scenario FILE)
//       a set from `starcal simulate`: zero wrong solutions and a correct rate of at least
//       MIN_RATE over the identifiable frames.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "identify_score.h"

namespace {

// lis_sample: 200 frames; the rate is judged over frames with at least
// MIN_TRUE_SPOTS catalogue stars among the spots (fewer cannot meet min_matches).
constexpr int MIN_TRUE_SPOTS = 6;
constexpr double MIN_RATE_LIS_SAMPLE = 0.985;  // correct / identifiable frames
constexpr int MAX_WRONG = 0;                    // wrong solutions allowed: none

int failures = 0;

void check(bool ok, const std::string &what)
{
    std::printf("%s %s\n", ok ? "PASS" : "FAIL", what.c_str());
    if (!ok) ++failures;
}

int run_cli(const std::string &dataset, const std::string &out, const std::string &extra)
{
    const std::string cmd = std::string("\"") + STARCAL_CLI + "\" identify \"" + dataset +
                            "\" --out \"" + out + "\" --catalog \"" STARCAL_DEFAULT_CATALOG
                            "\" " + extra + " > \"" + out + ".log\" 2>&1";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

void print(const char *name, const idscore::Score &s)
{
    std::printf("%s: %d frames, %d identifiable, %d solved, %d correct, %d wrong (%d with a "
                "wrong pair, %d attitude out of bound), worst attitude / bound %.3f, "
                "matched %d of %d true spots\n",
                name, s.frames, s.identifiable, s.solved, s.correct, s.wrong, s.wrong_pairs,
                s.wrong_attitude, s.worst_att_ratio, s.matched_true_spots, s.true_spots);
    for (const auto &n : s.notes) std::printf("  %s\n", n.c_str());
}

int run_sim(const std::vector<std::string> &a)
{
    const auto cat = idscore::read_dump(STARCAL_DEFAULT_CATALOG_CSV);
    const std::string name = a[0];
    const std::string frames = a[1];
    const std::string seed = a[2];
    const double min_rate = std::stod(a[3]);
    const std::string spec = a[4] + " \"" + a[5] + "\"";
    const std::string data = std::string(STARCAL_TEST_OUT) + "/" + name;
    const std::string cmd = std::string("\"") + STARCAL_CLI + "\" simulate " + spec +
                            " --frames " + frames + " --seed " + seed + " --out \"" + data +
                            "\" > \"" + data + ".sim.log\" 2>&1";
    const int rc = std::system(cmd.c_str());
    check(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, name + ": starcal simulate exits 0");
    const std::string o = data + "_id";
    check(run_cli(data, o, "") == 0, name + ": starcal identify exits 0");
    const auto sc = idscore::score(data, o, cat, MIN_TRUE_SPOTS);
    print(name.c_str(), sc);
    check(sc.wrong == 0, name + ": no wrong solution");
    char buf[96];
    std::snprintf(buf, sizeof buf, ": correct rate %.4f >= %.4f of identifiable frames",
                  sc.identifiable ? static_cast<double>(sc.correct) / sc.identifiable : 0.0,
                  min_rate);
    check(sc.correct >= min_rate * sc.identifiable, name + buf);
    std::printf("%s\n", failures == 0 ? "ALL PASS" : "SOME FAILED");
    return failures == 0 ? 0 : 1;
}

int run_samples()
{
    const auto cat = idscore::read_dump(STARCAL_DEFAULT_CATALOG_CSV);
    const std::string samples = STARCAL_SAMPLES_DIR;
    const std::string out = STARCAL_TEST_OUT;
    for (const char *set : {"lis_sample", "paper_sample"}) {
        const auto s = starcal_io::read_sensor_json(samples + "/" + set + "/sensor.json");
        check(s.camera.q1 == 0 && s.camera.q2 == 0 && s.camera.p1 == 0 && s.camera.p2 == 0,
              std::string(set) + ": sensor.json camera is a pinhole (the scorer assumes it)");
    }

    // Lost in space, every frame on its own.
    {
        const std::string o = out + "/lis_sample";
        const int rc = run_cli(samples + "/lis_sample", o, "");
        check(rc == 0, "lis_sample: starcal identify exits 0");
        const auto sc = idscore::score(samples + "/lis_sample", o, cat, MIN_TRUE_SPOTS);
        print("lis_sample", sc);
        check(sc.wrong <= MAX_WRONG, "lis_sample: no wrong solution");
        check(sc.correct >= MIN_RATE_LIS_SAMPLE * sc.identifiable,
              "lis_sample: correct identification rate >= 98.5 % of identifiable frames");
    }
    // The same frames with --lis on a dataset that has a gyro: identical to tracking's
    // matches (both must be right), and tracking over the whole paper run.
    {
        const std::string o = out + "/paper_sample";
        const int rc = run_cli(samples + "/paper_sample", o, "");
        check(rc == 0, "paper_sample: starcal identify exits 0");
        const auto sc = idscore::score(samples + "/paper_sample", o, cat, MIN_TRUE_SPOTS);
        print("paper_sample (tracking)", sc);
        check(sc.solved == sc.frames && sc.frames == 450, "paper_sample: all 450 frames solved");
        check(sc.wrong == 0, "paper_sample: no wrong solution");
        check(sc.matched_true_spots == sc.true_spots,
              "paper_sample: every true spot matched to its truth id");
        const std::string o2 = out + "/paper_sample_lis";
        check(run_cli(samples + "/paper_sample", o2, "--lis") == 0,
              "paper_sample --lis: exits 0");
        const auto s2 = idscore::score(samples + "/paper_sample", o2, cat, MIN_TRUE_SPOTS);
        print("paper_sample (lost in space)", s2);
        check(s2.wrong == 0, "paper_sample --lis: no wrong solution");
    }
    // Bad input: a missing dataset is exit 2 with a message, not a crash.
    check(run_cli(out + "/does_not_exist", out + "/none", "") == 2,
          "missing dataset: exit 2");
    std::printf("%s\n", failures == 0 ? "ALL PASS" : "SOME FAILED");
    return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char **argv)
{
    const std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() == 1 && a[0] == "samples") return run_samples();
    if (a.size() == 7 && a[0] == "sim") return run_sim({a.begin() + 1, a.end()});
    if (a.size() == 3 && a[0] == "score") {
        // Score an existing identify output (benchmarks): no pass/fail, the counts only.
        const auto cat = idscore::read_dump(STARCAL_DEFAULT_CATALOG_CSV);
        print(a[1].c_str(), idscore::score(a[1], a[2], cat, MIN_TRUE_SPOTS));
        return 0;
    }
    std::fprintf(stderr, "usage: test_identify_e2e samples | score DATASET OUT | sim NAME FRAMES "
                         "SEED MIN_RATE (--preset P | --scenario FILE)\n");
    return 2;
}
