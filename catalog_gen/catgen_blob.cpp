// Catalogue blob writer (layout owned by lib/include/starcal_catalog_format.h), C-source
// and CSV forms, sensor.json options, and the per-user catalogue cache.
#include "catgen.h"

#include "starcal_config.h"

#include <algorithm>
#include <cerrno>
#include <iterator>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

extern "C" {
#include "starcal_catalog.h"
}

namespace starcal_catgen {

namespace {

constexpr double kPi = 3.14159265358979323846;

class Writer {
public:
    explicit Writer(std::vector<uint8_t> &buf) : b_(buf) {}
    void u16(std::size_t off, uint16_t v)
    {
        b_[off] = static_cast<uint8_t>(v & 0xFFu);
        b_[off + 1] = static_cast<uint8_t>(v >> 8);
    }
    void u32(std::size_t off, uint32_t v)
    {
        for (int i = 0; i < 4; ++i) {
            b_[off + static_cast<std::size_t>(i)] = static_cast<uint8_t>((v >> (8 * i)) & 0xFFu);
        }
    }
    void f64(std::size_t off, double d)
    {
        uint64_t bits = 0;
        std::memcpy(&bits, &d, sizeof bits);
        u32(off, static_cast<uint32_t>(bits & 0xFFFFFFFFu));
        u32(off + 4, static_cast<uint32_t>(bits >> 32));
    }

private:
    std::vector<uint8_t> &b_;
};

struct PairRec {
    uint16_t a, b;
    double dot;
};

double dot_xyz(const Vec3 &a, const Vec3 &b)
{
    // Same evaluation order as lib/src/catalog.c (x, y, z; no FMA: -ffp-contract=off).
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

uint32_t to_u32(std::size_t v)
{
    if (v > 0xFFFFFFFFu) {
        throw std::invalid_argument("catalogue blob larger than 4 GiB");
    }
    return static_cast<uint32_t>(v);
}

std::string hex64(uint64_t v)
{
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
    return buf;
}

uint64_t fnv1a(const std::string &s)
{
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

bool same_options(const Options &a, const Options &b)
{
    return a.epoch_jyear == b.epoch_jyear && a.mag_limit == b.mag_limit &&
           std::max(a.mag_limit, a.companion_mag_limit) ==
               std::max(b.mag_limit, b.companion_mag_limit) &&
           a.sensor.width_px == b.sensor.width_px && a.sensor.height_px == b.sensor.height_px &&
           a.sensor.pitch_u_mm == b.sensor.pitch_u_mm &&
           a.sensor.pitch_v_mm == b.sensor.pitch_v_mm && a.sensor.f_mm == b.sensor.f_mm &&
           a.close_px == b.close_px && a.rule == b.rule &&
           max_pair_angle_rad(a) == max_pair_angle_rad(b) && a.cell_deg == b.cell_deg &&
           a.kvec_bins == b.kvec_bins;
}

std::string options_key(const Options &o)
{
    std::ostringstream os;
    os << std::setprecision(17) << "fmt=" << STARCAL_CATALOG_FORMAT_VERSION
       << ";epoch=" << o.epoch_jyear << ";mag=" << o.mag_limit
       << ";comp=" << std::max(o.mag_limit, o.companion_mag_limit) << ";w=" << o.sensor.width_px
       << ";h=" << o.sensor.height_px << ";pu=" << o.sensor.pitch_u_mm
       << ";pv=" << o.sensor.pitch_v_mm << ";f=" << o.sensor.f_mm << ";close=" << o.close_px
       << ";rule=" << close_rule_name(o.rule) << ";pair=" << max_pair_angle_rad(o)
       << ";cell=" << o.cell_deg << ";kvec=" << o.kvec_bins;
    return os.str();
}

bool blob_valid(const std::string &path)
{
    try {
        const std::vector<uint8_t> b = read_file(path);
        starcal_catalog_t cat;
        return starcal_catalog_init(&cat, b.data(), b.size()) == STARCAL_OK;
    } catch (const std::exception &) {
        return false;
    }
}

void make_dirs(const std::string &dir)
{
    std::string cur;
    std::stringstream ss(dir);
    std::string part;
    if (!dir.empty() && dir[0] == '/') {
        cur = "/";
    }
    while (std::getline(ss, part, '/')) {
        if (part.empty()) {
            continue;
        }
        cur += part + "/";
        if (::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
            throw std::runtime_error(cur + ": cannot create directory");
        }
    }
}

}  // namespace

double close_radius_rad(const Options &o)
{
    return pixels_to_rad(o.sensor, o.close_px);
}

double max_pair_angle_rad(const Options &o)
{
    return o.max_pair_angle_rad > 0.0 ? o.max_pair_angle_rad : field_width_rad(o.sensor);
}

std::vector<uint8_t> encode_blob(const std::vector<SkyEntry> &entries, const Options &o,
                                 BlobSizes *sizes)
{
    const std::size_t n = entries.size();
    if (n == 0 || n > STARCAL_CATALOG_MAX_STARS) {
        throw std::invalid_argument("catalogue must hold 1..65535 stars, has " +
                                    std::to_string(n));
    }
    const double max_pair = max_pair_angle_rad(o);
    if (!(max_pair > 0.0 && max_pair <= kPi)) {
        throw std::invalid_argument("maximum pair angle must be in (0, 180] deg");
    }
    if (!(o.cell_deg >= 0.05 && o.cell_deg <= 90.0)) {
        throw std::invalid_argument("cell size must be in [0.05, 90] deg");
    }
    // Sky cells: equal-height declination bands, each cut into RA cells about as wide.
    const int band_count = std::max(1, static_cast<int>(std::lround(180.0 / o.cell_deg)));
    const double band_h = kPi / band_count;
    std::vector<uint32_t> band_first(static_cast<std::size_t>(band_count));
    std::vector<uint32_t> band_nra(static_cast<std::size_t>(band_count));
    uint32_t cell_count = 0;
    for (int b = 0; b < band_count; ++b) {
        const double dec_c = -0.5 * kPi + (b + 0.5) * band_h;
        const long nra = std::max(1L, std::lround(2.0 * kPi * std::cos(dec_c) / band_h));
        band_first[static_cast<std::size_t>(b)] = cell_count;
        band_nra[static_cast<std::size_t>(b)] = static_cast<uint32_t>(nra);
        cell_count += static_cast<uint32_t>(nra);
    }
    std::vector<std::vector<uint16_t>> cells(cell_count);
    for (std::size_t i = 0; i < n; ++i) {
        double ra = 0, dec = 0;
        unit_to_radec(entries[i].u, ra, dec);
        const int b = std::min(band_count - 1,
                               std::max(0, static_cast<int>(std::floor((dec + 0.5 * kPi) / band_h))));
        const uint32_t nra = band_nra[static_cast<std::size_t>(b)];
        const double w = 2.0 * kPi / nra;
        const uint32_t k = std::min(nra - 1, static_cast<uint32_t>(std::max(0.0, std::floor(ra / w))));
        cells[band_first[static_cast<std::size_t>(b)] + k].push_back(static_cast<uint16_t>(i));
    }
    // Pairs within the maximum angle: sweep in z (|dz| <= angle).
    const double cos_max = std::cos(max_pair);
    std::vector<std::size_t> by_z(n);
    for (std::size_t i = 0; i < n; ++i) {
        by_z[i] = i;
    }
    std::sort(by_z.begin(), by_z.end(),
              [&entries](std::size_t a, std::size_t b) { return entries[a].u[2] < entries[b].u[2]; });
    std::vector<PairRec> pairs;
    for (std::size_t x = 0; x < n; ++x) {
        for (std::size_t y = x + 1; y < n; ++y) {
            const std::size_t i = by_z[x], j = by_z[y];
            if (entries[j].u[2] - entries[i].u[2] > max_pair) {
                break;
            }
            const std::size_t a = std::min(i, j), b = std::max(i, j);
            const double d = dot_xyz(entries[a].u, entries[b].u);
            if (d >= cos_max) {
                pairs.push_back({static_cast<uint16_t>(a), static_cast<uint16_t>(b), d});
            }
        }
    }
    std::sort(pairs.begin(), pairs.end(), [](const PairRec &p, const PairRec &q) {
        if (p.dot != q.dot) {
            return p.dot > q.dot;
        }
        if (p.a != q.a) {
            return p.a < q.a;
        }
        return p.b < q.b;
    });
    const std::size_t p_count = pairs.size();
    std::size_t bins = o.kvec_bins > 0 ? static_cast<std::size_t>(o.kvec_bins)
                                       : std::max<std::size_t>(16, (p_count + 31) / 32);
    bins = std::min<std::size_t>(bins, STARCAL_CATALOG_MAX_KVEC_BINS);
    std::vector<uint32_t> kvec(bins + 1, 0);
    {
        const double w = max_pair / static_cast<double>(bins);
        std::size_t idx = 0;
        for (std::size_t k = 0; k <= bins; ++k) {
            const double edge = static_cast<double>(k) * w;
            while (idx < p_count &&
                   (k == bins || std::acos(std::min(1.0, std::max(-1.0, pairs[idx].dot))) < edge)) {
                ++idx;
            }
            kvec[k] = to_u32(idx);
        }
    }
    uint32_t max_bin = 0;
    for (std::size_t k = 0; k < bins; ++k) {
        max_bin = std::max(max_bin, kvec[k + 1] - kvec[k]);
    }
    // Layout.
    BlobSizes sz;
    sz.header = STARCAL_CATALOG_HEADER_SIZE;
    const std::size_t off_stars = sz.header;
    sz.stars = n * STARCAL_CATALOG_STAR_SIZE;
    const std::size_t off_hip = off_stars + sz.stars;
    sz.hip_order = n * 2;
    const std::size_t off_bands = off_hip + sz.hip_order;
    const std::size_t off_cell_start = off_bands + static_cast<std::size_t>(band_count) * STARCAL_CATALOG_BAND_SIZE;
    const std::size_t off_members = off_cell_start + (cell_count + 1u) * 2u;
    const std::size_t off_pairs = off_members + n * 2;
    sz.cells = off_pairs - off_bands;
    sz.pairs = p_count * STARCAL_CATALOG_PAIR_SIZE;
    const std::size_t off_kvec = off_pairs + sz.pairs;
    sz.kvec = (bins + 1) * 4;
    sz.crc = STARCAL_CATALOG_CRC_SIZE;
    sz.total = off_kvec + sz.kvec + sz.crc;
    sz.star_count = n;
    sz.pair_count = p_count;
    sz.cell_count = cell_count;
    sz.kvec_bins = bins;

    std::vector<uint8_t> blob(sz.total, 0);
    Writer w(blob);
    std::memcpy(blob.data(), STARCAL_CATALOG_MAGIC, STARCAL_CATALOG_MAGIC_LEN);
    w.u32(STARCAL_CATALOG_OFF_VERSION, STARCAL_CATALOG_FORMAT_VERSION);
    w.u32(STARCAL_CATALOG_OFF_HEADER_SIZE, STARCAL_CATALOG_HEADER_SIZE);
    w.u32(STARCAL_CATALOG_OFF_TOTAL_SIZE, to_u32(sz.total));
    w.u32(STARCAL_CATALOG_OFF_STAR_COUNT, to_u32(n));
    w.f64(STARCAL_CATALOG_OFF_EPOCH, o.epoch_jyear);
    w.f64(STARCAL_CATALOG_OFF_MAG_LIMIT, o.mag_limit);
    w.f64(STARCAL_CATALOG_OFF_CLOSE_RADIUS, close_radius_rad(o));
    w.f64(STARCAL_CATALOG_OFF_MAX_PAIR_ANGLE, max_pair);
    const uint32_t rule = o.rule == CloseRule::merge  ? STARCAL_CATALOG_RULE_MERGE
                          : o.rule == CloseRule::drop ? STARCAL_CATALOG_RULE_DROP
                                                      : STARCAL_CATALOG_RULE_KEEP;
    w.u32(STARCAL_CATALOG_OFF_CLOSE_RULE, rule);
    w.u32(STARCAL_CATALOG_OFF_STARS, to_u32(off_stars));
    w.u32(STARCAL_CATALOG_OFF_HIP_ORDER, to_u32(off_hip));
    w.u32(STARCAL_CATALOG_OFF_BAND_COUNT, static_cast<uint32_t>(band_count));
    w.u32(STARCAL_CATALOG_OFF_BANDS, to_u32(off_bands));
    w.u32(STARCAL_CATALOG_OFF_CELL_COUNT, cell_count);
    w.u32(STARCAL_CATALOG_OFF_CELL_START, to_u32(off_cell_start));
    w.u32(STARCAL_CATALOG_OFF_CELL_MEMBERS, to_u32(off_members));
    w.u32(STARCAL_CATALOG_OFF_PAIR_COUNT, to_u32(p_count));
    w.u32(STARCAL_CATALOG_OFF_PAIRS, to_u32(off_pairs));
    w.u32(STARCAL_CATALOG_OFF_KVEC_BINS, to_u32(bins));
    w.u32(STARCAL_CATALOG_OFF_KVEC, to_u32(off_kvec));
    w.u32(STARCAL_CATALOG_OFF_KVEC_MAX_BIN, max_bin);
    for (std::size_t i = 0; i < n; ++i) {
        const SkyEntry &e = entries[i];
        const std::size_t r = off_stars + i * STARCAL_CATALOG_STAR_SIZE;
        w.f64(r + STARCAL_CATALOG_STAR_OFF_X, e.u[0]);
        w.f64(r + STARCAL_CATALOG_STAR_OFF_Y, e.u[1]);
        w.f64(r + STARCAL_CATALOG_STAR_OFF_Z, e.u[2]);
        w.u32(r + STARCAL_CATALOG_STAR_OFF_HIP, e.hip);
        const long mm = std::lround(e.mag * 1000.0);
        if (mm < -32768 || mm > 32767) {
            throw std::invalid_argument("magnitude out of the i16 milli-mag range");
        }
        w.u16(r + STARCAL_CATALOG_STAR_OFF_MAG, static_cast<uint16_t>(static_cast<int16_t>(mm)));
        w.u16(r + STARCAL_CATALOG_STAR_OFF_FLAGS, e.flags);
    }
    std::vector<uint16_t> hip_order(n);
    for (std::size_t i = 0; i < n; ++i) {
        hip_order[i] = static_cast<uint16_t>(i);
    }
    std::sort(hip_order.begin(), hip_order.end(),
              [&entries](uint16_t a, uint16_t b) { return entries[a].hip < entries[b].hip; });
    for (std::size_t i = 0; i < n; ++i) {
        if (i > 0 && entries[hip_order[i]].hip == entries[hip_order[i - 1]].hip) {
            throw std::invalid_argument("duplicate HIP " + std::to_string(entries[hip_order[i]].hip));
        }
        w.u16(off_hip + 2 * i, hip_order[i]);
    }
    for (int b = 0; b < band_count; ++b) {
        const std::size_t r = off_bands + static_cast<std::size_t>(b) * STARCAL_CATALOG_BAND_SIZE;
        w.u32(r, band_first[static_cast<std::size_t>(b)]);
        w.u32(r + 4, band_nra[static_cast<std::size_t>(b)]);
    }
    std::size_t m = 0;
    for (uint32_t c = 0; c < cell_count; ++c) {
        w.u16(off_cell_start + 2u * c, static_cast<uint16_t>(m));
        for (uint16_t s : cells[c]) {
            w.u16(off_members + 2 * m, s);
            ++m;
        }
    }
    w.u16(off_cell_start + 2u * cell_count, static_cast<uint16_t>(m));
    for (std::size_t k = 0; k < p_count; ++k) {
        w.u16(off_pairs + 4 * k, pairs[k].a);
        w.u16(off_pairs + 4 * k + 2, pairs[k].b);
    }
    for (std::size_t k = 0; k <= bins; ++k) {
        w.u32(off_kvec + 4 * k, kvec[k]);
    }
    const std::size_t body = sz.total - STARCAL_CATALOG_CRC_SIZE;
    w.u32(body, starcal_catalog_crc32(blob.data(), body));
    if (sizes != nullptr) {
        *sizes = sz;
    }
    return blob;
}

Catalog build_catalog(const std::vector<Hip2Star> &stars, const Options &o)
{
    if (!std::isfinite(o.epoch_jyear) || !std::isfinite(o.mag_limit) ||
        !(o.close_px >= 0.0) || !(o.sensor.f_mm > 0.0) || !(o.sensor.pitch_u_mm > 0.0) ||
        !(o.sensor.pitch_v_mm > 0.0) || o.sensor.width_px <= 0 || o.sensor.height_px <= 0) {
        throw std::invalid_argument("catalogue options out of range");
    }
    Catalog c;
    c.entries = build_star_list(stars, o.epoch_jyear, o.mag_limit, close_radius_rad(o), o.rule,
                                o.companion_mag_limit);
    c.blob = encode_blob(c.entries, o, &c.sizes);
    return c;
}

Catalog build_catalog(const Options &o)
{
    const std::string path = o.hip2_path.empty() ? find_hip2_dat() : o.hip2_path;
    return build_catalog(read_hip2(path), o);
}

std::string blob_to_c_source(const std::vector<uint8_t> &blob, const std::string &symbol)
{
    std::ostringstream os;
    os << "/* Generated by catalog_gen: starcal catalogue blob (" << blob.size()
       << " bytes, layout starcal_catalog_format.h). Do not edit. */\n"
       << "#include <stddef.h>\n#include <stdint.h>\n\n"
       << "extern const uint8_t " << symbol << "[" << blob.size() << "];\n"
       << "extern const size_t " << symbol << "_len;\n"
       << "const uint8_t " << symbol << "[" << blob.size() << "] = {\n";
    char buf[8];
    for (std::size_t i = 0; i < blob.size(); ++i) {
        std::snprintf(buf, sizeof buf, "0x%02x,", blob[i]);
        os << buf << ((i % 16 == 15 || i + 1 == blob.size()) ? "\n" : "");
    }
    os << "};\nconst size_t " << symbol << "_len = " << blob.size() << "u;\n";
    return os.str();
}

void write_dump_csv(std::ostream &os, const std::vector<SkyEntry> &entries)
{
    os << "hip,ra_rad,dec_rad,hp_mag,flags,members\n";
    char buf[128];
    for (const SkyEntry &e : entries) {
        double ra = 0, dec = 0;
        unit_to_radec(e.u, ra, dec);
        std::snprintf(buf, sizeof buf, "%u,%.17g,%.17g,%.3f,%u,", e.hip, ra, dec,
                      static_cast<double>(std::lround(e.mag * 1000.0)) / 1000.0,
                      static_cast<unsigned>(e.flags));
        os << buf;
        for (std::size_t i = 0; i < e.members.size(); ++i) {
            os << (i ? ";" : "") << e.members[i];
        }
        os << "\n";
    }
}

Options options_from_sensor_json(const std::string &path, Options base)
{
    std::ifstream in(path);
    if (!in) {
        throw std::runtime_error(path + ": cannot open");
    }
    nlohmann::json j;
    try {
        in >> j;
    } catch (const std::exception &e) {
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
    auto need = [&path](const nlohmann::json &obj, const char *key) -> const nlohmann::json & {
        if (!obj.is_object() || !obj.contains(key) || obj.at(key).is_null()) {
            throw std::runtime_error(path + ": missing field '" + key + "'");
        }
        return obj.at(key);
    };
    try {
        base.sensor.width_px = need(j, "width").get<int>();
        base.sensor.height_px = need(j, "height").get<int>();
        const nlohmann::json &pitch = need(j, "pitch_mm");
        if (!pitch.is_array() || pitch.size() != 2) {
            throw std::runtime_error(path + ": field 'pitch_mm' must be [pu, pv]");
        }
        base.sensor.pitch_u_mm = pitch[0].get<double>();
        base.sensor.pitch_v_mm = pitch[1].get<double>();
        base.sensor.f_mm = need(need(j, "camera"), "f_mm").get<double>();
        if (j.contains("catalog_epoch_jyear") && !j["catalog_epoch_jyear"].is_null()) {
            base.epoch_jyear = j["catalog_epoch_jyear"].get<double>();
        }
    } catch (const nlohmann::json::exception &e) {
        throw std::runtime_error(path + ": wrong field type: " + e.what());
    }
    const SensorGeometry &g = base.sensor;
    if (g.width_px <= 0 || g.height_px <= 0 || !(g.pitch_u_mm > 0) || !(g.pitch_v_mm > 0) ||
        !(g.f_mm > 0)) {
        throw std::runtime_error(path + ": width/height/pitch_mm/camera.f_mm must be positive");
    }
    base.mag_limit = mag_limit_for_field(g, base.mag_limit);
    return base;
}

double mag_limit_for_field(const SensorGeometry &g, double floor_mag)
{
    constexpr double kN6 = 4559.0;     // Hipparcos-2 entries with Hp <= 6
    constexpr double kSlope = 0.46;    // d log10 N / d Hp between Hp 6 and 8
    const double omega_sr = static_cast<double>(g.width_px) * g.height_px * g.pitch_u_mm *
                            g.pitch_v_mm / (g.f_mm * g.f_mm);
    const double n_sky = kStarsPerField * 4.0 * 3.14159265358979323846 / omega_sr;
    const double m = 6.0 + std::log10(n_sky / kN6) / kSlope;
    const double m_cap =
        6.0 + std::log10(0.9 * static_cast<double>(STARCAL_MAX_IDENTIFY_STARS) / kN6) / kSlope;
    return std::max(floor_mag, std::min(m, m_cap));
}

void write_file(const std::string &path, const std::vector<uint8_t> &bytes)
{
    const std::string tmp = path + ".tmp" + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) {
            throw std::runtime_error(tmp + ": cannot write");
        }
        out.write(reinterpret_cast<const char *>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
        if (!out) {
            throw std::runtime_error(tmp + ": write failed");
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot rename from " + tmp);
    }
}

std::vector<uint8_t> read_file(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw std::runtime_error(path + ": cannot open");
    }
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string cache_dir()
{
    const char *xdg = std::getenv("XDG_CACHE_HOME");
    if (xdg != nullptr && xdg[0] == '/') {
        return std::string(xdg) + "/starcal";
    }
    const char *home = std::getenv("HOME");
    if (home == nullptr || home[0] == '\0') {
        throw std::runtime_error("neither XDG_CACHE_HOME nor HOME is set: no catalogue cache");
    }
    return std::string(home) + "/.cache/starcal";
}

double utc_iso8601_to_jd(const std::string &utc)
{
    auto bad = [&utc](const char *why) {
        return std::invalid_argument("UTC time '" + utc + "': " + why +
                                     " (expected YYYY-MM-DDTHH:MM:SS[.fff]Z)");
    };
    if (utc.size() < 20 || utc[4] != '-' || utc[7] != '-' || (utc[10] != 'T' && utc[10] != ' ') ||
        utc[13] != ':' || utc[16] != ':' || utc.back() != 'Z') {
        throw bad("malformed");
    }
    auto num = [&](std::size_t pos, std::size_t len) {
        int v = 0;
        for (std::size_t i = pos; i < pos + len; ++i) {
            if (utc[i] < '0' || utc[i] > '9') {
                throw bad("non-digit");
            }
            v = v * 10 + (utc[i] - '0');
        }
        return v;
    };
    const int y = num(0, 4), mo = num(5, 2), d = num(8, 2), h = num(11, 2), mi = num(14, 2);
    const std::string sec_text = utc.substr(17, utc.size() - 18);
    char *end = nullptr;
    const double sec = std::strtod(sec_text.c_str(), &end);
    if (sec_text.size() < 2 || end != sec_text.c_str() + sec_text.size() || sec_text[0] < '0' ||
        sec_text[0] > '9' || !(sec >= 0.0 && sec < 60.0)) {
        throw bad("seconds out of range");
    }
    static const int k_mdays[12] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    if (y < 1900 || y > 2200 || mo < 1 || mo > 12 || d < 1 || d > k_mdays[mo - 1] ||
        (mo == 2 && d == 29 && !leap) || h > 23 || mi > 59) {
        throw bad("date or time out of range");
    }
    // Days since 1970-01-01 in the proleptic Gregorian calendar: count from March so the
    // leap day is last (era-of-400-years form of the civil-from-days inversion).
    const int yy = mo <= 2 ? y - 1 : y;
    const int era = yy / 400;
    const int yoe = yy - era * 400;
    const int mp = (mo + 9) % 12;
    const int doy = (153 * mp + 2) / 5 + d - 1;
    const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    const long days = static_cast<long>(era) * 146097L + doe - 719468L;
    return 2440587.5 + static_cast<double>(days) + (h * 3600.0 + mi * 60.0 + sec) / 86400.0;
}

std::string default_catalog_path()
{
#ifdef STARCAL_DEFAULT_CATALOG_PATH
    return STARCAL_DEFAULT_CATALOG_PATH;
#else
    return "";
#endif
}

std::string cached_catalog_for(const Options &o)
{
    const std::string def = default_catalog_path();
    if (same_options(o, Options()) && !def.empty() && blob_valid(def)) {
        return def;
    }
    const std::string hip2 = o.hip2_path.empty() ? find_hip2_dat() : o.hip2_path;
    struct stat st {};
    if (::stat(hip2.c_str(), &st) != 0) {
        throw std::runtime_error(hip2 + ": cannot stat");
    }
    const std::string key = options_key(o) + ";hip2size=" + std::to_string(st.st_size) +
                            ";hip2mtime=" + std::to_string(static_cast<long long>(st.st_mtime));
    const std::string dir = cache_dir();
    make_dirs(dir);
    const std::string path = dir + "/catalog_" + hex64(fnv1a(key)) + ".bin";
    if (blob_valid(path)) {
        return path;
    }
    Options oo = o;
    oo.hip2_path = hip2;
    const Catalog c = build_catalog(oo);
    write_file(path, c.blob);
    {
        std::ofstream k(path + ".key");
        k << key << "\n";
    }
    return path;
}

}  // namespace starcal_catgen
