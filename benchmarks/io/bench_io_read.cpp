// Dataset reader throughput: `bench_io_read make PATH N` writes an N-row gyro.csv with
// the io writer (deterministic pseudo-random rates, 100 Hz); `bench_io_read read PATH`
// reads it with the strict reader and prints the row count. Timed from outside with
// farm-bench against numpy.loadtxt (benchmarks/io/RESULTS.md).
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "io/dataset.h"

int main(int argc, char **argv)
{
    if (argc == 4 && std::string(argv[1]) == "make") {
        const long n = std::strtol(argv[3], nullptr, 10);
        std::mt19937_64 gen(1);
        std::normal_distribution<double> w(0.0, 0.01);
        std::vector<starcal_io::GyroSample> rows(static_cast<size_t>(n));
        for (long i = 0; i < n; ++i) {
            rows[static_cast<size_t>(i)] = {static_cast<double>(i) * 0.01, {{w(gen), w(gen), w(gen)}}};
        }
        starcal_io::write_gyro_csv(argv[2], rows);
        return 0;
    }
    if (argc == 3 && std::string(argv[1]) == "read") {
        const auto rows = starcal_io::read_gyro_csv(argv[2]);
        std::printf("%zu\n", rows.size());
        return 0;
    }
    std::fprintf(stderr, "usage: bench_io_read make PATH N | read PATH\n");
    return 2;
}
