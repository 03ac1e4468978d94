// Strictness of the dataset readers: every kind of malformed file of issue #4 and
// CONVENTIONS §5 is rejected with BadInput naming the file, line and column, with the
// message documented in docs/datasets.md; what the format allows (extra columns, any
// decimal notation, CRLF, BOM, quoted fields, matches.csv without rows) is accepted.
//
// The base dataset is written here as raw text, independent of the writers under test;
// each case changes one file and states the exact expected message, worked out by hand
// from the text (line, 1-based byte column of the offending field or JSON member key).
#include <functional>
#include <map>
#include <random>

#include "io/dataset.h"
#include "io_test_util.h"

using io_test::check;

namespace {

const char *kSensor =
    "{\n"
    "  \"width\": 64,\n"
    "  \"height\": 48,\n"
    "  \"pitch_mm\": [0.005, 0.005],\n"
    "  \"camera\": {\"cx\": 31.5, \"cy\": 23.5, \"f_mm\": 10.0, \"q1\": 0, \"q2\": 0, "
    "\"p1\": 0, \"p2\": 0},\n"
    "  \"mounting_q_sg\": [1, 0, 0, 0],\n"
    "  \"frame_rate_hz\": 5,\n"
    "  \"exposure_s\": 0.1,\n"
    "  \"gyro\": {\"rate_hz\": 10, \"bias_deg_h\": 0.01, \"arw_deg_rth\": 0.003},\n"
    "  \"catalog_epoch_jyear\": 2027.0\n"
    "}\n";

std::map<std::string, std::string> base_files()
{
    return {
        {"sensor.json", kSensor},
        {"frames.csv", "frame,t_s\n0,10.000000\n1,10.200000\n2,10.400000\n"},
        {"gyro.csv",
         "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n9.9,0.01,0,0\n10.0,0.01,0,0\n10.1,0.01,0,0\n"
         "10.2,0.01,0,0\n10.3,0.01,0,0\n10.4,0.01,0,0\n10.5,0.01,0,0\n"},
        {"centroids.csv",
         "frame,u_px,v_px,flux,hip\n0,10.5,20.25,1000,11767\n0,30,5,500,0\n"
         "1,11.5,21.25,990,11767\n2,12.5,22.25,980,11767\n"},
        {"velocity.csv", "t_s,vx_km_s,vy_km_s,vz_km_s\n10,29.8,0,0\n10.4,29.8,0.1,0\n"},
        {"table.csv", "frame,theta1_rad,theta2_rad\n0,0,0\n1,0.1,0\n2,0.2,0\n"},
        {"truth.json",
         "{\n  \"camera\": {\"cx\": 32, \"cy\": 23, \"f_mm\": 10.1, \"q1\": 2e-4, \"q2\": "
         "-4e-7, \"p1\": 2e-4, \"p2\": 2e-4},\n  \"mounting_q_sg\": [1, 0, 0, 0],\n"
         "  \"gyro_bias_rad_s\": [1e-8, 0, 0],\n  \"sim\": {\"seed\": 5}\n}\n"},
        {"truth_attitude.csv", "frame,qw,qx,qy,qz\n0,1,0,0,0\n1,0,1,0,0\n2,0.6,0.8,0,0\n"},
        {"attitudes.csv",
         "frame,qw,qx,qy,qz,n_matched,status\n0,1,0,0,0,5,ok\n1,,,,,0,no_solution\n"
         "2,0.6,0,0.8,0,4,ok\n"},
        {"matches.csv", "frame,u_px,v_px,hip\n0,10.5,20.25,11767\n2,12.5,22.25,11767\n"},
        {"gyro_attitude.csv", "frame,qw,qx,qy,qz\n0,1,0,0,0\n1,0.6,0,0,0.8\n2,0,0,0,1\n"},
    };
}

// A file's new content, or "" with remove = true to delete it.
struct Edit {
    std::string file;
    std::string content;
    bool remove = false;
};

Edit put(const std::string &f, const std::string &c) { return {f, c, false}; }
Edit del(const std::string &f) { return {f, "", true}; }
// sensor.json with one substring replaced.
Edit sensor_sub(const std::string &from, const std::string &to)
{
    std::string s = kSensor;
    const size_t at = s.find(from);
    if (at == std::string::npos) {
        std::fprintf(stderr, "test bug: \"%s\" not in the base sensor.json\n", from.c_str());
        std::abort();
    }
    s.replace(at, from.size(), to);
    return put("sensor.json", s);
}

struct Case {
    const char *name;
    std::vector<Edit> edits;
    std::string expect;    // what() with the directory prefix removed; "" = must read OK
    bool prefix = false;   // expect is a prefix of what() (the rest is a computed number)
};

int g_checks = 0;

void make(const io_test::TempDir &tmp, const std::vector<Edit> &edits)
{
    std::filesystem::remove_all(tmp.path());
    std::filesystem::create_directories(tmp.path());
    auto files = base_files();
    for (const Edit &e : edits) {
        if (e.remove) {
            files.erase(e.file);
        } else {
            files[e.file] = e.content;
        }
    }
    for (const auto &f : files) {
        std::filesystem::create_directories(
            std::filesystem::path(tmp.file(f.first)).parent_path());
        io_test::write_raw(tmp.file(f.first), f.second);
    }
}

// Reads the dataset; returns the message relative to the directory, or "" if it read.
std::string outcome(const io_test::TempDir &tmp, starcal_io::Dataset *out)
{
    try {
        *out = starcal_io::read_dataset(tmp.path());
        return "";
    } catch (const starcal_io::BadInput &e) {
        std::string w = e.what();
        const std::string pre = tmp.path() + "/";
        if (w.compare(0, pre.size(), pre) == 0) w = w.substr(pre.size());
        // The structured fields agree with the message.
        const std::string head = e.file() + ":" + std::to_string(e.line()) + ":" +
                                 std::to_string(e.column()) + ": " + e.problem();
        check(head == e.what(), std::string("BadInput fields vs what(): ") + e.what());
        return w;
    }
}

void run_case(const io_test::TempDir &tmp, const Case &c)
{
    make(tmp, c.edits);
    starcal_io::Dataset ds;
    const std::string got = outcome(tmp, &ds);
    ++g_checks;
    const bool ok = c.prefix ? got.compare(0, c.expect.size(), c.expect) == 0 && !got.empty()
                             : got == c.expect;
    check(ok, std::string(c.name) + ": expected \"" + c.expect + "\", got \"" + got + "\"");
}

std::vector<Case> cases()
{
    const std::string C = "centroids.csv";
    const std::string H = "frame,u_px,v_px,flux\n";
    std::string nul_frames = "frame,t_s\n0,10";
    nul_frames += '\0';
    nul_frames += "\n1,10.2\n";
    return {
        // ---- the valid base reads
        {"base dataset", {}, ""},
        // ---- missing column
        {"missing column", {put(C, "frame,u_px,v_px,hip\n0,1,2,3\n")},
         "centroids.csv:1:1: missing column \"flux\" (header: frame,u_px,v_px,hip)"},
        {"missing gyro column", {put("gyro.csv", "t_s,wx_rad_s,wy_rad_s\n9,0,0\n11,0,0\n")},
         "gyro.csv:1:1: missing column \"wz_rad_s\" (header: t_s,wx_rad_s,wy_rad_s)"},
        {"missing quaternion column",
         {put("truth_attitude.csv", "frame,qw,qx,qz\n0,1,0,0\n")},
         "truth_attitude.csv:1:1: missing column \"qy\" (header: frame,qw,qx,qz)"},
        {"duplicate column", {put(C, "frame,u_px,v_px,flux,u_px\n0,1,2,3,4\n")},
         "centroids.csv:1:22: duplicate column \"u_px\" in header"},
        // ---- non-numeric / non-finite
        {"non-numeric", {put(C, H + "0,10.5,abc,1000\n")},
         "centroids.csv:2:8: column \"v_px\": non-numeric field \"abc\""},
        {"hex is not decimal", {put(C, H + "0,0x10,1,1\n")},
         "centroids.csv:2:3: column \"u_px\": non-numeric field \"0x10\""},
        {"two points", {put(C, H + "0,1.2.3,1,1\n")},
         "centroids.csv:2:3: column \"u_px\": non-numeric field \"1.2.3\""},
        {"decimal comma", {put(C, H + "0,\"1,5\",1,1\n")},
         "centroids.csv:2:3: column \"u_px\": non-numeric field \"1,5\""},
        {"empty numeric field", {put(C, H + "0,1,,1\n")},
         "centroids.csv:2:5: column \"v_px\": empty field, expected a number"},
        {"nan", {put(C, H + "0,nan,2,3\n")},
         "centroids.csv:2:3: column \"u_px\": non-finite value \"nan\""},
        {"-Infinity", {put(C, H + "0,1,-Infinity,3\n")},
         "centroids.csv:2:5: column \"v_px\": non-finite value \"-Infinity\""},
        {"overflow", {put(C, H + "0,1,2,1e999\n")},
         "centroids.csv:2:7: column \"flux\": non-finite value \"1e999\""},
        {"inf in gyro",
         {put("gyro.csv", "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n9,0,0,0\n10,inf,0,0\n11,0,0,0\n")},
         "gyro.csv:3:4: column \"wx_rad_s\": non-finite value \"inf\""},
        {"non-finite time", {put("frames.csv", "frame,t_s\n0,NaN\n")},
         "frames.csv:2:3: column \"t_s\": non-finite value \"NaN\""},
        // ---- non-monotonic time
        {"repeated gyro time",
         {put("gyro.csv",
              "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n9.9,0,0,0\n10.0,0,0,0\n10.0,0,0,0\n11,0,0,0\n")},
         "gyro.csv:4:1: column \"t_s\": non-monotonic time: 10.0 is not after the previous "
         "row's 10.0"},
        {"frames backwards", {put("frames.csv", "frame,t_s\n0,10\n1,9\n2,10.4\n")},
         "frames.csv:3:3: column \"t_s\": non-monotonic time: 9 is not after the previous "
         "row's 10"},
        {"velocity backwards",
         {put("velocity.csv", "t_s,vx_km_s,vy_km_s,vz_km_s\n10,1,0,0\n9.5,1,0,0\n")},
         "velocity.csv:3:1: column \"t_s\": non-monotonic time: 9.5 is not after the "
         "previous row's 10"},
        {"gyro_inc backwards",
         {del("gyro.csv"),
          put("gyro_inc.csv", "t_s,dx_rad,dy_rad,dz_rad\n9,0,0,0\n11,0,0,0\n10.9,0,0,0\n")},
         "gyro_inc.csv:4:1: column \"t_s\": non-monotonic time: 10.9 is not after the "
         "previous row's 11"},
        // ---- duplicate frame ids
        {"duplicate frame", {put("frames.csv", "frame,t_s\n0,10\n1,10.2\n1,10.4\n")},
         "frames.csv:4:1: column \"frame\": duplicate frame id 1 (first on line 3)"},
        {"duplicate truth attitude",
         {put("truth_attitude.csv", "frame,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,0,0\n1,1,0,0,0\n")},
         "truth_attitude.csv:4:1: column \"frame\": duplicate frame id 1"},
        {"duplicate table row",
         {put("table.csv", "frame,theta1_rad,theta2_rad\n0,0,0\n0,0,0\n")},
         "table.csv:3:1: column \"frame\": duplicate frame id 0"},
        // ---- frame ids not in frames.csv
        {"centroid frame absent", {put(C, H + "0,1,2,3\n7,1,2,3\n")},
         "centroids.csv:3:1: column \"frame\": frame 7 is not in frames.csv"},
        {"table frame absent", {put("table.csv", "frame,theta1_rad,theta2_rad\n0,0,0\n5,0,0\n")},
         "table.csv:3:1: column \"frame\": frame 5 is not in frames.csv"},
        {"truth attitude frame absent",
         {put("truth_attitude.csv", "frame,qw,qx,qy,qz\n9,1,0,0,0\n")},
         "truth_attitude.csv:2:1: column \"frame\": frame 9 is not in frames.csv"},
        {"match frame absent", {put("matches.csv", "frame,u_px,v_px,hip\n3,1,2,3\n")},
         "matches.csv:2:1: column \"frame\": frame 3 is not in frames.csv"},
        {"centroids out of frame order", {put(C, H + "0,1,2,3\n1,1,2,3\n0,1,2,3\n")},
         "centroids.csv:4:1: column \"frame\": frame 0 after frame 1: rows must follow the "
         "order of frames.csv"},
        // ---- header with no rows
        {"centroids without rows", {put(C, H)}, "centroids.csv:2:1: header but no rows"},
        {"frames without rows", {put("frames.csv", "frame,t_s\n")},
         "frames.csv:2:1: header but no rows"},
        {"gyro without rows", {put("gyro.csv", "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n")},
         "gyro.csv:2:1: header but no rows"},
        {"truth attitude without rows", {put("truth_attitude.csv", "frame,qw,qx,qy,qz\n")},
         "truth_attitude.csv:2:1: header but no rows"},
        {"matches without rows is allowed", {put("matches.csv", "frame,u_px,v_px,hip\n")}, ""},
        {"empty file", {put(C, "")}, "centroids.csv:1:1: empty file: expected a header line"},
        // ---- truncated / ragged lines
        {"truncated last line", {put(C, H + "0,1,2,3\n1,1.5,2")},
         "centroids.csv:3:8: last line has no newline: truncated file"},
        {"complete last line without newline",
         {put("gyro.csv", "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n9,0,0,0\n11,0,0,0")},
         "gyro.csv:3:9: last line has no newline: truncated file"},
        {"short row", {put(C, H + "0,1,2\n1,1,2,3\n")},
         "centroids.csv:2:1: expected 4 fields as in the header, found 3"},
        {"long row", {put(C, H + "0,1,2,3,4\n")},
         "centroids.csv:2:1: expected 4 fields as in the header, found 5"},
        {"empty line", {put(C, H + "0,1,2,3\n\n1,1,2,3\n")}, "centroids.csv:3:1: empty line"},
        {"unterminated quote", {put("frames.csv", "frame,t_s\n0,\"10\n")},
         "frames.csv:2:3: unterminated quoted field"},
        // ---- not text
        {"NUL byte", {put("frames.csv", nul_frames)}, "frames.csv:2:5: NUL byte: not a text file"},
        {"binary garbage (PNG signature)", {put(C, std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16))},
         "centroids.csv:1:1: invalid UTF-8: not a text file"},
        {"control byte", {put(C, H + "0,1,2,3\x01\n")},
         "centroids.csv:2:8: control byte 0x01: not a text file"},
        {"lone CR", {put(C, H + "0,1,2,3\r1,1,2,3\n")},
         "centroids.csv:2:8: CR not followed by LF: not a text file"},
        {"binary sensor.json", {put("sensor.json", std::string("{\"width\": \xff\xfe}\n"))},
         "sensor.json:1:11: invalid UTF-8: not a text file"},
        {"overlong UTF-8", {put(C, H + "0,1,2,3\xc0\xaf\n")},
         "centroids.csv:2:8: invalid UTF-8: not a text file"},
        // ---- JSON types and values
        {"width as string", {sensor_sub("\"width\": 64", "\"width\": \"64\"")},
         "sensor.json:2:3: member \"width\": expected an integer, got string"},
        {"width not integral", {sensor_sub("\"width\": 64", "\"width\": 64.5")},
         "sensor.json:2:3: member \"width\": expected an integer in 1..1000000"},
        {"pitch of one", {sensor_sub("[0.005, 0.005]", "[0.005]")},
         "sensor.json:4:3: member \"pitch_mm\": expected an array of 2 numbers, got an "
         "array of 1"},
        {"pitch as number", {sensor_sub("[0.005, 0.005]", "0.005")},
         "sensor.json:4:3: member \"pitch_mm\": expected an array of 2 numbers, got number"},
        {"pitch element string", {sensor_sub("[0.005, 0.005]", "[0.005, \"x\"]")},
         "sensor.json:4:3: member \"pitch_mm\": expected a number in the array, got string"},
        {"camera as number",
         {sensor_sub("{\"cx\": 31.5, \"cy\": 23.5, \"f_mm\": 10.0, \"q1\": 0, \"q2\": 0, "
                     "\"p1\": 0, \"p2\": 0}",
                     "5")},
         "sensor.json:5:3: member \"camera\": expected an object, got number"},
        {"f_mm as string", {sensor_sub("\"f_mm\": 10.0", "\"f_mm\": \"10\"")},
         "sensor.json:5:38: member \"camera.f_mm\": expected a number, got string"},
        {"f_mm missing", {sensor_sub("\"f_mm\": 10.0, ", "")},
         "sensor.json:5:13: missing member \"f_mm\" in \"camera\""},
        {"f_mm zero", {sensor_sub("\"f_mm\": 10.0", "\"f_mm\": 0")},
         "sensor.json:5:38: member \"camera.f_mm\": must be > 0"},
        {"rate_hz boolean", {sensor_sub("\"rate_hz\": 10", "\"rate_hz\": true")},
         "sensor.json:9:12: member \"gyro.rate_hz\": expected a number, got boolean"},
        {"gyro as string",
         {sensor_sub("{\"rate_hz\": 10, \"bias_deg_h\": 0.01, \"arw_deg_rth\": 0.003}",
                     "\"none\"")},
         "sensor.json:9:3: member \"gyro\": expected an object, got string"},
        {"camera null", {sensor_sub("{\"cx\": 31.5, \"cy\": 23.5, \"f_mm\": 10.0, \"q1\": 0, "
                                    "\"q2\": 0, \"p1\": 0, \"p2\": 0}",
                                    "null")},
         "sensor.json:5:3: member \"camera\": must not be null"},
        {"mounting not unit", {sensor_sub("[1, 0, 0, 0]", "[0.7071, 0.7071, 0, 0]")},
         "sensor.json:6:3: member \"mounting_q_sg\": not a unit quaternion (|q| = ", true},
        {"mounting qw < 0", {sensor_sub("[1, 0, 0, 0]", "[-1, 0, 0, 0]")},
         "sensor.json:6:3: member \"mounting_q_sg\": qw < 0 (files store quaternions with "
         "qw >= 0)"},
        {"missing catalog epoch", {sensor_sub(",\n  \"catalog_epoch_jyear\": 2027.0", "")},
         "sensor.json:1:1: missing member \"catalog_epoch_jyear\""},
        {"duplicate member", {sensor_sub("  \"height\": 48,\n", "  \"width\": 65,\n")},
         "sensor.json:3:3: duplicate member \"width\""},
        {"top level array", {put("sensor.json", "[1, 2]\n")},
         "sensor.json:1:1: expected a JSON object, got array"},
        {"JSON syntax", {sensor_sub("\"width\": 64,", "\"width\": 64")},
         "sensor.json:3:10: invalid JSON: syntax error while parsing object - unexpected "
         "string literal; expected '}'"},
        {"JSON number overflow", {sensor_sub("\"frame_rate_hz\": 5", "\"frame_rate_hz\": 1e999")},
         "sensor.json:7:20: non-finite value (number out of range)"},
        {"empty sensor.json", {put("sensor.json", "")},
         "sensor.json:1:1: invalid JSON: syntax error while parsing value - unexpected end of "
         "input; expected '[', '{', or a literal"},
        {"bad utc_t0",
         {sensor_sub("\"catalog_epoch_jyear\": 2027.0",
                     "\"catalog_epoch_jyear\": 2027.0,\n  \"utc_t0\": \"2026-13-01T00:00:00Z\"")},
         "sensor.json:11:3: member \"utc_t0\": expected \"YYYY-MM-DDTHH:MM:SS[.f]Z\", got "
         "\"2026-13-01T00:00:00Z\""},
        {"site without utc_t0",
         {sensor_sub("\"catalog_epoch_jyear\": 2027.0",
                     "\"catalog_epoch_jyear\": 2027.0,\n  \"site\": {\"lat_deg\": 28.4, "
                     "\"lon_deg\": 114.1, \"height_m\": 1389, \"pressure_hpa\": 860, "
                     "\"temperature_c\": 5}")},
         "sensor.json:11:3: member \"site\": requires \"utc_t0\" (refraction needs each "
         "frame's UTC)"},
        {"site and utc_t0 accepted",
         {sensor_sub("\"catalog_epoch_jyear\": 2027.0",
                     "\"catalog_epoch_jyear\": 2027.0,\n  \"utc_t0\": \"2026-12-12T16:13:16Z\","
                     "\n  \"site\": {\"lat_deg\": 28.4, \"lon_deg\": 114.1, \"height_m\": 1389, "
                     "\"pressure_hpa\": 860, \"temperature_c\": 5}")},
         ""},
        {"truth bias of two",
         {put("truth.json", "{\"camera\": {\"cx\": 1, \"cy\": 1, \"f_mm\": 1, \"q1\": 0, "
                            "\"q2\": 0, \"p1\": 0, \"p2\": 0},\n\"gyro_bias_rad_s\": [0, 0]}\n")},
         "truth.json:2:1: member \"gyro_bias_rad_s\": expected an array of 3 numbers, got an "
         "array of 2"},
        {"sensor.json missing", {del("sensor.json")}, "sensor.json:1:1: cannot open file"},
        {"frames.csv missing", {del("frames.csv")}, "frames.csv:1:1: cannot open file"},
        // ---- quaternions in CSV
        {"truth attitude not unit",
         {put("truth_attitude.csv", "frame,qw,qx,qy,qz\n0,1,0,0,0.1\n")},
         "truth_attitude.csv:2:3: column \"qw\": not a unit quaternion (|q| = ", true},
        {"6-decimal quaternion is not unit",
         {put("gyro_attitude.csv",
              "frame,qw,qx,qy,qz\n0,0.683013,-0.183013,-0.183013,-0.683013\n")},
         "gyro_attitude.csv:2:3: column \"qw\": not a unit quaternion (|q| = ", true},
        {"gyro attitude qw < 0", {put("gyro_attitude.csv", "frame,qw,qx,qy,qz\n0,-1,0,0,0\n")},
         "gyro_attitude.csv:2:3: column \"qw\": qw < 0 (files store quaternions with qw >= 0)"},
        // ---- attitudes.csv statuses
        {"ok without quaternion",
         {put("attitudes.csv", "frame,qw,qx,qy,qz,n_matched,status\n0,,,,,5,ok\n")},
         "attitudes.csv:2:3: column \"qw\": status ok needs a quaternion"},
        {"no_solution with quaternion",
         {put("attitudes.csv", "frame,qw,qx,qy,qz,n_matched,status\n0,1,0,0,0,0,no_solution\n")},
         "attitudes.csv:2:3: column \"qw\": status no_solution needs an empty quaternion"},
        {"partial quaternion",
         {put("attitudes.csv", "frame,qw,qx,qy,qz,n_matched,status\n0,1,,,,0,no_solution\n")},
         "attitudes.csv:2:3: column \"qw\": quaternion partly empty: give all of qw,qx,qy,qz "
         "or none"},
        {"status not a word",
         {put("attitudes.csv", "frame,qw,qx,qy,qz,n_matched,status\n0,1,0,0,0,5,OK\n")},
         "attitudes.csv:2:13: column \"status\": status \"OK\" is not a word of [a-z0-9_]"},
        {"other documented status",
         {put("attitudes.csv",
              "frame,qw,qx,qy,qz,n_matched,status\n0,,,,,2,too_few_stars\n")},
         ""},
        {"negative n_matched",
         {put("attitudes.csv", "frame,qw,qx,qy,qz,n_matched,status\n0,1,0,0,0,-5,ok\n")},
         "attitudes.csv:2:11: column \"n_matched\": integer -5 outside 0..9223372036854775807"},
        // ---- integers
        {"negative frame id", {put("frames.csv", "frame,t_s\n-1,10\n")},
         "frames.csv:2:1: column \"frame\": integer -1 outside 0..9223372036854775807"},
        {"sign on sign", {put("frames.csv", "frame,t_s\n+-1,10\n")},
         "frames.csv:2:1: column \"frame\": not an integer \"+-1\""},
        {"fractional frame id", {put("frames.csv", "frame,t_s\n1.5,10\n")},
         "frames.csv:2:1: column \"frame\": not an integer \"1.5\""},
        {"negative hip", {put(C, "frame,u_px,v_px,flux,hip\n0,1,2,3,-4\n")},
         "centroids.csv:2:9: column \"hip\": integer -4 outside 0..4294967295"},
        // ---- cross-file rules
        {"gyro starts late",
         {put("gyro.csv", "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n10.1,0,0,0\n10.5,0,0,0\n")},
         "gyro.csv:2:1: gyro stream starts at camera time 10.100000 s, after the first frame "
         "(t_s 10.000000): it must cover every frame"},
        {"gyro ends early",
         {put("gyro.csv", "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n9,0,0,0\n10,0,0,0\n10.3,0,0,0\n")},
         "gyro.csv:4:1: gyro stream ends at camera time 10.300000 s, before the last frame "
         "(t_s 10.400000): it must cover every frame"},
        {"time offset moves the stream late",
         {sensor_sub("\"arw_deg_rth\": 0.003", "\"arw_deg_rth\": 0.003, \"time_offset_s\": 0.2")},
         "gyro.csv:2:1: gyro stream starts at camera time 10.100000 s, after the first frame "
         "(t_s 10.000000): it must cover every frame"},
        {"time offset within the margin",
         {sensor_sub("\"arw_deg_rth\": 0.003", "\"arw_deg_rth\": 0.003, \"time_offset_s\": 0.05")},
         ""},
        {"both gyro streams",
         {put("gyro_inc.csv", "t_s,dx_rad,dy_rad,dz_rad\n9,0,0,0\n11,0,0,0\n")},
         "gyro_inc.csv:1:1: both gyro.csv and gyro_inc.csv are present: give one gyro stream"},
        {"gyro_inc alone",
         {del("gyro.csv"), put("gyro_inc.csv", "t_s,dx_rad,dy_rad,dz_rad\n9,0,0,0\n11,0,0,0\n")},
         ""},
        {"gyro stream without gyro block",
         {sensor_sub("{\"rate_hz\": 10, \"bias_deg_h\": 0.01, \"arw_deg_rth\": 0.003}", "null")},
         "gyro.csv:1:1: gyro stream present but sensor.json has no \"gyro\" block"},
        {"no gyro at all", {sensor_sub("{\"rate_hz\": 10, \"bias_deg_h\": 0.01, "
                                       "\"arw_deg_rth\": 0.003}",
                                       "null"),
                            del("gyro.csv")},
         ""},
        {"no star data", {del(C)},
         "frames.csv:1:1: no star data: neither centroids.csv nor an image column in frames.csv"},
        {"image missing", {del(C), put("frames.csv", "frame,t_s,image\n0,10.000000,images/a.png\n")},
         "frames.csv:2:13: column \"image\": image file not found: images/a.png"},
        {"image present",
         {del(C),
          put("frames.csv",
              "frame,t_s,image\n0,10,images/a.png\n1,10.2,b.png\n2,10.4,\"images/c, d.png\"\n"),
          put("images/a.png", "not decoded by read_dataset"), put("b.png", "x"),
          put("images/c, d.png", "x")},
         ""},
        {"empty image cell", {put("frames.csv", "frame,t_s,image\n0,10,\n")},
         "frames.csv:2:6: column \"image\": empty image path"},
    };
}

// Accepted forms: values are checked against the text, parsed independently by hand.
void accepted_forms(const io_test::TempDir &tmp)
{
    starcal_io::Dataset ds;
    // Extra columns before, between and after; quoted and padded fields; decimal forms.
    make(tmp, {put("centroids.csv",
                   "x_extra,frame,u_px,note,v_px,flux,hip,tail\n"
                   "a,0,+1,\"q, with comma\",.5,5.,11767,z\n"
                   "b,0,1E3,n,-2.5e-3,  7 ,0,z\n"
                   "c,1,\"8\",n,1e-400,4.9e-324,12,z\n"
                   "d,2,1e+2,n,0,0,13,z\n")});
    std::string got = outcome(tmp, &ds);
    ++g_checks;
    check(got.empty(), "accepted forms read: " + got);
    if (got.empty() && ds.centroids && ds.centroids->size() == 4) {
        const auto &c = *ds.centroids;
        ++g_checks;
        check(c[0].frame == 0 && c[0].u_px == 1.0 && c[0].v_px == 0.5 && c[0].flux == 5.0 &&
                  c[0].hip && *c[0].hip == 11767u,
              "row 1 values");
        check(c[1].u_px == 1000.0 && c[1].v_px == -0.0025 && c[1].flux == 7.0 && *c[1].hip == 0u,
              "row 2 values");
        check(c[2].frame == 1 && c[2].u_px == 8.0 && c[2].v_px == 0.0 &&
                  c[2].flux == 4.9406564584124654e-324,
              "row 3 values (quoted, underflow to 0, smallest subnormal)");
        check(c[3].u_px == 100.0, "row 4 value");
    } else {
        check(false, "accepted forms: 4 centroids");
    }
    // CRLF line ends and a UTF-8 byte-order mark (spreadsheet exports).
    make(tmp, {put("frames.csv", "\xEF\xBB\xBF" "frame,t_s,exposure_ms\r\n0,10,150\r\n1,10.2,150\r\n"
                                 "2,10.4,150\r\n")});
    got = outcome(tmp, &ds);
    ++g_checks;
    check(got.empty() && ds.frames.size() == 3 && ds.frames[1].id == 1 &&
              ds.frames[1].t_s == 10.2 && !ds.frames_have_image,
          "CRLF + BOM frames.csv: " + got);
    // Base values, spot checks of every file.
    make(tmp, {});
    got = outcome(tmp, &ds);
    ++g_checks;
    check(got.empty(), "base reads");
    if (!got.empty()) return;
    const auto &s = ds.sensor;
    check(s.width == 64 && s.height == 48 && s.pitch_mm[0] == 0.005 && s.camera.cy == 23.5 &&
              s.camera.f_mm == 10.0 && s.mounting_q_sg && (*s.mounting_q_sg)[0] == 1.0 &&
              s.frame_rate_hz && *s.frame_rate_hz == 5.0 && s.gyro && s.gyro->rate_hz == 10.0 &&
              s.gyro->time_offset_s == 0.0 && s.row_time_s == 0.0 &&
              s.catalog_epoch_jyear == 2027.0 && !s.centroid_sigma_px && !s.site && !s.utc_t0 &&
              s.extra_json.empty(),
          "sensor.json values and defaults");
    check(ds.gyro && ds.gyro->size() == 7 && (*ds.gyro)[6].t_s == 10.5 &&
              (*ds.gyro)[0].w[0] == 0.01,
          "gyro.csv values");
    check(ds.velocity && (*ds.velocity)[1].v_km_s[1] == 0.1, "velocity.csv values");
    check(ds.table && (*ds.table)[2].theta1_rad == 0.2, "table.csv values");
    check(ds.truth && ds.truth->camera.q2 == -4e-7 && ds.truth->gyro_bias_rad_s &&
              (*ds.truth->gyro_bias_rad_s)[0] == 1e-8 &&
              ds.truth->extra_json == "{\"sim\":{\"seed\":5}}",
          "truth.json values and kept extra member");
    check(ds.truth_attitude && (*ds.truth_attitude)[2].q_si[1] == 0.8, "truth_attitude values");
    check(ds.attitudes && ds.attitudes->size() == 3 && !(*ds.attitudes)[1].q_si &&
              (*ds.attitudes)[1].status == "no_solution" && (*ds.attitudes)[2].n_matched == 4 &&
              (*(*ds.attitudes)[2].q_si)[2] == 0.8,
          "attitudes.csv values");
    check(ds.matches && (*ds.matches)[1].frame == 2 && (*ds.matches)[1].hip == 11767u,
          "matches.csv values");
    check(ds.gyro_attitude && (*ds.gyro_attitude)[1].q[3] == 0.8, "gyro_attitude values");
}

// Random binary files: rejected as BadInput (never a crash or another exception).
void random_garbage(const io_test::TempDir &tmp)
{
    std::mt19937 gen(99);
    const char *targets[] = {"sensor.json", "frames.csv", "gyro.csv", "centroids.csv",
                             "truth.json", "attitudes.csv"};
    for (int i = 0; i < 60; ++i) {
        std::string junk(static_cast<size_t>(1 + gen() % 300), '\0');
        for (char &ch : junk) ch = static_cast<char>(gen() & 0xFF);
        const std::string target = targets[i % 6];
        make(tmp, {put(target, junk)});
        starcal_io::Dataset ds;
        bool bad = false;
        try {
            ds = starcal_io::read_dataset(tmp.path());
        } catch (const starcal_io::BadInput &e) {
            bad = std::string(e.what()).find(target + ":") != std::string::npos;
        } catch (const std::exception &e) {
            check(false, std::string("garbage gave a non-BadInput exception: ") + e.what());
        }
        ++g_checks;
        check(bad, "random garbage in " + target + " rejected naming the file");
    }
}

// A directory where a file should be.
void not_regular(const io_test::TempDir &tmp)
{
    for (const char *name : {"sensor.json", "centroids.csv"}) {
        make(tmp, {del(name)});
        std::filesystem::create_directories(tmp.file(name));
        starcal_io::Dataset ds;
        ++g_checks;
        const std::string got = outcome(tmp, &ds);
        check(got == std::string(name) + ":1:1: not a regular file",
              std::string(name) + " as a directory: " + got);
    }
}

// Valid files cut short or with one byte changed: either still valid or BadInput naming a
// file of the dataset (a changed frames.csv can make another file's frame ids wrong),
// never another exception. Truncation inside a line is always refused.
void mutations(const io_test::TempDir &tmp)
{
    std::mt19937 gen(4242);
    const auto files = base_files();
    const char printable[] = "0123456789.,-+eE\"\n :{}[]ax";
    int unexpected = 0;
    int truncations_accepted = 0;
    for (int i = 0; i < 400; ++i) {
        auto it = files.begin();
        std::advance(it, static_cast<long>(gen() % files.size()));
        std::string text = it->second;
        const size_t at = gen() % text.size();
        const bool truncate = (i % 2) == 0;
        if (truncate) {
            text.resize(at);
        } else {
            text[at] = printable[gen() % (sizeof printable - 1)];
        }
        make(tmp, {put(it->first, text)});
        try {
            (void)starcal_io::read_dataset(tmp.path());
            // A CSV cut inside a line must not read (a cut at a line end may).
            if (truncate && it->first.find(".csv") != std::string::npos && !text.empty() &&
                text.back() != '\n') {
                ++truncations_accepted;
            }
        } catch (const starcal_io::BadInput &e) {
            if (e.file().rfind(tmp.path() + "/", 0) != 0) ++unexpected;
        } catch (const std::exception &e) {
            std::fprintf(stderr, "mutation %d of %s: %s\n", i, it->first.c_str(), e.what());
            ++unexpected;
        }
    }
    g_checks += 2;
    check(unexpected == 0, "mutated files: only BadInput naming a dataset file");
    check(truncations_accepted == 0, "CSV cut inside a line is refused");
}

}  // namespace

int main()
{
    io_test::TempDir tmp("strict");
    not_regular(tmp);
    for (const Case &c : cases()) run_case(tmp, c);
    accepted_forms(tmp);
    random_garbage(tmp);
    mutations(tmp);
    return io_test::finish("test_io_strict", g_checks);
}
