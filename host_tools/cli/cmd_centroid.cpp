// `starcal centroid DATASET [--out DIR]`: star spots of every image in frames.csv, with
// the flight centroiding code (lib/centroid), written as centroids.csv (accepted spots,
// brightest first per frame) and rejected.csv (rejected candidates and why).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.h"
#include "io/dataset.h"
#include "io/fs_util.h"
#include "io/image.h"

extern "C" {
#include "starcal_centroid.h"
}

namespace {

const char *kHelp =
    "usage: starcal centroid DATASET [--out DIR] [--method fit|windowed|mean]\n"
    "                        [--k-sigma K] [--gain E_PER_ADU] [--max-elongation R]\n"
    "                        [--min-noise ADU] [--saturation ADU] [--join-gap PX]\n\n"
    "Finds the star spots in every image named by DATASET/frames.csv (8/16-bit PNG,\n"
    "TIFF, JPEG; colour is read as luminance) and writes DIR/centroids.csv\n"
    "(frame,u_px,v_px,flux: accepted spots, brightest first in each frame; pixel (0,0)\n"
    "is the centre of the top-left pixel) and DIR/rejected.csv\n"
    "(frame,u_px,v_px,flux,peak,n_pix,reason). DIR defaults to DATASET (an existing\n"
    "centroids.csv there is replaced). Flux is in image units above the background.\n\n"
    "options (defaults of starcal_centroid_config_default):\n"
    "  --method M         sub-pixel method: fit (pixel-integrated Gaussian, default),\n"
    "                     windowed (adaptive Gaussian-windowed centre of gravity), mean\n"
    "  --k-sigma K        detection threshold above background in noise sigma (5)\n"
    "  --gain G           e-/ADU for the fit's shot-noise weights (1)\n"
    "  --max-elongation R trail rejection axis ratio (3)\n"
    "  --min-noise N      floor of the background noise estimate [ADU] (0.5)\n"
    "  --saturation S     saturation level [ADU] (full scale of the image depth)\n"
    "  --join-gap PX      join detected regions whose bounding boxes are at most PX\n"
    "                     pixels apart into one spot (fragments of one trailed or\n"
    "                     spread star image); 0 = off. Default from DATASET/sensor.json:\n"
    "                     floor(3 centroid_sigma_px), the 3-sigma centroid error within\n"
    "                     which two detections are not two stars at that accuracy (0 when\n"
    "                     the field or the file is absent; feb16's 1.0 px gives 3)\n\n"
    "example:\n"
    "  starcal centroid /work/shared/real/openstartracker_may8_0.1sec_gain40 --out /tmp/may8\n\n"
    "exit codes: 0 ok, 1 no spot accepted in any frame, 2 bad input\n";

const char *reason_name(uint8_t r)
{
    switch (r) {
    case STARCAL_CENTROID_REJ_TOO_SMALL: return "too_small";
    case STARCAL_CENTROID_REJ_TOO_LARGE: return "too_large";
    case STARCAL_CENTROID_REJ_HOT_PIXEL: return "hot_pixel";
    case STARCAL_CENTROID_REJ_COSMIC: return "cosmic_ray";
    case STARCAL_CENTROID_REJ_TRAIL: return "trail";
    case STARCAL_CENTROID_REJ_FAINT: return "faint";
    default: return "unknown";
    }
}

// The join gap from DATASET/sensor.json (default_join_gap_px); 0 without the file.
int dataset_join_gap(const std::string &dataset)
{
    const std::string path = starcal_io::join_path(dataset, "sensor.json");
    if (!starcal_io::file_exists(path)) return 0;
    return starcal_cli::default_join_gap_px(starcal_io::read_sensor_json(path).centroid_sigma_px);
}

bool parse_number(const std::string &opt, const std::string &text, double lo, double hi,
                  double *out)
{
    char *end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end == nullptr || *end != '\0' || !(v >= lo && v <= hi)) {
        std::fprintf(stderr, "starcal centroid: %s needs a number in [%g, %g], got '%s'\n",
                     opt.c_str(), lo, hi, text.c_str());
        return false;
    }
    *out = v;
    return true;
}

int run(const std::vector<std::string> &args)
{
    if (starcal_cli::wants_help(args)) {
        std::fputs(kHelp, stdout);
        return starcal_cli::kExitOk;
    }
    starcal_centroid_config_t cfg;
    starcal_centroid_config_default(&cfg);
    std::string dataset, out_dir;
    int join_gap = -1;  // -1: from sensor.json (dataset_join_gap)
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string &a = args[i];
        const bool has_value = i + 1 < args.size();
        double v = 0.0;
        if (a == "--out" && has_value) {
            out_dir = args[++i];
        } else if (a == "--method" && has_value) {
            const std::string m = args[++i];
            if (m == "fit") {
                cfg.method = STARCAL_CENTROID_GAUSS_FIT;
            } else if (m == "windowed") {
                cfg.method = STARCAL_CENTROID_WINDOWED;
            } else if (m == "mean") {
                cfg.method = STARCAL_CENTROID_MEAN;
            } else {
                std::fprintf(stderr, "starcal centroid: --method must be fit, windowed or mean\n");
                return starcal_cli::kExitBadInput;
            }
        } else if (a == "--k-sigma" && has_value) {
            if (!parse_number(a, args[++i], 1, 100, &v)) return starcal_cli::kExitBadInput;
            cfg.k_sigma = static_cast<float>(v);
        } else if (a == "--gain" && has_value) {
            if (!parse_number(a, args[++i], 0.01, 1000, &v)) return starcal_cli::kExitBadInput;
            cfg.gain_e_per_adu = static_cast<float>(v);
        } else if (a == "--max-elongation" && has_value) {
            if (!parse_number(a, args[++i], 1.01, 1000, &v)) return starcal_cli::kExitBadInput;
            cfg.max_elongation = static_cast<float>(v);
        } else if (a == "--min-noise" && has_value) {
            if (!parse_number(a, args[++i], 0.1, 1000, &v)) return starcal_cli::kExitBadInput;
            cfg.min_noise_adu = static_cast<float>(v);
        } else if (a == "--saturation" && has_value) {
            if (!parse_number(a, args[++i], 1, 65535, &v)) return starcal_cli::kExitBadInput;
            cfg.saturation_adu = static_cast<uint32_t>(v);
        } else if (a == "--join-gap" && has_value) {
            if (!parse_number(a, args[++i], 0, STARCAL_CENTROID_MAX_JOIN_GAP, &v)) {
                return starcal_cli::kExitBadInput;
            }
            if (v != std::floor(v)) {
                std::fprintf(stderr, "starcal centroid: --join-gap needs a whole number of "
                                     "pixels, got '%s'\n", args[i].c_str());
                return starcal_cli::kExitBadInput;
            }
            join_gap = static_cast<int>(v);
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "starcal centroid: unknown option or missing value: %s\n%s",
                         a.c_str(), kHelp);
            return starcal_cli::kExitBadInput;
        } else if (dataset.empty()) {
            dataset = a;
        } else {
            std::fprintf(stderr, "starcal centroid: unexpected argument %s\n%s", a.c_str(), kHelp);
            return starcal_cli::kExitBadInput;
        }
    }
    if (dataset.empty()) {
        std::fprintf(stderr, "starcal centroid: DATASET missing\n%s", kHelp);
        return starcal_cli::kExitBadInput;
    }
    if (out_dir.empty()) out_dir = dataset;
    if (join_gap < 0) {
        try {
            join_gap = dataset_join_gap(dataset);
        } catch (const starcal_io::BadInput &e) {
            std::fprintf(stderr, "%s\n", e.what());
            return starcal_cli::kExitBadInput;
        }
    }
    cfg.join_gap_px = static_cast<uint16_t>(join_gap);

    auto ctx = std::make_unique<starcal_centroid_ctx_t>();
    if (starcal_centroid_init(ctx.get(), &cfg) != STARCAL_OK) {
        std::fprintf(stderr, "starcal centroid: invalid configuration\n");
        return starcal_cli::kExitBadInput;
    }
    std::vector<starcal_io::Frame> frames;
    std::vector<starcal_io::Centroid> rows;
    struct Rej {
        int64_t frame;
        starcal_centroid_reject_t r;
    };
    std::vector<Rej> rejected;
    long total = 0;
    try {
        const std::string frames_path = starcal_io::join_path(dataset, "frames.csv");
        bool has_image = false;
        frames = starcal_io::read_frames_csv(frames_path, &has_image);
        if (!has_image) {
            std::fprintf(stderr, "%s:1:1: no image column: nothing to centroid\n",
                         frames_path.c_str());
            return starcal_cli::kExitBadInput;
        }
        for (const starcal_io::Frame &fr : frames) {
            const std::string path = starcal_io::join_path(dataset, fr.image);
            const starcal_io::Image16 img = starcal_io::load_image(path);
            std::vector<uint8_t> img8;
            starcal_frame_view_t view{};
            view.width_px = static_cast<uint32_t>(img.width);
            view.height_px = static_cast<uint32_t>(img.height);
            view.stride_px = static_cast<uint32_t>(img.width);
            if (img.bit_depth == 8) {
                img8.assign(img.data.begin(), img.data.end());
                view.data8 = img8.data();
                view.bit_depth = 8;
            } else {
                view.data16 = img.data.data();
                view.bit_depth = 16;
            }
            starcal_centroid_result_t res{};
            const starcal_status_t st = starcal_centroid_run(ctx.get(), &view, &res);
            if (st != STARCAL_OK) {
                std::fprintf(stderr, "%s:1:1: image not usable (%s, %dx%d)\n", path.c_str(),
                             starcal_status_str(st), img.width, img.height);
                return starcal_cli::kExitBadInput;
            }
            for (uint32_t i = 0; i < res.n_spots; ++i) {
                const starcal_centroid_spot_t *s = starcal_centroid_spot(ctx.get(), i);
                starcal_io::Centroid c;
                c.frame = fr.id;
                c.u_px = s->spot.u_px;
                c.v_px = s->spot.v_px;
                c.flux = s->spot.flux;
                rows.push_back(c);
            }
            for (uint32_t i = 0; i < res.n_rejected_stored; ++i) {
                rejected.push_back({fr.id, *starcal_centroid_rejected(ctx.get(), i)});
            }
            total += res.n_spots;
            std::printf("frame %lld: %u spots (%u found, %u fragments joined), %u rejected "
                        "(hot %u, cosmic %u, trail %u, faint %u, size %u), background %.2f "
                        "noise %.2f%s%s\n",
                        static_cast<long long>(fr.id), res.n_spots, res.n_accepted, res.n_joined,
                        res.n_rejected, res.rejected_by_reason[STARCAL_CENTROID_REJ_HOT_PIXEL],
                        res.rejected_by_reason[STARCAL_CENTROID_REJ_COSMIC],
                        res.rejected_by_reason[STARCAL_CENTROID_REJ_TRAIL],
                        res.rejected_by_reason[STARCAL_CENTROID_REJ_FAINT],
                        res.rejected_by_reason[STARCAL_CENTROID_REJ_TOO_SMALL] +
                            res.rejected_by_reason[STARCAL_CENTROID_REJ_TOO_LARGE],
                        static_cast<double>(res.bg_median_adu),
                        static_cast<double>(res.noise_median_adu),
                        (res.flags & STARCAL_CENTROID_OVERFLOW_SPOTS) ? ", spot capacity reached" : "",
                        (res.flags & STARCAL_CENTROID_FRAME_SATURATED) ? ", frame saturated" : "");
        }
    } catch (const starcal_io::BadInput &e) {
        std::fprintf(stderr, "%s\n", e.what());
        return starcal_cli::kExitBadInput;
    }
    try {
        starcal_io::ensure_dir(out_dir);
        starcal_io::write_centroids_csv(starcal_io::join_path(out_dir, "centroids.csv"), rows);
        const std::string rej_path = starcal_io::join_path(out_dir, "rejected.csv");
        std::ofstream rf(rej_path);
        rf << "frame,u_px,v_px,flux,peak,n_pix,reason\n";
        for (const Rej &r : rejected) {
            rf << r.frame << ',' << starcal_io::format_double(r.r.u_px) << ','
               << starcal_io::format_double(r.r.v_px) << ','
               << starcal_io::format_double(r.r.flux) << ','
               << starcal_io::format_double(r.r.peak) << ',' << r.r.n_pix << ','
               << reason_name(r.r.reason) << '\n';
        }
        if (!rf) throw std::runtime_error(rej_path + ": write failed");
    } catch (const std::exception &e) {
        std::fprintf(stderr, "starcal centroid: %s\n", e.what());
        return starcal_cli::kExitBadInput;
    }
    std::printf("%zu frames, %ld spots (join gap %d px) -> %s\n", frames.size(), total, join_gap,
                starcal_io::join_path(out_dir, "centroids.csv").c_str());
    return total > 0 ? starcal_cli::kExitOk : starcal_cli::kExitNoResult;
}

}  // namespace

int starcal_cli::default_join_gap_px(const std::optional<double> &centroid_sigma_px)
{
    if (!centroid_sigma_px || !(*centroid_sigma_px > 0.0)) return 0;
    const double g = std::floor(3.0 * *centroid_sigma_px);
    return static_cast<int>(std::min<double>(g, STARCAL_CENTROID_MAX_JOIN_GAP));
}

namespace {

const starcal_cli::Registration reg({"centroid", "star spots of every frame image -> centroids.csv", run});

}  // namespace
