// Strict text/CSV parsing for the dataset readers (see text_file.h).
#include "io/text_file.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace starcal_io {
namespace detail {

std::string read_file(const std::string &path)
{
    std::error_code ec;
    if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
        throw BadInput(path, 1, 1, "not a regular file");
    }
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw BadInput(path, 1, 1, "cannot open file");
    const std::streamoff size = in.tellg();
    if (size < 0) throw BadInput(path, 1, 1, "cannot read file");
    std::string s(static_cast<size_t>(size), '\0');
    in.seekg(0);
    try {
        in.read(s.data(), static_cast<std::streamsize>(size));
    } catch (const std::exception &) {
        throw BadInput(path, 1, 1, "cannot read file");
    }
    if (in.gcount() != static_cast<std::streamsize>(size)) {
        throw BadInput(path, 1, 1, "cannot read file");
    }
    return s;
}

void line_col(const std::string &text, size_t pos, long *line, long *col)
{
    long l = 1;
    size_t start = 0;
    for (size_t i = 0; i < pos && i < text.size(); ++i) {
        if (text[i] == '\n') {
            ++l;
            start = i + 1;
        }
    }
    *line = l;
    *col = static_cast<long>(pos - start) + 1;
}

static BadInput byte_error(const std::string &path, const std::string &text, size_t pos,
                           const std::string &what)
{
    long line = 0;
    long col = 0;
    line_col(text, pos, &line, &col);
    return BadInput(path, line, col, what);
}

void check_text(const std::string &path, const std::string &text)
{
    const size_t n = text.size();
    size_t i = 0;
    while (i < n) {
        const auto c = static_cast<unsigned char>(text[i]);
        if (c == 0) throw byte_error(path, text, i, "NUL byte: not a text file");
        if (c < 0x80) {
            if (c == '\r' && (i + 1 >= n || text[i + 1] != '\n')) {
                throw byte_error(path, text, i, "CR not followed by LF: not a text file");
            }
            if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) {
                char buf[64];
                std::snprintf(buf, sizeof buf, "control byte 0x%02X: not a text file", c);
                throw byte_error(path, text, i, buf);
            }
            ++i;
            continue;
        }
        // UTF-8 multi-byte sequence (RFC 3629: no overlongs, no surrogates, <= U+10FFFF).
        size_t len = 0;
        uint32_t cp = 0;
        if (c >= 0xC2 && c <= 0xDF) {
            len = 2;
            cp = c & 0x1Fu;
        } else if (c >= 0xE0 && c <= 0xEF) {
            len = 3;
            cp = c & 0x0Fu;
        } else if (c >= 0xF0 && c <= 0xF4) {
            len = 4;
            cp = c & 0x07u;
        } else {
            throw byte_error(path, text, i, "invalid UTF-8: not a text file");
        }
        if (i + len > n) throw byte_error(path, text, i, "invalid UTF-8: not a text file");
        for (size_t k = 1; k < len; ++k) {
            const auto cc = static_cast<unsigned char>(text[i + k]);
            if ((cc & 0xC0u) != 0x80u) {
                throw byte_error(path, text, i, "invalid UTF-8: not a text file");
            }
            cp = (cp << 6) | (cc & 0x3Fu);
        }
        const bool overlong = (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000);
        if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
            throw byte_error(path, text, i, "invalid UTF-8: not a text file");
        }
        i += len;
    }
}

static bool is_space(char c) { return c == ' ' || c == '\t'; }

size_t CsvFile::split(long line_no, size_t b, size_t e)
{
    const char *t = text_.data();
    const auto col_of = [b](size_t i) { return static_cast<uint32_t>(i - b + 1); };
    size_t count = 0;
    size_t i = b;
    while (true) {
        size_t j = i;
        while (j < e && is_space(t[j])) ++j;
        if (j < e && t[j] == '"') {
            const uint32_t col = col_of(j);
            ++j;
            const size_t start = j;
            bool escaped = false;
            bool closed = false;
            while (j < e) {
                if (t[j] == '"') {
                    if (j + 1 < e && t[j + 1] == '"') {
                        escaped = true;
                        j += 2;
                        continue;
                    }
                    closed = true;
                    break;
                }
                ++j;
            }
            if (!closed) throw BadInput(path_, line_no, col, "unterminated quoted field");
            Field f{t + start, static_cast<uint32_t>(j - start), col};
            if (escaped) {
                auto un = std::make_unique<std::string>();
                for (size_t k = start; k < j; ++k) {
                    un->push_back(t[k]);
                    if (t[k] == '"') ++k;  // "" -> "
                }
                f.p = un->data();
                f.len = static_cast<uint32_t>(un->size());
                quoted_.push_back(std::move(un));
            }
            ++j;  // closing quote
            while (j < e && is_space(t[j])) ++j;
            if (j < e && t[j] != ',') {
                throw BadInput(path_, line_no, col_of(j) , "unexpected text after a quoted field");
            }
            fields_.push_back(f);
            ++count;
            if (j >= e) break;
            i = j + 1;
            continue;
        }
        size_t k = i;
        while (k < e && t[k] != ',') ++k;
        size_t fb = i;
        size_t fe = k;
        while (fb < fe && is_space(t[fb])) ++fb;
        while (fe > fb && is_space(t[fe - 1])) --fe;
        for (size_t q = fb; q < fe; ++q) {
            if (t[q] == '"') throw BadInput(path_, line_no, col_of(fb), "quote inside an unquoted field");
        }
        fields_.push_back(Field{t + fb, static_cast<uint32_t>(fe - fb), col_of(fb)});
        ++count;
        if (k >= e) break;
        i = k + 1;
    }
    return count;
}

CsvFile::CsvFile(const std::string &path) : path_(path)
{
    text_ = read_file(path);
    check_text(path, text_);
    if (text_.empty()) throw BadInput(path, 1, 1, "empty file: expected a header line");
    if (text_.size() > 0xFFFFFFF0u) throw BadInput(path, 1, 1, "file larger than 4 GiB");
    size_t pos = 0;
    if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos = 3;  // UTF-8 byte-order mark
    long line_no = 0;
    bool header_done = false;
    const size_t n = text_.size();
    while (pos < n) {
        ++line_no;
        const size_t nl = text_.find('\n', pos);
        size_t e = nl == std::string::npos ? n : nl;
        if (e > pos && text_[e - 1] == '\r') --e;
        if (nl == std::string::npos) {
            throw BadInput(path, line_no, static_cast<long>(e - pos) + 1,
                           "last line has no newline: truncated file");
        }
        bool blank = true;
        for (size_t k = pos; k < e && blank; ++k) blank = is_space(text_[k]);
        if (blank) throw BadInput(path, line_no, 1, "empty line");
        const size_t first = fields_.size();
        const size_t count = split(line_no, pos, e);
        pos = nl + 1;
        if (!header_done) {
            for (size_t c = 0; c < count; ++c) {
                const Field &f = fields_[first + c];
                const std::string name(f.p, f.len);
                if (name.empty()) throw BadInput(path, line_no, f.col, "empty column name in header");
                for (const std::string &h : header_) {
                    if (h == name) {
                        throw BadInput(path, line_no, f.col,
                                       "duplicate column \"" + name + "\" in header");
                    }
                }
                header_.push_back(name);
            }
            fields_.clear();
            ncols_ = header_.size();
            header_done = true;
            continue;
        }
        if (count != ncols_) {
            const bool last = pos >= n;
            throw BadInput(path, line_no, 1,
                           "expected " + std::to_string(ncols_) +
                               " fields as in the header, found " + std::to_string(count) +
                               (last && count < ncols_ ? " (truncated file?)" : ""));
        }
        rows_.push_back(CsvRow{rows_.size(), line_no});
    }
    if (!header_done) throw BadInput(path, 1, 1, "empty file: expected a header line");
}

std::string_view CsvFile::text(const CsvRow &r, size_t c) const
{
    const Field &f = field(r, c);
    return std::string_view(f.p, f.len);
}

size_t CsvFile::require(const char *name) const
{
    const auto c = find(name);
    if (!c) {
        std::string have;
        for (size_t i = 0; i < header_.size(); ++i) have += (i ? "," : "") + header_[i];
        throw BadInput(path_, 1, 1,
                       std::string("missing column \"") + name + "\" (header: " + have + ")");
    }
    return *c;
}

std::optional<size_t> CsvFile::find(const char *name) const
{
    for (size_t i = 0; i < header_.size(); ++i) {
        if (header_[i] == name) return i;
    }
    return std::nullopt;
}

void CsvFile::require_rows() const
{
    if (rows_.empty()) throw BadInput(path_, 2, 1, "header but no rows");
}

BadInput CsvFile::error(const CsvRow &r, size_t c, const std::string &problem) const
{
    return BadInput(path_, r.line, static_cast<long>(field(r, c).col),
                    "column \"" + header_[c] + "\": " + problem);
}

BadInput CsvFile::error(const CsvRow &r, const std::string &problem) const
{
    return BadInput(path_, r.line, 1, problem);
}

static bool ieq(std::string_view a, const char *b)
{
    size_t i = 0;
    for (; i < a.size() && b[i]; ++i) {
        char x = a[i];
        if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
        if (x != b[i]) return false;
    }
    return i == a.size() && b[i] == '\0';
}

bool parse_decimal(std::string_view s, double *out, bool *finite)
{
    *finite = true;
    size_t i = 0;
    const size_t n = s.size();
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    const std::string_view body = s.substr(i);
    if (ieq(body, "inf") || ieq(body, "infinity") || ieq(body, "nan")) {
        *finite = false;
        return true;
    }
    // Grammar: digits [. digits] | . digits, then optional [eE][+-]digits.
    size_t digits = 0;
    size_t j = i;
    while (j < n && s[j] >= '0' && s[j] <= '9') ++j, ++digits;
    if (j < n && s[j] == '.') {
        ++j;
        while (j < n && s[j] >= '0' && s[j] <= '9') ++j, ++digits;
    }
    if (digits == 0) return false;
    if (j < n && (s[j] == 'e' || s[j] == 'E')) {
        ++j;
        if (j < n && (s[j] == '+' || s[j] == '-')) ++j;
        size_t ed = 0;
        while (j < n && s[j] >= '0' && s[j] <= '9') ++j, ++ed;
        if (ed == 0) return false;
    }
    if (j != n) return false;
    // from_chars does not take a leading '+'; it is locale-independent and exact.
    const char *first = s.data() + (s[0] == '+' ? 1 : 0);
    double v = 0.0;
    const auto res = std::from_chars(first, s.data() + n, v, std::chars_format::general);
    if (res.ec == std::errc::result_out_of_range) {
        v = std::strtod(std::string(s).c_str(), nullptr);  // +-HUGE_VAL on overflow, 0 on underflow
    } else if (res.ec != std::errc() || res.ptr != s.data() + n) {
        return false;
    }
    if (!std::isfinite(v)) *finite = false;
    *out = v;
    return true;
}

double CsvFile::number(const CsvRow &r, size_t c) const
{
    const std::string_view s = text(r, c);
    if (s.empty()) throw error(r, c, "empty field, expected a number");
    double v = 0.0;
    bool finite = true;
    if (!parse_decimal(s, &v, &finite)) {
        throw error(r, c, "non-numeric field \"" + std::string(s) + "\"");
    }
    if (!finite) throw error(r, c, "non-finite value \"" + std::string(s) + "\"");
    return v;
}

int64_t CsvFile::integer(const CsvRow &r, size_t c, int64_t lo, int64_t hi) const
{
    const std::string s(text(r, c));
    if (s.empty()) throw error(r, c, "empty field, expected an integer");
    const char *first = s.data() + (s[0] == '+' ? 1 : 0);
    if (first != s.data() && first < s.data() + s.size() && *first == '-') {
        throw error(r, c, "not an integer \"" + s + "\"");
    }
    int64_t v = 0;
    const auto res = std::from_chars(first, s.data() + s.size(), v);
    if (res.ec == std::errc::result_out_of_range) {
        throw error(r, c, "integer out of range \"" + s + "\"");
    }
    if (res.ec != std::errc() || res.ptr != s.data() + s.size() || first == s.data() + s.size()) {
        throw error(r, c, "not an integer \"" + s + "\"");
    }
    if (v < lo || v > hi) {
        throw error(r, c, "integer " + s + " outside " + std::to_string(lo) + ".." +
                              std::to_string(hi));
    }
    return v;
}

std::string quat_problem(const std::array<double, 4> &q)
{
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(std::fabs(n - 1.0) <= kUnitQuatTol)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "not a unit quaternion (|q| = %.17g)", n);
        return buf;
    }
    if (q[0] < 0.0) return "qw < 0 (files store quaternions with qw >= 0)";
    return "";
}

std::string csv_quote(const std::string &s)
{
    bool need = s.empty() ? false : (s.front() == ' ' || s.back() == ' ');
    for (char c : s) need = need || c == ',' || c == '"' || c == '\t';
    if (!need) return s;
    std::string out = "\"";
    for (char c : s) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + "\"";
}

void write_text_file(const std::string &path, const std::string &text)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace detail
}  // namespace starcal_io
