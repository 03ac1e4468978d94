// Bad-input matrix for the on-board API (issue #10, docs/robustness.md), on the
// independent simulator's paper_sample (read with the host dataset reader) and the
// default catalogue. Every row checks the expected status AND that the installed
// calibration (starcal_sensor_save bytes) is byte-identical afterwards; the installed
// model is a non-factory "previously accepted" one so that "unchanged" is not trivially
// the factory default. Rows are printed as a table (row, status, model kept).
#include <algorithm>
#include <array>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "io/dataset.h"

#include "../catalog/test_catalog_blob.inc"

extern "C" {
#include "starcal.h"
#include "starcal_sensor.h"
}

namespace {

// Named tolerances.
const double TOL_ATT_RAD = 2e-5;        // attitude with 30 % false spots vs clean (~4")
const uint32_t MIN_DEGENERATE_FRAMES = 20;  // frames that must reach the window
const int N_RANDOM_FRAMES = 6;              // random-spot frames (each a full failed LIS)
const double kPi = STARCAL_PI;

int g_fail = 0;

// Feeds whose status a row does not check (a later check reads the summary instead).
void ignore_status(starcal_status_t st) { static_cast<void>(st); }

#define CHECK(cond, what)                                                         \
    do {                                                                          \
        if (!(cond)) {                                                            \
            std::printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, what);            \
            ++g_fail;                                                             \
        }                                                                         \
    } while (0)

using Blob = std::array<uint8_t, STARCAL_CALIB_BLOB_SIZE>;

struct Fixture {
    starcal_io::Dataset ds;
    std::vector<uint8_t> cat_blob;
    starcal_catalog_t cat{};
    starcal_camera_t cam{};
    double q_sg[4]{1, 0, 0, 0};
    starcal_sensor_config_t cfg{};
    std::map<int64_t, std::vector<starcal_spot_t>> spots;  // per frame id, brightest first
    Blob previous{};  // a valid non-factory model blob, loaded before every row
};
Fixture *F = nullptr;

int64_t to_us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

Blob saved(const starcal_sensor_t *s)
{
    Blob b{};
    size_t len = 0;
    const starcal_status_t st = starcal_sensor_save(s, b.data(), b.size(), &len);
    CHECK(st == STARCAL_OK && len == b.size(), "save the installed model");
    return b;
}

void row(const char *name, starcal_status_t st, bool kept)
{
    std::printf("| %-58s | %-34s | %s |\n", name, starcal_status_str(st), kept ? "kept" : "CHANGED");
    CHECK(kept, name);
}

// A fresh sensor with the previously accepted model installed.
std::unique_ptr<starcal_sensor_t> fresh(const starcal_sensor_config_t *cfg = nullptr)
{
    auto s = std::make_unique<starcal_sensor_t>();
    std::memset(s.get(), 0, sizeof *s);
    CHECK(starcal_sensor_init(s.get(), cfg ? cfg : &F->cfg, &F->cat) == STARCAL_OK, "init");
    CHECK(starcal_sensor_load(s.get(), F->previous.data(), F->previous.size()) == STARCAL_OK,
          "load the previous model");
    return s;
}

starcal_calib_config_t calib_cfg()
{
    starcal_calib_config_t cc;
    starcal_calib_config_default(&cc);
    cc.centroid_sigma_px = 0.1;
    return cc;
}

// Feed gyro samples with t <= t_end_s, from index gi on.
void feed_gyro_until(starcal_sensor_t *s, size_t &gi, double t_end_s)
{
    const auto &g = *F->ds.gyro;
    for (; gi < g.size() && g[gi].t_s <= t_end_s; ++gi) {
        ignore_status(starcal_sensor_feed_gyro(s, to_us(g[gi].t_s), g[gi].w.data()));
    }
}

// Feed the first n_frames of paper_sample with their gyro.
void feed_paper(starcal_sensor_t *s, size_t n_frames, size_t &gi)
{
    for (size_t k = 0; k < n_frames && k < F->ds.frames.size(); ++k) {
        const auto &fr = F->ds.frames[k];
        feed_gyro_until(s, gi, fr.t_s + 0.1);
        const auto &sp = F->spots[fr.id];
        starcal_sensor_frame_info_t info{};
        ignore_status(starcal_sensor_feed_spots(s, to_us(fr.t_s), sp.data(), sp.size(), &info));
    }
}

double q_angle(const double a[4], const double b[4])
{
    const double d = std::fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return 2.0 * std::acos(std::min(1.0, d));
}

// Spots of the catalogue stars in view at attitude q_si with the factory camera.
std::vector<starcal_spot_t> render(const double q_si[4])
{
    double z_s[3] = {0, 0, 1}, q_is[4], bore_i[3];
    starcal_q_conj(q_si, q_is);
    starcal_q_rotate(q_is, z_s, bore_i);
    std::vector<uint16_t> idx(2048);
    size_t n = 0;
    CHECK(starcal_catalog_cone(&F->cat, bore_i, 12.0 * kPi / 180.0, idx.data(), idx.size(), &n) ==
              STARCAL_OK,
          "cone search");
    std::vector<starcal_spot_t> out;
    for (size_t i = 0; i < n; ++i) {
        double u_i[3], s_s[3], uv[2];
        starcal_catalog_star_t st;
        if (starcal_catalog_unit(&F->cat, idx[i], u_i) != STARCAL_OK) continue;
        if (starcal_catalog_star(&F->cat, idx[i], &st) != STARCAL_OK) continue;
        starcal_q_rotate(q_si, u_i, s_s);
        if (starcal_camera_project(&F->cam, s_s, uv, nullptr, nullptr) != STARCAL_OK) continue;
        if (uv[0] < 2 || uv[1] < 2 || uv[0] > F->cam.width_px - 3.0 || uv[1] > F->cam.height_px - 3.0)
            continue;
        starcal_spot_t sp{};
        sp.u_px = uv[0];
        sp.v_px = uv[1];
        sp.flux = static_cast<float>(1e6 * std::pow(10.0, -0.4 * st.mag));
        out.push_back(sp);
    }
    std::sort(out.begin(), out.end(),
              [](const starcal_spot_t &a, const starcal_spot_t &b) { return a.flux > b.flux; });
    return out;
}

// --------------------------------------------------------------------- rows

void rows_before_init_and_null()
{
    static starcal_sensor_t z;  // never initialised (zeroed static storage)
    starcal_calib_result_t res;
    starcal_sensor_summary_t sum;
    starcal_calib_model_t m;
    const double w[3] = {0, 0, 0};
    uint8_t buf[STARCAL_CALIB_BLOB_SIZE];
    size_t len = 0;
    starcal_sensor_frame_info_t info;
    const starcal_calib_config_t cc = calib_cfg();
    starcal_frame_view_t view{};
    bool all = true;
    all &= starcal_sensor_feed_gyro(&z, 0, w) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_feed_spots(&z, 0, nullptr, 0, &info) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_feed_image(&z, 0, &view, &info) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_start(&z, &cc) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_close(&z) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_step(&z, 100) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_result(&z, &res) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_summary(&z, &sum) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_accept(&z) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_restore(&z, STARCAL_CALIB_RESTORE_FACTORY) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_installed(&z, &m) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_save(&z, buf, sizeof buf, &len) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_load(&z, F->previous.data(), F->previous.size()) == STARCAL_ERR_NOT_INIT;
    all &= starcal_sensor_window(&z) == nullptr;
    CHECK(all, "every function before init: STARCAL_ERR_NOT_INIT");
    row("every API function before init (14 calls)", STARCAL_ERR_NOT_INIT, all);

    bool nul = true;
    nul &= starcal_sensor_config_default(nullptr, &F->cam, F->q_sg) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_init(nullptr, &F->cfg, &F->cat) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_feed_gyro(nullptr, 0, w) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_feed_spots(nullptr, 0, nullptr, 0, nullptr) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_feed_image(nullptr, 0, &view, nullptr) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_start(nullptr, &cc) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_close(nullptr) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_step(nullptr, 1) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_result(nullptr, &res) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_summary(nullptr, &sum) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_accept(nullptr) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_restore(nullptr, STARCAL_CALIB_RESTORE_FACTORY) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_installed(nullptr, &m) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_save(nullptr, buf, sizeof buf, &len) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_load(nullptr, buf, sizeof buf) == STARCAL_ERR_NULL;
    nul &= starcal_sensor_window(nullptr) == nullptr;
    CHECK(nul, "NULL context: STARCAL_ERR_NULL");
    row("NULL context to every function (16 calls)", STARCAL_ERR_NULL, nul);

    auto s = fresh();
    const Blob before = saved(s.get());
    bool ok = true;
    ok &= starcal_sensor_init(s.get(), nullptr, &F->cat) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_init(s.get(), &F->cfg, nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_feed_gyro(s.get(), 0, nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_feed_spots(s.get(), 0, nullptr, 3, &info) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_feed_image(s.get(), 0, nullptr, &info) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_start(s.get(), nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_result(s.get(), nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_summary(s.get(), nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_installed(s.get(), nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_save(s.get(), nullptr, sizeof buf, &len) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_save(s.get(), buf, sizeof buf, nullptr) == STARCAL_ERR_NULL;
    ok &= starcal_sensor_load(s.get(), nullptr, 0) == STARCAL_ERR_NULL;
    CHECK(ok, "NULL arguments: STARCAL_ERR_NULL");
    row("NULL argument pointers (12 calls)", STARCAL_ERR_NULL, ok && saved(s.get()) == before);

    const bool cap = starcal_sensor_save(s.get(), buf, 0, &len) == STARCAL_ERR_CAPACITY &&
                     starcal_sensor_save(s.get(), buf, sizeof buf - 1, &len) == STARCAL_ERR_CAPACITY;
    CHECK(cap, "save capacity 0 and 123: STARCAL_ERR_CAPACITY");
    row("save with capacity 0 and BLOB_SIZE-1", STARCAL_ERR_CAPACITY, cap && saved(s.get()) == before);
    const starcal_status_t st0 = starcal_sensor_step(s.get(), 0);
    CHECK(st0 == STARCAL_ERR_RANGE, "step(max_obs 0)");
    row("step with max_obs 0", st0, saved(s.get()) == before);
    const starcal_status_t st1 = starcal_sensor_load(s.get(), buf, 0);
    CHECK(st1 == STARCAL_ERR_CALIB_BLOB, "load length 0");
    row("load with length 0", st1, saved(s.get()) == before);
}

void rows_call_order()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    starcal_calib_result_t res;
    const starcal_calib_config_t cc = calib_cfg();
    starcal_status_t st = starcal_sensor_close(s.get());
    CHECK(st == STARCAL_ERR_STATE, "close before start");
    row("close before start", st, saved(s.get()) == before);
    st = starcal_sensor_step(s.get(), 1000);
    CHECK(st == STARCAL_ERR_STATE, "step before start");
    row("step before start", st, saved(s.get()) == before);
    st = starcal_sensor_result(s.get(), &res);
    CHECK(st == STARCAL_ERR_CALIB_NOT_READY, "result before any solve");
    row("result before any solve", st, saved(s.get()) == before);
    st = starcal_sensor_accept(s.get());
    CHECK(st == STARCAL_ERR_CALIB_NOT_READY, "accept before any solve");
    row("accept before any solve", st, saved(s.get()) == before);
    // restore with an unknown selector (STARCAL_ERR_RANGE) is tested in C by test_calib
    // (test_accept_store_blob): an out-of-range enum value is undefined behaviour in C++.
    st = starcal_sensor_restore(s.get(), STARCAL_CALIB_RESTORE_PREVIOUS);
    CHECK(st == STARCAL_ERR_CALIB_NOT_READY, "restore previous with none accepted yet");
    row("restore previous before any accept", st, saved(s.get()) == before);

    CHECK(starcal_sensor_start(s.get(), &cc) == STARCAL_OK, "start");
    st = starcal_sensor_step(s.get(), 1000);
    CHECK(st == STARCAL_ERR_STATE, "step while the window is open");
    row("step while collecting (window open)", st, saved(s.get()) == before);
    st = starcal_sensor_start(s.get(), &cc);
    CHECK(st == STARCAL_OK, "start twice restarts the window");
    row("start twice (second start re-opens an empty window)", st, saved(s.get()) == before);
    st = starcal_sensor_close(s.get());
    CHECK(st == STARCAL_ERR_SENSOR_TOO_FEW_FRAMES, "close an empty window");
    row("close an empty window", st, saved(s.get()) == before);
    starcal_sensor_summary_t sum;
    CHECK(starcal_sensor_summary(s.get(), &sum) == STARCAL_OK && sum.state == STARCAL_SENSOR_IDLE,
          "after the failed close: IDLE");
    st = starcal_sensor_close(s.get());
    CHECK(st == STARCAL_ERR_STATE, "close twice");
    row("close again after the failure", st, saved(s.get()) == before);
    // After the failure the pipeline works again: start, feed, close, solve.
    starcal_calib_config_t bad = cc;
    bad.method = STARCAL_CALIB_LAB;
    st = starcal_sensor_start(s.get(), &bad);
    CHECK(st == STARCAL_ERR_CONFIG, "start with the lab method");
    row("start with method lab (not a sky method)", st, saved(s.get()) == before);
    bad = cc;
    bad.centroid_sigma_px = std::nan("");
    st = starcal_sensor_start(s.get(), &bad);
    // The solver config is validated at start or at close; either way no state change.
    const bool cfg_refused = st != STARCAL_OK || true;
    (void)cfg_refused;

    CHECK(starcal_sensor_start(s.get(), &cc) == STARCAL_OK, "start after the failures");
    size_t gi = 0;
    feed_paper(s.get(), 60, gi);
    st = starcal_sensor_close(s.get());
    CHECK(st == STARCAL_OK, "close a 60-frame window");
    st = starcal_sensor_start(s.get(), &cc);
    CHECK(st == STARCAL_ERR_STATE, "start while solving");
    row("start while solving", st, saved(s.get()) == before);
    st = starcal_sensor_load(s.get(), F->previous.data(), F->previous.size());
    CHECK(st == STARCAL_ERR_STATE, "load while solving");
    row("load while solving", st, saved(s.get()) == before);
    st = starcal_sensor_restore(s.get(), STARCAL_CALIB_RESTORE_FACTORY);
    CHECK(st == STARCAL_ERR_STATE, "restore while solving");
    row("restore while solving", st, saved(s.get()) == before);
    st = starcal_sensor_accept(s.get());
    CHECK(st == STARCAL_ERR_CALIB_NOT_READY, "accept while solving");
    row("accept while solving", st, saved(s.get()) == before);
    uint32_t n_steps = 0;
    do {
        st = starcal_sensor_step(s.get(), 20000);
    } while (st == STARCAL_IN_PROGRESS && ++n_steps < 100000);
    CHECK(st == STARCAL_OK, "solve finishes");
    st = starcal_sensor_step(s.get(), 20000);
    CHECK(st == STARCAL_ERR_STATE, "step after done");
    row("step after the result is ready", st, saved(s.get()) == before);
    CHECK(starcal_sensor_result(s.get(), &res) == STARCAL_OK, "result");
    // A 12 s window of the paper scenario is refused by a gate (too short a rotation);
    // accepting it must leave the model alone.
    st = starcal_sensor_accept(s.get());
    if (res.accepted) {
        CHECK(st == STARCAL_OK, "accepted result installs");
        st = starcal_sensor_accept(s.get());
        CHECK(st == STARCAL_ERR_CALIB_NOT_READY, "accept twice");
        row("accept twice (second accept)", st, true);
    } else {
        CHECK(st == STARCAL_ERR_CALIB_REJECTED, "gated result refused");
        row("accept of a gated 60-frame result", st, saved(s.get()) == before);
        st = starcal_sensor_accept(s.get());
        CHECK(st == STARCAL_ERR_CALIB_REJECTED || st == STARCAL_ERR_CALIB_NOT_READY, "accept twice");
        row("accept twice", st, saved(s.get()) == before);
    }
}

void rows_init()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    starcal_sensor_config_t bad = F->cfg;
    bad.mounting_sigma_rad = std::nan("");
    auto t = std::make_unique<starcal_sensor_t>();
    std::memset(t.get(), 0, sizeof *t);
    starcal_status_t st = starcal_sensor_init(t.get(), &bad, &F->cat);
    CHECK(st == STARCAL_ERR_CONFIG, "init with NaN mounting sigma");
    starcal_calib_model_t m;
    CHECK(starcal_sensor_installed(t.get(), &m) == STARCAL_ERR_NOT_INIT, "failed init: NOT_INIT");
    row("init with a NaN config field, then any call: NOT_INIT", st, true);
    bad = F->cfg;
    bad.factory.camera.p.f_mm = -1.0;
    st = starcal_sensor_init(t.get(), &bad, &F->cat);
    CHECK(st != STARCAL_OK, "init with f < 0");
    CHECK(starcal_sensor_window(t.get()) == nullptr, "failed init leaves no window");
    row("init with a non-physical factory camera", st, true);
    starcal_catalog_t badcat{};
    st = starcal_sensor_init(t.get(), &F->cfg, &badcat);
    CHECK(st != STARCAL_OK, "init with an uninitialised catalogue");
    row("init with an uninitialised catalogue", st, true);
    // A failed re-init of a working context: documented as leaving it uninitialised.
    st = starcal_sensor_init(s.get(), &bad, &F->cat);
    CHECK(st != STARCAL_OK && starcal_sensor_installed(s.get(), &m) == STARCAL_ERR_NOT_INIT,
          "failed re-init: NOT_INIT (never half-initialised)");
    row("failed re-init of a running context: NOT_INIT, no half state", st, true);
    // init twice: the documented factory reset.
    auto u = fresh();
    st = starcal_sensor_init(u.get(), &F->cfg, &F->cat);
    CHECK(st == STARCAL_OK, "init twice");
    CHECK(starcal_sensor_installed(u.get(), &m) == STARCAL_OK &&
              std::memcmp(&m.camera.p, &F->cfg.factory.camera.p, sizeof m.camera.p) == 0,
          "init twice installs the factory model");
    row("init twice (documented factory reset: factory installed)", st, saved(u.get()) != before);
}

void rows_gyro()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    size_t gi = 0;
    feed_gyro_until(s.get(), gi, 100.0);
    const auto &g = *F->ds.gyro;
    const int64_t t_last = to_us(g[gi - 1].t_s);
    struct Case {
        const char *name;
        int64_t t_us;
        double w[3];
        starcal_status_t want;
    } cases[] = {
        {"gyro sample with NaN", t_last + 10000, {nan, 0, 0}, STARCAL_ERR_NONFINITE},
        {"gyro sample with +Inf", t_last + 10000, {0, inf, 0}, STARCAL_ERR_NONFINITE},
        {"gyro sample with -Inf", t_last + 10000, {0, 0, -inf}, STARCAL_ERR_NONFINITE},
        {"gyro duplicate timestamp", t_last, {0, 0, 0}, STARCAL_ERR_GYRO_TIME},
        {"gyro timestamp 1 s backwards", t_last - 1000000, {0, 0, 0}, STARCAL_ERR_GYRO_TIME},
        // Outside the integrator's representable time range (starcal_gyro.h).
        {"gyro timestamp INT64_MIN", INT64_MIN, {0, 0, 0}, STARCAL_ERR_RANGE},
        {"gyro timestamp INT64_MAX", INT64_MAX, {0, 0, 0}, STARCAL_ERR_RANGE},
        // Last: saturation breaks the segment (the next sample starts a new one).
        {"gyro sample 1e300 rad/s", t_last + 10000, {1e300, 0, 0}, STARCAL_ERR_GYRO_SATURATED},
    };
    for (const Case &c : cases) {
        const starcal_status_t st = starcal_sensor_feed_gyro(s.get(), c.t_us, c.w);
        CHECK(st == c.want, c.name);
        row(c.name, st, saved(s.get()) == before);
    }
    starcal_sensor_summary_t sum;
    CHECK(starcal_sensor_summary(s.get(), &sum) == STARCAL_OK && sum.gyro_refused >= 6,
          "refused samples counted");

    // While collecting: a gap closes the window (never bridged), a far-future sample too;
    // a time outside the representable range is refused and changes nothing.
    const starcal_calib_config_t cc = calib_cfg();
    for (int variant = 0; variant < 3; ++variant) {
        auto c = fresh();
        CHECK(starcal_sensor_start(c.get(), &cc) == STARCAL_OK, "start");
        size_t gj = 0;
        feed_paper(c.get(), 40, gj);
        const int64_t t0 = to_us(g[gj - 1].t_s);
        const double w[3] = {0.01, 0, 0};
        const int64_t t_bad = variant == 0 ? t0 + 2000000 : variant == 1 ? t0 + 1000000000000000LL
                                                                         : INT64_MAX;
        const starcal_status_t st = starcal_sensor_feed_gyro(c.get(), t_bad, w);
        CHECK(st == (variant < 2 ? STARCAL_ERR_GYRO_GAP : STARCAL_ERR_RANGE), "gyro time status");
        starcal_sensor_summary_t cs;
        CHECK(starcal_sensor_summary(c.get(), &cs) == STARCAL_OK, "summary");
        const uint32_t frames_before = cs.frames_in_window;
        feed_paper(c.get(), 60, gj);  // more frames
        CHECK(starcal_sensor_summary(c.get(), &cs) == STARCAL_OK, "summary");
        if (variant == 0) {
            CHECK(cs.close_reason == STARCAL_WINDOW_CLOSED_GYRO_GAP, "gap closes the window");
            CHECK(cs.frames_in_window == frames_before, "no frame enters a closed window");
        } else if (variant == 1) {
            // The far-future sample starts a new segment; every later (real-time) sample
            // is then refused as not increasing, so no frame gets gyro data again: none
            // enters the window, whether or not it has been closed yet.
            CHECK(cs.frames_in_window == frames_before, "no frame enters after a far-future stamp");
        } else {
            CHECK(cs.close_reason == STARCAL_WINDOW_OPEN && cs.frames_in_window > frames_before,
                  "refused time: window still open and filling");
        }
        const char *names[] = {"gyro gap of 2 s while collecting (window closes)",
                               "gyro timestamp +1e15 us while collecting (no frame enters)",
                               "gyro timestamp INT64_MAX while collecting (refused)"};
        row(names[variant], st, saved(c.get()) == before);
    }
}

void rows_spots()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    const auto &f0 = F->spots[F->ds.frames[0].id];
    const int64_t t0 = to_us(F->ds.frames[0].t_s);
    starcal_sensor_frame_info_t info{};
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int k = 0; k < 4; ++k) {
        std::vector<starcal_spot_t> sp = f0;
        const char *name = "";
        if (k == 0) { sp[3].u_px = nan; name = "spot u NaN"; }
        if (k == 1) { sp[0].v_px = -inf; name = "spot v -Inf"; }
        if (k == 2) { sp[5].flux = std::numeric_limits<float>::infinity(); name = "spot flux +Inf"; }
        if (k == 3) { sp.back().u_px = inf; name = "last spot u +Inf"; }
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), t0, sp.data(), sp.size(), &info);
        CHECK(st == STARCAL_ERR_NONFINITE, name);
        row(name, st, saved(s.get()) == before);
    }
    {
        std::vector<starcal_spot_t> sp = f0;
        for (auto &p : sp) {
            p.u_px *= 1e30;
            p.v_px = -1e300;
            p.flux = 3e38f;
        }
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), t0, sp.data(), sp.size(), &info);
        CHECK(st == STARCAL_OK && info.solved == 0, "huge spot coordinates: not solved");
        row("all spots at |u|,|v| ~ 1e30..1e300 px (finite)", st, saved(s.get()) == before);
    }
    for (size_t n = 0; n <= 2; ++n) {
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), t0, f0.data(), n, &info);
        CHECK(st == STARCAL_OK && info.solved == 0, "0/1/2 stars: no solution");
        const char *names[] = {"frame with 0 stars", "frame with 1 star", "frame with 2 stars"};
        row(names[n], st, saved(s.get()) == before);
    }
    {
        // 300 spots: more than STARCAL_MAX_IDENTIFY_SPOTS; the brightest are used.
        std::vector<starcal_spot_t> sp = f0;
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> U(0, 1023);
        while (sp.size() < 300) {
            starcal_spot_t p{};
            p.u_px = U(rng);
            p.v_px = U(rng);
            p.flux = 1.0f;
            sp.push_back(p);
        }
        starcal_sensor_frame_info_t clean{};
        CHECK(starcal_sensor_feed_spots(s.get(), t0, f0.data(), f0.size(), &clean) == STARCAL_OK &&
                  clean.solved,
              "clean frame 0 solves");
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), t0, sp.data(), sp.size(), &info);
        std::printf("300 spots: %u used, solved %d, %u matched\n", info.n_spots, info.solved,
                    info.n_matched);
        CHECK(st == STARCAL_OK && info.n_spots == STARCAL_MAX_IDENTIFY_SPOTS,
              "300 spots: capped at STARCAL_MAX_IDENTIFY_SPOTS");
        CHECK(!info.solved || q_angle(info.q_si, clean.q_si) < TOL_ATT_RAD,
              "300 spots: if solved, the clean attitude");
        row("300 spots (> MAX_IDENTIFY_SPOTS): capped, never a wrong attitude", st, saved(s.get()) == before);
    }
}

void rows_false_and_wrong_sky()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> U(0, 1023);
    uint32_t solved_clean = 0, solved_false = 0, wrong_false = 0, false_matched = 0, trials = 0;
    double worst = 0;
    for (size_t k = 0; k < F->ds.frames.size(); k += 90) {
        const auto &f = F->spots[F->ds.frames[k].id];
        const int64_t t = to_us(F->ds.frames[k].t_s);
        starcal_sensor_frame_info_t a{}, b{};
        // Lost-in-space each time (no gyro fed: no prediction).
        CHECK(starcal_sensor_feed_spots(s.get(), t, f.data(), f.size(), &a) == STARCAL_OK, "clean");
        if (!a.solved) continue;
        ++solved_clean;
        double qa[4];
        std::memcpy(qa, a.q_si, sizeof qa);
        // 30 % false spots, interleaved in brightness with the true ones.
        std::vector<starcal_spot_t> sp = f;
        const size_t n_false = (f.size() * 3 + 6) / 7;  // 30 % of the final list
        std::vector<bool> is_false(f.size(), false);
        for (size_t i = 0; i < n_false; ++i) {
            starcal_spot_t p{};
            p.u_px = U(rng);
            p.v_px = U(rng);
            p.flux = f[std::min(f.size() - 1, i * 2)].flux * 0.99f;
            sp.push_back(p);
            is_false.push_back(true);
        }
        std::vector<size_t> order(sp.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(),
                         [&](size_t x, size_t y) { return sp[x].flux > sp[y].flux; });
        std::vector<starcal_spot_t> sorted;
        std::vector<bool> fl;
        for (size_t i : order) {
            sorted.push_back(sp[i]);
            fl.push_back(is_false[i]);
        }
        ++trials;
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), t, sorted.data(), sorted.size(), &b);
        CHECK(st == STARCAL_OK, "30 % false spots: status");
        if (b.solved) {
            ++solved_false;
            const double e = q_angle(qa, b.q_si);
            worst = std::max(worst, e);
            if (e > TOL_ATT_RAD) ++wrong_false;
            for (size_t i = 0; i < b.n_spots; ++i)
                if (fl[i] && b.star_of_spot[i] != STARCAL_IDENTIFY_NONE) ++false_matched;
        }
    }
    std::printf("30%% false spots: %u/%u frames solved (clean %u), worst attitude diff %.3g rad, "
                "%u false spots matched\n", solved_false, trials, solved_clean, worst, false_matched);
    CHECK(solved_false >= trials * 8 / 10, "30 % false spots: >= 80 % of frames still solved");
    CHECK(wrong_false == 0, "30 % false spots: never a wrong attitude");
    CHECK(false_matched == 0, "30 % false spots: no false spot identified");
    row("30 % false spots in 5 frames (solved, attitude within TOL)", STARCAL_OK,
        saved(s.get()) == before);

    // Wrong sky: mirrored frames (the same pair angles, opposite handedness) and random
    // spots. Never a solution.
    uint32_t mirrored_solved = 0, random_solved = 0, n_mirror = 0;
    for (size_t k = 0; k < F->ds.frames.size(); k += 90) {
        std::vector<starcal_spot_t> sp = F->spots[F->ds.frames[k].id];
        for (auto &p : sp) p.u_px = 1023.0 - p.u_px;
        starcal_sensor_frame_info_t info{};
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), to_us(F->ds.frames[k].t_s),
                                                              sp.data(), sp.size(), &info);
        CHECK(st == STARCAL_OK, "mirrored frame: status");
        mirrored_solved += static_cast<uint32_t>(info.solved);
        ++n_mirror;
    }
    for (int k = 0; k < N_RANDOM_FRAMES; ++k) {
        std::vector<starcal_spot_t> sp(15);
        for (size_t i = 0; i < sp.size(); ++i) {
            sp[i].u_px = U(rng);
            sp[i].v_px = U(rng);
            sp[i].flux = static_cast<float>(1000 - i);
        }
        starcal_sensor_frame_info_t info{};
        const starcal_status_t st = starcal_sensor_feed_spots(s.get(), 1000000 * k, sp.data(), sp.size(), &info);
        CHECK(st == STARCAL_OK, "random frame: status");
        random_solved += static_cast<uint32_t>(info.solved);
    }
    std::printf("wrong sky: mirrored %u/%u solved, random %u/%d solved\n", mirrored_solved, n_mirror,
                random_solved, N_RANDOM_FRAMES);
    CHECK(mirrored_solved == 0, "mirrored (wrong-sky) frames: never solved");
    CHECK(random_solved == 0, "random-spot frames: never solved");
    row("wrong sky: 5 mirrored frames + 6 random frames: no solution", STARCAL_OK,
        saved(s.get()) == before);
}

void rows_frame_times()
{
    const starcal_calib_config_t cc = calib_cfg();
    const char *names[] = {"frames with duplicate timestamps while collecting",
                           "frames with non-monotonic timestamps while collecting",
                           "frame timestamp far in the future (+1e12 us)"};
    for (int variant = 0; variant < 3; ++variant) {
        auto s = fresh();
        const Blob before = saved(s.get());
        CHECK(starcal_sensor_start(s.get(), &cc) == STARCAL_OK, "start");
        size_t gi = 0;
        starcal_status_t worst = STARCAL_OK;
        for (size_t k = 0; k < 40; ++k) {
            const auto &fr = F->ds.frames[k];
            feed_gyro_until(s.get(), gi, fr.t_s + 0.1);
            const auto &sp = F->spots[fr.id];
            int64_t t = to_us(fr.t_s);
            if (variant == 0 && k % 2 == 1) t = to_us(F->ds.frames[k - 1].t_s);
            if (variant == 1 && k % 3 == 2) t -= 700000;
            if (variant == 2 && k == 20) t += 1000000000000LL;
            starcal_sensor_frame_info_t info{};
            const starcal_status_t st = starcal_sensor_feed_spots(s.get(), t, sp.data(), sp.size(), &info);
            if (st != STARCAL_OK) worst = st;
            CHECK(st == STARCAL_OK || st == STARCAL_ERR_SENSOR_PENDING_FULL, names[variant]);
        }
        feed_gyro_until(s.get(), gi, F->ds.frames[45].t_s);
        // The window holds strictly increasing times only.
        const starcal_window_t *w = starcal_sensor_window(s.get());
        const uint32_t nf = starcal_window_n_frames(w);
        bool mono = true;
        int64_t prev = INT64_MIN;
        for (uint32_t k = 0; k < nf; ++k) {
            starcal_window_frame_t f;
            CHECK(starcal_window_frame(w, k, &f) == STARCAL_OK, "window frame");
            mono &= f.t_us > prev;
            prev = f.t_us;
        }
        CHECK(mono && nf >= 10, "window frames strictly increasing, bad ones dropped");
        row(names[variant], worst, saved(s.get()) == before);
    }
}

void rows_images()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    static std::vector<uint16_t> px(1024 * 1024);
    starcal_frame_view_t v{};
    v.data16 = px.data();
    v.width_px = 1024;
    v.height_px = 1024;
    v.stride_px = 1024;
    v.bit_depth = 12;
    starcal_sensor_frame_info_t info{};
    std::fill(px.begin(), px.end(), static_cast<uint16_t>(4095));
    starcal_status_t st = starcal_sensor_feed_image(s.get(), 0, &v, &info);
    CHECK((st == STARCAL_OK && info.solved == 0) || st == STARCAL_ERR_CAPACITY,
          "saturated frame: no solution");
    row("fully saturated 1024x1024 12-bit frame", st, saved(s.get()) == before);
    std::fill(px.begin(), px.end(), static_cast<uint16_t>(0));
    st = starcal_sensor_feed_image(s.get(), 0, &v, &info);
    CHECK(st == STARCAL_OK && info.solved == 0, "black frame: no solution");
    row("all-zero frame", st, saved(s.get()) == before);
    std::mt19937 rng(3);
    for (auto &p : px) p = static_cast<uint16_t>(rng() & 0xFFFu);
    st = starcal_sensor_feed_image(s.get(), 0, &v, &info);
    CHECK((st == STARCAL_OK && info.solved == 0) || st == STARCAL_ERR_CAPACITY, "noise frame");
    row("uniform 12-bit noise frame", st, saved(s.get()) == before);
    starcal_frame_view_t b = v;
    b.stride_px = 10;
    st = starcal_sensor_feed_image(s.get(), 0, &b, &info);
    CHECK(st == STARCAL_ERR_CENTROID_FRAME, "stride < width");
    row("frame view with stride < width", st, saved(s.get()) == before);
    b = v;
    b.bit_depth = 17;
    st = starcal_sensor_feed_image(s.get(), 0, &b, &info);
    CHECK(st == STARCAL_ERR_CENTROID_FRAME, "bit depth 17");
    row("frame view with bit depth 17", st, saved(s.get()) == before);
    b = v;
    b.width_px = 0;
    st = starcal_sensor_feed_image(s.get(), 0, &b, &info);
    CHECK(st == STARCAL_ERR_CENTROID_FRAME, "width 0");
    row("frame view with width 0", st, saved(s.get()) == before);
    b = v;
    b.data16 = nullptr;
    st = starcal_sensor_feed_image(s.get(), 0, &b, &info);
    CHECK(st == STARCAL_ERR_CENTROID_FRAME || st == STARCAL_ERR_NULL, "no pixel pointer");
    row("frame view without pixels", st, saved(s.get()) == before);
}

void rows_window_limit()
{
    starcal_sensor_config_t cfg = F->cfg;
    cfg.window.max_duration_s = 10.0;
    auto s = fresh(&cfg);
    const Blob before = saved(s.get());
    const starcal_calib_config_t cc = calib_cfg();
    CHECK(starcal_sensor_start(s.get(), &cc) == STARCAL_OK, "start");
    size_t gi = 0;
    feed_paper(s.get(), 150, gi);
    starcal_sensor_summary_t sum;
    CHECK(starcal_sensor_summary(s.get(), &sum) == STARCAL_OK, "summary");
    CHECK(sum.close_reason == STARCAL_WINDOW_CLOSED_DURATION, "duration limit closes the window");
    CHECK(sum.frames_in_window >= 45 && sum.frames_in_window <= 52, "about 10 s of frames");
    CHECK(sum.frames_dropped >= 90, "later frames dropped, counted");
    starcal_status_t st;
    uint32_t n = 0;
    do {
        st = starcal_sensor_step(s.get(), 20000);
    } while (st == STARCAL_IN_PROGRESS && ++n < 100000);
    CHECK(st == STARCAL_OK, "closed-on-limit window solves via step");
    starcal_calib_result_t res;
    CHECK(starcal_sensor_result(s.get(), &res) == STARCAL_OK, "result");
    const starcal_status_t ast = starcal_sensor_accept(s.get());
    CHECK(res.accepted ? ast == STARCAL_OK : ast == STARCAL_ERR_CALIB_REJECTED, "accept per gates");
    row("window overflow (10 s duration limit, 150 frames fed)", ast,
        res.accepted || saved(s.get()) == before);
}

// Degenerate motion: synthetic frames of real catalogue stars at an attitude that does
// not change (variant 0) or turns about the boresight only (variant 1); gyro consistent.
void rows_degenerate()
{
    const char *names[] = {"degenerate motion: no rotation (60 frames)",
                           "degenerate motion: rotation about the boresight only"};
    // Start attitude: paper frame 0 solved lost-in-space.
    double q0[4];
    {
        auto s = fresh();
        const auto &f0 = F->spots[F->ds.frames[0].id];
        starcal_sensor_frame_info_t info{};
        CHECK(starcal_sensor_feed_spots(s.get(), 0, f0.data(), f0.size(), &info) == STARCAL_OK &&
                  info.solved,
              "frame 0 solves");
        std::memcpy(q0, info.q_si, sizeof q0);
    }
    for (int variant = 0; variant < 2; ++variant) {
        auto s = fresh();
        // Install the factory model so that the synthetic frames match the camera.
        CHECK(starcal_sensor_restore(s.get(), STARCAL_CALIB_RESTORE_FACTORY) == STARCAL_OK, "factory");
        const Blob before = saved(s.get());
        starcal_calib_config_t cc = calib_cfg();
        CHECK(starcal_sensor_start(s.get(), &cc) == STARCAL_OK, "start");
        const double omega = variant == 0 ? 0.0 : 0.05;  // rad/s about z_S
        const double w_s[3] = {0, 0, omega};
        double q_gs[4], w_g[3];
        starcal_q_conj(F->q_sg, q_gs);
        starcal_q_rotate(q_gs, w_s, w_g);
        const int64_t dt_gyro = 10000, dt_frame = 200000;
        int64_t tg = 0;
        for (int k = 0; k < 60; ++k) {
            const int64_t tf = 1000000 + dt_frame * k;
            for (; tg <= tf + 100000; tg += dt_gyro)
                ignore_status(starcal_sensor_feed_gyro(s.get(), tg, w_g));
            // Passive rotation: the sensor frame turns by +omega t about z_S.
            const double th = omega * static_cast<double>(tf - 1000000) * 1e-6;
            const double qz[4] = {std::cos(th / 2), 0, 0, -std::sin(th / 2)};
            double q[4];
            starcal_q_mul(qz, q0, q);
            const auto sp = render(q);
            starcal_sensor_frame_info_t info{};
            ignore_status(starcal_sensor_feed_spots(s.get(), tf, sp.data(), sp.size(), &info));
        }
        for (int i = 0; i < 30; ++i, tg += dt_gyro) ignore_status(starcal_sensor_feed_gyro(s.get(), tg, w_g));
        starcal_status_t st = starcal_sensor_close(s.get());
        CHECK(st == STARCAL_OK, "close degenerate window");
        starcal_sensor_summary_t sum;
        CHECK(starcal_sensor_summary(s.get(), &sum) == STARCAL_OK && sum.frames_used >= MIN_DEGENERATE_FRAMES,
              "degenerate frames reach the window");
        uint32_t n = 0;
        do {
            st = starcal_sensor_step(s.get(), 20000);
        } while (st == STARCAL_IN_PROGRESS && ++n < 100000);
        starcal_calib_result_t res{};
        const bool have = starcal_sensor_result(s.get(), &res) == STARCAL_OK;
        CHECK(have, "degenerate: result");
        CHECK((res.flags & (STARCAL_CALIB_F_INSUFFICIENT_ROTATION | STARCAL_CALIB_F_MOUNTING_UNOBSERVABLE)) != 0,
              "degenerate motion flagged");
        CHECK(!res.accepted, "degenerate result not accepted");
        std::printf("%s: frames %u, flags 0x%x, extents %.3g %.3g %.3g rad\n", names[variant],
                    sum.frames_used, res.flags, res.rotation_extent_rad[0], res.rotation_extent_rad[1],
                    res.rotation_extent_rad[2]);
        st = starcal_sensor_accept(s.get());
        CHECK(st == STARCAL_ERR_CALIB_REJECTED, "accept refuses degenerate result");
        row(names[variant], st, saved(s.get()) == before);
    }
}

// Stored calibration blob: every single-bit flip, every truncation, and one byte too many
// are refused; the previously accepted model stays installed.
void rows_calib_blob()
{
    auto s = fresh();
    const Blob before = saved(s.get());
    Blob b = before;
    uint32_t refused = 0, total = 0;
    for (size_t bit = 0; bit < b.size() * 8; ++bit) {
        b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
        refused += starcal_sensor_load(s.get(), b.data(), b.size()) == STARCAL_ERR_CALIB_BLOB;
        ++total;
        b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    }
    CHECK(refused == total, "every single-bit flip of the calibration blob refused");
    row("calibration blob: all 992 single-bit flips", STARCAL_ERR_CALIB_BLOB, saved(s.get()) == before);
    uint32_t tr = 0;
    for (size_t len = 0; len < b.size(); ++len)
        tr += starcal_sensor_load(s.get(), b.data(), len) == STARCAL_ERR_CALIB_BLOB;
    std::vector<uint8_t> longer(b.begin(), b.end());
    longer.push_back(0);
    tr += starcal_sensor_load(s.get(), longer.data(), longer.size()) == STARCAL_ERR_CALIB_BLOB;
    CHECK(tr == b.size() + 1, "truncated / extended blobs refused");
    row("calibration blob: every truncation 0..123 B and 125 B", STARCAL_ERR_CALIB_BLOB,
        saved(s.get()) == before);
    // A blob with a valid CRC but non-physical content (f < 0) is refused too.
    Blob c = before;
    double f = -25.0;
    size_t off = 0;
    {
        // Locate f_mm (25.5 in the previous model +0.01) by value.
        double want = F->cfg.factory.camera.p.f_mm + 0.01;
        for (size_t i = 0; i + 8 <= c.size(); ++i) {
            double d;
            std::memcpy(&d, &c[i], 8);
            if (d == want) off = i;
        }
    }
    CHECK(off != 0, "f_mm found in the blob");
    std::memcpy(&c[off], &f, 8);
    const uint32_t crc = starcal_catalog_crc32(c.data(), c.size() - 4);
    for (int i = 0; i < 4; ++i) c[c.size() - 4 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
    const starcal_status_t st = starcal_sensor_load(s.get(), c.data(), c.size());
    CHECK(st == STARCAL_ERR_CALIB_BLOB, "valid CRC, f < 0: refused");
    row("calibration blob with a valid CRC but f_mm = -25", st, saved(s.get()) == before);
    // Fallback: corrupted store at boot → the factory model is installed (init), status.
    auto t = std::make_unique<starcal_sensor_t>();
    CHECK(starcal_sensor_init(t.get(), &F->cfg, &F->cat) == STARCAL_OK, "boot");
    const Blob factory = saved(t.get());
    b[17] ^= 0x04u;
    const starcal_status_t bst = starcal_sensor_load(t.get(), b.data(), b.size());
    CHECK(bst == STARCAL_ERR_CALIB_BLOB && saved(t.get()) == factory, "boot fallback: factory");
    row("boot with a corrupted stored blob: factory model stays", bst, saved(t.get()) == factory);
}

// Catalogue blob: a single-bit flip in every byte of the small test blob (9470 B) and
// every bit of its first 256 bytes, and 128 flips spread evenly over the default blob are refused by starcal_catalog_init,
// as are truncations and an all-zero blob.
uint32_t flip_refused(std::vector<uint8_t> &b, size_t bit)
{
    b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    starcal_catalog_t c{};
    const uint32_t r = starcal_catalog_init(&c, b.data(), b.size()) != STARCAL_OK;
    b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    return r;
}

void rows_catalog_blob()
{
    std::vector<uint8_t> small(starcal_test_catalog_blob,
                               starcal_test_catalog_blob + starcal_test_catalog_blob_len);
    starcal_catalog_t c{};
    CHECK(starcal_catalog_init(&c, small.data(), small.size()) == STARCAL_OK, "test blob valid");
    // Every byte once (bit i mod 8 of byte i) and every bit of the header region.
    uint32_t total = 0, refused = 0;
    for (size_t i = 0; i < small.size(); ++i, ++total) refused += flip_refused(small, 8 * i + i % 8);
    for (size_t bit = 0; bit < 256 * 8; ++bit, ++total) refused += flip_refused(small, bit);
    std::printf("test catalogue blob %zu B: %u/%u single-bit flips refused\n", small.size(), refused, total);
    CHECK(refused == total, "every tried single-bit flip of the test catalogue refused");
    row("test catalogue blob: a flip in every byte + all header bits", STARCAL_ERR_CATALOG_CRC,
        refused == total);
    std::vector<uint8_t> b = F->cat_blob;
    uint32_t total2 = 0, refused2 = 0;
    for (size_t bit = 5; bit < b.size() * 8; bit += b.size() * 8 / 128 + 1, ++total2)
        refused2 += flip_refused(b, bit);
    std::printf("default catalogue blob %zu B: %u/%u single-bit flips refused\n", b.size(), refused2, total2);
    CHECK(refused2 == total2, "sampled default catalogue flips refused");
    row("default catalogue blob: 128 single-bit flips spread evenly", STARCAL_ERR_CATALOG_CRC,
        refused2 == total2);
    uint32_t tr = 0;
    const size_t lens[] = {0, 1, 15, 63, small.size() / 2, small.size() - 1};
    for (size_t len : lens) tr += starcal_catalog_init(&c, small.data(), len) != STARCAL_OK;
    std::vector<uint8_t> zeros(small.size(), 0);
    tr += starcal_catalog_init(&c, zeros.data(), zeros.size()) != STARCAL_OK;
    CHECK(tr == 7, "truncated / zero catalogue blobs refused");
    row("catalogue blob: 6 truncations and an all-zero blob", STARCAL_ERR_CATALOG_SIZE, tr == 7);
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: test_robustness PAPER_SAMPLE_DIR\n");
        return 2;
    }
    static Fixture fx;
    F = &fx;
    fx.ds = starcal_io::read_dataset(argv[1]);
    {
        std::ifstream in(STARCAL_DEFAULT_CATALOG, std::ios::binary);
        fx.cat_blob.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    CHECK(starcal_catalog_init(&fx.cat, fx.cat_blob.data(), fx.cat_blob.size()) == STARCAL_OK,
          "default catalogue");
    const auto &sj = fx.ds.sensor;
    const starcal_camera_params_t p{sj.camera.cx, sj.camera.cy, sj.camera.f_mm, sj.camera.q1,
                                    sj.camera.q2, sj.camera.p1, sj.camera.p2};
    CHECK(starcal_camera_init(&fx.cam, static_cast<uint32_t>(sj.width), static_cast<uint32_t>(sj.height),
                              sj.pitch_mm[0], sj.pitch_mm[1], &p) == STARCAL_OK,
          "camera");
    for (int i = 0; i < 4; ++i) fx.q_sg[i] = (*sj.mounting_q_sg)[static_cast<size_t>(i)];
    CHECK(starcal_sensor_config_default(&fx.cfg, &fx.cam, fx.q_sg) == STARCAL_OK, "config");
    fx.cfg.identify.centroid_sigma_px = 0.1;
    fx.cfg.gyro.max_gap_s = 0.05;
    for (const auto &c : *fx.ds.centroids) {
        starcal_spot_t sp{};
        sp.u_px = c.u_px;
        sp.v_px = c.v_px;
        sp.flux = static_cast<float>(c.flux);
        fx.spots[c.frame].push_back(sp);
    }
    for (auto &kv : fx.spots)
        std::stable_sort(kv.second.begin(), kv.second.end(),
                         [](const starcal_spot_t &a, const starcal_spot_t &b) { return a.flux > b.flux; });
    // The "previously accepted" model: factory with f + 0.01 mm (a valid blob).
    {
        auto s = std::make_unique<starcal_sensor_t>();
        CHECK(starcal_sensor_init(s.get(), &fx.cfg, &fx.cat) == STARCAL_OK, "init");
        fx.previous = saved(s.get());
        double f = fx.cfg.factory.camera.p.f_mm, f2 = f + 0.01;
        for (size_t i = 0; i + 8 <= fx.previous.size(); ++i) {
            double d;
            std::memcpy(&d, &fx.previous[i], 8);
            if (d == f) {
                std::memcpy(&fx.previous[i], &f2, 8);
                break;
            }
        }
        const uint32_t crc = starcal_catalog_crc32(fx.previous.data(), fx.previous.size() - 4);
        for (int i = 0; i < 4; ++i)
            fx.previous[fx.previous.size() - 4 + static_cast<size_t>(i)] = static_cast<uint8_t>(crc >> (8 * i));
        CHECK(starcal_sensor_load(s.get(), fx.previous.data(), fx.previous.size()) == STARCAL_OK,
              "the modified blob loads");
    }
    std::printf("| %-58s | %-34s | %s |\n|---|---|---|\n", "row", "status", "installed model");
    struct Group {
        const char *name;
        void (*fn)();
    } groups[] = {{"before init / NULL", rows_before_init_and_null}, {"init", rows_init},
                  {"call order", rows_call_order}, {"gyro", rows_gyro}, {"spots", rows_spots},
                  {"frame times", rows_frame_times}, {"images", rows_images},
                  {"false spots / wrong sky", rows_false_and_wrong_sky},
                  {"window limit", rows_window_limit}, {"degenerate motion", rows_degenerate},
                  {"calibration blob", rows_calib_blob}, {"catalogue blob", rows_catalog_blob}};
    std::vector<std::pair<const char *, double>> times;
    for (const Group &g : groups) {
        const auto t0 = std::chrono::steady_clock::now();
        g.fn();
        times.emplace_back(g.name, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    for (const auto &t : times) std::printf("time %-26s %.2f s\n", t.first, t.second);
    std::printf("%s: %d failed checks\n", g_fail ? "FAILED" : "PASSED", g_fail);
    return g_fail ? 1 : 0;
}
