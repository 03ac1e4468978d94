// Onboard star catalogue: validation and in-place reading of the blob described in
// starcal_catalog_format.h; star lookup, cone search (sky cells), pair search (k-vector).
#include "le_bytes.h"
#include "starcal_catalog.h"
#include "starcal_math.h"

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
    return starcal_le16(p);
}

static uint32_t rd32(const uint8_t *p)
{
    return starcal_le32(p);
}

static double rd64(const uint8_t *p)
{
    return starcal_le64_double(p);
}

// ---- CRC-32 ----------------------------------------------------------------------------

uint32_t starcal_catalog_crc32(const uint8_t *data, size_t len)
{
    // Reflected CRC-32 (IEEE 802.3), one byte per step with a 256-entry table (Sarwate,
    // Comm. ACM 31(8), 1988): T[i] is the register after shifting byte i through 8 steps
    // of polynomial 0xEDB88320.
    static const uint32_t k_tab[256] = {
        0x00000000u, 0x77073096u, 0xEE0E612Cu, 0x990951BAu, 0x076DC419u, 0x706AF48Fu,
        0xE963A535u, 0x9E6495A3u, 0x0EDB8832u, 0x79DCB8A4u, 0xE0D5E91Eu, 0x97D2D988u,
        0x09B64C2Bu, 0x7EB17CBDu, 0xE7B82D07u, 0x90BF1D91u, 0x1DB71064u, 0x6AB020F2u,
        0xF3B97148u, 0x84BE41DEu, 0x1ADAD47Du, 0x6DDDE4EBu, 0xF4D4B551u, 0x83D385C7u,
        0x136C9856u, 0x646BA8C0u, 0xFD62F97Au, 0x8A65C9ECu, 0x14015C4Fu, 0x63066CD9u,
        0xFA0F3D63u, 0x8D080DF5u, 0x3B6E20C8u, 0x4C69105Eu, 0xD56041E4u, 0xA2677172u,
        0x3C03E4D1u, 0x4B04D447u, 0xD20D85FDu, 0xA50AB56Bu, 0x35B5A8FAu, 0x42B2986Cu,
        0xDBBBC9D6u, 0xACBCF940u, 0x32D86CE3u, 0x45DF5C75u, 0xDCD60DCFu, 0xABD13D59u,
        0x26D930ACu, 0x51DE003Au, 0xC8D75180u, 0xBFD06116u, 0x21B4F4B5u, 0x56B3C423u,
        0xCFBA9599u, 0xB8BDA50Fu, 0x2802B89Eu, 0x5F058808u, 0xC60CD9B2u, 0xB10BE924u,
        0x2F6F7C87u, 0x58684C11u, 0xC1611DABu, 0xB6662D3Du, 0x76DC4190u, 0x01DB7106u,
        0x98D220BCu, 0xEFD5102Au, 0x71B18589u, 0x06B6B51Fu, 0x9FBFE4A5u, 0xE8B8D433u,
        0x7807C9A2u, 0x0F00F934u, 0x9609A88Eu, 0xE10E9818u, 0x7F6A0DBBu, 0x086D3D2Du,
        0x91646C97u, 0xE6635C01u, 0x6B6B51F4u, 0x1C6C6162u, 0x856530D8u, 0xF262004Eu,
        0x6C0695EDu, 0x1B01A57Bu, 0x8208F4C1u, 0xF50FC457u, 0x65B0D9C6u, 0x12B7E950u,
        0x8BBEB8EAu, 0xFCB9887Cu, 0x62DD1DDFu, 0x15DA2D49u, 0x8CD37CF3u, 0xFBD44C65u,
        0x4DB26158u, 0x3AB551CEu, 0xA3BC0074u, 0xD4BB30E2u, 0x4ADFA541u, 0x3DD895D7u,
        0xA4D1C46Du, 0xD3D6F4FBu, 0x4369E96Au, 0x346ED9FCu, 0xAD678846u, 0xDA60B8D0u,
        0x44042D73u, 0x33031DE5u, 0xAA0A4C5Fu, 0xDD0D7CC9u, 0x5005713Cu, 0x270241AAu,
        0xBE0B1010u, 0xC90C2086u, 0x5768B525u, 0x206F85B3u, 0xB966D409u, 0xCE61E49Fu,
        0x5EDEF90Eu, 0x29D9C998u, 0xB0D09822u, 0xC7D7A8B4u, 0x59B33D17u, 0x2EB40D81u,
        0xB7BD5C3Bu, 0xC0BA6CADu, 0xEDB88320u, 0x9ABFB3B6u, 0x03B6E20Cu, 0x74B1D29Au,
        0xEAD54739u, 0x9DD277AFu, 0x04DB2615u, 0x73DC1683u, 0xE3630B12u, 0x94643B84u,
        0x0D6D6A3Eu, 0x7A6A5AA8u, 0xE40ECF0Bu, 0x9309FF9Du, 0x0A00AE27u, 0x7D079EB1u,
        0xF00F9344u, 0x8708A3D2u, 0x1E01F268u, 0x6906C2FEu, 0xF762575Du, 0x806567CBu,
        0x196C3671u, 0x6E6B06E7u, 0xFED41B76u, 0x89D32BE0u, 0x10DA7A5Au, 0x67DD4ACCu,
        0xF9B9DF6Fu, 0x8EBEEFF9u, 0x17B7BE43u, 0x60B08ED5u, 0xD6D6A3E8u, 0xA1D1937Eu,
        0x38D8C2C4u, 0x4FDFF252u, 0xD1BB67F1u, 0xA6BC5767u, 0x3FB506DDu, 0x48B2364Bu,
        0xD80D2BDAu, 0xAF0A1B4Cu, 0x36034AF6u, 0x41047A60u, 0xDF60EFC3u, 0xA867DF55u,
        0x316E8EEFu, 0x4669BE79u, 0xCB61B38Cu, 0xBC66831Au, 0x256FD2A0u, 0x5268E236u,
        0xCC0C7795u, 0xBB0B4703u, 0x220216B9u, 0x5505262Fu, 0xC5BA3BBEu, 0xB2BD0B28u,
        0x2BB45A92u, 0x5CB36A04u, 0xC2D7FFA7u, 0xB5D0CF31u, 0x2CD99E8Bu, 0x5BDEAE1Du,
        0x9B64C2B0u, 0xEC63F226u, 0x756AA39Cu, 0x026D930Au, 0x9C0906A9u, 0xEB0E363Fu,
        0x72076785u, 0x05005713u, 0x95BF4A82u, 0xE2B87A14u, 0x7BB12BAEu, 0x0CB61B38u,
        0x92D28E9Bu, 0xE5D5BE0Du, 0x7CDCEFB7u, 0x0BDBDF21u, 0x86D3D2D4u, 0xF1D4E242u,
        0x68DDB3F8u, 0x1FDA836Eu, 0x81BE16CDu, 0xF6B9265Bu, 0x6FB077E1u, 0x18B74777u,
        0x88085AE6u, 0xFF0F6A70u, 0x66063BCAu, 0x11010B5Cu, 0x8F659EFFu, 0xF862AE69u,
        0x616BFFD3u, 0x166CCF45u, 0xA00AE278u, 0xD70DD2EEu, 0x4E048354u, 0x3903B3C2u,
        0xA7672661u, 0xD06016F7u, 0x4969474Du, 0x3E6E77DBu, 0xAED16A4Au, 0xD9D65ADCu,
        0x40DF0B66u, 0x37D83BF0u, 0xA9BCAE53u, 0xDEBB9EC5u, 0x47B2CF7Fu, 0x30B5FFE9u,
        0xBDBDF21Cu, 0xCABAC28Au, 0x53B39330u, 0x24B4A3A6u, 0xBAD03605u, 0xCDD70693u,
        0x54DE5729u, 0x23D967BFu, 0xB3667A2Eu, 0xC4614AB8u, 0x5D681B02u, 0x2A6F2B94u,
        0xB40BBE37u, 0xC30C8EA1u, 0x5A05DF1Bu, 0x2D02EF8Du};
    uint32_t crc = 0xFFFFFFFFu;
    if (data == NULL) {
        return 0u;
    }
    for (size_t i = 0; i < len; ++i) {
        crc = (crc >> 8) ^ k_tab[(crc ^ data[i]) & 0xFFu];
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
    const double cos_r = starcal_cos(radius_rad);
    const double dec0 = starcal_atan2(d[2], sqrt(d[0] * d[0] + d[1] * d[1]));
    double ra0 = starcal_atan2(d[1], d[0]);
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
        const double s = starcal_sin(radius_rad) / starcal_cos(dec0);
        half_ra = (s >= 1.0 ? 0.5 * k_pi : starcal_asin(s)) + k_cell_margin_rad;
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
    return first_dot_below(cat, lo, hi, starcal_cos(theta), le);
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

starcal_status_t starcal_catalog_star_view(const starcal_catalog_t *cat, const uint8_t **units,
                                          size_t *stride)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (units == NULL || stride == NULL) {
        return STARCAL_ERR_NULL;
    }
    *units = cat->blob + cat->off_stars + STARCAL_CATALOG_STAR_OFF_X;
    *stride = STARCAL_CATALOG_STAR_SIZE;
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_mag_view(const starcal_catalog_t *cat, const uint8_t **mags,
                                         size_t *stride)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (mags == NULL || stride == NULL) {
        return STARCAL_ERR_NULL;
    }
    *mags = cat->blob + cat->off_stars + STARCAL_CATALOG_STAR_OFF_MAG;
    *stride = STARCAL_CATALOG_STAR_SIZE;
    return STARCAL_OK;
}

starcal_status_t starcal_catalog_pair_block(const starcal_catalog_t *cat, uint32_t first,
                                           uint32_t n, starcal_catalog_pair_t *out)
{
    const starcal_status_t st = check_cat(cat);
    if (st != STARCAL_OK) {
        return st;
    }
    if (out == NULL && n > 0u) {
        return STARCAL_ERR_NULL;
    }
    if (first > cat->pair_count || n > cat->pair_count - first) {
        return STARCAL_ERR_RANGE;
    }
    const uint8_t *p = cat->blob + cat->off_pairs + (size_t)first * STARCAL_CATALOG_PAIR_SIZE;
    for (uint32_t i = 0; i < n; ++i, p += STARCAL_CATALOG_PAIR_SIZE) {
        out[i].a = rd16(p);
        out[i].b = rd16(p + 2);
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
    const uint32_t n_copy = count < capacity ? count : (uint32_t)capacity;
    const starcal_status_t sb = starcal_catalog_pair_block(cat, first, n_copy, out);
    if (sb != STARCAL_OK) {
        return sb;
    }
    *n_found = count;
    return count > capacity ? STARCAL_ERR_CAPACITY : STARCAL_OK;
}
