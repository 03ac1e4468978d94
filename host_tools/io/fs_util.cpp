#include "io/fs_util.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace starcal_io {

void ensure_dir(const std::string &dir)
{
    if (dir.empty()) return;
    std::error_code ec;
    const std::filesystem::path p(dir);
    if (std::filesystem::is_directory(p, ec)) return;
    std::filesystem::create_directories(p, ec);
    if (ec || !std::filesystem::is_directory(p)) {
        throw std::runtime_error(dir + ": cannot create directory" +
                                 (ec ? ": " + ec.message() : std::string()));
    }
}

std::string join_path(const std::string &a, const std::string &b)
{
    if (a.empty()) return b;
    if (b.empty()) return a;
    return (std::filesystem::path(a) / std::filesystem::path(b)).string();
}

std::string join_path(std::initializer_list<std::string> parts)
{
    std::string out;
    for (const auto &p : parts) out = join_path(out, p);
    return out;
}

bool file_exists(const std::string &path)
{
    std::error_code ec;
    return std::filesystem::is_regular_file(std::filesystem::path(path), ec);
}

}  // namespace starcal_io
