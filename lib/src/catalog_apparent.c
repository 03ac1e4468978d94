// Apparent star directions (CONVENTIONS §5): stellar aberration, local zenith from the
// Earth rotation angle and IAU 2006 precession, Saemundsson refraction. Model and
// accuracy: docs/catalog.md.
#include "starcal_catalog.h"
#include "starcal_math.h"

#include <math.h>

static const double k_pi = 3.14159265358979323846;
static const double k_arcsec = 3.14159265358979323846 / (180.0 * 3600.0);
static const double k_deg = 3.14159265358979323846 / 180.0;
// TT - UTC = 32.184 s + 37 leap seconds (valid since 2017-01-01; a future leap second
// changes the precession by 1e-10 rad, far below the model's accuracy).
static const double k_tt_minus_utc_s = 69.184;
// Below this true elevation the refraction formula is not used (star not observable).
static const double k_min_elev_deg = -1.0;

static int finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

starcal_status_t starcal_catalog_aberrate(const double u_i[3], const double v_obs_km_s[3],
                                          double u_app[3])
{
    if (u_i == NULL || v_obs_km_s == NULL || u_app == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!finite3(u_i) || !finite3(v_obs_km_s)) {
        return STARCAL_ERR_NONFINITE;
    }
    const double n = sqrt(dot3(u_i, u_i));
    if (!(n > 0.0)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    const double u[3] = {u_i[0] / n, u_i[1] / n, u_i[2] / n};
    const double beta[3] = {v_obs_km_s[0] / STARCAL_C_KM_S, v_obs_km_s[1] / STARCAL_C_KM_S,
                            v_obs_km_s[2] / STARCAL_C_KM_S};
    const double b2 = dot3(beta, beta);
    if (!(b2 < 1.0)) {
        return STARCAL_ERR_RANGE;
    }
    // u' = (u/gamma + beta + (u.beta) beta / (1 + 1/gamma)) / (1 + u.beta)
    // (Klioner 2003, AJ 125, 1580, eq. 61); the division by (1 + u.beta) only scales and is
    // replaced by the renormalisation.
    const double inv_gamma = sqrt(1.0 - b2);
    const double ub = dot3(u, beta);
    const double k = ub / (1.0 + inv_gamma);
    double w[3];
    for (int i = 0; i < 3; ++i) {
        w[i] = u[i] * inv_gamma + beta[i] * (1.0 + k);
    }
    const double wn = sqrt(dot3(w, w));
    if (!(wn > 0.0)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    for (int i = 0; i < 3; ++i) {
        u_app[i] = w[i] / wn;
    }
    return STARCAL_OK;
}

// r_out = R3(a) r (frame rotation about z: x' = c x + s y, y' = -s x + c y).
static void rot3(double a, double r[3])
{
    const double c = starcal_cos(a);
    const double s = starcal_sin(a);
    const double x = c * r[0] + s * r[1];
    const double y = -s * r[0] + c * r[1];
    r[0] = x;
    r[1] = y;
}

// r_out = R2(a) r (frame rotation about y: x' = c x - s z, z' = s x + c z).
static void rot2(double a, double r[3])
{
    const double c = starcal_cos(a);
    const double s = starcal_sin(a);
    const double x = c * r[0] - s * r[2];
    const double z = s * r[0] + c * r[2];
    r[0] = x;
    r[2] = z;
}

starcal_status_t starcal_catalog_zenith(const starcal_site_t *site, double jd_utc,
                                        double zenith_i[3])
{
    if (site == NULL || zenith_i == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!isfinite(site->lat_rad) || !isfinite(site->lon_rad) || !isfinite(site->dut1_s) ||
        !isfinite(jd_utc)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (fabs(site->lat_rad) > 0.5 * k_pi || fabs(site->dut1_s) >= 1.0 || jd_utc < 2400000.5 ||
        jd_utc > 2500000.0) {
        return STARCAL_ERR_RANGE;
    }
    // Earth rotation angle, IERS Conventions 2010 eq. (5.15); the integer part of D_U
    // is dropped before multiplying by 2 pi to keep precision.
    const double du = (jd_utc - 2451545.0) + site->dut1_s / 86400.0;
    const double frac = du - floor(du);
    const double era = 2.0 * k_pi * (frac + 0.7790572732640 + 0.00273781191135448 * du);
    // TT centuries since J2000.
    const double t = (jd_utc - 2451545.0 + k_tt_minus_utc_s / 86400.0) / 36525.0;
    // GMST (IAU 2006), Capitaine et al. 2003 eq. (42) / IERS 2010 eq. (5.32).
    const double gmst =
        era + (0.014506 +
               t * (4612.156534 +
                    t * (1.3915817 + t * (-0.00000044 + t * (-0.000029956 + t * -0.0000000368))))) *
                  k_arcsec;
    // Zenith in the mean equator and equinox of date.
    const double h = gmst + site->lon_rad;
    const double cl = starcal_cos(site->lat_rad);
    double r[3] = {cl * starcal_cos(h), cl * starcal_sin(h), starcal_sin(site->lat_rad)};
    // IAU 2006 precession angles, Capitaine et al. 2003 eq. (40) / IERS 2010 eq. (5.40):
    // r_date = R3(-z_A) R2(theta_A) R3(-zeta_A) r_J2000, hence
    // r_J2000 = R3(zeta_A) R2(-theta_A) R3(z_A) r_date.
    const double zeta =
        (2.650545 +
         t * (2306.083227 +
              t * (0.2988499 + t * (0.01801828 + t * (-0.000005971 + t * -0.0000003173))))) *
        k_arcsec;
    const double z =
        (-2.650545 +
         t * (2306.077181 +
              t * (1.0927348 + t * (0.01826837 + t * (-0.000028596 + t * -0.0000002904))))) *
        k_arcsec;
    const double theta =
        t * (2004.191903 +
             t * (-0.4294934 + t * (-0.04182264 + t * (-0.000007089 + t * -0.0000001274)))) *
        k_arcsec;
    rot3(z, r);
    rot2(-theta, r);
    rot3(zeta, r);
    const double n = sqrt(dot3(r, r));
    for (int i = 0; i < 3; ++i) {
        zenith_i[i] = r[i] / n;
    }
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_refraction(double elev_true_rad, double pressure_hpa,
                                            double temperature_c, double *refraction_rad)
{
    if (refraction_rad == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!isfinite(elev_true_rad) || !isfinite(pressure_hpa) || !isfinite(temperature_c)) {
        return STARCAL_ERR_NONFINITE;
    }
    const double h_deg = elev_true_rad / k_deg;
    if (h_deg < k_min_elev_deg || h_deg > 90.0 || pressure_hpa < 100.0 ||
        pressure_hpa > 1100.0 || temperature_c < -80.0 || temperature_c > 60.0) {
        return STARCAL_ERR_RANGE;
    }
    // Saemundsson 1986 (Meeus eq. 16.4), + 0.0019279' so that R(90 deg) = 0, times Meeus'
    // factor (P / 1010 hPa) (283 K / (273 K + T)).
    const double arg_deg = h_deg + 10.3 / (h_deg + 5.11);
    const double r_arcmin = 1.02 / starcal_tan(arg_deg * k_deg) + 0.0019279;
    const double scale = (pressure_hpa / 1010.0) * (283.0 / (273.0 + temperature_c));
    double r = r_arcmin * scale * (k_arcsec * 60.0);
    if (r < 0.0) {
        r = 0.0;  // only within 1e-9 rad of the zenith, where the offset overshoots
    }
    *refraction_rad = r;
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_refract(const starcal_site_t *site, const double zenith_i[3],
                                         const double u_i[3], double u_app[3],
                                         double *refraction_rad)
{
    if (site == NULL || zenith_i == NULL || u_i == NULL || u_app == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (!finite3(zenith_i) || !finite3(u_i) || !isfinite(site->pressure_hpa) ||
        !isfinite(site->temperature_c) || !isfinite(site->height_m)) {
        return STARCAL_ERR_NONFINITE;
    }
    const double nz = sqrt(dot3(zenith_i, zenith_i));
    const double nu = sqrt(dot3(u_i, u_i));
    if (!(nz > 0.0) || !(nu > 0.0)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    double p_hpa = site->pressure_hpa;
    if (p_hpa == 0.0) {
        if (site->height_m < -500.0 || site->height_m > 9000.0) {
            return STARCAL_ERR_RANGE;
        }
        // Isothermal barometric estimate, scale height 8434 m (U.S. Standard Atmosphere
        // at 15 deg C, R T / (M g)).
        p_hpa = 1013.25 * starcal_exp(-site->height_m / 8434.0);
    }
    const double zen[3] = {zenith_i[0] / nz, zenith_i[1] / nz, zenith_i[2] / nz};
    const double u[3] = {u_i[0] / nu, u_i[1] / nu, u_i[2] / nu};
    const double cz = dot3(u, zen);
    // Tangent t towards the zenith: zen - (u.zen) u, of length sin(zenith distance).
    double tv[3];
    for (int i = 0; i < 3; ++i) {
        tv[i] = zen[i] - cz * u[i];
    }
    const double sz = sqrt(dot3(tv, tv));
    const double elev = starcal_atan2(cz, sz);
    double r = 0.0;
    const starcal_status_t st = starcal_catalog_refraction(elev, p_hpa, site->temperature_c, &r);
    if (st != STARCAL_OK) {
        return st;
    }
    if (sz > 0.0) {
        const double c = starcal_cos(r);
        const double s = starcal_sin(r);
        for (int i = 0; i < 3; ++i) {
            u_app[i] = c * u[i] + s * tv[i] / sz;
        }
    } else {
        for (int i = 0; i < 3; ++i) {
            u_app[i] = u[i];
        }
    }
    if (refraction_rad != NULL) {
        *refraction_rad = r;
    }
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_apparent(const starcal_apparent_t *cfg, const double u_i[3],
                                          double u_app[3])
{
    if (cfg == NULL || u_i == NULL || u_app == NULL) {
        return STARCAL_ERR_NULL;
    }
    if ((cfg->flags & ~(STARCAL_APPARENT_ABERRATION | STARCAL_APPARENT_REFRACTION)) != 0u) {
        return STARCAL_ERR_CONFIG;
    }
    if (!finite3(u_i)) {
        return STARCAL_ERR_NONFINITE;
    }
    const double n = sqrt(dot3(u_i, u_i));
    if (!(n > 0.0)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    double u[3] = {u_i[0] / n, u_i[1] / n, u_i[2] / n};
    if ((cfg->flags & STARCAL_APPARENT_ABERRATION) != 0u) {
        const starcal_status_t st = starcal_catalog_aberrate(u, cfg->v_obs_km_s, u);
        if (st != STARCAL_OK) {
            return st;
        }
    }
    if ((cfg->flags & STARCAL_APPARENT_REFRACTION) != 0u) {
        const starcal_status_t st = starcal_catalog_refract(&cfg->site, cfg->zenith_i, u, u, NULL);
        if (st != STARCAL_OK) {
            return st;
        }
    }
    for (int i = 0; i < 3; ++i) {
        u_app[i] = u[i];
    }
    return STARCAL_OK;
}
