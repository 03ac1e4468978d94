// Strict text/CSV parsing for the dataset readers (see text_file.h).
#include "io/text_file.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace starcal_io {
namespace detail {

std::string read_file(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw BadInput(path, 1, 1, "cannot open file");
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw BadInput(path, 1, 1, "cannot read file");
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

static std::string trim(const std::string &s, long *col)
{
    size_t b = 0;
    size_t e = s.size();
    while (b < e && is_space(s[b])) ++b;
    while (e > b && is_space(s[e - 1])) --e;
    *col += static_cast<long>(b);
    return s.substr(b, e - b);
}

// Splits one line (without its LF/CRLF) into fields. `line_start_col` is 1.
static std::vector<CsvField> split_line(const std::string &path, long line_no,
                                        const std::string &line)
{
    std::vector<CsvField> out;
    size_t i = 0;
    const size_t n = line.size();
    while (true) {
        CsvField f;
        f.col = static_cast<long>(i) + 1;
        size_t j = i;
        while (j < n && is_space(line[j])) ++j;
        if (j < n && line[j] == '"') {
            f.col = static_cast<long>(j) + 1;
            ++j;
            std::string v;
            bool closed = false;
            while (j < n) {
                if (line[j] == '"') {
                    if (j + 1 < n && line[j + 1] == '"') {
                        v += '"';
                        j += 2;
                        continue;
                    }
                    closed = true;
                    ++j;
                    break;
                }
                v += line[j++];
            }
            if (!closed) throw BadInput(path, line_no, f.col, "unterminated quoted field");
            while (j < n && is_space(line[j])) ++j;
            if (j < n && line[j] != ',') {
                throw BadInput(path, line_no, static_cast<long>(j) + 1,
                               "unexpected text after a quoted field");
            }
            f.text = v;
            out.push_back(f);
            if (j >= n) break;
            i = j + 1;
            continue;
        }
        size_t k = line.find(',', i);
        if (k == std::string::npos) k = n;
        long col = f.col;
        f.text = trim(line.substr(i, k - i), &col);
        f.col = col;
        if (f.text.find('"') != std::string::npos) {
            throw BadInput(path, line_no, f.col, "quote inside an unquoted field");
        }
        out.push_back(f);
        if (k >= n) break;
        i = k + 1;
    }
    return out;
}

CsvFile::CsvFile(const std::string &path) : path_(path)
{
    std::string text = read_file(path);
    check_text(path, text);
    if (text.empty()) throw BadInput(path, 1, 1, "empty file: expected a header line");
    size_t pos = 0;
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) pos = 3;  // UTF-8 byte-order mark
    long line_no = 0;
    bool header_done = false;
    while (pos < text.size()) {
        ++line_no;
        const size_t nl = text.find('\n', pos);
        std::string line;
        if (nl == std::string::npos) {
            line = text.substr(pos);
            if (!line.empty() && line.back() == '\r') line.pop_back();
            throw BadInput(path, line_no, static_cast<long>(line.size()) + 1,
                           "last line has no newline: truncated file");
        }
        line = text.substr(pos, nl - pos);
        pos = nl + 1;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        bool blank = true;
        for (char c : line) blank = blank && is_space(c);
        if (blank) throw BadInput(path, line_no, 1, "empty line");
        std::vector<CsvField> fields = split_line(path, line_no, line);
        if (!header_done) {
            for (size_t c = 0; c < fields.size(); ++c) {
                if (fields[c].text.empty()) {
                    throw BadInput(path, line_no, fields[c].col, "empty column name in header");
                }
                for (size_t d = 0; d < c; ++d) {
                    if (fields[d].text == fields[c].text) {
                        throw BadInput(path, line_no, fields[c].col,
                                       "duplicate column \"" + fields[c].text + "\" in header");
                    }
                }
                header_.push_back(fields[c].text);
            }
            header_done = true;
            continue;
        }
        if (fields.size() != header_.size()) {
            const bool last = pos >= text.size();
            throw BadInput(path, line_no, 1,
                           "expected " + std::to_string(header_.size()) +
                               " fields as in the header, found " +
                               std::to_string(fields.size()) +
                               (last && fields.size() < header_.size() ? " (truncated file?)"
                                                                       : ""));
        }
        CsvRow r;
        r.line = line_no;
        r.fields = std::move(fields);
        rows_.push_back(std::move(r));
    }
    if (!header_done) throw BadInput(path, 1, 1, "empty file: expected a header line");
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
    return BadInput(path_, r.line, r.fields[c].col,
                    "column \"" + header_[c] + "\": " + problem);
}

BadInput CsvFile::error(const CsvRow &r, const std::string &problem) const
{
    return BadInput(path_, r.line, 1, problem);
}

static bool ieq(const std::string &a, const char *b)
{
    size_t i = 0;
    for (; i < a.size() && b[i]; ++i) {
        char x = a[i];
        if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
        if (x != b[i]) return false;
    }
    return i == a.size() && b[i] == '\0';
}

bool parse_decimal(const std::string &s, double *out, bool *finite)
{
    *finite = true;
    size_t i = 0;
    const size_t n = s.size();
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    const std::string body = s.substr(i);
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
        v = std::strtod(s.c_str(), nullptr);  // +-HUGE_VAL on overflow, 0 on underflow
    } else if (res.ec != std::errc() || res.ptr != s.data() + n) {
        return false;
    }
    if (!std::isfinite(v)) *finite = false;
    *out = v;
    return true;
}

double CsvFile::number(const CsvRow &r, size_t c) const
{
    const std::string &s = r.fields[c].text;
    if (s.empty()) throw error(r, c, "empty field, expected a number");
    double v = 0.0;
    bool finite = true;
    if (!parse_decimal(s, &v, &finite)) throw error(r, c, "non-numeric field \"" + s + "\"");
    if (!finite) throw error(r, c, "non-finite value \"" + s + "\"");
    return v;
}

int64_t CsvFile::integer(const CsvRow &r, size_t c, int64_t lo, int64_t hi) const
{
    const std::string &s = r.fields[c].text;
    if (s.empty()) throw error(r, c, "empty field, expected an integer");
    const char *first = s.data() + (s[0] == '+' ? 1 : 0);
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
