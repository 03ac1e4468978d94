// docs/datasets.md stays true: its worked-example datasets (fenced blocks tagged
// `example=<name> file=<file>`) are written out verbatim and read with read_dataset,
// their content checked against what the page says, and the error message the page
// shows is the one the reader gives.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "io/dataset.h"
#include "io/fs_util.h"
#include "io_test_util.h"

using io_test::check;

namespace {

int g_checks = 0;

// example name -> file name -> content, from the fenced blocks of the page.
std::map<std::string, std::map<std::string, std::string>> examples(const std::string &md)
{
    std::map<std::string, std::map<std::string, std::string>> out;
    std::istringstream in(md);
    std::string line;
    std::string ex;
    std::string file;
    std::string body;
    bool inside = false;
    while (std::getline(in, line)) {
        if (!inside && line.rfind("```", 0) == 0) {
            inside = true;
            body.clear();
            ex.clear();
            file.clear();
            const size_t e = line.find("example=");
            const size_t f = line.find("file=");
            if (e != std::string::npos && f != std::string::npos) {
                ex = line.substr(e + 8, line.find(' ', e) - e - 8);
                file = line.substr(f + 5);
            }
            continue;
        }
        if (inside && line == "```") {
            inside = false;
            if (!ex.empty()) out[ex][file] = body;
            continue;
        }
        if (inside) body += line + "\n";
    }
    return out;
}

}  // namespace

int main()
{
    const std::string md = io_test::read_raw(std::string(STARCAL_DOCS_DIR) + "/datasets.md");
    check(!md.empty(), "docs/datasets.md readable");
    const auto ex = examples(md);
    g_checks += 2;
    check(ex.count("bench") && ex.at("bench").size() == 5, "bench example has 5 files");
    check(ex.count("field") && ex.at("field").size() == 2, "field example has 2 files");
    io_test::TempDir tmp("docs");
    for (const auto &e : ex) {
        const std::string dir = tmp.file(e.first);
        starcal_io::ensure_dir(dir);
        for (const auto &f : e.second) io_test::write_raw(dir + "/" + f.first, f.second);
    }

    // bench: sensor with gyro and offset, 3 frames, 7 gyro samples covering them in camera
    // time, 9 centroids with an extra column, attitudes with a no_solution row.
    try {
        const starcal_io::Dataset b = starcal_io::read_dataset(tmp.file("bench"));
        g_checks += 6;
        check(b.sensor.gyro && b.sensor.gyro->time_offset_s == 0.002 &&
                  b.sensor.catalog_epoch_jyear == 2026.95 &&
                  b.sensor.extra_json == "{\"notes\":\"turntable run 3, unit SN 0042\"}",
              "bench sensor.json");
        check(b.frames.size() == 3 && b.frames[2].t_s == 1.4, "bench frames");
        check(b.gyro && b.gyro->size() == 7 && (*b.gyro)[0].t_s + 0.002 <= b.frames[0].t_s,
              "bench gyro covers the frames");
        check(b.centroids && b.centroids->size() == 9 && !(*b.centroids)[0].hip &&
                  (*b.centroids)[8].v_px == 939.23,
              "bench centroids");
        // The page's claim: about 13.8 px per frame along v, u nearly constant.
        bool moves = true;
        for (size_t i = 0; i < 3; ++i) {
            const auto &c0 = (*b.centroids)[i];
            const auto &c1 = (*b.centroids)[i + 3];
            moves = moves && std::fabs(c1.v_px - c0.v_px - 13.8) < 0.2 &&
                    std::fabs(c1.u_px - c0.u_px) < 0.05;
        }
        check(moves, "bench stars move ~13.8 px per frame along v");
        check(b.attitudes && b.attitudes->size() == 3 && !(*b.attitudes)[2].q_si,
              "bench attitudes");
    } catch (const std::exception &e) {
        check(false, std::string("bench reads: ") + e.what());
    }

    // field: images named in frames.csv must exist; then it reads (no centroids needed).
    bool refused = false;
    try {
        (void)starcal_io::read_dataset(tmp.file("field"));
    } catch (const starcal_io::BadInput &e) {
        refused = e.problem().find("image file not found") != std::string::npos;
    }
    ++g_checks;
    check(refused, "field without its images is refused");
    starcal_io::ensure_dir(tmp.file("field/images"));
    io_test::write_raw(tmp.file("field/images/IMG_0001.png"), "x");
    io_test::write_raw(tmp.file("field/images/IMG_0002.png"), "x");
    try {
        const starcal_io::Dataset f = starcal_io::read_dataset(tmp.file("field"));
        ++g_checks;
        check(!f.sensor.gyro && !f.sensor.mounting_q_sg && f.sensor.site &&
                  f.sensor.site->pressure_hpa == 860.0 && f.frames_have_image &&
                  !f.centroids && f.frames[1].image == "images/IMG_0002.png",
              "field example");
    } catch (const std::exception &e) {
        check(false, std::string("field reads: ") + e.what());
    }

    // The error shown on the page.
    std::string c = ex.at("bench").at("centroids.csv");
    const std::string from = "2,312.49,229.50,15260,95.3";
    c.replace(c.find(from), from.size(), "3,312.49,229.50,15260,95.3");
    io_test::write_raw(tmp.file("bench/centroids.csv"), c);
    std::string msg;
    try {
        (void)starcal_io::read_dataset(tmp.file("bench"));
    } catch (const starcal_io::BadInput &e) {
        msg = e.what();
        msg = msg.substr(tmp.path().size() + 1);
    }
    ++g_checks;
    check(!msg.empty() && md.find("\n" + msg + "\n") != std::string::npos,
          "the page shows the reader's message: " + msg);
    return io_test::finish("test_io_docs", g_checks);
}
