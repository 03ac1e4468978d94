// Internal to host_tools/io: strict text and CSV parsing shared by the dataset readers.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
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

/// One data row of a CsvFile (an index; the fields live in the file object).
struct CsvRow {
    size_t index = 0;  ///< 0-based data row
    long line = 0;     ///< 1-based line number in the file
};

/// A parsed CSV file: one header line, rows with exactly the header's field count, every
/// line terminated by LF (CRLF accepted), RFC 4180 quotes allowed. Fields are views into
/// the file's text (flat storage: about 16 bytes per field beyond the text itself).
class CsvFile {
public:
    explicit CsvFile(const std::string &path);
    CsvFile(const CsvFile &) = delete;
    CsvFile &operator=(const CsvFile &) = delete;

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
    /// The field's text: unquoted, surrounding spaces trimmed; valid while *this lives.
    std::string_view text(const CsvRow &r, size_t c) const;

    /// BadInput at the field (r, c): "column \"name\": " + problem.
    BadInput error(const CsvRow &r, size_t c, const std::string &problem) const;
    /// BadInput at the start of row r.
    BadInput error(const CsvRow &r, const std::string &problem) const;

private:
    struct Field {
        const char *p;  // into text_ or into one of quoted_
        uint32_t len;
        uint32_t col;   // 1-based byte column of the field's start
    };
    // Splits the line [b, e) of text_ (no LF/CR) into fields_, returns the count.
    size_t split(long line_no, size_t b, size_t e);
    const Field &field(const CsvRow &r, size_t c) const { return fields_[r.index * ncols_ + c]; }

    std::string path_;
    std::string text_;
    std::vector<std::string> header_;
    size_t ncols_ = 0;
    std::vector<Field> fields_;
    std::vector<CsvRow> rows_;
    std::vector<std::unique_ptr<std::string>> quoted_;  // unescaped quoted fields with ""
};

/// Parses a whole decimal number: optional sign, digits, '.', exponent. Returns false if
/// `s` is not such a number; sets *finite false for inf/nan/overflow.
bool parse_decimal(std::string_view s, double *out, bool *finite);

/// | |q| - 1 | accepted for a quaternion in a file (CONVENTIONS §1: full precision, so a
/// quaternion rounded to 6 decimals fails).
constexpr double kUnitQuatTol = 1e-9;

/// "" if q is a file quaternion (unit within kUnitQuatTol, qw >= 0), else the problem.
std::string quat_problem(const std::array<double, 4> &q);

/// CSV writer helpers.
std::string csv_quote(const std::string &s);
void write_text_file(const std::string &path, const std::string &text);

}  // namespace detail
}  // namespace starcal_io
