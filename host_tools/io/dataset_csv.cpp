// CSV files of CONVENTIONS §5: frames, gyro, gyro_inc, velocity, centroids, table,
// truth_attitude, and the tools' attitudes, matches, gyro_attitude.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>

#include "io/dataset.h"
#include "io/fs_util.h"
#include "io/text_file.h"

namespace starcal_io {

using detail::CsvFile;
using detail::CsvRow;

namespace {

constexpr int64_t kMaxId = std::numeric_limits<int64_t>::max();
constexpr int64_t kMaxHip = std::numeric_limits<uint32_t>::max();

// Time column: finite and strictly increasing.
class TimeCheck {
public:
    double next(const CsvFile &f, const CsvRow &r, size_t c)
    {
        const double t = f.number(r, c);
        if (have_ && !(t > prev_)) {
            throw f.error(r, c, "non-monotonic time: " + std::string(f.text(r, c)) +
                                    " is not after the previous row's " +
                                    std::string(prev_text_));
        }
        have_ = true;
        prev_ = t;
        prev_text_ = f.text(r, c);
        return t;
    }

private:
    bool have_ = false;
    double prev_ = 0.0;
    std::string_view prev_text_;  // valid while the CsvFile lives
};

// Frame ids against frames.csv: present, and in frames.csv order (strictly, for files
// with one row per frame; non-decreasing for files with many rows per frame).
class FrameCheck {
public:
    FrameCheck(const std::vector<Frame> &frames, bool one_per_frame)
        : one_per_frame_(one_per_frame)
    {
        for (size_t i = 0; i < frames.size(); ++i) index_[frames[i].id] = i;
    }
    int64_t next(const CsvFile &f, const CsvRow &r, size_t c)
    {
        const int64_t id = f.integer(r, c, 0, kMaxId);
        const auto it = index_.find(id);
        if (it == index_.end()) {
            throw f.error(r, c, "frame " + std::to_string(id) + " is not in frames.csv");
        }
        if (have_) {
            if (one_per_frame_ && it->second == prev_) {
                throw f.error(r, c, "duplicate frame id " + std::to_string(id));
            }
            if (it->second < prev_) {
                throw f.error(r, c, "frame " + std::to_string(id) + " after frame " +
                                        std::to_string(prev_id_) +
                                        ": rows must follow the order of frames.csv");
            }
        }
        have_ = true;
        prev_ = it->second;
        prev_id_ = id;
        return id;
    }

private:
    bool one_per_frame_;
    std::map<int64_t, size_t> index_;
    bool have_ = false;
    size_t prev_ = 0;
    int64_t prev_id_ = 0;
};

std::array<double, 4> read_quat(const CsvFile &f, const CsvRow &r, const size_t c[4])
{
    std::array<double, 4> q{};
    for (int k = 0; k < 4; ++k) q[static_cast<size_t>(k)] = f.number(r, c[k]);
    const std::string problem = detail::quat_problem(q);
    if (!problem.empty()) throw f.error(r, c[0], problem);
    return q;
}

void quat_columns(const CsvFile &f, size_t c[4])
{
    c[0] = f.require("qw");
    c[1] = f.require("qx");
    c[2] = f.require("qy");
    c[3] = f.require("qz");
}

// Writer side.
class Out {
public:
    explicit Out(std::string path, const char *header) : path_(std::move(path))
    {
        s_ = header;
        s_ += '\n';
    }
    Out &num(double v)
    {
        finite(v);
        sep();
        s_ += format_double(v);
        return *this;
    }
    Out &time(double v)
    {
        finite(v);
        sep();
        s_ += format_time(v);
        return *this;
    }
    Out &id(int64_t v)
    {
        if (v < 0) throw std::invalid_argument(path_ + ": row " + std::to_string(row_) +
                                               ": negative frame id");
        sep();
        s_ += std::to_string(v);
        return *this;
    }
    Out &integer(int64_t v)
    {
        sep();
        s_ += std::to_string(v);
        return *this;
    }
    Out &str(const std::string &v)
    {
        sep();
        s_ += detail::csv_quote(v);
        return *this;
    }
    Out &empty()
    {
        sep();
        return *this;
    }
    Out &quat(std::array<double, 4> q)
    {
        if (q[0] < 0.0) {
            for (double &v : q) v = -v;
        }
        for (double v : q) num(v);
        return *this;
    }
    void end_row()
    {
        s_ += '\n';
        first_ = true;
        ++row_;
    }
    void write() const { detail::write_text_file(path_, s_); }
    const std::string &path() const { return path_; }

private:
    void sep()
    {
        if (!first_) s_ += ',';
        first_ = false;
    }
    void finite(double v) const
    {
        if (!std::isfinite(v)) {
            throw std::invalid_argument(path_ + ": row " + std::to_string(row_) +
                                        ": non-finite value");
        }
    }
    std::string path_;
    std::string s_;
    bool first_ = true;
    size_t row_ = 1;
};

}  // namespace

// ------------------------------------------------------------------ number formatting

std::string format_double(double x)
{
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

std::string format_time(double t_s)
{
    // Shortest fixed-notation text that reads back to t_s (std::to_chars guarantees the
    // round trip), padded with zeros to at least 6 decimals. 512 bytes hold any double
    // (1e308 has 309 digits, the smallest subnormal 324 decimals).
    char buf[512];
    const auto res = std::to_chars(buf, buf + sizeof buf, t_s, std::chars_format::fixed);
    std::string s(buf, res.ptr);
    size_t dot = s.find('.');
    if (dot == std::string::npos) {
        dot = s.size();
        s += '.';
    }
    const size_t decimals = s.size() - dot - 1;
    if (decimals < 6) s.append(6 - decimals, '0');
    return s;
}

// ------------------------------------------------------------------ readers

std::vector<Frame> read_frames_csv(const std::string &path, bool *has_image)
{
    const CsvFile f(path);
    const size_t c_id = f.require("frame");
    const size_t c_t = f.require("t_s");
    const auto c_img = f.find("image");
    f.require_rows();
    if (has_image) *has_image = c_img.has_value();
    const std::string dir = std::filesystem::path(path).parent_path().string();
    std::map<int64_t, long> seen;
    TimeCheck tc;
    std::vector<Frame> out;
    out.reserve(f.rows().size());
    for (const CsvRow &r : f.rows()) {
        Frame fr;
        fr.id = f.integer(r, c_id, 0, kMaxId);
        const auto ins = seen.emplace(fr.id, r.line);
        if (!ins.second) {
            throw f.error(r, c_id, "duplicate frame id " + std::to_string(fr.id) +
                                       " (first on line " + std::to_string(ins.first->second) +
                                       ")");
        }
        fr.t_s = tc.next(f, r, c_t);
        if (c_img) {
            fr.image = std::string(f.text(r, *c_img));
            if (fr.image.empty()) throw f.error(r, *c_img, "empty image path");
            if (!file_exists(join_path(dir, fr.image))) {
                throw f.error(r, *c_img, "image file not found: " + fr.image);
            }
        }
        out.push_back(std::move(fr));
    }
    return out;
}

// Files of rows `t_s,<x>,<y>,<z>` (gyro.csv, gyro_inc.csv, velocity.csv).
template <class Row, std::array<double, 3> Row::*Vec>
static std::vector<Row> read_time_vec3(const std::string &path, const char *const names[4])
{
    const CsvFile f(path);
    const size_t c[4] = {f.require(names[0]), f.require(names[1]), f.require(names[2]),
                         f.require(names[3])};
    f.require_rows();
    TimeCheck tc;
    std::vector<Row> out;
    out.reserve(f.rows().size());
    for (const CsvRow &r : f.rows()) {
        Row g;
        g.t_s = tc.next(f, r, c[0]);
        for (size_t k = 0; k < 3; ++k) (g.*Vec)[k] = f.number(r, c[k + 1]);
        out.push_back(g);
    }
    return out;
}

static const char *const kGyroCols[4] = {"t_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"};
static const char *const kGyroIncCols[4] = {"t_s", "dx_rad", "dy_rad", "dz_rad"};
static const char *const kVelocityCols[4] = {"t_s", "vx_km_s", "vy_km_s", "vz_km_s"};

std::vector<GyroSample> read_gyro_csv(const std::string &path)
{
    return read_time_vec3<GyroSample, &GyroSample::w>(path, kGyroCols);
}

std::vector<GyroIncrement> read_gyro_inc_csv(const std::string &path)
{
    return read_time_vec3<GyroIncrement, &GyroIncrement::d>(path, kGyroIncCols);
}

std::vector<Velocity> read_velocity_csv(const std::string &path)
{
    return read_time_vec3<Velocity, &Velocity::v_km_s>(path, kVelocityCols);
}

std::vector<Centroid> read_centroids_csv(const std::string &path,
                                         const std::vector<Frame> &frames)
{
    const CsvFile f(path);
    const size_t c_f = f.require("frame");
    const size_t c_u = f.require("u_px");
    const size_t c_v = f.require("v_px");
    const size_t c_flux = f.require("flux");
    const auto c_hip = f.find("hip");
    f.require_rows();
    FrameCheck fc(frames, false);
    std::vector<Centroid> out;
    out.reserve(f.rows().size());
    for (const CsvRow &r : f.rows()) {
        Centroid c;
        c.frame = fc.next(f, r, c_f);
        c.u_px = f.number(r, c_u);
        c.v_px = f.number(r, c_v);
        c.flux = f.number(r, c_flux);
        if (c_hip) c.hip = static_cast<uint32_t>(f.integer(r, *c_hip, 0, kMaxHip));
        out.push_back(c);
    }
    return out;
}

std::vector<TableRow> read_table_csv(const std::string &path, const std::vector<Frame> &frames)
{
    const CsvFile f(path);
    const size_t c_f = f.require("frame");
    const size_t c_1 = f.require("theta1_rad");
    const size_t c_2 = f.require("theta2_rad");
    f.require_rows();
    FrameCheck fc(frames, true);
    std::vector<TableRow> out;
    for (const CsvRow &r : f.rows()) {
        TableRow t;
        t.frame = fc.next(f, r, c_f);
        t.theta1_rad = f.number(r, c_1);
        t.theta2_rad = f.number(r, c_2);
        out.push_back(t);
    }
    return out;
}

// Files of rows `frame,qw,qx,qy,qz`, one per frame (truth_attitude.csv, gyro_attitude.csv).
template <class Row, std::array<double, 4> Row::*Q>
static std::vector<Row> read_frame_quat(const std::string &path, const std::vector<Frame> &frames)
{
    const CsvFile f(path);
    const size_t c_f = f.require("frame");
    size_t c_q[4];
    quat_columns(f, c_q);
    f.require_rows();
    FrameCheck fc(frames, true);
    std::vector<Row> out;
    out.reserve(f.rows().size());
    for (const CsvRow &r : f.rows()) {
        Row t;
        t.frame = fc.next(f, r, c_f);
        t.*Q = read_quat(f, r, c_q);
        out.push_back(t);
    }
    return out;
}

std::vector<TruthAttitude> read_truth_attitude_csv(const std::string &path,
                                                   const std::vector<Frame> &frames)
{
    return read_frame_quat<TruthAttitude, &TruthAttitude::q_si>(path, frames);
}

static bool valid_status(const std::string &s)
{
    if (s.empty()) return false;
    for (char ch : s) {
        if (!((ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_')) return false;
    }
    return true;
}

std::vector<Attitude> read_attitudes_csv(const std::string &path,
                                         const std::vector<Frame> &frames)
{
    const CsvFile f(path);
    const size_t c_f = f.require("frame");
    size_t c_q[4];
    quat_columns(f, c_q);
    const size_t c_n = f.require("n_matched");
    const size_t c_s = f.require("status");
    f.require_rows();
    FrameCheck fc(frames, true);
    std::vector<Attitude> out;
    for (const CsvRow &r : f.rows()) {
        Attitude a;
        a.frame = fc.next(f, r, c_f);
        a.status = std::string(f.text(r, c_s));
        if (!valid_status(a.status)) {
            throw f.error(r, c_s, "status \"" + a.status + "\" is not a word of [a-z0-9_]");
        }
        int n_empty = 0;
        for (size_t k = 0; k < 4; ++k) n_empty += f.text(r, c_q[k]).empty() ? 1 : 0;
        if (n_empty == 0) {
            a.q_si = read_quat(f, r, c_q);
        } else if (n_empty != 4) {
            throw f.error(r, c_q[0], "quaternion partly empty: give all of qw,qx,qy,qz or none");
        }
        if (a.status == "ok" && !a.q_si) throw f.error(r, c_q[0], "status ok needs a quaternion");
        if (a.status == "no_solution" && a.q_si) {
            throw f.error(r, c_q[0], "status no_solution needs an empty quaternion");
        }
        a.n_matched = f.integer(r, c_n, 0, kMaxId);
        out.push_back(a);
    }
    return out;
}

std::vector<Match> read_matches_csv(const std::string &path, const std::vector<Frame> &frames)
{
    const CsvFile f(path);
    const size_t c_f = f.require("frame");
    const size_t c_u = f.require("u_px");
    const size_t c_v = f.require("v_px");
    const size_t c_h = f.require("hip");
    FrameCheck fc(frames, false);
    std::vector<Match> out;
    out.reserve(f.rows().size());
    for (const CsvRow &r : f.rows()) {
        Match m;
        m.frame = fc.next(f, r, c_f);
        m.u_px = f.number(r, c_u);
        m.v_px = f.number(r, c_v);
        m.hip = static_cast<uint32_t>(f.integer(r, c_h, 0, kMaxHip));
        out.push_back(m);
    }
    return out;
}

std::vector<GyroAttitude> read_gyro_attitude_csv(const std::string &path,
                                                 const std::vector<Frame> &frames)
{
    return read_frame_quat<GyroAttitude, &GyroAttitude::q>(path, frames);
}

// ------------------------------------------------------------------ writers

void write_frames_csv(const std::string &path, const std::vector<Frame> &frames, bool with_image)
{
    Out o(path, with_image ? "frame,t_s,image" : "frame,t_s");
    for (const Frame &f : frames) {
        o.id(f.id).time(f.t_s);
        if (with_image) {
            if (f.image.empty()) throw std::invalid_argument(path + ": empty image path");
            o.str(f.image);
        }
        o.end_row();
    }
    o.write();
}

template <class Row, std::array<double, 3> Row::*Vec>
static void write_time_vec3(const std::string &path, const char *const names[4],
                            const std::vector<Row> &rows)
{
    const std::string header = std::string(names[0]) + "," + names[1] + "," + names[2] + "," +
                               names[3];
    Out o(path, header.c_str());
    for (const Row &g : rows) {
        o.time(g.t_s).num((g.*Vec)[0]).num((g.*Vec)[1]).num((g.*Vec)[2]);
        o.end_row();
    }
    o.write();
}

void write_gyro_csv(const std::string &path, const std::vector<GyroSample> &rows)
{
    write_time_vec3<GyroSample, &GyroSample::w>(path, kGyroCols, rows);
}

void write_gyro_inc_csv(const std::string &path, const std::vector<GyroIncrement> &rows)
{
    write_time_vec3<GyroIncrement, &GyroIncrement::d>(path, kGyroIncCols, rows);
}

void write_velocity_csv(const std::string &path, const std::vector<Velocity> &rows)
{
    write_time_vec3<Velocity, &Velocity::v_km_s>(path, kVelocityCols, rows);
}

void write_centroids_csv(const std::string &path, const std::vector<Centroid> &rows)
{
    size_t n_hip = 0;
    for (const Centroid &c : rows) n_hip += c.hip ? 1u : 0u;
    if (n_hip != 0 && n_hip != rows.size()) {
        throw std::invalid_argument(path + ": some centroids have a hip and some do not");
    }
    const bool with_hip = !rows.empty() && n_hip == rows.size();
    Out o(path, with_hip ? "frame,u_px,v_px,flux,hip" : "frame,u_px,v_px,flux");
    for (const Centroid &c : rows) {
        o.id(c.frame).num(c.u_px).num(c.v_px).num(c.flux);
        if (with_hip) o.integer(*c.hip);
        o.end_row();
    }
    o.write();
}

void write_table_csv(const std::string &path, const std::vector<TableRow> &rows)
{
    Out o(path, "frame,theta1_rad,theta2_rad");
    for (const TableRow &t : rows) {
        o.id(t.frame).num(t.theta1_rad).num(t.theta2_rad);
        o.end_row();
    }
    o.write();
}

template <class Row, std::array<double, 4> Row::*Q>
static void write_frame_quat(const std::string &path, const std::vector<Row> &rows)
{
    Out o(path, "frame,qw,qx,qy,qz");
    for (const Row &t : rows) {
        o.id(t.frame).quat(t.*Q);
        o.end_row();
    }
    o.write();
}

void write_truth_attitude_csv(const std::string &path, const std::vector<TruthAttitude> &rows)
{
    write_frame_quat<TruthAttitude, &TruthAttitude::q_si>(path, rows);
}

void write_attitudes_csv(const std::string &path, const std::vector<Attitude> &rows)
{
    Out o(path, "frame,qw,qx,qy,qz,n_matched,status");
    for (const Attitude &a : rows) {
        if (!valid_status(a.status)) {
            throw std::invalid_argument(path + ": status \"" + a.status + "\" is not a word");
        }
        if (a.n_matched < 0) throw std::invalid_argument(path + ": negative n_matched");
        o.id(a.frame);
        if (a.q_si) {
            o.quat(*a.q_si);
        } else {
            o.empty().empty().empty().empty();
        }
        o.integer(a.n_matched).str(a.status);
        o.end_row();
    }
    o.write();
}

void write_matches_csv(const std::string &path, const std::vector<Match> &rows)
{
    Out o(path, "frame,u_px,v_px,hip");
    for (const Match &m : rows) {
        o.id(m.frame).num(m.u_px).num(m.v_px).integer(m.hip);
        o.end_row();
    }
    o.write();
}

void write_gyro_attitude_csv(const std::string &path, const std::vector<GyroAttitude> &rows)
{
    write_frame_quat<GyroAttitude, &GyroAttitude::q>(path, rows);
}

}  // namespace starcal_io
