// Golden battery of lib/camera with the paper's Table 1 distortion: projections with both
// Jacobians over the field, and the Newton inverse over the detector plus a margin.
#include "golden.h"
#include "sc_test.h"
#include "starcal_camera.h"

#define GRID 9                 // GRID x GRID directions and pixels
#define FIELD_TAN 0.2          // |s_x/s_z|, |s_y/s_z| up to this (beyond the corners)
#define PIXEL_MARGIN_PX 50.0   // unprojection checked this far outside the detector

void sc_golden_battery_camera(void);

void sc_golden_battery_camera(void)
{
    const starcal_camera_params_t p = {516.5, 506.5, 25.6, 2e-4, -4e-7, 2e-4, 2e-4};
    starcal_camera_t cam;
    sc_golden_i64("init.status",
                  starcal_camera_init(&cam, 1024u, 1024u, 0.00645, 0.00645, &p));
    char key[64];
    unsigned k = 0;
    for (int i = 0; i < GRID; ++i) {
        for (int j = 0; j < GRID; ++j, ++k) {
            const double s[3] = {-FIELD_TAN + 2.0 * FIELD_TAN * i / (GRID - 1),
                                 -FIELD_TAN + 2.0 * FIELD_TAN * j / (GRID - 1), 1.0};
            double uv[2];
            double jp[2][7];
            double js[2][3];
            sc_golden_i64(sc_golden_key(key, "project.status", k),
                          starcal_camera_project(&cam, s, uv, jp, js));
            sc_golden_f64s(sc_golden_key(key, "project.uv", k), uv, 2);
            sc_golden_f64s(sc_golden_key(key, "project.d_params", k), &jp[0][0], 14);
            sc_golden_f64s(sc_golden_key(key, "project.d_s", k), &js[0][0], 6);
        }
    }
    k = 0;
    for (int i = 0; i < GRID; ++i) {
        for (int j = 0; j < GRID; ++j, ++k) {
            const double u = -PIXEL_MARGIN_PX + (1023.0 + 2.0 * PIXEL_MARGIN_PX) * i / (GRID - 1);
            const double v = -PIXEL_MARGIN_PX + (1023.0 + 2.0 * PIXEL_MARGIN_PX) * j / (GRID - 1);
            double s[3] = {0.0, 0.0, 0.0};
            sc_golden_i64(sc_golden_key(key, "unproject.status", k),
                          starcal_camera_unproject(&cam, u, v, s));
            sc_golden_f64s(sc_golden_key(key, "unproject.s", k), s, 3);
        }
    }
    // Random sub-pixel positions on the detector.
    sc_rng_t r = {0xCA3u};
    for (k = 0; k < 32u; ++k) {
        double s[3] = {0.0, 0.0, 0.0};
        const double u = sc_rng_range(&r, 0.0, 1023.0);
        const double v = sc_rng_range(&r, 0.0, 1023.0);
        sc_golden_i64(sc_golden_key(key, "unproject_rand.status", k),
                      starcal_camera_unproject(&cam, u, v, s));
        sc_golden_f64s(sc_golden_key(key, "unproject_rand.s", k), s, 3);
    }
    double x0;
    double y0;
    double cx;
    double cy;
    starcal_camera_pp_to_offset(&cam, 516.5, 506.5, &x0, &y0);
    starcal_camera_offset_to_pp(&cam, x0, y0, &cx, &cy);
    sc_golden_f64("pp_to_offset.x0", x0);
    sc_golden_f64("pp_to_offset.y0", y0);
    sc_golden_f64("offset_to_pp.cx", cx);
    sc_golden_f64("offset_to_pp.cy", cy);
}
