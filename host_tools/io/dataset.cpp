// The dataset directory as a whole: presence and cross-file rules of CONVENTIONS §5.
#include "io/dataset.h"

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "io/fs_util.h"

namespace starcal_io {

BadInput::BadInput(const std::string &file, long line, long column, const std::string &problem)
    : std::runtime_error(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                         ": " + problem),
      file_(file),
      line_(line),
      column_(column),
      problem_(problem)
{
}

// ------------------------------------------------------------------ equality

bool operator==(const CameraJson &a, const CameraJson &b)
{
    return a.cx == b.cx && a.cy == b.cy && a.f_mm == b.f_mm && a.q1 == b.q1 && a.q2 == b.q2 &&
           a.p1 == b.p1 && a.p2 == b.p2;
}
bool operator==(const GyroJson &a, const GyroJson &b)
{
    return a.rate_hz == b.rate_hz && a.bias_deg_h == b.bias_deg_h &&
           a.arw_deg_rth == b.arw_deg_rth && a.time_offset_s == b.time_offset_s;
}
bool operator==(const SiteJson &a, const SiteJson &b)
{
    return a.lat_deg == b.lat_deg && a.lon_deg == b.lon_deg && a.height_m == b.height_m &&
           a.pressure_hpa == b.pressure_hpa && a.temperature_c == b.temperature_c;
}
bool operator==(const SensorJson &a, const SensorJson &b)
{
    return a.width == b.width && a.height == b.height && a.pitch_mm == b.pitch_mm &&
           a.camera == b.camera && a.mounting_q_sg == b.mounting_q_sg &&
           a.frame_rate_hz == b.frame_rate_hz && a.exposure_s == b.exposure_s &&
           a.gyro == b.gyro && a.row_time_s == b.row_time_s &&
           a.catalog_epoch_jyear == b.catalog_epoch_jyear &&
           a.centroid_sigma_px == b.centroid_sigma_px &&
           a.observer_velocity_km_s == b.observer_velocity_km_s && a.utc_t0 == b.utc_t0 &&
           a.site == b.site && a.extra_json == b.extra_json;
}
bool operator==(const Truth &a, const Truth &b)
{
    return a.camera == b.camera && a.mounting_q_sg == b.mounting_q_sg &&
           a.gyro_bias_rad_s == b.gyro_bias_rad_s && a.extra_json == b.extra_json;
}
bool operator==(const GyroSample &a, const GyroSample &b) { return a.t_s == b.t_s && a.w == b.w; }
bool operator==(const GyroIncrement &a, const GyroIncrement &b)
{
    return a.t_s == b.t_s && a.d == b.d;
}
bool operator==(const Velocity &a, const Velocity &b)
{
    return a.t_s == b.t_s && a.v_km_s == b.v_km_s;
}
bool operator==(const Frame &a, const Frame &b)
{
    return a.id == b.id && a.t_s == b.t_s && a.image == b.image;
}
bool operator==(const Centroid &a, const Centroid &b)
{
    return a.frame == b.frame && a.u_px == b.u_px && a.v_px == b.v_px && a.flux == b.flux &&
           a.hip == b.hip;
}
bool operator==(const TableRow &a, const TableRow &b)
{
    return a.frame == b.frame && a.theta1_rad == b.theta1_rad && a.theta2_rad == b.theta2_rad;
}
bool operator==(const TruthAttitude &a, const TruthAttitude &b)
{
    return a.frame == b.frame && a.q_si == b.q_si;
}
bool operator==(const Attitude &a, const Attitude &b)
{
    return a.frame == b.frame && a.q_si == b.q_si && a.n_matched == b.n_matched &&
           a.status == b.status;
}
bool operator==(const Match &a, const Match &b)
{
    return a.frame == b.frame && a.u_px == b.u_px && a.v_px == b.v_px && a.hip == b.hip;
}
bool operator==(const GyroAttitude &a, const GyroAttitude &b)
{
    return a.frame == b.frame && a.q == b.q;
}
bool operator==(const Dataset &a, const Dataset &b)
{
    return a.sensor == b.sensor && a.frames == b.frames &&
           a.frames_have_image == b.frames_have_image && a.gyro == b.gyro &&
           a.gyro_inc == b.gyro_inc && a.velocity == b.velocity && a.centroids == b.centroids &&
           a.table == b.table && a.truth == b.truth && a.truth_attitude == b.truth_attitude &&
           a.attitudes == b.attitudes && a.matches == b.matches &&
           a.gyro_attitude == b.gyro_attitude;
}

// ------------------------------------------------------------------ whole dataset

std::string image_path(const Dataset &ds, const Frame &frame)
{
    return join_path(ds.dir, frame.image);
}

namespace {

std::string time_text(double t)
{
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6f", t);
    return buf;
}

// The gyro stream covers every frame in camera time (sample t_s + time_offset_s).
template <class Row>
void check_coverage(const std::string &path, const std::vector<Row> &rows,
                    const std::vector<Frame> &frames, double offset_s)
{
    const double first = rows.front().t_s + offset_s;
    const double last = rows.back().t_s + offset_s;
    if (first > frames.front().t_s) {
        throw BadInput(path, 2, 1,
                       "gyro stream starts at camera time " + time_text(first) +
                           " s, after the first frame (t_s " + time_text(frames.front().t_s) +
                           "): it must cover every frame");
    }
    if (last < frames.back().t_s) {
        throw BadInput(path, static_cast<long>(rows.size()) + 1, 1,
                       "gyro stream ends at camera time " + time_text(last) +
                           " s, before the last frame (t_s " + time_text(frames.back().t_s) +
                           "): it must cover every frame");
    }
}

}  // namespace

namespace {

// Present in any form: a directory or device under a dataset file's name is then refused
// by the reader ("not a regular file") rather than skipped.
bool present(const std::string &path)
{
    std::error_code ec;
    return std::filesystem::exists(std::filesystem::path(path), ec);
}

}  // namespace

Dataset read_dataset(const std::string &dir)
{
    Dataset ds;
    ds.dir = dir;
    const auto p = [&dir](const char *name) { return join_path(dir, name); };
    ds.sensor = read_sensor_json(p("sensor.json"));
    ds.frames = read_frames_csv(p("frames.csv"), &ds.frames_have_image);

    const bool has_gyro = present(p("gyro.csv"));
    const bool has_inc = present(p("gyro_inc.csv"));
    if (has_gyro && has_inc) {
        throw BadInput(p("gyro_inc.csv"), 1, 1,
                       "both gyro.csv and gyro_inc.csv are present: give one gyro stream");
    }
    if ((has_gyro || has_inc) && !ds.sensor.gyro) {
        throw BadInput(p(has_gyro ? "gyro.csv" : "gyro_inc.csv"), 1, 1,
                       "gyro stream present but sensor.json has no \"gyro\" block");
    }
    const double offset = ds.sensor.gyro ? ds.sensor.gyro->time_offset_s : 0.0;
    if (has_gyro) {
        ds.gyro = read_gyro_csv(p("gyro.csv"));
        check_coverage(p("gyro.csv"), *ds.gyro, ds.frames, offset);
    }
    if (has_inc) {
        ds.gyro_inc = read_gyro_inc_csv(p("gyro_inc.csv"));
        check_coverage(p("gyro_inc.csv"), *ds.gyro_inc, ds.frames, offset);
    }
    if (present(p("velocity.csv"))) ds.velocity = read_velocity_csv(p("velocity.csv"));
    if (present(p("centroids.csv"))) {
        ds.centroids = read_centroids_csv(p("centroids.csv"), ds.frames);
    } else if (!ds.frames_have_image) {
        throw BadInput(p("frames.csv"), 1, 1,
                       "no star data: neither centroids.csv nor an image column in frames.csv");
    }
    if (present(p("table.csv"))) ds.table = read_table_csv(p("table.csv"), ds.frames);
    if (present(p("truth.json"))) ds.truth = read_truth_json(p("truth.json"));
    if (present(p("truth_attitude.csv"))) {
        ds.truth_attitude = read_truth_attitude_csv(p("truth_attitude.csv"), ds.frames);
    }
    if (present(p("attitudes.csv"))) {
        ds.attitudes = read_attitudes_csv(p("attitudes.csv"), ds.frames);
    }
    if (present(p("matches.csv"))) ds.matches = read_matches_csv(p("matches.csv"), ds.frames);
    if (present(p("gyro_attitude.csv"))) {
        ds.gyro_attitude = read_gyro_attitude_csv(p("gyro_attitude.csv"), ds.frames);
    }
    return ds;
}

void write_dataset(const Dataset &ds, const std::string &dir)
{
    ensure_dir(dir);
    const auto p = [&dir](const char *name) { return join_path(dir, name); };
    write_sensor_json(p("sensor.json"), ds.sensor);
    write_frames_csv(p("frames.csv"), ds.frames, ds.frames_have_image);
    if (ds.gyro) write_gyro_csv(p("gyro.csv"), *ds.gyro);
    if (ds.gyro_inc) write_gyro_inc_csv(p("gyro_inc.csv"), *ds.gyro_inc);
    if (ds.velocity) write_velocity_csv(p("velocity.csv"), *ds.velocity);
    if (ds.centroids) write_centroids_csv(p("centroids.csv"), *ds.centroids);
    if (ds.table) write_table_csv(p("table.csv"), *ds.table);
    if (ds.truth) write_truth_json(p("truth.json"), *ds.truth);
    if (ds.truth_attitude) write_truth_attitude_csv(p("truth_attitude.csv"), *ds.truth_attitude);
    if (ds.attitudes) write_attitudes_csv(p("attitudes.csv"), *ds.attitudes);
    if (ds.matches) write_matches_csv(p("matches.csv"), *ds.matches);
    if (ds.gyro_attitude) write_gyro_attitude_csv(p("gyro_attitude.csv"), *ds.gyro_attitude);
}

}  // namespace starcal_io
