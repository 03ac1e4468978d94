// `starcal identify` end to end (CONVENTIONS §5 datasets). Truth (the hip column) is read
// only here.
//   test_identify_e2e samples
//       the independent simulator's samples: lost-in-space on lis_sample (uncalibrated
//       optics, 0.3 px, false and missed stars) and gyro tracking on paper_sample, also
//       with a 2 s hole cut into its gyro stream;
//   test_identify_e2e score DATASET OUT
//       prints the score of an existing `starcal identify` output (benchmarks);
//   test_identify_e2e sim NAME FRAMES SEED MIN_RATE (--preset P | --scenario FILE)
//       a set from `starcal simulate`: zero wrong solutions and a correct rate of at least
//       MIN_RATE over the identifiable frames.
//   test_identify_e2e regress NAME DATASET
//       one stored dataset (a frame cut out of a long run that once went wrong): no wrong
//       solution.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "identify_score.h"

namespace {

// lis_sample: 200 frames; the rate is judged over frames with at least
// MIN_TRUE_SPOTS catalogue stars among the spots (fewer cannot meet min_matches).
constexpr int MIN_TRUE_SPOTS = 6;
constexpr double MIN_RATE_LIS_SAMPLE = 0.985;  // correct / identifiable frames
constexpr int MAX_WRONG = 0;                    // wrong solutions allowed: none
// The gyro hole cut into paper_sample's stream: [GAP_T0_S, GAP_T1_S] has no samples.
// The frames at 5 Hz inside it, and the first after it, have no gyro attitude related to
// their last solved frame (lib/gyro ends the segment): they are solved lost in space.
constexpr double GAP_T0_S = 140.0;
constexpr double GAP_T1_S = 142.0;
constexpr int MIN_LIS_FRAMES_GAP = 10;  // 2 s at 5 Hz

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

// A frame that once produced a wrong solution, cut out of its 10,000-frame set (same
// sensor.json and truth; lost in space treats every frame on its own, so the cut frame is
// solved exactly as in the whole set).
int run_regress(const std::string &name, const std::string &dataset)
{
    const auto cat = idscore::read_dump(STARCAL_DEFAULT_CATALOG_CSV);
    const std::string o = std::string(STARCAL_TEST_OUT) + "/" + name;
    // Exit 1 = ran, no accepted solution: allowed (an unsolved frame is not a wrong one).
    const int rc = run_cli(dataset, o, "");
    check(rc == 0 || rc == 1, name + ": starcal identify exits 0 or 1");
    const auto sc = idscore::score(dataset, o, cat, MIN_TRUE_SPOTS);
    print(name.c_str(), sc);
    check(sc.frames == 1, name + ": the dataset holds one frame");
    check(sc.wrong == 0, name + ": no wrong solution");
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
    // A hole in the gyro stream: lib/gyro ends the segment, tracking cannot bridge it, the
    // frames across it are solved lost in space and the rest is tracked again.
    {
        namespace fs = std::filesystem;
        const std::string g = out + "/paper_gyro_gap";
        fs::create_directories(g);
        for (const char *f : {"sensor.json", "frames.csv", "centroids.csv"})
            fs::copy_file(samples + "/paper_sample/" + f, g + "/" + f,
                          fs::copy_options::overwrite_existing);
        std::ifstream in(samples + "/paper_sample/gyro.csv");
        std::ofstream o(g + "/gyro.csv");
        std::string line;
        int kept = 0, cut = 0;
        for (bool head = true; std::getline(in, line); head = false) {
            const double t = head ? 0.0 : std::stod(line.substr(0, line.find(',')));
            if (!head && t >= GAP_T0_S && t <= GAP_T1_S) { ++cut; continue; }
            o << line << "\n";
            ++kept;
        }
        o.close();
        check(cut > 0 && kept > 2, "paper_sample gyro hole: samples cut from gyro.csv");
        const std::string og = out + "/paper_gyro_gap_id";
        check(run_cli(g, og, "") == 0, "paper_sample gyro hole: exits 0");
        const auto sg = idscore::score(g, og, cat, MIN_TRUE_SPOTS);
        print("paper_sample (gyro hole)", sg);
        check(sg.solved == sg.frames && sg.wrong == 0 && sg.matched_true_spots == sg.true_spots,
              "paper_sample gyro hole: every frame solved, every true spot matched, none wrong");
        std::ifstream log(og + ".log");
        int n_track = -1, n_lis = -1;
        while (std::getline(log, line)) {
            const size_t p = line.find(" tracking, ");
            const size_t b = line.rfind('(', p);
            if (p != std::string::npos && b != std::string::npos) {
                n_track = std::atoi(line.c_str() + b + 1);
                n_lis = std::atoi(line.c_str() + p + 11);
            }
        }
        check(n_lis >= MIN_LIS_FRAMES_GAP && n_track + n_lis == sg.frames,
              "paper_sample gyro hole: the frames across it solved lost in space (" +
                  std::to_string(n_lis) + "), the others tracked (" + std::to_string(n_track) +
                  ")");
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
    if (a.size() == 3 && a[0] == "regress") return run_regress(a[1], a[2]);
    if (a.size() == 3 && a[0] == "score") {
        // Score an existing identify output (benchmarks): no pass/fail, the counts only.
        const auto cat = idscore::read_dump(STARCAL_DEFAULT_CATALOG_CSV);
        print(a[1].c_str(), idscore::score(a[1], a[2], cat, MIN_TRUE_SPOTS));
        return 0;
    }
    std::fprintf(stderr, "usage: test_identify_e2e samples | score DATASET OUT | sim NAME FRAMES "
                         "SEED MIN_RATE (--preset P | --scenario FILE) | regress NAME DATASET\n");
    return 2;
}
