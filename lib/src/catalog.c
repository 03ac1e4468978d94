// Onboard star catalogue: validation and in-place reading of the blob described in
// starcal_catalog_format.h; star lookup, cone search (sky cells), pair search (k-vector).
#include "starcal_catalog.h"

#include <math.h>
#include <string.h>

#define CAT_VALID 0x43415431u /* "CAT1" */

static const double k_pi = 3.14159265358979323846;
// Margin added to the cell search bounds so that a star on a cell border is never missed
// through rounding (the exact test is the dot product; a wider search only costs time).
static const double k_cell_margin_rad = 1e-9;
// Unit vectors in the blob are normalised by the writer to ~1e-16; anything worse is corrupt.
static const double k_unit_tol = 1e-12;

// ---- little-endian readers (byte assembly: any alignment, any host byte order) --------

static uint16_t rd16(const uint8_t *p)
{
    return (uint16_t)((uint16_t)p[0] | (uint16_t)((uint16_t)p[1] << 8));
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}

static double rd64(const uint8_t *p)
{
    const uint64_t lo = rd32(p);
    const uint64_t hi = rd32(p + 4);
    const uint64_t bits = lo | (hi << 32);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

// ---- CRC-32 ----------------------------------------------------------------------------

uint32_t starcal_catalog_crc32(const uint8_t *data, size_t len)
{
    // Reflected CRC-32 (IEEE 802.3), processed a nibble at a time with a 16-entry table:
    // T[i] is the CRC register after shifting nibble i through 4 steps of polynomial
    // 0xEDB88320 (Sarwate's table method, Comm. ACM 31(8), 1988, at 4 bits).
    static const uint32_t k_tab[16] = {
        0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
        0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
        0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
    uint32_t crc = 0xFFFFFFFFu;
    if (data == NULL) {
        return 0u;
    }
    for (size_t i = 0; i < len; ++i) {
        crc ^= data[i];
        crc = (crc >> 4) ^ k_tab[crc & 0x0Fu];
        crc = (crc >> 4) ^ k_tab[crc & 0x0Fu];
    }
    return crc ^ 0xFFFFFFFFu;
}

// ---- section helpers -------------------------------------------------------------------

static const uint8_t *star_rec(const starcal_catalog_t *cat, uint32_t i)
{
    return cat->blob + cat->off_stars + (size_t)i * STARCAL_CATALOG_STAR_SIZE;
}

static void star_unit(const starcal_catalog_t *cat, uint32_t i, double u[3])
{
    const uint8_t *r = star_rec(cat, i);
    u[0] = rd64(r + STARCAL_CATALOG_STAR_OFF_X);
    u[1] = rd64(r + STARCAL_CATALOG_STAR_OFF_Y);
    u[2] = rd64(r + STARCAL_CATALOG_STAR_OFF_Z);
}

static uint32_t star_hip(const starcal_catalog_t *cat, uint32_t i)
{
    return rd32(star_rec(cat, i) + STARCAL_CATALOG_STAR_OFF_HIP);
}

static uint16_t u16_at(const starcal_catalog_t *cat, uint32_t off, uint32_t i)
{
    return rd16(cat->blob + off + (size_t)i * 2u);
}

static uint32_t u32_at(const starcal_catalog_t *cat, uint32_t off, uint32_t i)
{
    return rd32(cat->blob + off + (size_t)i * 4u);
}

// Dot product of pair k, evaluated exactly as the writer sorted it (x, y, z order).
static double pair_dot(const starcal_catalog_t *cat, uint32_t k)
{
    const uint8_t *p = cat->blob + cat->off_pairs + (size_t)k * STARCAL_CATALOG_PAIR_SIZE;
    double a[3];
    double b[3];
    star_unit(cat, rd16(p), a);
    star_unit(cat, rd16(p + 2), b);
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// True if [off, off + count*elem) lies inside the payload [header, size - crc).
static int section_ok(uint32_t size, uint32_t off, uint64_t count, uint32_t elem)
{
    const uint64_t end = (uint64_t)off + count * (uint64_t)elem;
    return off >= STARCAL_CATALOG_HEADER_SIZE &&
           end <= (uint64_t)size - STARCAL_CATALOG_CRC_SIZE;
}

static int finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

// Content checks after the CRC: guarantee that no query can index outside the blob and
// that the binary searches see the order they assume.
static starcal_status_t validate_content(starcal_catalog_t *c)
{
    const uint8_t *b = c->blob;
    c->star_count = rd32(b + STARCAL_CATALOG_OFF_STAR_COUNT);
    c->epoch_jyear = rd64(b + STARCAL_CATALOG_OFF_EPOCH);
    c->mag_limit = rd64(b + STARCAL_CATALOG_OFF_MAG_LIMIT);
    c->close_radius_rad = rd64(b + STARCAL_CATALOG_OFF_CLOSE_RADIUS);
    c->max_pair_angle_rad = rd64(b + STARCAL_CATALOG_OFF_MAX_PAIR_ANGLE);
    c->close_rule = rd32(b + STARCAL_CATALOG_OFF_CLOSE_RULE);
    c->off_stars = rd32(b + STARCAL_CATALOG_OFF_STARS);
    c->off_hip_order = rd32(b + STARCAL_CATALOG_OFF_HIP_ORDER);
    c->band_count = rd32(b + STARCAL_CATALOG_OFF_BAND_COUNT);
    c->off_bands = rd32(b + STARCAL_CATALOG_OFF_BANDS);
    c->cell_count = rd32(b + STARCAL_CATALOG_OFF_CELL_COUNT);
    c->off_cell_start = rd32(b + STARCAL_CATALOG_OFF_CELL_START);
    c->off_cell_members = rd32(b + STARCAL_CATALOG_OFF_CELL_MEMBERS);
    c->pair_count = rd32(b + STARCAL_CATALOG_OFF_PAIR_COUNT);
    c->off_pairs = rd32(b + STARCAL_CATALOG_OFF_PAIRS);
    c->kvec_bins = rd32(b + STARCAL_CATALOG_OFF_KVEC_BINS);
    c->off_kvec = rd32(b + STARCAL_CATALOG_OFF_KVEC);
    c->kvec_max_bin = rd32(b + STARCAL_CATALOG_OFF_KVEC_MAX_BIN);

    for (uint32_t i = STARCAL_CATALOG_OFF_RESERVED; i < STARCAL_CATALOG_HEADER_SIZE; ++i) {
        if (b[i] != 0u) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
    }
    const uint32_t n = c->star_count;
    if (n == 0u || n > STARCAL_CATALOG_MAX_STARS || c->band_count == 0u ||
        c->band_count > STARCAL_CATALOG_MAX_BANDS || c->cell_count == 0u ||
        c->cell_count > STARCAL_CATALOG_MAX_CELLS || c->kvec_bins == 0u ||
        c->kvec_bins > STARCAL_CATALOG_MAX_KVEC_BINS ||
        c->close_rule > STARCAL_CATALOG_RULE_DROP) {
        return STARCAL_ERR_CATALOG_CORRUPT;
    }
    if (!isfinite(c->epoch_jyear) || !isfinite(c->mag_limit) ||
        !(c->close_radius_rad >= 0.0 && c->close_radius_rad < k_pi) ||
        !(c->max_pair_angle_rad > 0.0 && c->max_pair_angle_rad <= k_pi)) {
        return STARCAL_ERR_CATALOG_CORRUPT;
    }
    const uint32_t sz = c->size;
    if (!section_ok(sz, c->off_stars, n, STARCAL_CATALOG_STAR_SIZE) ||
        !section_ok(sz, c->off_hip_order, n, 2u) ||
        !section_ok(sz, c->off_bands, c->band_count, STARCAL_CATALOG_BAND_SIZE) ||
        !section_ok(sz, c->off_cell_start, (uint64_t)c->cell_count + 1u, 2u) ||
        !section_ok(sz, c->off_cell_members, n, 2u) ||
        !section_ok(sz, c->off_pairs, c->pair_count, STARCAL_CATALOG_PAIR_SIZE) ||
        !section_ok(sz, c->off_kvec, (uint64_t)c->kvec_bins + 1u, 4u)) {
        return STARCAL_ERR_CATALOG_SIZE;
    }
    for (uint32_t i = 0; i < n; ++i) {
        double u[3];
        star_unit(c, i, u);
        if (!finite3(u) || fabs(u[0] * u[0] + u[1] * u[1] + u[2] * u[2] - 1.0) > k_unit_tol) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
    }
    // HIP order: valid indices with strictly increasing HIP (binary search relies on it).
    uint32_t prev_hip = 0u;
    for (uint32_t i = 0; i < n; ++i) {
        const uint16_t s = u16_at(c, c->off_hip_order, i);
        if (s >= n) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
        const uint32_t h = star_hip(c, s);
        if (i > 0u && h <= prev_hip) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
        prev_hip = h;
    }
    // Bands tile the cells in order.
    uint32_t next_cell = 0u;
    for (uint32_t bnd = 0; bnd < c->band_count; ++bnd) {
        const uint8_t *r = b + c->off_bands + (size_t)bnd * STARCAL_CATALOG_BAND_SIZE;
        const uint32_t first = rd32(r);
        const uint32_t n_ra = rd32(r + 4);
        if (first != next_cell || n_ra == 0u || n_ra > c->cell_count - next_cell) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
        next_cell += n_ra;
    }
    if (next_cell != c->cell_count) {
        return STARCAL_ERR_CATALOG_CORRUPT;
    }
    // Cell starts monotone from 0 to N; members valid.
    if (u16_at(c, c->off_cell_start, 0u) != 0u ||
        u16_at(c, c->off_cell_start, c->cell_count) != n) {
        return STARCAL_ERR_CATALOG_CORRUPT;
    }
    for (uint32_t i = 0; i < c->cell_count; ++i) {
        if (u16_at(c, c->off_cell_start, i + 1u) < u16_at(c, c->off_cell_start, i)) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
    }
    for (uint32_t i = 0; i < n; ++i) {
        if (u16_at(c, c->off_cell_members, i) >= n) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
    }
    // Pairs a < b < N.
    for (uint32_t k = 0; k < c->pair_count; ++k) {
        const uint8_t *p = b + c->off_pairs + (size_t)k * STARCAL_CATALOG_PAIR_SIZE;
        const uint16_t pa = rd16(p);
        const uint16_t pb = rd16(p + 2);
        if (!(pa < pb && pb < n)) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
    }
    // k-vector monotone from 0 to P, bins no larger than recorded.
    if (u32_at(c, c->off_kvec, 0u) != 0u ||
        u32_at(c, c->off_kvec, c->kvec_bins) != c->pair_count) {
        return STARCAL_ERR_CATALOG_CORRUPT;
    }
    for (uint32_t k = 0; k < c->kvec_bins; ++k) {
        const uint32_t lo = u32_at(c, c->off_kvec, k);
        const uint32_t hi = u32_at(c, c->off_kvec, k + 1u);
        if (hi < lo || hi - lo > c->kvec_max_bin) {
            return STARCAL_ERR_CATALOG_CORRUPT;
        }
    }
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_init(starcal_catalog_t *cat, const uint8_t *blob, size_t len)
{
    if (cat == NULL || blob == NULL) {
        return STARCAL_ERR_NULL;
    }
    memset(cat, 0, sizeof *cat);
    if (len < (size_t)STARCAL_CATALOG_HEADER_SIZE + STARCAL_CATALOG_CRC_SIZE ||
        len > (size_t)UINT32_MAX) {
        return STARCAL_ERR_CATALOG_SIZE;
    }
    if (memcmp(blob, STARCAL_CATALOG_MAGIC, STARCAL_CATALOG_MAGIC_LEN) != 0) {
        return STARCAL_ERR_CATALOG_MAGIC;
    }
    if (rd32(blob + STARCAL_CATALOG_OFF_VERSION) != STARCAL_CATALOG_FORMAT_VERSION) {
        return STARCAL_ERR_CATALOG_VERSION;
    }
    if (rd32(blob + STARCAL_CATALOG_OFF_HEADER_SIZE) != STARCAL_CATALOG_HEADER_SIZE ||
        rd32(blob + STARCAL_CATALOG_OFF_TOTAL_SIZE) != (uint32_t)len) {
        return STARCAL_ERR_CATALOG_SIZE;
    }
    const size_t body = len - STARCAL_CATALOG_CRC_SIZE;
    if (starcal_catalog_crc32(blob, body) != rd32(blob + body)) {
        return STARCAL_ERR_CATALOG_CRC;
    }
    starcal_catalog_t tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.blob = blob;
    tmp.size = (uint32_t)len;
    const starcal_status_t st = validate_content(&tmp);
    if (st != STARCAL_OK) {
        return st;
    }
    tmp.valid = CAT_VALID;
    *cat = tmp;
    return STARCAL_OK;
}

static starcal_status_t check_cat(const starcal_catalog_t *cat)
{
    if (cat == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (cat->valid != CAT_VALID || cat->blob == NULL) {
        return STARCAL_ERR_NOT_INIT;
    }
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_info(const starcal_catalog_t *cat, starcal_catalog_info_t *info)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (info == NULL) {
        return STARCAL_ERR_NULL;
    }
    info->star_count = cat->star_count;
    info->pair_count = cat->pair_count;
    info->cell_count = cat->cell_count;
    info->kvec_bins = cat->kvec_bins;
    info->close_rule = cat->close_rule;
    info->epoch_jyear = cat->epoch_jyear;
    info->mag_limit = cat->mag_limit;
    info->close_radius_rad = cat->close_radius_rad;
    info->max_pair_angle_rad = cat->max_pair_angle_rad;
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_star(const starcal_catalog_t *cat, uint16_t index,
                                      starcal_catalog_star_t *star)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (star == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (index >= cat->star_count) {
        return STARCAL_ERR_RANGE;
    }
    const uint8_t *r = star_rec(cat, index);
    star_unit(cat, index, star->u_i);
    star->hip = rd32(r + STARCAL_CATALOG_STAR_OFF_HIP);
    star->mag = (float)(int16_t)rd16(r + STARCAL_CATALOG_STAR_OFF_MAG) * 0.001f;
    star->flags = rd16(r + STARCAL_CATALOG_STAR_OFF_FLAGS);
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_unit(const starcal_catalog_t *cat, uint16_t index,
                                      double u_i[3])
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (u_i == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (index >= cat->star_count) {
        return STARCAL_ERR_RANGE;
    }
    star_unit(cat, index, u_i);
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_find_hip(const starcal_catalog_t *cat, uint32_t hip,
                                          uint16_t *index)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (index == NULL) {
        return STARCAL_ERR_NULL;
    }
    // Binary search over the HIP order (strictly increasing, checked at init):
    // at most 17 iterations for N <= 65535.
    uint32_t lo = 0u;
    uint32_t hi = cat->star_count;
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2u;
        const uint16_t s = u16_at(cat, cat->off_hip_order, mid);
        const uint32_t h = star_hip(cat, s);
        if (h == hip) {
            *index = s;
            return STARCAL_OK;
        }
        if (h < hip) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return STARCAL_ERR_CATALOG_NOT_FOUND;
}

static int32_t floor_to_i32(double x, int32_t lo, int32_t hi)
{
    const double f = floor(x);
    if (f < (double)lo) {
        return lo;
    }
    if (f > (double)hi) {
        return hi;
    }
    return (int32_t)f;
}

starcal_status_t starcal_catalog_cone(const starcal_catalog_t *cat, const double u_i[3],
                                      double radius_rad, uint16_t *out, size_t capacity,
                                      size_t *n_found)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (u_i == NULL || n_found == NULL || (out == NULL && capacity > 0u)) {
        return STARCAL_ERR_NULL;
    }
    *n_found = 0u;
    if (!finite3(u_i) || !isfinite(radius_rad)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (radius_rad < 0.0 || radius_rad > k_pi) {
        return STARCAL_ERR_RANGE;
    }
    const double norm = sqrt(u_i[0] * u_i[0] + u_i[1] * u_i[1] + u_i[2] * u_i[2]);
    if (!(norm > 0.0)) {
        return STARCAL_ERR_MATH_DEGENERATE;
    }
    const double d[3] = {u_i[0] / norm, u_i[1] / norm, u_i[2] / norm};
    const double cos_r = cos(radius_rad);
    const double dec0 = atan2(d[2], sqrt(d[0] * d[0] + d[1] * d[1]));
    double ra0 = atan2(d[1], d[0]);
    if (ra0 < 0.0) {
        ra0 += 2.0 * k_pi;
    }
    // Cone bounds in (RA, Dec): Dec within dec0 +- r; if no pole is inside, RA within
    // ra0 +- asin(sin r / cos dec0), the exact RA half-width of a small circle.
    const double band_h = k_pi / (double)cat->band_count;
    const double dec_lo = dec0 - radius_rad - k_cell_margin_rad;
    const double dec_hi = dec0 + radius_rad + k_cell_margin_rad;
    const int full_ra = dec_hi >= 0.5 * k_pi || dec_lo <= -0.5 * k_pi;
    double half_ra = 0.0;
    if (!full_ra) {
        const double s = sin(radius_rad) / cos(dec0);
        half_ra = (s >= 1.0 ? 0.5 * k_pi : asin(s)) + k_cell_margin_rad;
    }
    const int32_t last_band = (int32_t)cat->band_count - 1;
    const int32_t b_lo = floor_to_i32((dec_lo + 0.5 * k_pi) / band_h, 0, last_band);
    const int32_t b_hi = floor_to_i32((dec_hi + 0.5 * k_pi) / band_h, 0, last_band);
    size_t found = 0u;
    for (int32_t bnd = b_lo; bnd <= b_hi; ++bnd) {
        const uint8_t *r = cat->blob + cat->off_bands + (size_t)bnd * STARCAL_CATALOG_BAND_SIZE;
        const uint32_t first_cell = rd32(r);
        const int32_t n_ra = (int32_t)rd32(r + 4);
        int32_t k_lo = 0;
        int32_t k_hi = n_ra - 1;
        if (!full_ra) {
            const double w = 2.0 * k_pi / (double)n_ra;
            k_lo = floor_to_i32((ra0 - half_ra) / w, -n_ra, 2 * n_ra);
            k_hi = floor_to_i32((ra0 + half_ra) / w, -n_ra, 2 * n_ra);
            if (k_hi - k_lo + 1 >= n_ra) {
                k_lo = 0;
                k_hi = n_ra - 1;
            }
        }
        for (int32_t k = k_lo; k <= k_hi; ++k) {
            const int32_t kk = ((k % n_ra) + n_ra) % n_ra;
            const uint32_t cell = first_cell + (uint32_t)kk;
            const uint32_t s0 = u16_at(cat, cat->off_cell_start, cell);
            const uint32_t s1 = u16_at(cat, cat->off_cell_start, cell + 1u);
            for (uint32_t m = s0; m < s1; ++m) {
                const uint16_t s = u16_at(cat, cat->off_cell_members, m);
                double u[3];
                star_unit(cat, s, u);
                if (u[0] * d[0] + u[1] * d[1] + u[2] * d[2] >= cos_r) {
                    if (found < capacity) {
                        out[found] = s;
                    }
                    ++found;
                }
            }
        }
    }
    *n_found = found;
    return found > capacity ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}

// First index in [lo, hi) whose dot satisfies the predicate (dot <= c if le, else
// dot < c); the pairs' dots are non-increasing, so the predicate is monotone. hi if none.
static uint32_t first_dot_below(const starcal_catalog_t *cat, uint32_t lo, uint32_t hi,
                                double c, int le)
{
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2u;
        const double dp = pair_dot(cat, mid);
        const int below = le ? (dp <= c) : (dp < c);
        if (below) {
            hi = mid;
        } else {
            lo = mid + 1u;
        }
    }
    return lo;
}

// Index of the first pair whose angle is >= theta (le = 1) or > theta (le = 0), using the
// k-vector to narrow the search to the bins around theta (one bin either side covers
// any rounding of acos in the writer).
static uint32_t kvec_bound(const starcal_catalog_t *cat, double theta, int le)
{
    const double w = cat->max_pair_angle_rad / (double)cat->kvec_bins;
    const int32_t kb = floor_to_i32(theta / w, 0, (int32_t)cat->kvec_bins - 1);
    const uint32_t b = (uint32_t)kb;
    const uint32_t lo_bin = b > 0u ? b - 1u : 0u;
    const uint32_t hi_bin = b + 2u < cat->kvec_bins ? b + 2u : cat->kvec_bins;
    const uint32_t lo = u32_at(cat, cat->off_kvec, lo_bin);
    const uint32_t hi = u32_at(cat, cat->off_kvec, hi_bin);
    return first_dot_below(cat, lo, hi, cos(theta), le);
}

starcal_status_t starcal_catalog_pair_range(const starcal_catalog_t *cat, double min_rad,
                                            double max_rad, uint32_t *first, uint32_t *count)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (first == NULL || count == NULL) {
        return STARCAL_ERR_NULL;
    }
    *first = 0u;
    *count = 0u;
    if (!isfinite(min_rad) || !isfinite(max_rad)) {
        return STARCAL_ERR_NONFINITE;
    }
    if (min_rad < 0.0 || max_rad < min_rad || max_rad > k_pi) {
        return STARCAL_ERR_RANGE;
    }
    if (min_rad > cat->max_pair_angle_rad || cat->pair_count == 0u) {
        return STARCAL_OK;
    }
    // first: angle >= min  <=>  dot <= cos(min); end: first with angle > max <=> dot < cos(max).
    const uint32_t lo = min_rad > 0.0 ? kvec_bound(cat, min_rad, 1) : 0u;
    const uint32_t hi = max_rad >= cat->max_pair_angle_rad ? cat->pair_count
                                                           : kvec_bound(cat, max_rad, 0);
    *first = lo;
    *count = hi > lo ? hi - lo : 0u;
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_pair(const starcal_catalog_t *cat, uint32_t k,
                                      starcal_catalog_pair_t *pair, double *cos_angle)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (pair == NULL) {
        return STARCAL_ERR_NULL;
    }
    if (k >= cat->pair_count) {
        return STARCAL_ERR_RANGE;
    }
    const uint8_t *p = cat->blob + cat->off_pairs + (size_t)k * STARCAL_CATALOG_PAIR_SIZE;
    pair->a = rd16(p);
    pair->b = rd16(p + 2);
    if (cos_angle != NULL) {
        *cos_angle = pair_dot(cat, k);
    }
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_pairs(const starcal_catalog_t *cat, double min_rad,
                                       double max_rad, starcal_catalog_pair_t *out,
                                       size_t capacity, size_t *n_found)
{
    if (n_found == NULL || (out == NULL && capacity > 0u)) {
        return check_cat(cat) != STARCAL_OK ? check_cat(cat) : STARCAL_ERR_NULL;
    }
    *n_found = 0u;
    uint32_t first = 0u;
    uint32_t count = 0u;
    const starcal_status_t st = starcal_catalog_pair_range(cat, min_rad, max_rad, &first, &count);
    if (st != STARCAL_OK) {
        return st;
    }
    const size_t n_copy = count < capacity ? count : capacity;
    for (size_t i = 0; i < n_copy; ++i) {
        const uint8_t *p =
            cat->blob + cat->off_pairs + ((size_t)first + i) * STARCAL_CATALOG_PAIR_SIZE;
        out[i].a = rd16(p);
        out[i].b = rd16(p + 2);
    }
    *n_found = count;
    return count > capacity ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}
