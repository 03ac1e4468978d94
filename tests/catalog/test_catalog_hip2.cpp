// Host checks of the default catalogue against hip2.dat read and propagated here,
// independently of catalog_gen (own fixed-column reader, Eigen for the geometry):
// the Hp <= 6.0 count with merges, every dumped star to 1e-9 rad, named stars against
// hand-computed values, cone and pair search against brute force on the full default
// blob, corruption detection on the default blob, the strict parser's error messages,
// the checked-in firmware test blob against a fresh build, the CMake-embedded C array
// against the blob file, sensor.json options and the catalogue cache.
#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <array>
#include <iterator>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "catgen.h"

extern "C" {
#include "starcal_catalog.h"
#include "test_catalog_blob.inc"
// The default blob embedded by cmake/StarcalEmbedBlob.cmake (starcal_catalog_default_blob).
extern const uint8_t starcal_default_catalog_blob[];
extern const size_t starcal_default_catalog_blob_len;
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kTolDirRad = 1e-9;       // dump vs independent propagation
constexpr double kTolNamedRad = 1e-9;     // named stars vs hand-computed RA/Dec
constexpr double kTolLiteratureDeg = 0.01; // named stars vs published J2000 values (sanity)
constexpr double kTolBlobMatchRad = 1e-12; // checked-in test blob vs fresh build
constexpr double kMergeRadiusRad = 2.0 * 0.00645 / 25.6;
constexpr int kConeCases = 3000;
constexpr int kPairCases = 200;
constexpr int kCorruptSamples = 500;

int g_fail = 0;

#define CHECK(cond, ...)                                                                   \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            if (g_fail < 30) {                                                             \
                std::fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);       \
                std::fprintf(stderr, __VA_ARGS__);                                         \
                std::fprintf(stderr, "\n");                                                \
            }                                                                              \
            ++g_fail;                                                                      \
        }                                                                                  \
    } while (0)

struct Star {
    uint32_t hip;
    double ra, dec, pmra, pmdec, hp;
};

// Independent reader: I/311 columns HIP 1-6, RArad 16-28, DErad 30-42, pmRA 52-59,
// pmDE 61-68, Hpmag 130-136.
std::vector<Star> read_hip2_here(const std::string &path)
{
    std::ifstream in(path);
    std::vector<Star> v;
    std::string l;
    while (std::getline(in, l)) {
        Star s;
        s.hip = static_cast<uint32_t>(std::stoul(l.substr(0, 6)));
        s.ra = std::stod(l.substr(15, 13));
        s.dec = std::stod(l.substr(29, 13));
        s.pmra = std::stod(l.substr(51, 8));
        s.pmdec = std::stod(l.substr(60, 8));
        s.hp = std::stod(l.substr(129, 7));
        v.push_back(s);
    }
    return v;
}

Eigen::Vector3d unit(double ra, double dec)
{
    return Eigen::Vector3d(std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra),
                           std::sin(dec));
}

// CONVENTIONS §5 written out with Eigen: u = normalize(u0 + dt (mu_a* e_a + mu_d e_d)).
Eigen::Vector3d propagate_here(const Star &s, double epoch)
{
    const double mas = kPi / 180.0 / 3600.0 / 1000.0;
    const double dt = epoch - 1991.25;
    const Eigen::Vector3d ea(-std::sin(s.ra), std::cos(s.ra), 0.0);
    const Eigen::Vector3d ed(-std::sin(s.dec) * std::cos(s.ra), -std::sin(s.dec) * std::sin(s.ra),
                             std::cos(s.dec));
    return (unit(s.ra, s.dec) + dt * mas * (s.pmra * ea + s.pmdec * ed)).normalized();
}

double angle(const Eigen::Vector3d &a, const Eigen::Vector3d &b)
{
    return std::atan2(a.cross(b).norm(), a.dot(b));
}

std::vector<std::string> split(const std::string &s, char sep)
{
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string f;
    while (std::getline(ss, f, sep)) {
        out.push_back(f);
    }
    if (!s.empty() && s.back() == sep) {
        out.emplace_back();
    }
    return out;
}

std::vector<uint8_t> slurp(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void check_counts_and_dump(const std::vector<Star> &hip2, const starcal_catalog_t &cat)
{
    std::map<uint32_t, Star> by_hip;
    std::vector<Star> bright;
    for (const Star &s : hip2) {
        by_hip[s.hip] = s;
        if (s.hp <= 6.0) {
            bright.push_back(s);
        }
    }
    // Independent merge accounting: single-linkage groups under the 2 px radius by brute
    // force over all bright pairs.
    const std::size_t nb = bright.size();
    std::vector<Eigen::Vector3d> u(nb);
    for (std::size_t i = 0; i < nb; ++i) {
        u[i] = propagate_here(bright[i], 2027.0);
    }
    std::vector<std::size_t> parent(nb);
    for (std::size_t i = 0; i < nb; ++i) {
        parent[i] = i;
    }
    auto root = [&parent](std::size_t i) {
        while (parent[i] != i) {
            i = parent[i];
        }
        return i;
    };
    for (std::size_t i = 0; i < nb; ++i) {
        for (std::size_t j = i + 1; j < nb; ++j) {
            if (angle(u[i], u[j]) < kMergeRadiusRad) {
                parent[root(j)] = root(i);
            }
        }
    }
    std::set<std::size_t> groups;
    for (std::size_t i = 0; i < nb; ++i) {
        groups.insert(root(i));
    }
    starcal_catalog_info_t info;
    CHECK(starcal_catalog_info(&cat, &info) == STARCAL_OK, "info");
    std::printf("hip2.dat: %zu stars with Hp <= 6.0, %zu after merging; blob: %u\n", nb,
                groups.size(), info.star_count);
    CHECK(info.star_count == groups.size(), "blob %u vs independent %zu", info.star_count,
          groups.size());

    // Every dumped entry against the independent propagation (flux-weighted for merges).
    std::ifstream csv(STARCAL_DEFAULT_CATALOG_CSV);
    std::string line;
    std::getline(csv, line);
    CHECK(line.rfind("hip,ra_rad,dec_rad,hp_mag", 0) == 0, "header '%s'", line.c_str());
    std::size_t rows = 0, merged = 0, members_total = 0;
    double worst = 0.0;
    while (std::getline(csv, line)) {
        const std::vector<std::string> f = split(line, ',');
        CHECK(f.size() == 6, "row '%s'", line.c_str());
        if (f.size() != 6) {
            continue;
        }
        const uint32_t hip = static_cast<uint32_t>(std::stoul(f[0]));
        const Eigen::Vector3d got = unit(std::stod(f[1]), std::stod(f[2]));
        const std::vector<std::string> mem = split(f[5], ';');
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        double wsum = 0.0;
        double brightest = 99.0;
        uint32_t brightest_hip = 0;
        for (const std::string &m : mem) {
            const Star &s = by_hip.at(static_cast<uint32_t>(std::stoul(m)));
            const double w = std::pow(10.0, -0.4 * s.hp);
            sum += w * propagate_here(s, 2027.0);
            wsum += w;
            if (s.hp < brightest) {
                brightest = s.hp;
                brightest_hip = s.hip;
            }
        }
        const double err = angle(got, sum.normalized());
        worst = std::max(worst, err);
        CHECK(err < kTolDirRad, "HIP %u: %.3g rad from the independent propagation", hip, err);
        CHECK(hip == brightest_hip, "HIP %u is not the brightest member %u", hip, brightest_hip);
        CHECK(std::fabs(std::stod(f[3]) - (-2.5 * std::log10(wsum))) < 0.0006, "HIP %u mag", hip);
        merged += mem.size() > 1;
        members_total += mem.size();
        // The blob holds the same star at the same index.
        starcal_catalog_star_t st;
        CHECK(starcal_catalog_star(&cat, static_cast<uint16_t>(rows), &st) == STARCAL_OK, "star");
        CHECK(st.hip == hip, "row %zu hip %u vs blob %u", rows, hip, st.hip);
        CHECK(angle(Eigen::Vector3d(st.u_i[0], st.u_i[1], st.u_i[2]), got) < 1e-15 + 1e-15,
              "row %zu direction vs blob", rows);
        CHECK(((st.flags & STARCAL_CATALOG_STAR_MERGED) != 0) == (mem.size() > 1), "flag %u", hip);
        ++rows;
    }
    std::printf("dump: %zu rows, %zu merged, worst %.3g rad vs independent propagation\n", rows,
                merged, worst);
    CHECK(rows == info.star_count, "rows %zu", rows);
    CHECK(members_total == nb, "members %zu vs Hp<=6 stars %zu", members_total, nb);
}

void check_named_stars(const starcal_catalog_t &cat)
{
    // Hand-computed (CONVENTIONS §5 formula evaluated separately from hip2.dat's values)
    // RA/Dec at 2027.0 [rad], and published J2000 positions (SIMBAD/Hipparcos, deg) as a
    // sanity check on units and signs.
    struct Named {
        const char *name;
        uint32_t hip;
        double ra, dec;          // at 2027.0
        double ra2000, dec2000;  // J2000 literature, deg
        double pm_ra, pm_dec;    // mas/yr, literature
    };
    const Named named[] = {
        {"Sirius", 32349, 1.767719720639293, -0.291911357033391, 101.28715, -16.71612, -546.01, -1223.07},
        {"Vega", 91262, 4.873599251978180, 0.676940535351227, 279.23473, 38.78369, 200.94, 286.23},
        {"Polaris", 11767, 0.662885317491263, 1.557951052034134, 37.95456, 89.26411, 44.48, -11.85},
        {"Arcturus", 69673, 3.733374790741225, 0.334534385590970, 213.91530, 19.18241, -1093.39, -2000.06},
        {"61 Cyg A", 104214, 5.528590560895822, 0.676733058165704, 316.72475, 38.74942, 4168.31, 3269.20},
    };
    for (const Named &n : named) {
        uint16_t idx = 0;
        CHECK(starcal_catalog_find_hip(&cat, n.hip, &idx) == STARCAL_OK, "%s not found", n.name);
        starcal_catalog_star_t s;
        CHECK(starcal_catalog_star(&cat, idx, &s) == STARCAL_OK, "%s", n.name);
        const Eigen::Vector3d got(s.u_i[0], s.u_i[1], s.u_i[2]);
        const double err = angle(got, unit(n.ra, n.dec));
        std::printf("%-9s HIP %6u index %4u Hp %.3f: %.3g rad from hand value\n", n.name, n.hip,
                    idx, static_cast<double>(s.mag), err);
        CHECK(err < kTolNamedRad, "%s off by %.3g rad", n.name, err);
        // Literature J2000 moved by 27 years of proper motion.
        const double mas = kPi / 180.0 / 3600.0 / 1000.0;
        const double dec27 = n.dec2000 * kDeg + 27.0 * n.pm_dec * mas;
        const double ra27 = n.ra2000 * kDeg + 27.0 * n.pm_ra * mas / std::cos(n.dec2000 * kDeg);
        const double lit = angle(got, unit(ra27, dec27)) / kDeg;
        CHECK(lit < kTolLiteratureDeg * (n.hip == 11767 ? 10.0 : 1.0), "%s %.4f deg from literature",
              n.name, lit);
    }
}

void check_cone(const starcal_catalog_t &cat)
{
    starcal_catalog_info_t info;
    CHECK(starcal_catalog_info(&cat, &info) == STARCAL_OK, "info");
    std::vector<Eigen::Vector3d> u(info.star_count);
    for (uint32_t i = 0; i < info.star_count; ++i) {
        double v[3];
        CHECK(starcal_catalog_unit(&cat, static_cast<uint16_t>(i), v) == STARCAL_OK, "unit");
        u[i] = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    std::mt19937_64 gen(2027);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    std::vector<uint16_t> out(info.star_count + 1);
    for (int c = 0; c < kConeCases; ++c) {
        Eigen::Vector3d d;
        do {
            d = Eigen::Vector3d(uni(gen), uni(gen), uni(gen));
        } while (d.norm() > 1.0 || d.norm() < 0.1);
        d.normalize();
        const double r = (c % 5 == 0) ? std::fabs(uni(gen)) * kPi : std::fabs(uni(gen)) * 0.3;
        std::set<uint16_t> expect;
        const double cr = std::cos(r);
        for (uint32_t i = 0; i < info.star_count; ++i) {
            if (u[i][0] * d[0] + u[i][1] * d[1] + u[i][2] * d[2] >= cr) {
                expect.insert(static_cast<uint16_t>(i));
            }
        }
        std::size_t n = 0;
        const double dv[3] = {d[0], d[1], d[2]};
        CHECK(starcal_catalog_cone(&cat, dv, r, out.data(), out.size(), &n) == STARCAL_OK, "cone");
        const std::set<uint16_t> got(out.begin(), out.begin() + static_cast<long>(n));
        CHECK(got == expect && got.size() == n, "case %d: %zu found, %zu expected", c, n,
              expect.size());
    }
}

void check_pairs(const starcal_catalog_t &cat)
{
    starcal_catalog_info_t info;
    CHECK(starcal_catalog_info(&cat, &info) == STARCAL_OK, "info");
    const uint32_t n = info.star_count;
    std::vector<std::array<double, 3>> u(n);
    for (uint32_t i = 0; i < n; ++i) {
        CHECK(starcal_catalog_unit(&cat, static_cast<uint16_t>(i), u[i].data()) == STARCAL_OK, "u");
    }
    // Brute force: all pairs within the maximum angle, with their dot products.
    struct P {
        double dot;
        uint16_t a, b;
    };
    std::vector<P> all;
    const double cmax = std::cos(info.max_pair_angle_rad);
    for (uint32_t a = 0; a < n; ++a) {
        for (uint32_t b = a + 1; b < n; ++b) {
            const double d = u[a][0] * u[b][0] + u[a][1] * u[b][1] + u[a][2] * u[b][2];
            if (d >= cmax) {
                all.push_back({d, static_cast<uint16_t>(a), static_cast<uint16_t>(b)});
            }
        }
    }
    std::printf("pairs: brute force %zu, blob %u (max %.3f deg)\n", all.size(), info.pair_count,
                info.max_pair_angle_rad / kDeg);
    CHECK(all.size() == info.pair_count, "pair count");
    std::mt19937_64 gen(7);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int c = 0; c < kPairCases; ++c) {
        const double lo = uni(gen) * info.max_pair_angle_rad * 1.05;
        const double hi = lo + uni(gen) * 0.002 * (c % 10 == 0 ? 50.0 : 1.0);
        std::set<std::pair<uint16_t, uint16_t>> expect;
        const double c_lo = std::cos(lo), c_hi = std::cos(hi);
        for (const P &p : all) {
            if (p.dot <= c_lo && (hi >= info.max_pair_angle_rad || p.dot >= c_hi)) {
                expect.insert({p.a, p.b});
            }
        }
        uint32_t first = 0, count = 0;
        CHECK(starcal_catalog_pair_range(&cat, lo, hi, &first, &count) == STARCAL_OK, "range");
        std::set<std::pair<uint16_t, uint16_t>> got;
        for (uint32_t k = first; k < first + count; ++k) {
            starcal_catalog_pair_t p;
            CHECK(starcal_catalog_pair(&cat, k, &p, nullptr) == STARCAL_OK, "pair");
            got.insert({p.a, p.b});
        }
        CHECK(got == expect && got.size() == count, "case %d [%.6f, %.6f]: %u vs %zu", c, lo, hi,
              count, expect.size());
    }
}

void check_corruption(const std::vector<uint8_t> &blob)
{
    std::vector<uint8_t> b = blob;
    std::vector<std::size_t> pos;
    for (std::size_t i = 0; i < STARCAL_CATALOG_HEADER_SIZE; ++i) {
        pos.push_back(i);
    }
    for (std::size_t i = b.size() - 8; i < b.size(); ++i) {
        pos.push_back(i);
    }
    std::mt19937_64 gen(99);
    std::uniform_int_distribution<std::size_t> any(0, b.size() - 1);
    for (int k = 0; k < kCorruptSamples; ++k) {
        pos.push_back(any(gen));
    }
    int undetected = 0;
    for (std::size_t i : pos) {
        const uint8_t orig = b[i];
        b[i] = static_cast<uint8_t>(orig ^ (1u + (i * 37u) % 255u));
        starcal_catalog_t c;
        if (starcal_catalog_init(&c, b.data(), b.size()) == STARCAL_OK) {
            ++undetected;
        }
        b[i] = orig;
    }
    std::printf("corruption: %zu single-byte changes of the default blob, %d undetected\n",
                pos.size(), undetected);
    CHECK(undetected == 0, "%d undetected", undetected);
}

void check_parser_errors(const std::string &hip2)
{
    std::ifstream in(hip2);
    std::string l1, l2, l3;
    std::getline(in, l1);
    std::getline(in, l2);
    std::getline(in, l3);
    const char *tmp = "test_catalog_bad_hip2.dat";
    struct Case {
        std::string line3;
        const char *expect;
    };
    std::string bad_ra = l3;
    bad_ra[20] = 'x';
    std::string bad_sep = l3;
    bad_sep[28] = '5';
    const Case cases[] = {
        {bad_ra, ":3: column 21: RArad"},
        {bad_sep, ":3: column 29"},
        {l3.substr(0, 200), ":3: column 201: record length 200"},
        {l2, ":3: column 1: duplicate HIP"},
    };
    for (const Case &c : cases) {
        {
            std::ofstream out(tmp);
            out << l1 << "\n" << l2 << "\n" << c.line3 << "\n";
        }
        std::string msg;
        try {
            (void)starcal_catgen::read_hip2(tmp);
        } catch (const starcal_catgen::ParseError &e) {
            msg = e.what();
        }
        CHECK(msg.find(c.expect) != std::string::npos, "message '%s' lacks '%s'", msg.c_str(),
              c.expect);
    }
    std::remove(tmp);
}

// The firmware test's compiled-in blob must be what catalog_gen builds today.
void check_test_blob_current(const std::vector<starcal_catgen::Hip2Star> &stars)
{
    starcal_catgen::Options o;
    o.mag_limit = 3.0;
    o.max_pair_angle_rad = 20.0 * kDeg;
    o.cell_deg = 10.0;
    o.kvec_bins = 64;
    const starcal_catgen::Catalog fresh = starcal_catgen::build_catalog(stars, o);
    starcal_catalog_t a, b;
    CHECK(starcal_catalog_init(&a, starcal_test_catalog_blob, starcal_test_catalog_blob_len) ==
              STARCAL_OK, "checked-in");
    CHECK(starcal_catalog_init(&b, fresh.blob.data(), fresh.blob.size()) == STARCAL_OK, "fresh");
    CHECK(fresh.blob.size() == starcal_test_catalog_blob_len,
          "tests/catalog/test_catalog_blob.inc is stale (size %zu vs %zu): regenerate it with "
          "the command in tests/catalog/tests.cmake", fresh.blob.size(),
          static_cast<std::size_t>(starcal_test_catalog_blob_len));
    if (fresh.blob.size() != starcal_test_catalog_blob_len) {
        return;
    }
    std::size_t diff_bytes = 0;
    for (std::size_t i = 0; i < fresh.blob.size(); ++i) {
        diff_bytes += fresh.blob[i] != starcal_test_catalog_blob[i];
    }
    if (diff_bytes != 0) {
        // Allowed only through last-bit libm differences in the directions.
        for (uint16_t i = 0; i < fresh.entries.size(); ++i) {
            starcal_catalog_star_t sa, sb;
            CHECK(starcal_catalog_star(&a, i, &sa) == STARCAL_OK &&
                      starcal_catalog_star(&b, i, &sb) == STARCAL_OK, "star");
            const Eigen::Vector3d va(sa.u_i[0], sa.u_i[1], sa.u_i[2]);
            const Eigen::Vector3d vb(sb.u_i[0], sb.u_i[1], sb.u_i[2]);
            CHECK(sa.hip == sb.hip && sa.mag == sb.mag && angle(va, vb) < kTolBlobMatchRad,
                  "test blob star %u differs from a fresh build", i);
        }
    }
    std::printf("checked-in test blob: %zu bytes, %zu differ from a fresh build\n",
                fresh.blob.size(), diff_bytes);
}

void check_sensor_and_cache(const std::vector<starcal_catgen::Hip2Star> &)
{
    namespace cg = starcal_catgen;
    // Default options map to the build's default blob.
    CHECK(cg::cached_catalog_for(cg::Options()) == STARCAL_DEFAULT_CATALOG, "default path");
    // sensor.json with a different focal length and epoch: cached under XDG_CACHE_HOME.
    char dir[] = "/tmp/starcal_cache_testXXXXXX";
    CHECK(::mkdtemp(dir) != nullptr, "mkdtemp");
    const std::string sensor = std::string(dir) + "/sensor.json";
    {
        std::ofstream s(sensor);
        s << R"({ "width": 640, "height": 480, "pitch_mm": [0.0048, 0.0048],
                  "camera": { "cx": 319.5, "cy": 239.5, "f_mm": 16.0, "q1": 0, "q2": 0,
                              "p1": 0, "p2": 0 }, "catalog_epoch_jyear": 2030.5 })";
    }
    cg::Options o = cg::options_from_sensor_json(sensor);
    CHECK(o.sensor.width_px == 640 && o.sensor.height_px == 480 && o.sensor.f_mm == 16.0 &&
              o.epoch_jyear == 2030.5, "sensor.json fields");
    o.mag_limit = 4.0;
    ::setenv("XDG_CACHE_HOME", dir, 1);
    const std::string p1 = cg::cached_catalog_for(o);
    CHECK(p1.rfind(std::string(dir) + "/starcal/catalog_", 0) == 0, "cache path %s", p1.c_str());
    struct stat st1 {}, st2 {};
    CHECK(::stat(p1.c_str(), &st1) == 0, "cached file");
    const std::vector<uint8_t> blob = slurp(p1);
    starcal_catalog_t c;
    CHECK(starcal_catalog_init(&c, blob.data(), blob.size()) == STARCAL_OK, "cached blob valid");
    starcal_catalog_info_t info;
    CHECK(starcal_catalog_info(&c, &info) == STARCAL_OK, "info");
    CHECK(info.epoch_jyear == 2030.5 && info.mag_limit == 4.0, "cached header");
    CHECK(std::fabs(info.max_pair_angle_rad - 2.0 * std::atan(320.0 * 0.0048 / 16.0)) < 1e-15,
          "pair angle = field width");
    CHECK(std::fabs(info.close_radius_rad - 2.0 * 0.0048 / 16.0) < 1e-15, "2 px radius");
    const std::string p2 = cg::cached_catalog_for(o);
    CHECK(p1 == p2 && ::stat(p2.c_str(), &st2) == 0 && st1.st_mtime == st2.st_mtime &&
              st1.st_ino == st2.st_ino, "second call reuses the cache");
    o.epoch_jyear = 2031.0;
    CHECK(cg::cached_catalog_for(o) != p1, "other epoch, other file");
    // Missing field names the file and the field.
    {
        std::ofstream s(sensor);
        s << R"({ "width": 640, "height": 480, "camera": { "f_mm": 16.0 } })";
    }
    std::string msg;
    try {
        (void)cg::options_from_sensor_json(sensor);
    } catch (const std::runtime_error &e) {
        msg = e.what();
    }
    CHECK(msg.find(sensor) != std::string::npos && msg.find("pitch_mm") != std::string::npos,
          "message '%s'", msg.c_str());
    const std::string cmd = std::string("rm -rf ") + dir;
    CHECK(std::system(cmd.c_str()) == 0, "cleanup");
}

void check_utc()
{
    namespace cg = starcal_catgen;
    struct Case {
        const char *text;
        double jd;
    };
    // Known: J2000.0 = 2000-01-01T12:00:00 (JD 2451545.0, here as UTC), the Unix epoch
    // (JD 2440587.5), and the CONVENTIONS example utc_t0 (datetime arithmetic).
    const Case cases[] = {{"2000-01-01T12:00:00Z", 2451545.0},
                          {"1970-01-01T00:00:00Z", 2440587.5},
                          {"2026-12-12T16:13:16Z", 2461387.1758796297},
                          {"2024-02-29T06:00:00.5Z", 2460369.7500057872}};
    for (const Case &c : cases) {
        const double jd = cg::utc_iso8601_to_jd(c.text);
        CHECK(std::fabs(jd - c.jd) < 1e-9, "%s: %.10f vs %.10f", c.text, jd, c.jd);
    }
    for (const char *b : {"2023-02-29T00:00:00Z", "2026-12-12T16:13:16", "2026-13-01T00:00:00Z",
                          "2026-12-12T24:00:00Z", "2026-12-12T16:13:60Z", "x"}) {
        bool threw = false;
        try {
            (void)cg::utc_iso8601_to_jd(b);
        } catch (const std::invalid_argument &e) {
            threw = std::string(e.what()).find(b) != std::string::npos;
        }
        CHECK(threw, "'%s' not rejected with its text", b);
    }
}

// The tool itself: exit codes and messages (CLI conventions: 0 ok, 2 bad input naming
// file and line, --help exits 0).
int run(const std::string &cmd, std::string &out)
{
    out.clear();
    FILE *p = ::popen((cmd + " 2>&1").c_str(), "r");
    if (p == nullptr) {
        return -1;
    }
    char buf[512];
    while (std::fgets(buf, sizeof buf, p) != nullptr) {
        out += buf;
    }
    const int st = ::pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void check_tool(const std::string &hip2)
{
    const std::string exe = CATALOG_GEN_EXE;
    std::string out;
    CHECK(run(exe + " --help", out) == 0 && out.find("example:") != std::string::npos, "--help");
    CHECK(run(exe + " --mag-limit 6 --bogus 1 --out x.bin", out) == 2 &&
              out.find("--bogus") != std::string::npos, "unknown option: %s", out.c_str());
    // A malformed line 2 of a copy of hip2.dat: exit 2, message names file and line.
    const char *bad = "test_catalog_tool_bad.dat";
    {
        std::ifstream in(hip2);
        std::ofstream o(bad);
        std::string l;
        for (int i = 0; i < 3 && std::getline(in, l); ++i) {
            if (i == 1) {
                l[131] = '?';
            }
            o << l << "\n";
        }
    }
    CHECK(run(exe + " --hip2 " + bad + " --out x.bin", out) == 2 &&
              out.find(std::string(bad) + ":2: column 132: Hpmag") != std::string::npos,
          "bad hip2: %s", out.c_str());
    std::remove(bad);
    // A small catalogue in every output form, from a sensor.json.
    const std::string dir = "test_catalog_tool_out";
    CHECK(std::system(("mkdir -p " + dir).c_str()) == 0, "mkdir");
    {
        std::ofstream s(dir + "/sensor.json");
        s << R"({"width": 2048, "height": 2048, "pitch_mm": [0.0055, 0.0055],
                 "camera": {"f_mm": 35.0}, "catalog_epoch_jyear": 2025.0})";
    }
    CHECK(run(exe + " --sensor " + dir + "/sensor.json --mag-limit 2.5 --out " + dir +
                  "/c.bin --c-source " + dir + "/c.c --dump-csv " + dir + "/c.csv",
              out) == 0 &&
              out.find("pairs <= 18.") != std::string::npos,
          "sensor.json run: %s", out.c_str());
    const std::vector<uint8_t> b = slurp(dir + "/c.bin");
    starcal_catalog_t c;
    starcal_catalog_info_t info{};
    CHECK(starcal_catalog_init(&c, b.data(), b.size()) == STARCAL_OK &&
              starcal_catalog_info(&c, &info) == STARCAL_OK && info.epoch_jyear == 2025.0 &&
              std::fabs(info.max_pair_angle_rad - 2.0 * std::atan(1024 * 0.0055 / 35.0)) < 1e-15,
          "tool blob");
    std::ifstream csv(dir + "/c.csv");
    std::string header;
    std::getline(csv, header);
    CHECK(header == "hip,ra_rad,dec_rad,hp_mag,flags,members", "csv header '%s'", header.c_str());
    std::ifstream csrc(dir + "/c.c");
    const std::string text((std::istreambuf_iterator<char>(csrc)), {});
    CHECK(text.find("const uint8_t starcal_catalog_blob[" + std::to_string(b.size()) + "]") !=
              std::string::npos, "C source");
    CHECK(std::system(("rm -rf " + dir).c_str()) == 0, "cleanup");
}

}  // namespace

double seconds_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

#define TIMED(call)                                                                        \
    do {                                                                                   \
        const auto t0_ = std::chrono::steady_clock::now();                                 \
        call;                                                                              \
        std::printf("  [%s: %.2f s]\n", #call, seconds_since(t0_));                       \
    } while (0)

int main()
{
    const std::string hip2 = starcal_catgen::find_hip2_dat();
    const std::vector<Star> stars = read_hip2_here(hip2);
    CHECK(stars.size() == 117955, "hip2.dat has %zu records", stars.size());
    const std::vector<uint8_t> blob = slurp(STARCAL_DEFAULT_CATALOG);
    starcal_catalog_t cat;
    const starcal_status_t st = starcal_catalog_init(&cat, blob.data(), blob.size());
    CHECK(st == STARCAL_OK, "default blob init %d", static_cast<int>(st));
    if (st != STARCAL_OK) {
        return 1;
    }
    std::printf("default blob %s: %zu bytes\n", STARCAL_DEFAULT_CATALOG, blob.size());
    CHECK(blob.size() <= 1024u * 1024u, "default blob over 1 MiB");
    CHECK(starcal_default_catalog_blob_len == blob.size() &&
              std::equal(blob.begin(), blob.end(), starcal_default_catalog_blob),
          "CMake-embedded C array differs from the blob file");
    TIMED(check_counts_and_dump(stars, cat));
    TIMED(check_named_stars(cat));
    TIMED(check_cone(cat));
    TIMED(check_pairs(cat));
    TIMED(check_corruption(blob));
    TIMED(check_parser_errors(hip2));
    const std::vector<starcal_catgen::Hip2Star> parsed = starcal_catgen::read_hip2(hip2);
    TIMED(check_test_blob_current(parsed));
    TIMED(check_sensor_and_cache(parsed));
    TIMED(check_utc());
    TIMED(check_tool(hip2));
    if (g_fail != 0) {
        std::fprintf(stderr, "%d failures\n", g_fail);
        return 1;
    }
    std::printf("PASS\n");
    return 0;
}
