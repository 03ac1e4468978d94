// `starcal` CLI entry point: dispatch to a registered subcommand.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli.h"

namespace starcal_cli {

static std::vector<Command> &registry()
{
    static std::vector<Command> r;
    return r;
}

Registration::Registration(const Command &c) { registry().push_back(c); }

const std::vector<Command> &commands() { return registry(); }

bool wants_help(const std::vector<std::string> &args)
{
    for (const auto &a : args) {
        if (a == "-h" || a == "--help") return true;
    }
    return false;
}

}  // namespace starcal_cli

static void usage(FILE *out)
{
    std::fprintf(out,
                 "usage: starcal <command> [options]\n\n"
                 "Star sensor calibration tools (docs/ and README.md).\n\ncommands:\n");
    for (const auto &c : starcal_cli::commands()) {
        std::fprintf(out, "  %-12s %s\n", c.name, c.summary);
    }
    std::fprintf(out, "\n`starcal <command> --help` shows each command's options and an example.\n"
                      "exit codes: 0 ok, 1 no accepted result, 2 bad input\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return starcal_cli::kExitBadInput;
    }
    const std::string name = argv[1];
    if (name == "-h" || name == "--help" || name == "help") {
        usage(stdout);
        return starcal_cli::kExitOk;
    }
    if (name == "--version") {
        std::printf("starcal 0.1.0\n");
        return starcal_cli::kExitOk;
    }
    std::vector<std::string> args(argv + 2, argv + argc);
    for (const auto &c : starcal_cli::commands()) {
        if (name == c.name) {
            try {
                return c.run(args);
            } catch (const std::exception &e) {
                std::fprintf(stderr, "starcal %s: %s\n", c.name, e.what());
                return starcal_cli::kExitBadInput;
            }
        }
    }
    std::fprintf(stderr, "starcal: unknown command '%s'\n\n", name.c_str());
    usage(stderr);
    return starcal_cli::kExitBadInput;
}
