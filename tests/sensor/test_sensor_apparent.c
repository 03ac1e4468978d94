// The sensor's apparent-direction configuration (CONVENTIONS §5): constant and tabulated
// observer velocity (linear interpolation, held at the ends), ground-site refraction at
// each frame's time, and the init-time validation of those fields. The end-to-end effect
// on a calibration is tests/cli/test_apparent_cli.py.
#include <string.h>

#include "sc_test.h"
#include "starcal.h"

#define TOL_EXACT 0.0            // interpolation between exactly representable rows
#define TOL_SIDEREAL_DEG 0.01    // zenith arc after 6 h vs the sidereal rotation
#define DEG (STARCAL_PI / 180.0)

static starcal_sensor_t sensor; // large: static storage (firmware stack)
static starcal_sensor_config_t cfg;

static void base_config(void)
{
    starcal_camera_t cam;
    starcal_camera_params_t p = {0};
    p.f_mm = 25.6;
    p.cx = 511.5;
    p.cy = 511.5;
    assert_int_equal(starcal_camera_init(&cam, 1024u, 1024u, 0.00645, 0.00645, &p), STARCAL_OK);
    const double q_sg[4] = {1.0, 0.0, 0.0, 0.0};
    assert_int_equal(starcal_sensor_config_default(&cfg, &cam, q_sg), STARCAL_OK);
}

static void test_default_has_no_corrections(void **state)
{
    (void)state;
    base_config();
    starcal_apparent_t a;
    assert_int_equal(starcal_sensor_apparent(&cfg, 123456789, &a), STARCAL_OK);
    assert_int_equal((int)a.flags, 0);
    assert_int_equal(starcal_sensor_apparent(NULL, 0, &a), STARCAL_ERR_NULL);
    assert_int_equal(starcal_sensor_apparent(&cfg, 0, NULL), STARCAL_ERR_NULL);
}

static void test_velocity_constant_and_table(void **state)
{
    (void)state;
    base_config();
    cfg.has_velocity = 1u;
    cfg.observer_velocity_km_s[0] = 7.5;
    starcal_apparent_t a;
    assert_int_equal(starcal_sensor_apparent(&cfg, 5, &a), STARCAL_OK);
    assert_int_equal((int)a.flags, (int)STARCAL_APPARENT_ABERRATION);
    SC_ASSERT_NEAR(a.v_obs_km_s[0], 7.5, TOL_EXACT);
    // The table overrides the constant: rows at 0 s, 2 s, 4 s.
    cfg.n_velocity_rows = 3u;
    const double v[3][3] = {{0.0, 0.0, 0.0}, {2.0, 4.0, -6.0}, {2.0, 0.0, 0.0}};
    for (uint32_t k = 0; k < 3u; ++k) {
        cfg.velocity_rows[k].t_us = (int64_t)k * 2000000;
        memcpy(cfg.velocity_rows[k].v_km_s, v[k], sizeof v[k]);
    }
    const int64_t t[5] = {-1000000, 1000000, 2000000, 3000000, 9000000};
    const double want[5][3] = {{0, 0, 0}, {1, 2, -3}, {2, 4, -6}, {2, 2, -3}, {2, 0, 0}};
    for (int i = 0; i < 5; ++i) {
        assert_int_equal(starcal_sensor_apparent(&cfg, t[i], &a), STARCAL_OK);
        for (int c = 0; c < 3; ++c) {
            SC_ASSERT_NEAR(a.v_obs_km_s[c], want[i][c], TOL_EXACT);
        }
    }
}

static void test_site_zenith_turns_with_the_earth(void **state)
{
    (void)state;
    base_config();
    cfg.has_site = 1u;
    cfg.site.lat_rad = 28.4222 * DEG;
    cfg.site.lon_rad = 114.1157 * DEG;
    cfg.site.pressure_hpa = 860.0;
    cfg.site.temperature_c = 5.0;
    cfg.jd_utc_t0 = 2461387.0;
    starcal_apparent_t a0;
    starcal_apparent_t a6;
    assert_int_equal(starcal_sensor_apparent(&cfg, 0, &a0), STARCAL_OK);
    assert_int_equal(starcal_sensor_apparent(&cfg, (int64_t)6 * 3600 * 1000000, &a6), STARCAL_OK);
    assert_int_equal((int)a0.flags, (int)STARCAL_APPARENT_REFRACTION);
    // The zenith (ellipsoid normal) keeps the declination of the geodetic latitude (of
    // date) and turns at the sidereal rate: after 6 h UTC by dH = 90.2464° of hour angle,
    // so the arc between the two is cos θ = sin²φ + cos²φ cos dH, whatever the frame's
    // precession (a rotation) does to the individual right ascensions.
    const double phi = 28.4222 * DEG;
    const double dh = 6.0 * 15.0 * 1.00273781191135448 * DEG;
    const double cos_th = sin(phi) * sin(phi) + cos(phi) * cos(phi) * cos(dh);
    const double dot = a0.zenith_i[0] * a6.zenith_i[0] + a0.zenith_i[1] * a6.zenith_i[1] +
                       a0.zenith_i[2] * a6.zenith_i[2];
    SC_ASSERT_NEAR(acos(dot) / DEG, acos(cos_th) / DEG, TOL_SIDEREAL_DEG);
    // Refraction lifts a star towards the zenith: a direction 45° from the zenith moves
    // closer to it.
    const double u[3] = {a0.zenith_i[1], -a0.zenith_i[0], 0.0};
    double s[3];
    double n = 0.0;
    for (int c = 0; c < 3; ++c) {
        s[c] = a0.zenith_i[c] + u[c] / sqrt(u[0] * u[0] + u[1] * u[1]);
        n += s[c] * s[c];
    }
    for (int c = 0; c < 3; ++c) {
        s[c] /= sqrt(n);
    }
    double r[3];
    assert_int_equal(starcal_catalog_apparent(&a0, s, r), STARCAL_OK);
    const double dot_s = s[0] * a0.zenith_i[0] + s[1] * a0.zenith_i[1] + s[2] * a0.zenith_i[2];
    const double dot_r = r[0] * a0.zenith_i[0] + r[1] * a0.zenith_i[1] + r[2] * a0.zenith_i[2];
    assert_true(dot_r > dot_s);
}

static void test_init_refuses_bad_apparent_fields(void **state)
{
    (void)state;
    // The configuration is refused before the catalogue is read: a zeroed one suffices.
    static starcal_catalog_t cat;
    base_config();
    cfg.has_velocity = 2u;
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
    base_config();
    cfg.has_velocity = 1u;
    cfg.n_velocity_rows = STARCAL_SENSOR_MAX_VELOCITY_ROWS + 1u;
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
    base_config();
    cfg.has_velocity = 1u;
    cfg.n_velocity_rows = 2u; // not increasing in time
    cfg.velocity_rows[0].t_us = 5;
    cfg.velocity_rows[1].t_us = 5;
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
    base_config();
    cfg.has_velocity = 1u;
    cfg.n_velocity_rows = 1u;
    cfg.velocity_rows[0].v_km_s[1] = NAN;
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
    base_config();
    cfg.has_site = 1u;
    cfg.jd_utc_t0 = 0.0; // outside 2400000.5..2500000
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
    base_config();
    cfg.has_site = 1u;
    cfg.jd_utc_t0 = 2461387.0;
    cfg.site.lat_rad = 2.0; // beyond the pole
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
    base_config();
    cfg.has_site = 1u;
    cfg.jd_utc_t0 = 2461387.0;
    cfg.site.temperature_c = 200.0;
    assert_int_equal(starcal_sensor_init(&sensor, &cfg, &cat), STARCAL_ERR_CONFIG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_has_no_corrections),
        cmocka_unit_test(test_velocity_constant_and_table),
        cmocka_unit_test(test_site_zenith_turns_with_the_earth),
        cmocka_unit_test(test_init_refuses_bad_apparent_fields),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
