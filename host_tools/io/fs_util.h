// Small filesystem helpers shared by the host tools and every CLI subcommand.
#pragma once

#include <initializer_list>
#include <string>

namespace starcal_io {

/// Creates `dir` and its missing parents (like `mkdir -p`). An existing directory is
/// fine. Throws std::runtime_error naming the path when it cannot be created or exists
/// as something other than a directory.
void ensure_dir(const std::string &dir);

/// Joins path parts with '/', skipping empty parts; an absolute later part replaces
/// what came before (as std::filesystem::path::operator/). join_path("a", "b.csv") ==
/// "a/b.csv"; join_path("", "b.csv") == "b.csv".
std::string join_path(const std::string &a, const std::string &b);
std::string join_path(std::initializer_list<std::string> parts);

/// True if `path` names an existing regular file (or symlink to one).
bool file_exists(const std::string &path);

}  // namespace starcal_io
