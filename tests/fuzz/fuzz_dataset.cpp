// libFuzzer: the host dataset reader (starcal_io::read_dataset). The first input byte
// picks which file of a minimal valid dataset (sensor.json, frames.csv, centroids.csv,
// gyro.csv) the rest of the input replaces. Property: the reader returns or throws
// starcal_io::BadInput; anything else (another exception, a crash, a sanitizer report)
// is a finding.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "io/dataset.h"

namespace {

const char *kSensor =
    "{\"width\": 64, \"height\": 48, \"pitch_mm\": [0.01, 0.01],\n"
    " \"camera\": {\"cx\": 31.5, \"cy\": 23.5, \"f_mm\": 5.0, \"q1\": 0, \"q2\": 0, \"p1\": 0, \"p2\": 0},\n"
    " \"gyro\": {\"rate_hz\": 100.0, \"bias_deg_h\": 0.01, \"arw_deg_rth\": 0.003}}\n";
const char *kFrames = "frame,t_s\n0,1.0\n1,1.2\n";
const char *kCentroids = "frame,u_px,v_px,flux\n0,10.5,11.25,100\n1,12,13,90.5\n";
const char *kGyro = "t_s,wx_rad_s,wy_rad_s,wz_rad_s\n0.99,0.01,0,0\n1.00,0.01,0,1e-3\n";
const char *kNames[4] = {"sensor.json", "frames.csv", "centroids.csv", "gyro.csv"};

std::string g_dir;

void write(const std::string &path, const uint8_t *p, size_t n)
{
    std::ofstream o(path, std::ios::binary | std::ios::trunc);
    o.write(reinterpret_cast<const char *>(p), static_cast<std::streamsize>(n));
}

void write(const std::string &path, const char *s)
{
    write(path, reinterpret_cast<const uint8_t *>(s), std::char_traits<char>::length(s));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (g_dir.empty()) {
        char tmpl[] = "/tmp/starcal_fuzz_dataset_XXXXXX";
        const char *d = mkdtemp(tmpl);
        if (d == nullptr) std::abort();
        g_dir = d;
    }
    write(g_dir + "/sensor.json", kSensor);
    write(g_dir + "/frames.csv", kFrames);
    write(g_dir + "/centroids.csv", kCentroids);
    write(g_dir + "/gyro.csv", kGyro);
    if (size > 0) {
        write(g_dir + "/" + kNames[data[0] % 4u], data + 1, size - 1);
    }
    try {
        const starcal_io::Dataset ds = starcal_io::read_dataset(g_dir);
        (void)ds;
    } catch (const starcal_io::BadInput &) {
        // the documented refusal
    }
    return 0;
}
