// The `starcal` CLI: subcommand registry and shared conventions.
//
// Exit codes for every subcommand: 0 success; 1 ran but gave no accepted result;
// 2 bad input (message names file, line and problem). `--help` exits 0.
#pragma once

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

}  // namespace starcal_cli
