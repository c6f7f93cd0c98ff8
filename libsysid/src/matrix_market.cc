// Matrix Market files (sysid/matrix_market.h).
#include "sysid/matrix_market.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "internal/text_fields.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace sysid {
namespace {

using Eigen::Index;

std::string Dims(Index r, Index c) { return std::to_string(r) + " x " + std::to_string(c); }

// ------------------------------------------------------------------------------------------
// Matrix Market reading.

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

using Token = internal::TextField;

// Splits a line into blank-separated tokens with their 1-based columns.
std::vector<Token> Tokens(std::string_view line) {
  return internal::BlankSeparatedFields(line, " \t\r");  // IsBlank's characters
}

class MtxParser {
 public:
  MtxParser(std::string_view text, const std::string& path) : text_(text), path_(path) {}

  /// The matrix; with `header_only`, only the banner and the size line are read and checked,
  /// the sizes left in rows() and cols() and an empty matrix returned.
  SparseMatrixD Run(bool header_only = false);
  long rows() const { return rows_; }
  long cols() const { return cols_; }

 private:
  [[noreturn]] void Fail(long line, long column, const std::string& what) const {
    throw InputError(path_, line, column, what);
  }
  // Next line (without '\n'); false at the end of the text.
  bool NextLine(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    const size_t e = text_.find('\n', pos_);
    const size_t end = e == std::string_view::npos ? text_.size() : e;
    *line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++line_no_;
    return true;
  }
  // Next line that is neither blank nor a comment.
  bool NextDataLine(std::string_view* line) {
    while (NextLine(line)) {
      size_t i = 0;
      while (i < line->size() && IsBlank((*line)[i])) ++i;
      if (i == line->size() || (*line)[i] == '%') continue;
      return true;
    }
    return false;
  }
  long ParseIndex(const Token& t, const char* what, long limit) const;
  double ParseValue(const Token& t) const;

  std::string_view text_;
  const std::string& path_;
  long rows_ = 0, cols_ = 0;
  size_t pos_ = 0;
  long line_no_ = 0;
  bool integer_ = false;
};

long MtxParser::ParseIndex(const Token& t, const char* what, long limit) const {
  long v = 0;
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) {
    Fail(line_no_, t.column,
         std::string(what) + " '" + std::string(t.text) +
             "' is not an integer (fix this entry: 'ROW COLUMN VALUE', 1-based)");
  }
  if (v < 1 || v > limit) {
    Fail(line_no_, t.column,
         std::string(what) + " " + std::to_string(v) + " is out of range 1.." +
             std::to_string(limit) + " (indices are 1-based and must fit the size line)");
  }
  return v;
}

double MtxParser::ParseValue(const Token& t) const {
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  if (b < e && *b == '+') ++b;
  double v = 0.0;
  if (integer_) {
    long long iv = 0;
    const auto r = std::from_chars(b, e, iv);
    if (r.ec != std::errc() || r.ptr != e) {
      Fail(line_no_, t.column,
           "value '" + std::string(t.text) +
               "' is not an integer (the banner says 'integer'; fix the value or declare "
               "the field 'real')");
    }
    v = static_cast<double>(iv);
  } else {
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v)) {
      Fail(line_no_, t.column,
           "value '" + std::string(t.text) + "' is not a finite number (fix this entry)");
    }
  }
  return v;
}

SparseMatrixD MtxParser::Run(bool header_only) {
  std::string_view line;
  if (!NextLine(&line)) {
    Fail(0, 0,
         "empty file, not a Matrix Market file (the first line must be '%%MatrixMarket matrix "
         "coordinate real general' or similar)");
  }
  const std::vector<Token> banner = Tokens(line);
  if (banner.empty() || Lower(banner[0].text) != "%%matrixmarket") {
    Fail(1, 1,
         "not a Matrix Market file: the first line must start with '%%MatrixMarket' (e.g. "
         "'%%MatrixMarket matrix coordinate real general')");
  }
  if (banner.size() != 5) {
    Fail(1, 1,
         "the banner must have 5 words, '%%MatrixMarket matrix FORMAT FIELD SYMMETRY' (e.g. "
         "'%%MatrixMarket matrix coordinate real general')");
  }
  if (Lower(banner[1].text) != "matrix") {
    Fail(1, banner[1].column,
         "object '" + std::string(banner[1].text) + "' is not supported (only 'matrix')");
  }
  const std::string format = Lower(banner[2].text);
  if (format != "coordinate" && format != "array") {
    Fail(1, banner[2].column,
         "format '" + std::string(banner[2].text) + "' must be 'coordinate' or 'array'");
  }
  const bool coordinate = format == "coordinate";
  const std::string field = Lower(banner[3].text);
  if (field == "complex") {
    Fail(1, banner[3].column, "complex matrices are not supported (give a real model)");
  }
  if (field != "real" && field != "integer" && field != "pattern" && field != "double") {
    Fail(1, banner[3].column,
         "field '" + std::string(banner[3].text) + "' must be 'real', 'integer' or 'pattern'");
  }
  const bool pattern = field == "pattern";
  integer_ = field == "integer";
  if (pattern && !coordinate) {
    Fail(1, banner[3].column, "'pattern' needs the 'coordinate' format (use 'real')");
  }
  const std::string symmetry = Lower(banner[4].text);
  if (symmetry != "general" && symmetry != "symmetric" && symmetry != "skew-symmetric") {
    Fail(1, banner[4].column,
         "symmetry '" + std::string(banner[4].text) +
             "' must be 'general', 'symmetric' or 'skew-symmetric'");
  }
  const bool symmetric = symmetry == "symmetric", skew = symmetry == "skew-symmetric";

  if (!NextDataLine(&line)) {
    Fail(line_no_ + 1, 0,
         std::string("missing size line (after the banner and comments give 'ROWS COLUMNS") +
             (coordinate ? " ENTRIES')" : "')"));
  }
  const std::vector<Token> size = Tokens(line);
  const size_t want = coordinate ? 3 : 2;
  const std::string size_form = coordinate ? "'ROWS COLUMNS ENTRIES'" : "'ROWS COLUMNS'";
  if (size.size() != want) {
    Fail(line_no_, 1,
         "bad size line '" + std::string(line) + "': expected " + size_form +
             " (non-negative integers)");
  }
  long dims[3] = {0, 0, 0};
  const long kMaxDim = std::numeric_limits<int>::max();
  for (size_t k = 0; k < want; ++k) {
    const char* b = size[k].text.data();
    const char* e = b + size[k].text.size();
    const auto r = std::from_chars(b, e, dims[k]);
    if (r.ec != std::errc() || r.ptr != e || dims[k] < 0 || dims[k] > kMaxDim) {
      Fail(line_no_, size[k].column,
           "bad size line: '" + std::string(size[k].text) + "' is not a non-negative integer " +
               "below 2^31 (expected " + size_form + ")");
    }
  }
  // Every declared size is checked against the limit and against what the rest of the file
  // can hold before anything is allocated (issue 16: 2^31-1 dimensions or 2e9 entries ran out
  // of memory, a 1e8-state model ran for minutes).
  const long max_dim = MaxSparseDimension();
  for (size_t k = 0; k < 2; ++k) {
    if (dims[k] > max_dim) {
      Fail(line_no_, size[k].column,
           "the size line declares " + std::to_string(dims[k]) + (k == 0 ? " rows" : " columns") +
               ", more than the limit of " + std::to_string(max_dim) +
               " (set FLAPKIT_MAX_SPARSE_STATES to raise it; docs/reliability.md)");
    }
  }
  const size_t remaining = text_.size() - std::min(pos_, text_.size());
  {
    // The fewest bytes one entry can take: "1 1\n" (pattern), "1 1 0\n"; a value "0\n".
    const long long per = coordinate ? (pattern ? 4 : 6) : 2;
    const long long most = static_cast<long long>(remaining) / per + 1;
    const long long declared =
        coordinate ? dims[2]
                   : (symmetric ? dims[0] * (dims[0] + 1) / 2
                                : skew ? dims[0] * (dims[0] - 1) / 2 : dims[0] * dims[1]);
    if (declared > most) {
      Fail(line_no_, coordinate ? size[2].column : 1,
           "the size line declares " + std::to_string(declared) +
               (coordinate ? " entries" : " values") + ", but the " + std::to_string(remaining) +
               " bytes after it can hold at most " + std::to_string(most) +
               " (fix the size line, or the file was cut short)");
    }
  }
  const long rows = dims[0], cols = dims[1];
  rows_ = rows;
  cols_ = cols;
  const long size_line = line_no_;
  if ((symmetric || skew) && rows != cols) {
    Fail(line_no_, 1,
         symmetry + " matrix must be square, the size line says " + Dims(rows, cols) +
             " (fix the size line or declare 'general')");
  }
  if (header_only) return SparseMatrixD();
  std::vector<Eigen::Triplet<double, int>> trip;
  if (coordinate) {
    const long entries = dims[2];
    if (static_cast<double>(entries) > static_cast<double>(rows) * static_cast<double>(cols)) {
      Fail(line_no_, size[2].column,
           "bad size line: " + std::to_string(entries) + " entries do not fit a " +
               Dims(rows, cols) + " matrix");
    }
    trip.reserve(static_cast<size_t>(entries) * ((symmetric || skew) ? 2 : 1));
    const size_t fields = pattern ? 2 : 3;
    long count = 0;
    while (NextDataLine(&line)) {
      const std::vector<Token> t = Tokens(line);
      if (count == entries) {
        Fail(line_no_, t[0].column,
             "too many entries: the size line (line " + std::to_string(size_line) + ") says " +
                 std::to_string(entries) + " (remove this entry or fix the size line)");
      }
      if (t.size() != fields) {
        Fail(line_no_, t.size() > fields ? t[fields].column : 1,
             std::string("malformed entry '") + std::string(line) + "': expected " +
                 (pattern ? "'ROW COLUMN'" : "'ROW COLUMN VALUE'") + " (fix this line)");
      }
      const long i = ParseIndex(t[0], "row index", rows);
      const long j = ParseIndex(t[1], "column index", cols);
      const double v = pattern ? 1.0 : ParseValue(t[2]);
      if (skew && i == j && v != 0.0) {
        Fail(line_no_, t[0].column,
             "a skew-symmetric matrix has a zero diagonal, this entry is on it (remove it or "
             "declare 'general')");
      }
      trip.emplace_back(static_cast<int>(i - 1), static_cast<int>(j - 1), v);
      if ((symmetric || skew) && i != j) {
        trip.emplace_back(static_cast<int>(j - 1), static_cast<int>(i - 1), skew ? -v : v);
      }
      ++count;
    }
    if (count < entries) {
      Fail(line_no_, 0,
           "too few entries: found " + std::to_string(count) + ", the size line (line " +
               std::to_string(size_line) + ") says " + std::to_string(entries) +
               " (add the missing entries or fix the size line)");
    }
  } else {
    // Column-major values; symmetric: the lower triangle with the diagonal, skew: without.
    long expected = rows * cols;
    if (symmetric) expected = rows * (rows + 1) / 2;
    if (skew) expected = rows * (rows - 1) / 2;
    long count = 0, i = 0, j = 0;
    if (symmetric || skew) i = skew ? 1 : 0;
    auto advance = [&]() {
      ++i;
      if (i >= rows) {
        ++j;
        i = (symmetric || skew) ? j + (skew ? 1 : 0) : 0;
      }
    };
    while (NextDataLine(&line)) {
      for (const Token& t : Tokens(line)) {
        if (count == expected) {
          Fail(line_no_, t.column,
               "too many values: a " + Dims(rows, cols) + " " + symmetry + " array has " +
                   std::to_string(expected) + " (remove the extra values or fix the size line)");
        }
        const double v = ParseValue(t);
        if (v != 0.0) {
          trip.emplace_back(static_cast<int>(i), static_cast<int>(j), v);
          if ((symmetric || skew) && i != j) {
            trip.emplace_back(static_cast<int>(j), static_cast<int>(i), skew ? -v : v);
          }
        }
        ++count;
        advance();
      }
    }
    if (count < expected) {
      Fail(line_no_, 0,
           "too few values: found " + std::to_string(count) + ", a " + Dims(rows, cols) + " " +
               symmetry + " array has " + std::to_string(expected) +
               " (add the missing values or fix the size line on line " +
               std::to_string(size_line) + ")");
    }
  }
  SparseMatrixD m(static_cast<int>(rows), static_cast<int>(cols));
  m.setFromTriplets(trip.begin(), trip.end());  // duplicates are summed
  m.makeCompressed();
  return m;
}

}  // namespace

long MaxSparseDimension() {
  return static_cast<long>(EnvLimit("FLAPKIT_MAX_SPARSE_STATES", 2'000'000));
}

SparseMatrixD ParseMatrixMarket(std::string_view text, const std::string& source) {
  MtxParser parser(text, source);
  return parser.Run();
}

SparseMatrixD ReadMatrixMarket(const std::string& path) {
  MappedFile file(path);
  return ParseMatrixMarket(file.view(), path);
}

std::pair<long, long> ReadMatrixMarketSize(const std::string& path) {
  MappedFile file(path);
  MtxParser parser(file.view(), path);
  parser.Run(/*header_only=*/true);
  return {parser.rows(), parser.cols()};
}

void WriteMatrixMarket(const SparseMatrixD& m, const std::string& path) {
  std::string out = "%%MatrixMarket matrix coordinate real general\n";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%ld %ld %ld\n", static_cast<long>(m.rows()),
                static_cast<long>(m.cols()), static_cast<long>(m.nonZeros()));
  out += buf;
  out.reserve(out.size() + 40 * static_cast<size_t>(m.nonZeros()));
  for (int c = 0; c < m.outerSize(); ++c) {
    for (SparseMatrixD::InnerIterator it(m, c); it; ++it) {
      const int len = std::snprintf(buf, sizeof buf, "%ld %d %.17g\n",
                                    static_cast<long>(it.row()) + 1, c + 1, it.value());
      out.append(buf, static_cast<size_t>(len));
    }
  }
  WriteFileAtomic(path, out);
}

}  // namespace sysid
