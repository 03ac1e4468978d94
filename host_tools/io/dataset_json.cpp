// sensor.json and truth.json: nlohmann_json parses; a parse callback and a counting input
// iterator record where each member's key sits so that type and range errors name the
// line and column of the offending member.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "io/dataset.h"
#include "io/text_file.h"

namespace starcal_io {

using Json = nlohmann::ordered_json;

namespace {

// Forward iterator over the text that remembers the offset of the last byte read.
struct CountingIt {
    using iterator_category = std::forward_iterator_tag;
    using value_type = char;
    using difference_type = std::ptrdiff_t;
    using pointer = const char *;
    using reference = const char &;
    const char *p = nullptr;
    const char *base = nullptr;
    size_t *last = nullptr;
    reference operator*() const
    {
        *last = static_cast<size_t>(p - base);
        return *p;
    }
    CountingIt &operator++()
    {
        ++p;
        return *this;
    }
    CountingIt operator++(int)
    {
        CountingIt t = *this;
        ++p;
        return t;
    }
    bool operator==(const CountingIt &o) const { return p == o.p; }
    bool operator!=(const CountingIt &o) const { return p != o.p; }
};

// A parsed JSON file with the byte offset of every member key ("/a/b") and object start.
class JsonDoc {
public:
    explicit JsonDoc(const std::string &path) : path_(path)
    {
        text_ = detail::read_file(path);
        detail::check_text(path, text_);
        size_t last = 0;
        struct Level {
            bool is_object;
            std::string path;
            std::string key;
            size_t index;
            std::set<std::string> keys;
        };
        std::vector<Level> stack;
        auto child_path = [&stack]() -> std::string {
            if (stack.empty()) return "";
            const Level &t = stack.back();
            return t.path + "/" + (t.is_object ? t.key : std::to_string(t.index));
        };
        Json::parser_callback_t cb = [&](int, Json::parse_event_t ev, Json &parsed) -> bool {
            switch (ev) {
            case Json::parse_event_t::object_start:
            case Json::parse_event_t::array_start: {
                const std::string p = child_path();
                if (ev == Json::parse_event_t::object_start) obj_pos_[p] = last;
                stack.push_back({ev == Json::parse_event_t::object_start, p, "", 0, {}});
                break;
            }
            case Json::parse_event_t::key: {
                Level &t = stack.back();
                t.key = parsed.get<std::string>();
                const size_t kpos = key_start(last);
                if (!t.keys.insert(t.key).second) {
                    throw_at(kpos, "duplicate member \"" + dotted(t.path + "/" + t.key) + "\"");
                }
                key_pos_[t.path + "/" + t.key] = kpos;
                break;
            }
            case Json::parse_event_t::object_end:
            case Json::parse_event_t::array_end:
                stack.pop_back();
                if (!stack.empty() && !stack.back().is_object) ++stack.back().index;
                break;
            case Json::parse_event_t::value:
                if (!stack.empty() && !stack.back().is_object) ++stack.back().index;
                break;
            }
            return true;
        };
        CountingIt first{text_.data(), text_.data(), &last};
        CountingIt end{text_.data() + text_.size(), text_.data(), &last};
        try {
            root_ = Json::parse(first, end, cb, true, false);
        } catch (const Json::parse_error &e) {
            // what() is "[json.exception.parse_error.101] parse error at line L, column C:
            // <problem>"; keep <problem>, our own line:column replace theirs.
            const size_t at = e.byte > 0 ? e.byte - 1 : 0;
            const std::string what = e.what();
            const size_t c = what.find("column ");
            const size_t colon = what.find(": ", c == std::string::npos ? 0 : c);
            throw_at(at, "invalid JSON: " +
                             (colon == std::string::npos ? what : what.substr(colon + 2)));
        } catch (const Json::out_of_range &) {
            // Number overflow; `last` is the byte after the number: point at its start.
            size_t b = last;
            while (b > 0 && std::strchr("0123456789+-.eE", text_[b - 1]) != nullptr) --b;
            throw_at(b, "non-finite value (number out of range)");
        } catch (const Json::exception &e) {
            throw_at(last, std::string("invalid JSON: ") + e.what());
        }
    }

    const Json &root() const { return root_; }
    const std::string &path() const { return path_; }

    static std::string dotted(const std::string &p)
    {
        std::string s = p.size() > 0 && p[0] == '/' ? p.substr(1) : p;
        for (char &c : s) {
            if (c == '/') c = '.';
        }
        return s;
    }

    [[noreturn]] void throw_at(size_t pos, const std::string &problem) const
    {
        long line = 0;
        long col = 0;
        detail::line_col(text_, pos, &line, &col);
        throw BadInput(path_, line, col, problem);
    }
    [[noreturn]] void member_error(const std::string &p, const std::string &problem) const
    {
        auto it = key_pos_.find(p);
        throw_at(it == key_pos_.end() ? 0 : it->second,
                 "member \"" + dotted(p) + "\": " + problem);
    }
    [[noreturn]] void object_error(const std::string &p, const std::string &problem) const
    {
        auto it = obj_pos_.find(p);
        throw_at(it == obj_pos_.end() ? 0 : it->second, problem);
    }

private:
    // The parser reports a key after reading its closing quote: walk back to the opening
    // quote (one not escaped by an odd run of backslashes).
    size_t key_start(size_t close) const
    {
        size_t i = close;
        while (i > 0) {
            --i;
            if (text_[i] != '"') continue;
            size_t bs = 0;
            while (i >= bs + 1 && text_[i - bs - 1] == '\\') ++bs;
            if (bs % 2 == 0) return i;
        }
        return close;
    }

    std::string path_;
    std::string text_;
    Json root_;
    std::map<std::string, size_t> key_pos_;
    std::map<std::string, size_t> obj_pos_;
};

const char *type_name(const Json &j)
{
    if (j.is_null()) return "null";
    if (j.is_boolean()) return "boolean";
    if (j.is_number()) return "number";
    if (j.is_string()) return "string";
    if (j.is_array()) return "array";
    return "object";
}

// Typed access to one object's members; `path` is the object's JSON pointer.
class Obj {
public:
    Obj(const JsonDoc &doc, const Json &j, std::string path)
        : doc_(doc), j_(j), path_(std::move(path))
    {
        if (!j_.is_object()) {
            if (path_.empty()) doc_.throw_at(0, std::string("expected a JSON object, got ") +
                                                    type_name(j_));
            doc_.member_error(path_, std::string("expected an object, got ") + type_name(j_));
        }
    }

    // nullptr when absent or null.
    const Json *get(const char *key) const
    {
        auto it = j_.find(key);
        if (it == j_.end() || it->is_null()) return nullptr;
        return &*it;
    }
    bool has(const char *key) const { return get(key) != nullptr; }
    std::string mpath(const char *key) const { return path_ + "/" + key; }
    [[noreturn]] void error(const char *key, const std::string &problem) const
    {
        doc_.member_error(mpath(key), problem);
    }
    const Json &need(const char *key) const
    {
        const Json *v = get(key);
        if (!v) {
            const std::string where = path_.empty() ? "" : " in \"" + JsonDoc::dotted(path_) + "\"";
            auto it = j_.find(key);
            if (it != j_.end()) error(key, "must not be null");
            doc_.object_error(path_, std::string("missing member \"") + key + "\"" + where);
        }
        return *v;
    }
    double num_of(const char *key, const Json &v, const char *what = "") const
    {
        if (!v.is_number()) {
            error(key, std::string("expected a number") + what + ", got " + type_name(v));
        }
        const double d = v.get<double>();
        if (!std::isfinite(d)) error(key, "non-finite value");
        return d;
    }
    double number(const char *key) const { return num_of(key, need(key)); }
    std::optional<double> opt_number(const char *key) const
    {
        const Json *v = get(key);
        if (!v) return std::nullopt;
        return num_of(key, *v);
    }
    template <size_t N>
    std::array<double, N> array(const char *key, const Json &v) const
    {
        if (!v.is_array() || v.size() != N) {
            error(key, "expected an array of " + std::to_string(N) + " numbers, got " +
                           (v.is_array() ? "an array of " + std::to_string(v.size())
                                         : std::string(type_name(v))));
        }
        std::array<double, N> a{};
        for (size_t i = 0; i < N; ++i) a[i] = num_of(key, v[i], " in the array");
        return a;
    }
    template <size_t N>
    std::optional<std::array<double, N>> opt_array(const char *key) const
    {
        const Json *v = get(key);
        if (!v) return std::nullopt;
        return array<N>(key, *v);
    }
    std::array<double, 4> quat(const char *key, const Json &v) const
    {
        const auto q = array<4>(key, v);
        const std::string problem = detail::quat_problem(q);
        if (!problem.empty()) error(key, problem);
        return q;
    }
    std::optional<std::array<double, 4>> opt_quat(const char *key) const
    {
        const Json *v = get(key);
        if (!v) return std::nullopt;
        return quat(key, *v);
    }
    Obj child(const char *key) const { return Obj(doc_, need(key), mpath(key)); }
    const Json &json() const { return j_; }

    // Range checks.
    double positive(const char *key, double v) const
    {
        if (!(v > 0.0)) error(key, "must be > 0");
        return v;
    }
    double nonneg(const char *key, double v) const
    {
        if (!(v >= 0.0)) error(key, "must be >= 0");
        return v;
    }

private:
    const JsonDoc &doc_;
    const Json &j_;
    std::string path_;
};

CameraJson read_camera(const Obj &o)
{
    CameraJson c;
    c.cx = o.number("cx");
    c.cy = o.number("cy");
    c.f_mm = o.positive("f_mm", o.number("f_mm"));
    c.q1 = o.number("q1");
    c.q2 = o.number("q2");
    c.p1 = o.number("p1");
    c.p2 = o.number("p2");
    return c;
}

int read_dim(const Obj &o, const char *key)
{
    const Json &v = o.need(key);
    if (!v.is_number()) o.error(key, std::string("expected an integer, got ") + type_name(v));
    const double d = v.get<double>();
    if (!(d == std::floor(d)) || !(d >= 1.0) || !(d <= 1.0e6)) {
        o.error(key, "expected an integer in 1..1000000");
    }
    return static_cast<int>(d);
}

bool digits_ok(const std::string &s, size_t at, size_t n)
{
    for (size_t i = at; i < at + n; ++i) {
        if (i >= s.size() || s[i] < '0' || s[i] > '9') return false;
    }
    return true;
}

int num_at(const std::string &s, size_t at, size_t n)
{
    return std::stoi(s.substr(at, n));
}

// "YYYY-MM-DDTHH:MM:SS[.fff]Z" (ISO 8601 UTC).
bool valid_utc(const std::string &s)
{
    if (s.size() < 20) return false;
    if (!digits_ok(s, 0, 4) || s[4] != '-' || !digits_ok(s, 5, 2) || s[7] != '-' ||
        !digits_ok(s, 8, 2) || s[10] != 'T' || !digits_ok(s, 11, 2) || s[13] != ':' ||
        !digits_ok(s, 14, 2) || s[16] != ':' || !digits_ok(s, 17, 2)) {
        return false;
    }
    size_t i = 19;
    if (s[i] == '.') {
        ++i;
        const size_t d0 = i;
        while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
        if (i == d0) return false;
    }
    if (i + 1 != s.size() || s[i] != 'Z') return false;
    const int mo = num_at(s, 5, 2);
    const int da = num_at(s, 8, 2);
    const int hh = num_at(s, 11, 2);
    const int mi = num_at(s, 14, 2);
    const int ss = num_at(s, 17, 2);
    return mo >= 1 && mo <= 12 && da >= 1 && da <= 31 && hh <= 23 && mi <= 59 && ss <= 60;
}

std::string extras(const Json &root, const std::set<std::string> &known)
{
    Json e = Json::object();
    for (auto it = root.begin(); it != root.end(); ++it) {
        if (!known.count(it.key())) e[it.key()] = it.value();
    }
    return e.empty() ? std::string() : e.dump();
}

const std::set<std::string> kSensorKeys = {
    "width", "height", "pitch_mm", "camera", "mounting_q_sg", "frame_rate_hz",
    "exposure_s", "gyro", "row_time_s", "catalog_epoch_jyear", "centroid_sigma_px",
    "observer_velocity_km_s", "utc_t0", "site"};
const std::set<std::string> kTruthKeys = {"camera", "mounting_q_sg", "gyro_bias_rad_s"};

Json camera_json(const CameraJson &c)
{
    Json j = Json::object();
    j["cx"] = c.cx;
    j["cy"] = c.cy;
    j["f_mm"] = c.f_mm;
    j["q1"] = c.q1;
    j["q2"] = c.q2;
    j["p1"] = c.p1;
    j["p2"] = c.p2;
    return j;
}

void check_finite(const std::string &path, const char *what, double v)
{
    if (!std::isfinite(v)) {
        throw std::invalid_argument(path + ": " + what + ": non-finite value");
    }
}

template <size_t N>
Json array_json(const std::string &path, const char *what, const std::array<double, N> &a)
{
    Json j = Json::array();
    for (double v : a) {
        check_finite(path, what, v);
        j.push_back(v);
    }
    return j;
}

Json quat_json(const std::string &path, const char *what, std::array<double, 4> q)
{
    if (q[0] < 0.0) {
        for (double &v : q) v = -v;
    }
    return array_json(path, what, q);
}

void merge_extras(const std::string &path, Json &j, const std::string &extra)
{
    if (extra.empty()) return;
    Json e;
    try {
        e = Json::parse(extra);
    } catch (const Json::exception &) {
        throw std::invalid_argument(path + ": extra_json is not valid JSON");
    }
    if (!e.is_object()) throw std::invalid_argument(path + ": extra_json is not an object");
    for (auto it = e.begin(); it != e.end(); ++it) {
        if (j.contains(it.key())) {
            throw std::invalid_argument(path + ": extra_json repeats member \"" + it.key() +
                                        "\"");
        }
        j[it.key()] = it.value();
    }
}

void check_json_finite(const std::string &path, const Json &j)
{
    if (j.is_number_float() && !std::isfinite(j.get<double>())) {
        throw std::invalid_argument(path + ": non-finite value");
    }
    if (j.is_structured()) {
        for (const auto &v : j) check_json_finite(path, v);
    }
}

}  // namespace

SensorJson read_sensor_json(const std::string &path)
{
    JsonDoc doc(path);
    Obj o(doc, doc.root(), "");
    SensorJson s;
    s.width = read_dim(o, "width");
    s.height = read_dim(o, "height");
    s.pitch_mm = o.array<2>("pitch_mm", o.need("pitch_mm"));
    if (!(s.pitch_mm[0] > 0.0) || !(s.pitch_mm[1] > 0.0)) o.error("pitch_mm", "must be > 0");
    s.camera = read_camera(o.child("camera"));
    s.mounting_q_sg = o.opt_quat("mounting_q_sg");
    s.frame_rate_hz = o.opt_number("frame_rate_hz");
    if (s.frame_rate_hz) o.positive("frame_rate_hz", *s.frame_rate_hz);
    s.exposure_s = o.opt_number("exposure_s");
    if (s.exposure_s) o.nonneg("exposure_s", *s.exposure_s);
    if (o.has("gyro")) {
        const Obj g = o.child("gyro");
        GyroJson gj;
        gj.rate_hz = g.positive("rate_hz", g.number("rate_hz"));
        gj.bias_deg_h = g.nonneg("bias_deg_h", g.number("bias_deg_h"));
        gj.arw_deg_rth = g.nonneg("arw_deg_rth", g.number("arw_deg_rth"));
        gj.time_offset_s = g.opt_number("time_offset_s").value_or(0.0);
        s.gyro = gj;
    }
    s.row_time_s = o.opt_number("row_time_s").value_or(0.0);
    s.catalog_epoch_jyear = o.number("catalog_epoch_jyear");
    s.centroid_sigma_px = o.opt_number("centroid_sigma_px");
    if (s.centroid_sigma_px) o.nonneg("centroid_sigma_px", *s.centroid_sigma_px);
    s.observer_velocity_km_s = o.opt_array<3>("observer_velocity_km_s");
    if (o.has("utc_t0")) {
        const Json &u = o.need("utc_t0");
        if (!u.is_string()) o.error("utc_t0", std::string("expected a string, got ") + type_name(u));
        const std::string t = u.get<std::string>();
        if (!valid_utc(t)) o.error("utc_t0", "expected \"YYYY-MM-DDTHH:MM:SS[.f]Z\", got \"" + t + "\"");
        s.utc_t0 = t;
    }
    if (o.has("site")) {
        const Obj g = o.child("site");
        SiteJson site;
        site.lat_deg = g.number("lat_deg");
        if (!(site.lat_deg >= -90.0 && site.lat_deg <= 90.0)) g.error("lat_deg", "must be in -90..90");
        site.lon_deg = g.number("lon_deg");
        site.height_m = g.number("height_m");
        site.pressure_hpa = g.nonneg("pressure_hpa", g.number("pressure_hpa"));
        site.temperature_c = g.number("temperature_c");
        if (!(site.temperature_c > -273.15)) g.error("temperature_c", "must be > -273.15");
        if (!s.utc_t0) o.error("site", "requires \"utc_t0\" (refraction needs each frame's UTC)");
        s.site = site;
    }
    s.extra_json = extras(doc.root(), kSensorKeys);
    return s;
}

Truth read_truth_json(const std::string &path)
{
    JsonDoc doc(path);
    Obj o(doc, doc.root(), "");
    Truth t;
    t.camera = read_camera(o.child("camera"));
    t.mounting_q_sg = o.opt_quat("mounting_q_sg");
    t.gyro_bias_rad_s = o.opt_array<3>("gyro_bias_rad_s");
    t.extra_json = extras(doc.root(), kTruthKeys);
    return t;
}

void write_sensor_json(const std::string &path, const SensorJson &s)
{
    if (s.width < 1 || s.height < 1) throw std::invalid_argument(path + ": width/height < 1");
    if (s.site && !s.utc_t0) throw std::invalid_argument(path + ": site without utc_t0");
    Json j = Json::object();
    j["width"] = s.width;
    j["height"] = s.height;
    j["pitch_mm"] = array_json(path, "pitch_mm", s.pitch_mm);
    j["camera"] = camera_json(s.camera);
    j["mounting_q_sg"] = s.mounting_q_sg ? quat_json(path, "mounting_q_sg", *s.mounting_q_sg)
                                         : Json(nullptr);
    j["frame_rate_hz"] = s.frame_rate_hz ? Json(*s.frame_rate_hz) : Json(nullptr);
    j["exposure_s"] = s.exposure_s ? Json(*s.exposure_s) : Json(nullptr);
    if (s.gyro) {
        Json g = Json::object();
        g["rate_hz"] = s.gyro->rate_hz;
        g["bias_deg_h"] = s.gyro->bias_deg_h;
        g["arw_deg_rth"] = s.gyro->arw_deg_rth;
        g["time_offset_s"] = s.gyro->time_offset_s;
        j["gyro"] = g;
    } else {
        j["gyro"] = nullptr;
    }
    j["row_time_s"] = s.row_time_s;
    j["catalog_epoch_jyear"] = s.catalog_epoch_jyear;
    if (s.centroid_sigma_px) j["centroid_sigma_px"] = *s.centroid_sigma_px;
    if (s.observer_velocity_km_s) {
        j["observer_velocity_km_s"] =
            array_json(path, "observer_velocity_km_s", *s.observer_velocity_km_s);
    }
    if (s.utc_t0) j["utc_t0"] = *s.utc_t0;
    if (s.site) {
        Json g = Json::object();
        g["lat_deg"] = s.site->lat_deg;
        g["lon_deg"] = s.site->lon_deg;
        g["height_m"] = s.site->height_m;
        g["pressure_hpa"] = s.site->pressure_hpa;
        g["temperature_c"] = s.site->temperature_c;
        j["site"] = g;
    }
    merge_extras(path, j, s.extra_json);
    check_json_finite(path, j);
    detail::write_text_file(path, j.dump(2) + "\n");
}

void write_truth_json(const std::string &path, const Truth &t)
{
    Json j = Json::object();
    j["camera"] = camera_json(t.camera);
    j["mounting_q_sg"] = t.mounting_q_sg ? quat_json(path, "mounting_q_sg", *t.mounting_q_sg)
                                         : Json(nullptr);
    j["gyro_bias_rad_s"] = t.gyro_bias_rad_s
                               ? array_json(path, "gyro_bias_rad_s", *t.gyro_bias_rad_s)
                               : Json(nullptr);
    merge_extras(path, j, t.extra_json);
    check_json_finite(path, j);
    detail::write_text_file(path, j.dump(2) + "\n");
}

}  // namespace starcal_io
