// Dataset I/O: readers and writers for every file of CONVENTIONS §5 (and sensor.json /
// truth.json for §6's sensor_calibrated.json). Plain structs, no hidden state.
//
// Every reader is strict: a malformed file throws BadInput whose what() is
//     <path>:<line>:<column>: <problem>
// (line and column 1-based; column counts bytes from the start of the line). The
// problem texts are listed in docs/datasets.md ("Error messages") and are stable.
// Writers produce files the readers accept: numbers with %.17g (they read back to the
// same double), times t_s with at least 6 decimals, quaternions with qw >= 0.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace starcal_io {

// ---------------------------------------------------------------- errors

/// Malformed input. what() == file + ":" + line + ":" + column + ": " + problem.
class BadInput : public std::runtime_error {
public:
    BadInput(const std::string &file, long line, long column, const std::string &problem);
    const std::string &file() const { return file_; }
    long line() const { return line_; }
    long column() const { return column_; }
    const std::string &problem() const { return problem_; }

private:
    std::string file_;
    long line_;
    long column_;
    std::string problem_;
};

// ---------------------------------------------------------------- sensor.json / truth.json

/// Camera model parameters of CONVENTIONS §4 (the JSON `camera` block).
struct CameraJson {
    double cx = 0.0;    ///< principal point column [px]
    double cy = 0.0;    ///< principal point row [px]
    double f_mm = 0.0;  ///< focal length [mm], > 0
    double q1 = 0.0;    ///< radial [mm^-2]
    double q2 = 0.0;    ///< radial [mm^-4]
    double p1 = 0.0;    ///< tangential [mm^-1]
    double p2 = 0.0;    ///< tangential [mm^-1]
};

/// The `gyro` block of sensor.json.
struct GyroJson {
    double rate_hz = 0.0;        ///< sample rate [Hz], > 0
    double bias_deg_h = 0.0;     ///< 1 sigma per axis of the turn-on bias [deg/h], >= 0
    double arw_deg_rth = 0.0;    ///< angle random walk [deg/sqrt(h)], >= 0
    double time_offset_s = 0.0;  ///< sample stamped t_s was taken at camera time t_s + this
};

/// The optional `site` block (ground data; requires utc_t0).
struct SiteJson {
    double lat_deg = 0.0;        ///< geodetic latitude [deg], -90..90
    double lon_deg = 0.0;        ///< longitude, east positive [deg]
    double height_m = 0.0;       ///< height above the ellipsoid [m]
    double pressure_hpa = 0.0;   ///< air pressure [hPa], >= 0
    double temperature_c = 0.0;  ///< air temperature [deg C]
};

/// sensor.json (also sensor_calibrated.json). Nullable fields are std::optional
/// (JSON null and an absent key both read as std::nullopt; writers write null).
struct SensorJson {
    int width = 0;                                        ///< [px], > 0
    int height = 0;                                       ///< [px], > 0
    std::array<double, 2> pitch_mm{{0.0, 0.0}};           ///< (pu, pv) [mm/px], > 0
    CameraJson camera;                                    ///< initial camera
    std::optional<std::array<double, 4>> mounting_q_sg;   ///< q_SG (w,x,y,z), unit, w >= 0
    std::optional<double> frame_rate_hz;                  ///< [Hz], > 0
    std::optional<double> exposure_s;                     ///< [s], >= 0
    std::optional<GyroJson> gyro;
    double row_time_s = 0.0;                              ///< rolling shutter [s/row], 0 = global
    double catalog_epoch_jyear = 0.0;                     ///< Julian year of star positions
    std::optional<double> centroid_sigma_px;              ///< [px], >= 0
    std::optional<std::array<double, 3>> observer_velocity_km_s;  ///< ICRS [km/s]
    std::optional<std::string> utc_t0;                    ///< "YYYY-MM-DDTHH:MM:SS[.f]Z"
    std::optional<SiteJson> site;
    /// Unknown top-level members, kept verbatim as a JSON object text ("" = none) so that
    /// reading and rewriting a file (e.g. into sensor_calibrated.json) loses nothing.
    std::string extra_json;
};

/// truth.json (simulated data).
struct Truth {
    CameraJson camera;                                   ///< true camera
    std::optional<std::array<double, 4>> mounting_q_sg;  ///< true q_SG
    std::optional<std::array<double, 3>> gyro_bias_rad_s;  ///< true bias in G [rad/s]
    std::string extra_json;                              ///< unknown members (e.g. "sim")
};

// ---------------------------------------------------------------- CSV rows

/// gyro.csv: instantaneous angular rate of G relative to I, in G.
struct GyroSample {
    double t_s = 0.0;                      ///< gyro clock [s]
    std::array<double, 3> w{{0, 0, 0}};    ///< wx,wy,wz [rad/s]
};

/// gyro_inc.csv: rotation increment in G over (previous t_s, t_s].
struct GyroIncrement {
    double t_s = 0.0;
    std::array<double, 3> d{{0, 0, 0}};    ///< dx,dy,dz [rad]
};

/// velocity.csv: ICRS observer velocity.
struct Velocity {
    double t_s = 0.0;
    std::array<double, 3> v_km_s{{0, 0, 0}};
};

/// frames.csv.
struct Frame {
    int64_t id = 0;      ///< `frame`, >= 0, unique
    double t_s = 0.0;    ///< mid-exposure time of the centre row [s], strictly increasing
    std::string image;   ///< path relative to the dataset; "" when there is no image column
};

/// centroids.csv.
struct Centroid {
    int64_t frame = 0;
    double u_px = 0.0;
    double v_px = 0.0;
    double flux = 0.0;
    std::optional<uint32_t> hip;   ///< simulated data only: true HIP, 0 = false star
};

/// table.csv (rotation-table data).
struct TableRow {
    int64_t frame = 0;
    double theta1_rad = 0.0;
    double theta2_rad = 0.0;
};

/// truth_attitude.csv: q_SI per frame.
struct TruthAttitude {
    int64_t frame = 0;
    std::array<double, 4> q_si{{1, 0, 0, 0}};
};

/// attitudes.csv (identify): q_SI per frame; q_si is empty exactly when unsolved.
struct Attitude {
    int64_t frame = 0;
    std::optional<std::array<double, 4>> q_si;  ///< required when status == "ok"
    int64_t n_matched = 0;                       ///< >= 0
    std::string status;                          ///< "ok", "no_solution" or another [a-z0-9_]+
};

/// matches.csv (identify).
struct Match {
    int64_t frame = 0;
    double u_px = 0.0;   ///< copied unchanged from centroids.csv
    double v_px = 0.0;
    uint32_t hip = 0;    ///< identified star
};

/// gyro_attitude.csv (propagate): R(q) = C_SG dC_G(0->k) C_SG^T.
struct GyroAttitude {
    int64_t frame = 0;
    std::array<double, 4> q{{1, 0, 0, 0}};
};

bool operator==(const CameraJson &a, const CameraJson &b);
bool operator==(const GyroJson &a, const GyroJson &b);
bool operator==(const SiteJson &a, const SiteJson &b);
bool operator==(const SensorJson &a, const SensorJson &b);
bool operator==(const Truth &a, const Truth &b);
bool operator==(const GyroSample &a, const GyroSample &b);
bool operator==(const GyroIncrement &a, const GyroIncrement &b);
bool operator==(const Velocity &a, const Velocity &b);
bool operator==(const Frame &a, const Frame &b);
bool operator==(const Centroid &a, const Centroid &b);
bool operator==(const TableRow &a, const TableRow &b);
bool operator==(const TruthAttitude &a, const TruthAttitude &b);
bool operator==(const Attitude &a, const Attitude &b);
bool operator==(const Match &a, const Match &b);
bool operator==(const GyroAttitude &a, const GyroAttitude &b);

// ---------------------------------------------------------------- the dataset

/// A dataset directory. Absent files are std::nullopt (an empty vector means a file with
/// a header and no rows, allowed only for matches.csv).
struct Dataset {
    std::string dir;                       ///< where it was read from ("" if built in memory)
    SensorJson sensor;                     ///< sensor.json (required)
    std::vector<Frame> frames;             ///< frames.csv (required, >= 1 row)
    bool frames_have_image = false;        ///< frames.csv has the `image` column
    std::optional<std::vector<GyroSample>> gyro;          ///< gyro.csv
    std::optional<std::vector<GyroIncrement>> gyro_inc;   ///< gyro_inc.csv
    std::optional<std::vector<Velocity>> velocity;        ///< velocity.csv
    std::optional<std::vector<Centroid>> centroids;       ///< centroids.csv
    std::optional<std::vector<TableRow>> table;           ///< table.csv
    std::optional<Truth> truth;                           ///< truth.json
    std::optional<std::vector<TruthAttitude>> truth_attitude;  ///< truth_attitude.csv
    std::optional<std::vector<Attitude>> attitudes;       ///< attitudes.csv
    std::optional<std::vector<Match>> matches;            ///< matches.csv
    std::optional<std::vector<GyroAttitude>> gyro_attitude;  ///< gyro_attitude.csv
};

/// Equal content (ignores `dir`).
bool operator==(const Dataset &a, const Dataset &b);
inline bool operator!=(const Dataset &a, const Dataset &b) { return !(a == b); }

/// Reads the dataset in `dir`: sensor.json and frames.csv are required; every other file
/// of §5 is read when present. Cross-file rules: not both gyro.csv and gyro_inc.csv; a
/// gyro stream needs sensor.json's `gyro` block and covers every frame (in camera time,
/// t_s + time_offset_s); every frame id of centroids/table/truth_attitude/attitudes/
/// matches/gyro_attitude is in frames.csv, in frames.csv order; either centroids.csv or
/// an image column; every image file exists. Throws BadInput.
Dataset read_dataset(const std::string &dir);

/// Writes every present part of `ds` into `dir` (created with parents). Throws
/// std::runtime_error on I/O failure, std::invalid_argument for data the readers would
/// reject (non-finite numbers, negative frame ids, ...).
void write_dataset(const Dataset &ds, const std::string &dir);

/// Path of a frame's image: join_path(ds.dir, frame.image).
std::string image_path(const Dataset &ds, const Frame &frame);

// ---------------------------------------------------------------- per-file readers

SensorJson read_sensor_json(const std::string &path);
Truth read_truth_json(const std::string &path);
/// Checks ids unique and >= 0, t_s strictly increasing; image cells non-empty and each
/// image file present (relative to the directory of `path`). `has_image` (may be null)
/// receives whether the image column is present.
std::vector<Frame> read_frames_csv(const std::string &path, bool *has_image = nullptr);
/// t_s strictly increasing, >= 1 row.
std::vector<GyroSample> read_gyro_csv(const std::string &path);
std::vector<GyroIncrement> read_gyro_inc_csv(const std::string &path);
std::vector<Velocity> read_velocity_csv(const std::string &path);
/// The readers below check each frame id against `frames` (present, rows in frames.csv
/// order; at most one row per frame except in centroids.csv and matches.csv). Each needs
/// >= 1 row, except matches.csv.
std::vector<Centroid> read_centroids_csv(const std::string &path,
                                         const std::vector<Frame> &frames);
std::vector<TableRow> read_table_csv(const std::string &path, const std::vector<Frame> &frames);
std::vector<TruthAttitude> read_truth_attitude_csv(const std::string &path,
                                                   const std::vector<Frame> &frames);
std::vector<Attitude> read_attitudes_csv(const std::string &path,
                                         const std::vector<Frame> &frames);
std::vector<Match> read_matches_csv(const std::string &path, const std::vector<Frame> &frames);
std::vector<GyroAttitude> read_gyro_attitude_csv(const std::string &path,
                                                 const std::vector<Frame> &frames);

// ---------------------------------------------------------------- per-file writers

void write_sensor_json(const std::string &path, const SensorJson &s);
void write_truth_json(const std::string &path, const Truth &t);
/// Writes the image column iff `with_image`.
void write_frames_csv(const std::string &path, const std::vector<Frame> &frames,
                      bool with_image);
void write_gyro_csv(const std::string &path, const std::vector<GyroSample> &rows);
void write_gyro_inc_csv(const std::string &path, const std::vector<GyroIncrement> &rows);
void write_velocity_csv(const std::string &path, const std::vector<Velocity> &rows);
/// Writes the hip column iff every row has a hip (mixed rows: std::invalid_argument).
void write_centroids_csv(const std::string &path, const std::vector<Centroid> &rows);
void write_table_csv(const std::string &path, const std::vector<TableRow> &rows);
void write_truth_attitude_csv(const std::string &path, const std::vector<TruthAttitude> &rows);
void write_attitudes_csv(const std::string &path, const std::vector<Attitude> &rows);
void write_matches_csv(const std::string &path, const std::vector<Match> &rows);
void write_gyro_attitude_csv(const std::string &path, const std::vector<GyroAttitude> &rows);

// ---------------------------------------------------------------- number formatting

/// %.17g: reads back to the same double.
std::string format_double(double x);
/// At least 6 decimals, fixed notation, and reads back to the same double.
std::string format_time(double t_s);

}  // namespace starcal_io
