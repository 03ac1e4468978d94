// Internal to host_tools/io: strict text and CSV parsing shared by the dataset readers.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/dataset.h"

namespace starcal_io {
namespace detail {

/// Reads a whole file. Throws BadInput(path, 1, 1, "cannot open file") if unreadable.
std::string read_file(const std::string &path);

/// Checks that `text` is text: no NUL, no control bytes other than TAB/CR/LF, valid
/// UTF-8, CR only before LF. Throws BadInput naming the first bad byte's line/column.
void check_text(const std::string &path, const std::string &text);

/// 1-based (line, column) of byte offset `pos` in `text`.
void line_col(const std::string &text, size_t pos, long *line, long *col);

struct CsvField {
    std::string text;  ///< unquoted, surrounding spaces trimmed
    long col = 1;      ///< 1-based byte column where the field starts
};

struct CsvRow {
    long line = 0;  ///< 1-based line number in the file
    std::vector<CsvField> fields;
};

/// A parsed CSV file: one header line, rows with exactly the header's field count, every
/// line terminated by LF (CRLF accepted), RFC 4180 quotes allowed.
class CsvFile {
public:
    explicit CsvFile(const std::string &path);

    const std::string &path() const { return path_; }
    const std::vector<CsvRow> &rows() const { return rows_; }

    /// Index of a required column; throws "missing column \"name\"".
    size_t require(const char *name) const;
    /// Index of an optional column.
    std::optional<size_t> find(const char *name) const;
    /// Throws "header but no rows" if the file has no data rows.
    void require_rows() const;

    /// Parses a finite decimal number ("non-numeric field", "non-finite value").
    double number(const CsvRow &r, size_t c) const;
    /// Parses a decimal integer in [lo, hi].
    int64_t integer(const CsvRow &r, size_t c, int64_t lo, int64_t hi) const;
    const std::string &text(const CsvRow &r, size_t c) const { return r.fields[c].text; }

    /// BadInput at the field (r, c): "column \"name\": " + problem.
    BadInput error(const CsvRow &r, size_t c, const std::string &problem) const;
    /// BadInput at the start of row r.
    BadInput error(const CsvRow &r, const std::string &problem) const;

private:
    std::string path_;
    std::vector<std::string> header_;
    std::vector<CsvRow> rows_;
};

/// Parses a whole decimal number: optional sign, digits, '.', exponent. Returns false if
/// `s` is not such a number; sets *finite false for inf/nan/overflow.
bool parse_decimal(const std::string &s, double *out, bool *finite);

/// CSV writer helpers.
std::string csv_quote(const std::string &s);
void write_text_file(const std::string &path, const std::string &text);

}  // namespace detail
}  // namespace starcal_io
