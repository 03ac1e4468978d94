// Round trips: a dataset with every file of CONVENTIONS §5 (and the tools' outputs),
// filled with awkward doubles, is written and read back identical (bit for bit); writing
// it again gives byte-identical files; the number formats keep their promises (%.17g
// reads back exactly, t_s has >= 6 decimals, quaternions come out with qw >= 0); writers
// refuse data the readers would reject.
#include <algorithm>
#include <cmath>
#include <functional>
#include <cstring>
#include <random>

#include "io/dataset.h"
#include "io/fs_util.h"
#include "io_test_util.h"

using io_test::check;

namespace {

constexpr int kFormatCases = 20000;
int g_checks = 0;

// Awkward finite doubles: random bit patterns, tiny, huge, subnormal, negative zero,
// decimals that are not exact in binary.
double awkward(std::mt19937_64 &gen)
{
    switch (gen() % 6) {
    case 0: {
        double d = 0.0;
        uint64_t bits = 0;
        do {
            bits = gen();
            std::memcpy(&d, &bits, sizeof d);
        } while (!std::isfinite(d));
        return d;
    }
    case 1: return std::ldexp(static_cast<double>(gen() % 1000 + 1), -1074 + static_cast<int>(gen() % 40));
    case 2: return static_cast<double>(gen() % 100000) / 7.0 - 5000.0;
    case 3: return 0.1 * static_cast<double>(gen() % 1000);
    case 4: return (gen() % 2) ? -0.0 : 1e308;
    default: return std::uniform_real_distribution<double>(-1e-3, 1e-3)(gen);
    }
}

std::array<double, 4> unit_quat(std::mt19937_64 &gen)
{
    std::normal_distribution<double> n(0.0, 1.0);
    std::array<double, 4> q{};
    double s = 0.0;
    for (double &v : q) {
        v = n(gen);
        s += v * v;
    }
    s = std::sqrt(s);
    for (double &v : q) v /= s;
    if (q[0] < 0.0) {
        for (double &v : q) v = -v;
    }
    return q;
}

// Strictly increasing times with non-terminating binary expansions.
std::vector<double> times(std::mt19937_64 &gen, size_t n, double t0)
{
    std::vector<double> t(n);
    double x = t0;
    for (size_t i = 0; i < n; ++i) {
        x += 0.01 + std::uniform_real_distribution<double>(0.0, 0.3)(gen);
        t[i] = x;
    }
    return t;
}

starcal_io::Dataset full_dataset(std::mt19937_64 &gen)
{
    using namespace starcal_io;
    Dataset ds;
    SensorJson &s = ds.sensor;
    s.width = 1024;
    s.height = 768;
    s.pitch_mm = {0.00645, 0.00645 * 1.0000001};
    s.camera = {511.5 + 1.0 / 3.0, 383.5 - 0.1, 25.6, 2e-4, -4e-7, 2e-4 / 3.0, -2e-4};
    s.mounting_q_sg = unit_quat(gen);
    s.frame_rate_hz = 5.0;
    s.exposure_s = 0.15;
    s.gyro = GyroJson{100.0, 0.01, 0.003, -0.0123456789};
    s.row_time_s = 1.0 / 30000.0;
    s.catalog_epoch_jyear = 2027.0 + 1.0 / 365.25;
    s.centroid_sigma_px = 0.1;
    s.observer_velocity_km_s = std::array<double, 3>{{29.78 / 3.0, -7.5, 1e-9}};
    s.utc_t0 = "2026-12-12T16:13:16.25Z";
    s.site = SiteJson{28.4222, 114.1157, 1389.0, 860.0, 5.0 / 3.0};
    s.extra_json = "{\"note\":\"kept\",\"lens\":{\"serial\":42}}";

    const size_t n_frames = 40;
    const std::vector<double> tf = times(gen, n_frames, 100.0);
    for (size_t i = 0; i < n_frames; ++i) {
        // Frame ids in time order but not contiguous.
        ds.frames.push_back({static_cast<int64_t>(3 * i + (i % 2)), tf[i],
                             "img/frame " + std::to_string(i) + (i % 5 == 0 ? ",x.png" : ".png")});
    }
    ds.frames_have_image = true;

    std::vector<GyroSample> g;
    const std::vector<double> tg = times(gen, 400, 99.0);
    // Cover the frames: times() steps are < 0.31 s, frames end before 100 + 40 * 0.31.
    for (size_t i = 0; i < tg.size(); ++i) {
        g.push_back({tg[i] * 0.1 + 90.0 + static_cast<double>(i) * 0.05,
                     {{awkward(gen), awkward(gen), awkward(gen)}}});
    }
    ds.gyro = g;
    std::vector<Velocity> v;
    for (double t : times(gen, 5, 90.0)) v.push_back({t, {{awkward(gen), 7.5, -1.0 / 3.0}}});
    ds.velocity = v;

    std::vector<Centroid> c;
    std::vector<Match> m;
    std::vector<TableRow> tab;
    std::vector<TruthAttitude> ta;
    std::vector<Attitude> at;
    std::vector<GyroAttitude> ga;
    for (size_t i = 0; i < n_frames; ++i) {
        const int64_t id = ds.frames[i].id;
        for (int k = 0; k < 3; ++k) {
            c.push_back({id, awkward(gen), awkward(gen), awkward(gen),
                         static_cast<uint32_t>(gen() % 120000)});
        }
        m.push_back({id, c.back().u_px, c.back().v_px, 4294967295u});
        tab.push_back({id, awkward(gen), -awkward(gen)});
        ta.push_back({id, unit_quat(gen)});
        if (i % 3 == 1) {
            at.push_back({id, std::nullopt, 2, "no_solution"});
        } else if (i % 7 == 2) {
            at.push_back({id, unit_quat(gen), 3, "low_confidence_2"});
        } else {
            at.push_back({id, unit_quat(gen), static_cast<int64_t>(gen() % 40), "ok"});
        }
        ga.push_back({id, unit_quat(gen)});
    }
    ds.centroids = c;
    ds.matches = m;
    ds.table = tab;
    ds.truth_attitude = ta;
    ds.attitudes = at;
    ds.gyro_attitude = ga;
    Truth t;
    t.camera = {516.5, 506.5, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    t.mounting_q_sg = unit_quat(gen);
    t.gyro_bias_rad_s = std::array<double, 3>{{5.391819756630294e-08, -3.365051433791716e-08,
                                              awkward(gen)}};
    t.extra_json = "{\"sim\":{\"seed\":500,\"set\":\"roundtrip\"}}";
    ds.truth = t;
    return ds;
}

void touch_images(const starcal_io::Dataset &ds, const std::string &dir)
{
    for (const auto &f : ds.frames) {
        const std::string p = starcal_io::join_path(dir, f.image);
        starcal_io::ensure_dir(std::filesystem::path(p).parent_path().string());
        io_test::write_raw(p, "placeholder image bytes: read_dataset only checks existence");
    }
}

std::vector<std::string> dataset_files(const std::string &dir)
{
    std::vector<std::string> out;
    for (const auto &e : std::filesystem::directory_iterator(dir)) {
        if (e.is_regular_file()) out.push_back(e.path().filename().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

void full_round_trip(const io_test::TempDir &tmp)
{
    std::mt19937_64 gen(2027);
    const starcal_io::Dataset ds = full_dataset(gen);
    const std::string a = tmp.file("a/nested");
    const std::string b = tmp.file("b");
    starcal_io::write_dataset(ds, a);
    touch_images(ds, a);
    starcal_io::Dataset back;
    try {
        back = starcal_io::read_dataset(a);
    } catch (const std::exception &e) {
        check(false, std::string("full dataset reads back: ") + e.what());
        return;
    }
    ++g_checks;
    check(back == ds, "full dataset: written and read back identical");
    // Field by field too, so a broken operator== cannot hide a difference.
    ++g_checks;
    check(back.sensor == ds.sensor && back.sensor.extra_json == ds.sensor.extra_json &&
              back.sensor.site->temperature_c == ds.sensor.site->temperature_c &&
              back.sensor.gyro->time_offset_s == ds.sensor.gyro->time_offset_s,
          "sensor.json fields");
    bool same_bits = back.gyro->size() == ds.gyro->size();
    for (size_t i = 0; same_bits && i < ds.gyro->size(); ++i) {
        same_bits = std::memcmp(&(*back.gyro)[i], &(*ds.gyro)[i], sizeof(starcal_io::GyroSample)) == 0;
    }
    ++g_checks;
    check(same_bits, "gyro.csv samples bit-identical (incl. -0.0 and subnormals)");
    ++g_checks;
    check(back.frames.size() == ds.frames.size() && back.frames[5].image == ds.frames[5].image &&
              back.centroids->size() == ds.centroids->size() &&
              (*back.attitudes)[1].status == "no_solution" && !(*back.attitudes)[1].q_si,
          "frames, centroids, attitudes");
    // Writing what was read gives the same bytes.
    starcal_io::write_dataset(back, b);
    for (const std::string &f : dataset_files(a)) {
        ++g_checks;
        check(io_test::read_raw(a + "/" + f) == io_test::read_raw(b + "/" + f),
              f + ": rewrite is byte-identical");
    }
    ++g_checks;
    check(dataset_files(a).size() == 11, "11 dataset files written (all but gyro_inc.csv)");
    // Absent parts stay absent; matches.csv without rows stays an empty file.
    starcal_io::Dataset small = ds;
    small.gyro.reset();
    small.velocity.reset();
    small.truth.reset();
    small.table.reset();
    small.matches = std::vector<starcal_io::Match>{};
    small.frames_have_image = false;
    for (auto &f : small.frames) f.image.clear();
    small.sensor = starcal_io::SensorJson{};
    small.sensor.width = 10;
    small.sensor.height = 10;
    small.sensor.pitch_mm = {0.01, 0.01};
    small.sensor.camera.f_mm = 5.0;
    const std::string c = tmp.file("c");
    starcal_io::write_dataset(small, c);
    const starcal_io::Dataset back_small = starcal_io::read_dataset(c);
    ++g_checks;
    check(back_small == small && !back_small.gyro && !back_small.truth &&
              back_small.matches && back_small.matches->empty() && !back_small.sensor.gyro &&
              !back_small.sensor.mounting_q_sg && !back_small.sensor.frame_rate_hz,
          "partial dataset with nulls round trip");
    // gyro_inc.csv instead of gyro.csv.
    starcal_io::Dataset inc = small;
    inc.sensor.gyro = starcal_io::GyroJson{200.0, 0.0, 0.0, 0.0};
    std::vector<starcal_io::GyroIncrement> d;
    for (const auto &s : *ds.gyro) d.push_back({s.t_s, {{s.w[0] * 0.005, s.w[1], s.w[2]}}});
    inc.gyro_inc = d;
    const std::string e = tmp.file("e");
    starcal_io::write_dataset(inc, e);
    ++g_checks;
    check(starcal_io::read_dataset(e) == inc, "gyro_inc.csv round trip");
}

int decimals(const std::string &s)
{
    const size_t dot = s.find('.');
    return dot == std::string::npos ? 0 : static_cast<int>(s.size() - dot - 1);
}

void formats()
{
    std::mt19937_64 gen(7);
    int bad_double = 0;
    int bad_time = 0;
    for (int i = 0; i < kFormatCases; ++i) {
        const double x = awkward(gen);
        const std::string s = starcal_io::format_double(x);
        double y = std::strtod(s.c_str(), nullptr);
        if (std::memcmp(&x, &y, sizeof x) != 0) ++bad_double;
        // Times: plausible clock values and arbitrary finite ones.
        const double t = (i % 2) ? std::uniform_real_distribution<double>(0, 1e7)(gen) : x;
        const std::string ts = starcal_io::format_time(t);
        y = std::strtod(ts.c_str(), nullptr);
        if (y != t || decimals(ts) < 6 || ts.find_first_of("eE") != std::string::npos) {
            if (bad_time < 5) std::fprintf(stderr, "format_time(%.17g) = %s\n", t, ts.c_str());
            ++bad_time;
        }
    }
    g_checks += 2;
    check(bad_double == 0, "format_double reads back to the same double");
    check(bad_time == 0, "format_time: >= 6 decimals, fixed, reads back exactly");
    g_checks += 3;
    check(starcal_io::format_time(100.2) == "100.200000", "format_time(100.2)");
    check(starcal_io::format_time(0.5) == "0.500000", "format_time(0.5)");
    check(starcal_io::format_double(0.1) == "0.10000000000000001", "format_double is %.17g");
}

void quaternion_sign_and_refusals(const io_test::TempDir &tmp)
{
    using namespace starcal_io;
    const std::vector<Frame> frames = {{0, 1.0, ""}, {1, 2.0, ""}};
    const std::string p = tmp.file("q.csv");
    write_truth_attitude_csv(p, {{0, {{-0.6, 0.0, -0.8, 0.0}}}, {1, {{0.0, -1.0, 0.0, 0.0}}}});
    const auto q = read_truth_attitude_csv(p, frames);
    g_checks += 1;
    check(q[0].q_si == std::array<double, 4>{{0.6, -0.0, 0.8, -0.0}} &&
              q[1].q_si == std::array<double, 4>{{0.0, -1.0, 0.0, 0.0}},
          "quaternions written with qw >= 0 (same rotation)");
    SensorJson s;
    s.width = 4;
    s.height = 4;
    s.pitch_mm = {0.01, 0.01};
    s.camera.f_mm = 1.0;
    s.mounting_q_sg = std::array<double, 4>{{-1.0, 0.0, 0.0, 0.0}};
    write_sensor_json(tmp.file("s.json"), s);
    g_checks += 1;
    check((*read_sensor_json(tmp.file("s.json")).mounting_q_sg)[0] == 1.0,
          "sensor.json mounting written with qw >= 0");

    auto refuses = [&](const char *what, const std::function<void()> &f) {
        bool threw = false;
        try {
            f();
        } catch (const std::invalid_argument &) {
            threw = true;
        }
        ++g_checks;
        check(threw, std::string("writer refuses ") + what);
    };
    refuses("NaN in gyro.csv", [&] {
        write_gyro_csv(tmp.file("g.csv"), {{1.0, {{NAN, 0, 0}}}});
    });
    refuses("inf time in frames.csv", [&] {
        write_frames_csv(tmp.file("f.csv"), {{0, INFINITY, ""}}, false);
    });
    refuses("negative frame id", [&] {
        write_centroids_csv(tmp.file("c.csv"), {{-1, 1, 2, 3, std::nullopt}});
    });
    refuses("mixed hip column", [&] {
        write_centroids_csv(tmp.file("c.csv"), {{0, 1, 2, 3, 5u}, {0, 1, 2, 3, std::nullopt}});
    });
    refuses("status with a comma", [&] {
        write_attitudes_csv(tmp.file("a.csv"), {{0, std::nullopt, 0, "no,solution"}});
    });
    refuses("NaN in sensor.json", [&] {
        SensorJson t = s;
        t.camera.cx = NAN;
        write_sensor_json(tmp.file("t.json"), t);
    });
    refuses("extra_json repeating a known member", [&] {
        SensorJson t = s;
        t.extra_json = "{\"width\": 5}";
        write_sensor_json(tmp.file("t.json"), t);
    });
    refuses("site without utc_t0", [&] {
        SensorJson t = s;
        t.site = SiteJson{};
        write_sensor_json(tmp.file("t.json"), t);
    });
}

// Datasets written by the independent simulator and the real sets: read, write, read
// back identical (the images of the real sets are linked into the copy).
void samples(const io_test::TempDir &tmp)
{
    const std::string root = STARCAL_SHARED_DIR;
    const char *sets[] = {"samples/paper_sample", "samples/lis_sample", "real/granasat",
                          "real/openstartracker_feb16",
                          "real/openstartracker_may8_0.1sec_gain40"};
    int k = 0;
    for (const char *set : sets) {
        const std::string src = starcal_io::join_path(root, set);
        const std::string dst = tmp.file("copy" + std::to_string(k++));
        try {
            const starcal_io::Dataset ds = starcal_io::read_dataset(src);
            starcal_io::write_dataset(ds, dst);
            if (ds.frames_have_image) {
                std::filesystem::create_directory_symlink(src + "/images", dst + "/images");
            }
            const starcal_io::Dataset back = starcal_io::read_dataset(dst);
            ++g_checks;
            check(back == ds, std::string(set) + ": written and read back identical");
        } catch (const std::exception &e) {
            ++g_checks;
            check(false, std::string(set) + ": " + e.what());
        }
    }
    // sensor_calibrated.json: sensor.json with a new camera and mounting, rewritten.
    starcal_io::SensorJson s =
        starcal_io::read_sensor_json(root + "/samples/paper_sample/sensor.json");
    s.camera = {516.49, 506.51, 25.6001, 2.0001e-4, -4.0001e-7, 1.9999e-4, 2.0001e-4};
    s.mounting_q_sg = std::array<double, 4>{{0.0778214681229448, -0.2515505611902259,
                                            0.0034321350474883277, -0.964704283556929}};
    starcal_io::write_sensor_json(tmp.file("sensor_calibrated.json"), s);
    ++g_checks;
    check(starcal_io::read_sensor_json(tmp.file("sensor_calibrated.json")) == s,
          "sensor_calibrated.json round trip");
}

void fs_helpers(const io_test::TempDir &tmp)
{
    const std::string deep = starcal_io::join_path({tmp.path(), "x", "y", "z"});
    starcal_io::ensure_dir(deep);
    starcal_io::ensure_dir(deep);  // existing: fine
    g_checks += 5;
    check(std::filesystem::is_directory(deep), "ensure_dir creates parents");
    check(starcal_io::join_path("a", "b.csv") == "a/b.csv", "join_path a b");
    check(starcal_io::join_path("", "b.csv") == "b.csv", "join_path empty");
    check(starcal_io::join_path("a/", "b.csv") == "a/b.csv", "join_path trailing slash");
    bool threw = false;
    io_test::write_raw(tmp.file("plain"), "x");
    try {
        starcal_io::ensure_dir(tmp.file("plain") + "/sub");
    } catch (const std::runtime_error &) {
        threw = true;
    }
    check(threw, "ensure_dir under a file throws");
}

}  // namespace

int main()
{
    io_test::TempDir tmp("roundtrip");
    full_round_trip(tmp);
    formats();
    quaternion_sign_and_refusals(tmp);
    samples(tmp);
    fs_helpers(tmp);
    return io_test::finish("test_io_roundtrip", g_checks);
}
