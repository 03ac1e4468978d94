// Shared workload of the gyro benchmarks (host: bench_gyro.c, Cortex-M7: bench_gyro_fw.c):
// a 100 Hz sample stream of the 1 deg / 1 Hz coning motion, precomputed so that the
// timed loops contain only the library's work.
#ifndef BENCH_GYRO_COMMON_H
#define BENCH_GYRO_COMMON_H

#include <math.h>
#include <stdint.h>

#define BENCH_PI 3.14159265358979323846
#define BENCH_STEP_US 10000

// Rate (inc = 0) or increment (inc = 1) sample k of the coning motion.
static inline void bench_sample(int inc, uint32_t k, double v[3])
{
    const double b = BENCH_PI / 180.0;
    const double om = 2.0 * BENCH_PI;
    const double t1 = (double)k * 0.01;
    const double t0 = t1 - 0.01;
    const double s2 = sin(0.5 * b);
    if (!inc) {
        v[0] = -om * sin(b) * sin(om * t1);
        v[1] = om * sin(b) * cos(om * t1);
        v[2] = -2.0 * om * s2 * s2;
    } else {
        v[0] = sin(b) * (cos(om * t1) - cos(om * t0));
        v[1] = sin(b) * (sin(om * t1) - sin(om * t0));
        v[2] = -2.0 * om * s2 * s2 * (t1 - t0);
    }
}

#endif
