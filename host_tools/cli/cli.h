// The `starcal` CLI: subcommand registry and shared conventions.
//
// Exit codes for every subcommand: 0 success; 1 ran but gave no accepted result;
// 2 bad input (message names file, line and problem). `--help` exits 0.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace starcal_cli {

constexpr int kExitOk = 0;
constexpr int kExitNoResult = 1;
constexpr int kExitBadInput = 2;

using CommandFn = int (*)(const std::vector<std::string> &args);

struct Command {
    const char *name;
    const char *summary;  // one line for `starcal --help`
    CommandFn run;        // receives the arguments after the subcommand name
};

// Registers a subcommand; used through a file-scope `static const Registration`.
struct Registration {
    explicit Registration(const Command &c);
};

const std::vector<Command> &commands();

// True if args contain -h or --help.
bool wants_help(const std::vector<std::string> &args);

// Default centroid fragment-joining gap [px] (starcal_centroid_config_t::join_gap_px) for
// a sensor.json centroid_sigma_px: floor(3 sigma), capped at STARCAL_CENTROID_MAX_JOIN_GAP;
// 0 (off) without it. Detections whose regions come within the 3-sigma centroid error are
// not two stars at that accuracy (identification's gates, derived from the same sigma,
// could not tell them apart). Used by `centroid` and by `calibrate` on images.
int default_join_gap_px(const std::optional<double> &centroid_sigma_px);

}  // namespace starcal_cli
