// Catalogue query timings on the host: blob init (CRC + validation), cone search of the
// reference field (radius = half the diagonal, 10.37 deg) through the sky-cell index vs a
// brute-force scan of every star, and pair range search through the k-vector vs a plain
// binary search over the whole pair table. Medians over repetitions (thread CPU time),
// same process.
//   usage: bench_catalog [blob]   (default: the build's default catalogue)
#include <algorithm>
#include <array>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

extern "C" {
#include "starcal_catalog.h"
}

namespace {

// Thread CPU time: on a shared machine, time spent descheduled is not counted.
double now_us()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
constexpr double kPi = 3.14159265358979323846;
constexpr int kQueries = 2000;
constexpr int kReps = 15;
volatile std::size_t g_sink = 0;

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

template <class F>
double per_call_us(F &&f, int n)
{
    std::vector<double> reps;
    for (int r = 0; r < kReps; ++r) {
        const double t0 = now_us();
        for (int i = 0; i < n; ++i) {
            f(i);
        }
        reps.push_back((now_us() - t0) / n);
    }
    return median(reps);
}

}  // namespace

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : STARCAL_DEFAULT_CATALOG;
    std::ifstream in(path, std::ios::binary);
    const std::vector<uint8_t> blob(std::istreambuf_iterator<char>(in), {});
    starcal_catalog_t cat;
    if (starcal_catalog_init(&cat, blob.data(), blob.size()) != STARCAL_OK) {
        std::fprintf(stderr, "%s: not a valid catalogue blob\n", path);
        return 2;
    }
    starcal_catalog_info_t info;
    if (starcal_catalog_info(&cat, &info) != STARCAL_OK) {
        return 2;
    }
    const double fov_r = std::atan(std::hypot(512.0, 512.0) * 0.00645 / 25.6);
    std::mt19937_64 gen(1);
    std::normal_distribution<double> g;
    std::vector<std::array<double, 3>> dirs(kQueries);
    for (auto &d : dirs) {
        d = {g(gen), g(gen), g(gen)};
    }
    std::vector<uint16_t> out(info.star_count);
    std::vector<std::array<double, 3>> u(info.star_count);
    for (uint32_t i = 0; i < info.star_count; ++i) {
        if (starcal_catalog_unit(&cat, static_cast<uint16_t>(i), u[i].data()) != STARCAL_OK) {
            return 2;
        }
    }
    std::size_t total_found = 0;
    const double t_init = per_call_us(
        [&](int) {
            starcal_catalog_t c;
            g_sink = g_sink + static_cast<std::size_t>(starcal_catalog_init(&c, blob.data(), blob.size()));
        },
        3);
    const double t_cone = per_call_us(
        [&](int i) {
            std::size_t n = 0;
            if (starcal_catalog_cone(&cat, dirs[static_cast<std::size_t>(i)].data(), fov_r, out.data(),
                                     out.size(), &n) == STARCAL_OK) {
                total_found += n;
            }
        },
        kQueries);
    const double cr = std::cos(fov_r);
    const double t_brute = per_call_us(
        [&](int i) {
            const auto &d0 = dirs[static_cast<std::size_t>(i)];
            const double nn = std::sqrt(d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2]);
            const double d[3] = {d0[0] / nn, d0[1] / nn, d0[2] / nn};
            std::size_t n = 0;
            for (uint32_t s = 0; s < info.star_count; ++s) {
                double v[3];
                if (starcal_catalog_unit(&cat, static_cast<uint16_t>(s), v) == STARCAL_OK &&
                    v[0] * d[0] + v[1] * d[1] + v[2] * d[2] >= cr) {
                    out[n++] = static_cast<uint16_t>(s);
                }
            }
            g_sink = g_sink + n;
        },
        kQueries / 10);
    // Pair ranges: +-2 px (5e-4 rad) around random angles up to the maximum.
    std::uniform_real_distribution<double> ang(0.001, info.max_pair_angle_rad - 0.001);
    std::vector<double> centres(kQueries);
    for (double &c : centres) {
        c = ang(gen);
    }
    std::size_t pairs_found = 0;
    const double t_pair = per_call_us(
        [&](int i) {
            uint32_t first = 0, count = 0;
            const double c = centres[static_cast<std::size_t>(i)];
            if (starcal_catalog_pair_range(&cat, c - 5e-4, c + 5e-4, &first, &count) == STARCAL_OK) {
                pairs_found += count;
            }
        },
        kQueries);
    auto lower = [&](double cval, bool le) {
        uint32_t lo = 0, hi = info.pair_count;
        while (lo < hi) {
            const uint32_t mid = lo + (hi - lo) / 2;
            starcal_catalog_pair_t p;
            double d = 0;
            if (starcal_catalog_pair(&cat, mid, &p, &d) != STARCAL_OK) {
                break;
            }
            if (le ? d <= cval : d < cval) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        return lo;
    };
    const double t_bsearch = per_call_us(
        [&](int i) {
            const double c = centres[static_cast<std::size_t>(i)];
            g_sink = g_sink + lower(std::cos(c + 5e-4), false) - lower(std::cos(c - 5e-4), true);
        },
        kQueries);
    std::printf("blob %s: %zu bytes, %u stars, %u pairs, %u cells, %u k-vector bins\n", path,
                blob.size(), info.star_count, info.pair_count, info.cell_count, info.kvec_bins);
    std::printf("init (CRC + validation): %.0f us median\n", t_init);
    std::printf("cone r = %.3f deg: %.3f us median per query (%.1f stars found on average); "
                "brute force %.3f us; ratio brute/cells %.1f\n",
                fov_r * 180.0 / kPi, t_cone,
                static_cast<double>(total_found) / (kReps * kQueries), t_brute, t_brute / t_cone);
    std::printf("pair range +-5e-4 rad: %.3f us median per query (%.1f pairs on average); "
                "full binary search %.3f us; ratio %.2f\n",
                t_pair, static_cast<double>(pairs_found) / (kReps * kQueries), t_bsearch,
                t_bsearch / t_pair);
    return 0;
}
