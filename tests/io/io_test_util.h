// Shared helpers for the dataset I/O host tests: a failure counter, a scratch directory
// that is removed afterwards, and raw file writing (independent of the code under test).
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>

namespace io_test {

inline int &failures()
{
    static int n = 0;
    return n;
}

inline void check(bool ok, const std::string &what)
{
    if (!ok) {
        std::fprintf(stderr, "FAIL %s\n", what.c_str());
        ++failures();
    }
}

inline int finish(const char *name, int n_checks)
{
    std::printf("%s: %d checks, %d failed\n", name, n_checks, failures());
    return failures() == 0 ? 0 : 1;
}

// A fresh directory under the system temp dir, removed with its content on destruction.
class TempDir {
public:
    explicit TempDir(const std::string &tag)
    {
        std::random_device rd;
        const auto base = std::filesystem::temp_directory_path();
        path_ = (base / ("starcal_" + tag + "_" + std::to_string(::getpid()) + "_" +
                         std::to_string(rd())))
                    .string();
        std::filesystem::create_directories(path_);
    }
    ~TempDir()
    {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    TempDir(const TempDir &) = delete;
    TempDir &operator=(const TempDir &) = delete;
    const std::string &path() const { return path_; }
    std::string file(const std::string &name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

inline void write_raw(const std::string &path, const std::string &bytes)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_raw(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace io_test
