// CSV data records: see sysid/csv.h and docs/cli.md, "Data records: CSV".
//
// The text is scanned once with pointers. A row of the usual form (numbers and delimiters, no
// blanks, quotes or '+', LF or CRLF) is parsed in one walk from its first character to the next
// line (Parser::ParseRowFast, numbers by Clinger's fast path: internal/csv_scan.h); any other
// line is found with memchr and parsed by the general ParseRow, whose cells go through
// std::from_chars. Both give the same values bit for bit (correct rounding) and the same
// messages (a line the fast walk does not take is parsed again by ParseRow from its start).
// The unselected cells are skipped without being looked at. Nothing is allocated per row or per
// field; u, y (and t) are sized from a count of the line breaks up front (CountLines: SSE2,
// with the check for NUL bytes). Error paths are allowed to be slow (they re-split lines,
// build strings).
#include "sysid/csv.h"

#include <fcntl.h>
#include <locale.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "internal/csv_large_file.h"
#include "internal/csv_scan.h"
#include "sysid/error.h"
#include "sysid/file_io.h"
#include "sysid/text.h"

namespace sysid {
namespace {

// Roles a column can play; a column plays at most one (checked when the columns are chosen).
constexpr std::uint8_t kNone = 0;
constexpr std::uint8_t kInput = 1;
constexpr std::uint8_t kOutput = 2;
constexpr std::uint8_t kTime = 3;

// Longest cell text quoted in a message; longer cells are cut with "...".
constexpr std::size_t kMaxQuoted = 40;
// Most column names listed in a message.
constexpr std::size_t kMaxNamesListed = 20;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Shortest round-trip form, or `digits` significant digits when digits > 0.
std::string FormatDouble(double v, int digits = 0) {
  char buf[64];
  if (digits > 0) {
    const int n = std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
    return std::string(buf, static_cast<std::size_t>(std::clamp(n, 0, 63)));
  }
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// `s` made safe to print in a one-line message (sysid/text.h), cut at kMaxQuoted characters.
std::string Printable(std::string_view s) { return sysid::Printable(s, kMaxQuoted); }

// 1-based character column of `p` on the line that starts at `line_begin` (UTF-8 continuation
// bytes do not start a character).
long CharColumn(const char* line_begin, const char* p) {
  long column = 1;
  for (const char* q = line_begin; q < p; ++q) {
    if ((static_cast<unsigned char>(*q) & 0xC0) != 0x80) ++column;
  }
  return column;
}

// A large regular file (above `threshold` bytes, internal/csv_large_file.h: 64 MB, within
// MaxInputBytes) mapped without populating
// it, so that the reader can let the pages it has passed leave memory (Release): a long
// record's text is then not resident beside its samples (20,000,000 rows are 740 MB of text
// and 320 MB of samples). Anything else (small files, pipes, errors) goes through MappedFile.
// Asks the kernel to map the whole pages of [p, p + bytes) for writing now, in one call, instead
// of one page fault per 4 kB page when the rows are stored (a 200,000-row record's u and y are
// 780 pages: ~780 faults, each an exception and, on a virtual machine, often an exit). Advice
// only: without MADV_POPULATE_WRITE (Linux < 5.14) or on failure the pages fault in as before,
// and the values stored are the same either way.
void PrefaultForWriting(void* p, std::size_t bytes) {
#ifdef MADV_POPULATE_WRITE
  const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + page - 1) / page * page;
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) / page * page;
  if (end > begin + 16 * page) {  // small vectors: not worth a system call
    (void)::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
  }
#else
  (void)p;
  (void)bytes;
#endif
}

class LargeFileMap {
 public:
  LargeFileMap(const std::string& path, std::size_t threshold) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
        static_cast<std::size_t>(st.st_size) > threshold &&
        static_cast<unsigned long long>(st.st_size) <= MaxInputBytes()) {
      void* p =
          ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        size_ = static_cast<std::size_t>(st.st_size);
        (void)::madvise(map_, size_, MADV_SEQUENTIAL);
      }
    }
    ::close(fd);
  }
  ~LargeFileMap() {
    if (map_ != nullptr) ::munmap(map_, size_);
  }
  LargeFileMap(const LargeFileMap&) = delete;
  LargeFileMap& operator=(const LargeFileMap&) = delete;

  bool mapped() const { return map_ != nullptr; }
  std::string_view view() const { return {static_cast<const char*>(map_), size_}; }

  // The whole pages inside [begin, end) leave memory; they are read from the file again if
  // touched (a private mapping that was never written). Advice only: on failure they stay.
  void Release(const char* begin, const char* end) const {
    const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
    const char* base = static_cast<const char*>(map_);
    const std::size_t first = (static_cast<std::size_t>(begin - base) + page - 1) / page * page;
    const std::size_t last = std::min(static_cast<std::size_t>(end - base), size_) / page * page;
    if (last > first)
      (void)::madvise(static_cast<char*>(map_) + first, last - first, MADV_DONTNEED);
  }

 private:
  void* map_ = nullptr;
  std::size_t size_ = 0;
};

struct Line {
  const char* begin = nullptr;
  const char* end = nullptr;  // without the '\n' and a '\r' before it
  long number = 0;            // 1-based
};

class LineReader {
 public:
  explicit LineReader(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

  // The start of the next line, and a step past a line that was parsed without Next.
  const char* position() const { return p_; }
  void Skip(const char* next, long lines) {
    p_ = next;
    number_ += lines;
  }

  bool Next(Line* line) {
    if (p_ >= end_) return false;
    const auto* nl = static_cast<const char*>(std::memchr(p_, '\n', end_ - p_));
    const char* e = nl != nullptr ? nl : end_;
    line->begin = p_;
    line->end = (e > p_ && e[-1] == '\r') ? e - 1 : e;
    line->number = ++number_;
    p_ = nl != nullptr ? nl + 1 : end_;
    return true;
  }

 private:
  const char* p_;
  const char* end_;
  long number_ = 0;
};

enum class LineKind { kBlank, kComment, kContent };

LineKind Classify(const Line& line) {
  const char* p = line.begin;
  // Fast path: data lines start with a digit or a sign.
  if (p < line.end && (IsDigit(*p) || *p == '-')) return LineKind::kContent;
  while (p < line.end && IsBlank(*p)) ++p;
  if (p == line.end) return LineKind::kBlank;
  return *p == '#' ? LineKind::kComment : LineKind::kContent;
}

struct Field {
  const char* begin;  // first character after leading blanks
  const char* end;    // after the last non-blank character
};

// Splits a line into fields, blanks around them trimmed (the slow path: first line, errors).
std::vector<Field> SplitFields(const Line& line, char delimiter) {
  std::vector<Field> fields;
  const char* p = line.begin;
  const char* const end = line.end;
  if (delimiter == ' ') {
    while (true) {
      while (p < end && IsBlank(*p)) ++p;
      if (p == end) break;
      const char* b = p;
      while (p < end && !IsBlank(*p)) ++p;
      fields.push_back({b, p});
    }
    return fields;
  }
  while (true) {
    const char* b = p;
    while (b < end && IsBlank(*b) && *b != delimiter) ++b;
    const char* e = b;
    while (e < end && *e != delimiter) ++e;
    const char* next = e;
    while (e > b && IsBlank(e[-1]) && e[-1] != delimiter) --e;
    fields.push_back({b, e});
    if (next == end) break;
    p = next + 1;
  }
  return fields;
}

// Removes one pair of double quotes around [*b, *e) and the blanks inside them.
void Unquote(const char** b, const char** e) {
  if (*e - *b >= 2 && **b == '"' && (*e)[-1] == '"') {
    ++*b;
    --*e;
    while (*b < *e && IsBlank(**b)) ++*b;
    while (*e > *b && IsBlank((*e)[-1])) --*e;
  }
}

// Parses a number at p (no leading blanks); returns the end of the number, or nullptr when no
// number starts at p. Non-finite results (nan, inf, overflow) are returned as such; underflow
// gives the nearest representable value (from_chars reports it as out of range).
const char* ParseNumber(const char* p, const char* end, double* value) {
  if (const char* q = internal::ParsePlainDecimal(p, end, value); q != nullptr) return q;
  if (p < end && *p == '+' && end - p >= 2 && (IsDigit(p[1]) || p[1] == '.')) ++p;
  const auto r = std::from_chars(p, end, *value, std::chars_format::general);
  if (r.ec == std::errc()) return r.ptr;
  if (r.ec != std::errc::result_out_of_range) return nullptr;
  // 0 or a subnormal on underflow, inf on overflow; in the "C" locale whatever the program's.
  static const locale_t c_locale = ::newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(0));
  const std::string copy(p, r.ptr);
  *value = c_locale != static_cast<locale_t>(0) ? ::strtod_l(copy.c_str(), nullptr, c_locale)
                                                : std::strtod(copy.c_str(), nullptr);
  return r.ptr;
}

bool IsNumber(Field f) {
  Unquote(&f.begin, &f.end);
  double v;
  return f.begin < f.end && ParseNumber(f.begin, f.end, &v) == f.end;
}

std::string_view View(const char* b, const char* e) {
  return std::string_view(b, static_cast<std::size_t>(e - b));
}

std::string Quoted(std::string_view s) { return "'" + Printable(s) + "'"; }

const char* RoleName(std::uint8_t role) {
  switch (role) {
    case kInput:
      return "input";
    case kOutput:
      return "output";
    case kTime:
      return "time";
    default:
      return "";
  }
}

// Everything the row loop and the error paths need to know about the columns.
struct Layout {
  char delimiter = ',';
  bool has_header = false;
  std::vector<std::string> header;
  long columns = 0;                   // fields per row
  int index[4] = {0, 0, 0, 0};        // 1-based column of each role, 0 when not read
  std::vector<std::uint8_t> role_of;  // role of each 1-based column, size columns + 1
  long first_data_line = 0;

  // "'y'" with a header, else "input", "output" or "time" (or nothing for unselected columns).
  std::string Label(long column) const {
    if (has_header && column >= 1 && column <= columns) return Quoted(header[column - 1]);
    if (column >= 1 && column <= columns && role_of[column] != kNone) {
      return RoleName(role_of[column]);
    }
    return {};
  }
  std::string FieldName(long column) const {
    const std::string label = Label(column);
    return "field " + std::to_string(column) + (label.empty() ? "" : " (" + label + ")");
  }
};

class Parser {
 public:
  Parser(std::string_view text, const std::string& source, const CsvOptions& options,
         const LargeFileMap* file = nullptr,
         std::ptrdiff_t release_bytes = internal::CsvLargeFile().release_bytes)
      : release_bytes_(release_bytes),
        original_(text),
        text_(text),
        source_(source),
        options_(options),
        file_(file) {}

  IoRecord Run();

 private:
  [[noreturn]] void Fail(long line, long column, const std::string& what) const {
    throw InputError(source_, line, column, what);
  }

  void CheckNoNul() const;
  void CheckFirstLineIsText(const Line& line) const;
  void ReadFirstLine(const Line& line);
  void ChooseColumns();
  int FindName(const std::string& name) const;
  int ResolveColumn(const std::string& spec, std::uint8_t role) const;
  void ParseRow(const Line& line, long row);
  const char* ParseRowFast(const char* p, long row);
  long ParseFastRows(LineReader* reader, long row);
  void Store(std::uint8_t role, long row, double value);
  [[noreturn]] void FailCell(const Line& line, const char* cell, long column) const;
  [[noreturn]] void FailFieldCount(const Line& line, long fields) const;
  bool EndsWithDelimiter(const Line& line) const;
  void CheckTimeAgainstFs() const;
  std::string TimeUnitWarning(double fs) const;
  double SampleRateFromTime() const;
  double CheckedRate(double mean) const;
  bool TimeIsUniform() const;
  Field LocateCell(long row, long column, Line* line) const;

  // Lets the pages of a large mapped file that a pass has left behind leave memory (LargeFileMap)
  // once every release_bytes_: a long record's text is not kept resident beside its samples.
  void Release(const char* p) {
    if (file_ != nullptr && p >= next_release_) {
      file_->Release(released_, p);
      released_ = p;
      next_release_ = p + release_bytes_;
    }
  }
  // Starts a pass over the text: released again as the pass goes.
  void StartPass() { released_ = next_release_ = text_.data(); }
  std::ptrdiff_t release_bytes_;

  std::string_view original_;  // before the byte order mark is dropped
  std::string_view text_;
  const std::string& source_;
  const CsvOptions& options_;
  const LargeFileMap* file_;
  const char* terminated_end_ = nullptr;  // after the text's last '\n' (ParseRowFast)
  const char* next_release_ = nullptr;
  const char* released_ = nullptr;
  Layout layout_;
  Eigen::VectorXd u_, y_;
  // The time column: its first and last values and the range of its steps, from which the
  // usual uniform column is accepted without storing it (TimeIsUniform); the column itself
  // (t_) only when keep_time_ (the exact check, and its error messages).
  bool keep_time_ = false;
  std::vector<double> t_;
  long time_rows_ = 0;
  double t_first_ = 0, t_prev_ = 0, min_step_ = INFINITY, max_step_ = -INFINITY;
};

void Parser::CheckNoNul() const {
  const auto* nul = static_cast<const char*>(std::memchr(text_.data(), '\0', text_.size()));
  if (nul == nullptr) return;
  const char* line_begin = text_.data();
  long line = 1;
  for (const char* p = text_.data(); p < nul; ++p) {
    if (*p == '\n') {
      ++line;
      line_begin = p + 1;
    }
  }
  Fail(line, CharColumn(line_begin, nul),
       "NUL byte: this is a binary file, not CSV text (give a text file of numbers)");
}

// The first content line decides the delimiter and the header, so junk there gets a clear
// message instead of a confusing one later.
void Parser::CheckFirstLineIsText(const Line& line) const {
  const auto* p = reinterpret_cast<const unsigned char*>(line.begin);
  const auto* end = reinterpret_cast<const unsigned char*>(line.end);
  while (p < end) {
    const std::size_t n = Utf8Length(p, end);
    const char* byte = reinterpret_cast<const char*>(p);
    auto column = [&] { return CharColumn(line.begin, byte); };  // only on error: O(line)
    if (n == 0) {
      Fail(line.number, column(),
           "byte " + Printable(View(byte, byte + 1)) +
               " is not UTF-8 text: this does not look like a CSV file (save it as UTF-8 text)");
    }
    if (*p == '\r') {
      Fail(line.number, column(),
           "carriage return inside a line: lines must end with LF or CRLF (convert the line "
           "endings)");
    }
    if (n == 1 && ((*p < 0x20 && *p != '\t') || *p == 0x7F)) {
      Fail(line.number, column(),
           "control character " + Printable(View(byte, byte + 1)) +
               ": this does not look like a CSV text file (give a text file of numbers)");
    }
    p += n;
  }
}

void Parser::ReadFirstLine(const Line& line) {
  CheckFirstLineIsText(line);
  const std::string_view view = View(line.begin, line.end);
  if (view.find('\t') != std::string_view::npos) {
    layout_.delimiter = '\t';
    // Numbers separated by runs of tabs and spaces (a .dat file): when the tabs do not split
    // the line into numbers (an empty field between two tabs, "1 2" in one field) but blanks
    // do, it is whitespace-delimited.
    auto numbers = [&](const std::vector<Field>& f, bool allow_trailing_empty) {
      for (std::size_t k = 0; k < f.size(); ++k) {
        const bool last_empty = allow_trailing_empty && k + 1 == f.size() && k > 0 &&
                                f[k].begin == f[k].end;
        if (!last_empty && !IsNumber(f[k])) return false;
      }
      return true;
    };
    const std::vector<Field> by_blanks = SplitFields(line, ' ');
    if (!numbers(SplitFields(line, '\t'), true) && by_blanks.size() >= 2 &&
        numbers(by_blanks, false)) {
      layout_.delimiter = ' ';
    }
  } else if (view.find(';') != std::string_view::npos) {
    layout_.delimiter = ';';
  } else if (view.find(',') != std::string_view::npos) {
    layout_.delimiter = ',';
  } else {
    layout_.delimiter = ' ';
  }
  std::vector<Field> fields = SplitFields(line, layout_.delimiter);
  // A delimiter at the end of the line (as some loggers write every line) ends the last field;
  // it does not start another one.
  if (fields.size() > 1 && fields.back().begin == fields.back().end) fields.pop_back();
  layout_.columns = static_cast<long>(fields.size());
  // A header iff some field is not a number; empty fields do not count (they are an error in a
  // data row only when selected).
  layout_.has_header = std::any_of(fields.begin(), fields.end(),
                                   [](const Field& f) { return f.begin != f.end && !IsNumber(f); });
  if (layout_.has_header) {
    for (Field f : fields) {
      Unquote(&f.begin, &f.end);
      layout_.header.emplace_back(f.begin, f.end);
    }
  }
}

int Parser::FindName(const std::string& name) const {
  int found = 0;
  for (std::size_t i = 0; i < layout_.header.size(); ++i) {
    if (layout_.header[i] != name) continue;
    if (found != 0) {
      Fail(0, 0,
           "the header names two columns " + Quoted(name) + " (" + std::to_string(found) + " and " +
               std::to_string(i + 1) +
               "); rename one or choose the column by its "
               "1-based index");
    }
    found = static_cast<int>(i + 1);
  }
  return found;
}

int Parser::ResolveColumn(const std::string& spec, std::uint8_t role) const {
  const std::string what = std::string(RoleName(role)) + " column";
  if (layout_.has_header) {
    if (const int i = FindName(spec); i != 0) return i;
  }
  const bool digits =
      !spec.empty() && std::all_of(spec.begin(), spec.end(), [](char c) { return IsDigit(c); });
  const std::string range = "1 to " + std::to_string(layout_.columns);
  if (digits) {
    long index = 0;
    const auto r = std::from_chars(spec.data(), spec.data() + spec.size(), index);
    if (r.ec == std::errc() && index >= 1 && index <= layout_.columns) {
      return static_cast<int>(index);
    }
    Fail(0, 0,
         what + " " + Printable(spec) + " does not exist: the file has " +
             std::to_string(layout_.columns) + (layout_.columns == 1 ? " column" : " columns") +
             " (give " + range + (layout_.has_header ? " or a column name)" : ")"));
  }
  if (!layout_.has_header) {
    Fail(0, 0,
         "no " + what + " named " + Quoted(spec) +
             ": the file has no header (give a 1-based column index, " + range + ")");
  }
  std::string names;
  for (std::size_t i = 0; i < layout_.header.size(); ++i) {
    if (i == kMaxNamesListed) {
      names += ", ... (" + std::to_string(layout_.header.size()) + " columns)";
      break;
    }
    names += (i == 0 ? "" : ", ") + Printable(layout_.header[i]);
  }
  Fail(0, 0,
       "no " + what + " named " + Quoted(spec) + " (available: " + names +
           "; names are case-sensitive, or give a 1-based index)");
}

void Parser::ChooseColumns() {
  const long n = layout_.columns;
  if (n < 2) {
    Fail(0, 0,
         "the file has " + std::to_string(n) +
             " column: a record needs an input and an output column (check the delimiter)");
  }
  auto pick = [&](const std::string& spec, std::uint8_t role, const char* name, int fallback) {
    if (!spec.empty()) return ResolveColumn(spec, role);
    if (layout_.has_header) {
      if (const int i = FindName(name); i != 0) return i;
    }
    return fallback;
  };
  int* index = layout_.index;
  index[kInput] = pick(options_.input_column, kInput, "u", n == 3 ? 2 : 1);
  index[kOutput] = pick(options_.output_column, kOutput, "y", n == 3 ? 3 : 2);
  if (options_.fs_hz > 0.0 && options_.check_time_against_fs && layout_.has_header) {
    // Read only to be checked against fs (Run); a `t` chosen as input or output is not a time.
    int t = FindName("t");
    if (t == 0) t = FindName("time");
    if (t != index[kInput] && t != index[kOutput]) index[kTime] = t;
  } else if (options_.fs_hz <= 0.0) {
    if (!options_.time_column.empty()) {
      index[kTime] = ResolveColumn(options_.time_column, kTime);
    } else if (layout_.has_header) {
      index[kTime] = FindName("t");
      if (index[kTime] == 0) index[kTime] = FindName("time");
    }
    if (index[kTime] == 0) {
      Fail(0, 0,
           "no sample rate: give 'fs_hz' HZ or a time column named t or time (or 'time_column' "
           "COL)");
    }
  }
  auto describe = [&](int column) {
    return "column " + std::to_string(column) +
           (layout_.has_header ? " (" + Quoted(layout_.header[column - 1]) + ")" : "");
  };
  if (index[kInput] == index[kOutput]) {
    Fail(0, 0,
         "the input and the output are the same " + describe(index[kInput]) +
             " (choose different columns)");
  }
  for (std::uint8_t role : {kInput, kOutput}) {
    if (index[kTime] == index[role]) {
      Fail(0, 0,
           "the " + std::string(RoleName(role)) + " and the time are the same " +
               describe(index[role]) + " (choose different columns, or give 'fs_hz' HZ)");
    }
  }
  layout_.role_of.assign(static_cast<std::size_t>(n) + 1, kNone);
  for (std::uint8_t role : {kInput, kOutput, kTime}) {
    if (index[role] != 0) layout_.role_of[index[role]] = role;
  }
}

[[noreturn]] void Parser::FailCell(const Line& line, const char* cell, long column) const {
  // The cell's extent: up to the delimiter (a blank for whitespace-delimited records).
  const char* e = cell;
  if (layout_.delimiter == ' ') {
    while (e < line.end && !IsBlank(*e)) ++e;
  } else {
    while (e < line.end && *e != layout_.delimiter) ++e;
    while (e > cell && IsBlank(e[-1])) --e;
  }
  const std::string_view text = View(cell, e);
  std::string what = layout_.FieldName(column);
  if (text.empty()) {
    what += " is empty, not a finite number (fill in or remove this row)";
  } else {
    what += " is " + Quoted(text) + ", not a finite number (fix or remove this row";
    if (layout_.delimiter != ',' && text.find(',') != std::string_view::npos) {
      what += "; the decimal separator must be '.'";
    }
    what += ")";
  }
  Fail(line.number, CharColumn(line.begin, cell), what);
}

[[noreturn]] void Parser::FailFieldCount(const Line& line, long fields) const {
  const long n = layout_.columns;
  const std::string has =
      "row has " + std::to_string(fields) + (fields == 1 ? " field" : " fields");
  if (fields > n) {
    // Column of the first extra field.
    const std::vector<Field> split = SplitFields(line, layout_.delimiter);
    const long column = CharColumn(line.begin, split[static_cast<std::size_t>(n)].begin);
    Fail(line.number, column,
         has + ", the " + (layout_.has_header ? "header" : "first row") + " has " +
             std::to_string(n) + " (remove the extra fields" +
             (layout_.has_header ? " or name them in the header)" : ")"));
  }
  // The first missing selected column, else the first missing column.
  long missing = fields + 1;
  for (long c = fields + 1; c <= n; ++c) {
    if (layout_.role_of[c] != kNone) {
      missing = c;
      break;
    }
  }
  const std::string label = layout_.Label(missing);
  Fail(line.number, CharColumn(line.begin, line.end),
       has + ", column " + std::to_string(missing) + (label.empty() ? "" : " (" + label + ")") +
           " is missing (every row needs " + std::to_string(n) + " fields)");
}

// The hot loop: one row, the selected cells parsed in place, the others skipped.
void Parser::ParseRow(const Line& line, long row) {
  const char* p = line.begin;
  const char* const end = line.end;
  const char delimiter = layout_.delimiter;
  const long n = layout_.columns;
  const std::uint8_t* role_of = layout_.role_of.data();
  long column = 1;
  if (delimiter == ' ') {
    while (p < end && IsBlank(*p)) ++p;  // the line is not blank
  }
  while (true) {
    const std::uint8_t role = column <= n ? role_of[column] : kNone;
    if (role != kNone) {
      while (p < end && IsBlank(*p) && *p != delimiter) ++p;
      const char* cell = p;
      double value = 0.0;
      const bool quoted = p < end && *p == '"';
      if (quoted) {
        ++p;
        while (p < end && IsBlank(*p)) ++p;
      }
      p = ParseNumber(p, end, &value);
      if (p == nullptr || !std::isfinite(value)) FailCell(line, cell, column);
      if (quoted) {
        while (p < end && IsBlank(*p)) ++p;
        if (p == end || *p != '"') FailCell(line, cell, column);
        ++p;
      }
      if (delimiter == ' ') {
        if (p < end && !IsBlank(*p)) FailCell(line, cell, column);
      } else {
        while (p < end && IsBlank(*p) && *p != delimiter) ++p;
        if (p < end && *p != delimiter) FailCell(line, cell, column);
      }
      Store(role, row, value);
    } else if (delimiter == ' ') {
      while (p < end && !IsBlank(*p)) ++p;
    } else {
      const auto* d = static_cast<const char*>(std::memchr(p, delimiter, end - p));
      p = d != nullptr ? d : end;
    }
    // p is at a delimiter or at the end of the line.
    if (delimiter == ' ') {
      while (p < end && IsBlank(*p)) ++p;
      if (p == end) break;
    } else {
      if (p == end) break;
      ++p;
    }
    ++column;
  }
  if (column != n && !(column == n + 1 && EndsWithDelimiter(line))) FailFieldCount(line, column);
}

// The value of a selected cell of data row `row` (0-based).
inline void Parser::Store(std::uint8_t role, long row, double value) {
  switch (role) {
    case kInput:
      u_[row] = value;
      break;
    case kOutput:
      y_[row] = value;
      break;
    default:
      if (keep_time_) t_[static_cast<std::size_t>(row)] = value;
      if (row == 0) {
        t_first_ = value;
      } else {
        const double step = value - t_prev_;
        min_step_ = std::min(min_step_, step);
        max_step_ = std::max(max_step_, step);
      }
      t_prev_ = value;
      time_rows_ = row + 1;
      break;
  }
}

// The hot loop's fast walk: the data row that starts at p (a line start after the first
// content line; delimiter ',', ';' or tab) when it has the usual form: a first character that
// makes it a content line (a digit, '-' or '.'), each selected cell a plain decimal
// (internal::ParsePlainDecimal) directly between delimiters, exactly `columns` fields, and an
// LF, a CRLF or the end of the text after the last. Returns the start of the next line, the
// values stored. Anything else (blanks, quotes, a '+', from_chars's forms, a missing or an extra
// field, a trailing delimiter, a comment or a blank line) returns nullptr with nothing stored:
// the caller reads the line with LineReader and parses it with ParseRow, which accepts it or
// names what is wrong. On the lines it takes, ParseRow would store the same values: the same
// fields (unselected cells end at the delimiter, as ParseRow's memchr finds it), the same
// numbers (bit for bit, internal/csv_scan.h) and the same line end (LineReader drops a '\r'
// only before the '\n' or at the end of the text).
const char* Parser::ParseRowFast(const char* p, long row) {
  // Only lines that end with a '\n' (the parsing below relies on one ahead; the text's last line
  // without one goes through ParseRow).
  const char* const end = terminated_end_;
  if (p >= end) return nullptr;
  const char delimiter = layout_.delimiter;
  const long n = layout_.columns;
  const std::uint8_t* role_of = layout_.role_of.data();
  // A selected first cell that parses starts with one of these itself.
  if (role_of[1] == kNone && !(IsDigit(*p) || *p == '-' || *p == '.')) return nullptr;
  double values[4];  // by role; values[kNone] unused, values[kTime] only with a time column
  for (long column = 1;; ++column) {
    if (const std::uint8_t role = role_of[column]; role != kNone) {
      p = internal::ParsePlainDecimalTerminated(p, end, &values[role]);
      if (p == nullptr) return nullptr;
    } else {
      while (*p != delimiter && *p != '\n') ++p;  // a '\n' is ahead
    }
    if (column == n) break;
    if (*p != delimiter) return nullptr;  // p is before the '\n' ahead
    ++p;
  }
  if (*p == '\r') ++p;
  if (*p != '\n') return nullptr;
  u_[row] = values[kInput];
  y_[row] = values[kOutput];
  if (layout_.index[kTime] != 0) Store(kTime, row, values[kTime]);
  return p + 1;
}

// The rows from the reader's position on that take the fast walk, up to the first one that does
// not (left to the reader and ParseRow); `row` is the first one's index. Returns how many.
long Parser::ParseFastRows(LineReader* reader, long row) {
  const char* p = reader->position();
  const long first = row;
  while (const char* next = ParseRowFast(p, row)) {
    Release(p);
    p = next;
    ++row;
  }
  reader->Skip(p, row - first);
  return row - first;
}

// The line's last non-blank character is the delimiter: an empty last field, ignored.
bool Parser::EndsWithDelimiter(const Line& line) const {
  if (layout_.delimiter == ' ') return false;
  const char* e = line.end;
  while (e > line.begin && IsBlank(e[-1]) && e[-1] != layout_.delimiter) --e;
  return e > line.begin && e[-1] == layout_.delimiter;
}

// Finds the line of data row `row` (0-based) and the extent of its 1-based `column`; only used
// for messages, after the text was parsed successfully up to that row.
Field Parser::LocateCell(long row, long column, Line* line) const {
  LineReader reader(text_);
  long r = -1;
  while (reader.Next(line)) {
    if (line->number < layout_.first_data_line) continue;
    if (Classify(*line) != LineKind::kContent) continue;
    if (++r == row) break;
  }
  const std::vector<Field> fields = SplitFields(*line, layout_.delimiter);
  return fields[static_cast<std::size_t>(column - 1)];
}

double Parser::SampleRateFromTime() const {
  const long rows = time_rows_;
  const long column = layout_.index[kTime];
  if (rows < 2) {
    Fail(0, 0,
         "one data row: a time column needs at least two rows to give the sample rate "
         "(add rows or give 'fs_hz' HZ)");
  }
  const double mean = (t_prev_ - t_first_) / static_cast<double>(rows - 1);
  if (!keep_time_) return CheckedRate(mean);  // TimeIsUniform() holds
  // Each step is compared with the median step, not the mean: one dropped sample shifts the
  // mean by 1/rows, which would flag the first row instead of the gap.
  double reference = mean;
  {
    std::vector<double> steps(static_cast<std::size_t>(rows - 1));
    for (long k = 1; k < rows; ++k) {
      steps[static_cast<std::size_t>(k - 1)] =
          t_[static_cast<std::size_t>(k)] - t_[static_cast<std::size_t>(k - 1)];
    }
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    if (steps[steps.size() / 2] > 0.0) reference = steps[steps.size() / 2];
  }
  const double tolerance = options_.time_tolerance * reference;
  for (long k = 1; k < rows; ++k) {
    const double t0 = t_[static_cast<std::size_t>(k - 1)];
    const double t1 = t_[static_cast<std::size_t>(k)];
    const double step = t1 - t0;
    std::string what;
    if (!(step > 0.0)) {
      what = "time " + FormatDouble(t1) + " is not after the previous row's " + FormatDouble(t0) +
             " (the time column must increase strictly)";
    } else if (reference > 0.0 && !(std::fabs(step - reference) <= tolerance)) {
      // (reference <= 0 means some later step is not positive; that one is reported.)
      what = "time step " + FormatDouble(step, 6) +
             " from the previous row differs from the "
             "median step " +
             FormatDouble(reference, 6) + " by " +
             FormatDouble(std::fabs(step - reference) / reference, 3) + " relative, more than " +
             FormatDouble(options_.time_tolerance) +
             " (the time column must be uniform; fix it or give 'fs_hz' HZ)";
    } else {
      continue;
    }
    Line line;
    const Field cell = LocateCell(k, column, &line);
    Fail(line.number, CharColumn(line.begin, cell.begin), layout_.FieldName(column) + ": " + what);
  }
  return CheckedRate(mean);
}

double Parser::CheckedRate(double mean) const {
  const double fs = 1.0 / mean;
  if (!std::isfinite(fs) || !(fs > 0.0)) {
    Fail(0, 0,
         "the mean time step " + FormatDouble(mean) +
             " gives no finite sample rate (check the time column or give 'fs_hz' HZ)");
  }
  return fs;
}

// Every step positive and within time_tolerance of every other, relative to the smallest:
// then each is within the tolerance of the median step, and SampleRateFromTime's check (which
// needs the whole column) would pass. Otherwise the column is read again and checked exactly.
bool Parser::TimeIsUniform() const {
  if (time_rows_ < 2) return true;  // SampleRateFromTime reports it
  return min_step_ > 0.0 && max_step_ - min_step_ <= options_.time_tolerance * min_step_;
}

// With fs_hz given, a time column must agree with it (the mean step, first to last row).
void Parser::CheckTimeAgainstFs() const {
  const long rows = time_rows_;
  if (rows < 2) return;
  const double step = (t_prev_ - t_first_) / static_cast<double>(rows - 1);
  const double rate = 1.0 / step;
  const double fs = options_.fs_hz;
  if (std::isfinite(rate) && rate > 0.0 && std::fabs(rate - fs) <= 1e-3 * fs) return;
  std::string what = "'fs_hz' " + FormatDouble(fs) + " Hz disagrees with the time in " +
                     layout_.FieldName(layout_.index[kTime]) + ": its mean step " +
                     FormatDouble(step, 6) + " gives " +
                     (std::isfinite(rate) && rate > 0.0 ? FormatDouble(rate, 6) + " Hz"
                                                        : std::string("no sample rate")) +
                     " (";
  // A ratio near a power of 1000: the time is in ms, us or ks, not seconds.
  const double decades = std::log10(fs / rate) / 3.0;
  if (std::isfinite(decades) && std::lround(decades) != 0 &&
      std::fabs(decades - static_cast<double>(std::lround(decades))) < 0.005) {
    what += "its unit may not be seconds; ";
  }
  Fail(0, 0, what + "give the right 'fs_hz', or leave 'fs_hz' out to take the rate from the time)");
}

// A rate from the time column outside 1 Hz .. 10 MHz: the column is probably not in seconds.
std::string Parser::TimeUnitWarning(double fs) const {
  if (fs >= 1.0 && fs <= 1e7) return {};
  return source_ + ": the time in " + layout_.FieldName(layout_.index[kTime]) +
         " gives a sample rate of " + FormatDouble(fs, 6) + " Hz, " +
         (fs < 1.0 ? "below 1 Hz" : "above 10 MHz") +
         ": its unit may not be seconds (give the time in seconds, or 'fs_hz' HZ)";
}

IoRecord Parser::Run() {
  if (const std::string e = options_.Validate(); !e.empty()) {
    throw std::invalid_argument("CsvOptions: " + e);
  }
  // A UTF-8 byte order mark (as some spreadsheet programs write) is not part of the first field.
  text_ = WithoutUtf8Bom(text_);
  // Upper bound on the rows: one per line, counted in slices that are then released, with the
  // check for NUL bytes.
  long max_rows = 1;
  StartPass();
  for (const char *q = text_.data(), *end = q + text_.size(); q < end;) {
    const char* slice_end = q + std::min<std::ptrdiff_t>(end - q, release_bytes_);
    bool nul = false;
    max_rows += internal::CountLines(q, slice_end, &nul);
    if (nul) CheckNoNul();
    q = slice_end;
    Release(q);
  }
  StartPass();
  terminated_end_ = text_.data() + text_.size();
  while (terminated_end_ > text_.data() && terminated_end_[-1] != '\n') --terminated_end_;

  LineReader reader(text_);
  Line line;
  bool first = true;
  long rows = 0;
  long pending_blank = 0;  // first blank line since the last content line
  long header_line = 0;
  bool fast_rows = false;  // ParseRowFast applies (not for whitespace-delimited records)
  while (true) {
    if (fast_rows && pending_blank == 0) rows += ParseFastRows(&reader, rows);
    if (!reader.Next(&line)) break;
    const LineKind kind = Classify(line);
    if (kind == LineKind::kComment) continue;
    if (kind == LineKind::kBlank) {
      if (!first && pending_blank == 0) pending_blank = line.number;
      continue;
    }
    if (pending_blank != 0) {
      Fail(pending_blank, 0,
           "empty line inside the data (remove it, or start it with # to make it a comment)");
    }
    if (first) {
      first = false;
      ReadFirstLine(line);
      ChooseColumns();
      fast_rows = layout_.delimiter != ' ';
      u_.resize(max_rows);
      y_.resize(max_rows);
      if (file_ == nullptr) {  // (the large-file path, LargeFileMap, is left as it was)
        PrefaultForWriting(u_.data(), sizeof(double) * static_cast<std::size_t>(max_rows));
        PrefaultForWriting(y_.data(), sizeof(double) * static_cast<std::size_t>(max_rows));
      }
      if (layout_.index[kTime] != 0 && keep_time_) t_.resize(static_cast<std::size_t>(max_rows));
      if (layout_.has_header) {
        header_line = line.number;
        layout_.first_data_line = line.number + 1;
        continue;
      }
      layout_.first_data_line = line.number;
    }
    ParseRow(line, rows);
    ++rows;
    Release(line.begin);
  }
  if (first) Fail(0, 0, "no data rows (the file is empty or has only comments)");
  if (rows == 0) {
    Fail(header_line, 0, "header but no data rows (add data rows below the header)");
  }

  IoRecord record;
  u_.conservativeResize(rows);
  y_.conservativeResize(rows);
  t_.resize(layout_.index[kTime] != 0 && keep_time_ ? static_cast<std::size_t>(rows) : 0);
  if (options_.fs_hz > 0.0) {
    record.sample_rate_hz = options_.fs_hz;
    if (layout_.index[kTime] != 0) CheckTimeAgainstFs();
  } else {
    if (!keep_time_ && !TimeIsUniform()) {
      // The exact check against the median step, with the column kept (and its messages).
      u_.resize(0);
      y_.resize(0);
      Parser exact(original_, source_, options_, file_);
      exact.keep_time_ = true;
      return exact.Run();
    }
    record.sample_rate_hz = SampleRateFromTime();
    if (std::string w = TimeUnitWarning(record.sample_rate_hz); !w.empty()) {
      record.warnings.push_back(std::move(w));
    }
  }
  record.u = std::move(u_);
  record.y = std::move(y_);
  record.source = source_;
  record.header = std::move(layout_.header);
  record.input_index = layout_.index[kInput];
  record.output_index = layout_.index[kOutput];
  record.time_index = options_.fs_hz > 0.0 ? 0 : layout_.index[kTime];
  record.delimiter = layout_.delimiter;
  return record;
}

}  // namespace

std::string CsvOptions::Validate() const {
  if (!std::isfinite(fs_hz) || fs_hz < 0.0) {
    return "fs_hz is " + FormatDouble(fs_hz) +
           " (give a positive sample rate in Hz, or 0 to take it from the time column)";
  }
  if (fs_hz > 0.0 && !time_column.empty()) {
    return "both fs_hz (" + FormatDouble(fs_hz) + ") and time_column ('" + time_column +
           "') are given (give one of them)";
  }
  if (!std::isfinite(time_tolerance) || time_tolerance < 0.0) {
    return "time_tolerance is " + FormatDouble(time_tolerance) +
           " (give a relative tolerance >= 0, e.g. 1e-6)";
  }
  return {};
}

IoRecord ParseIoCsv(std::string_view text, const std::string& source, const CsvOptions& options) {
  return Parser(text, source, options).Run();
}

IoRecord ReadIoCsv(const std::string& path, const CsvOptions& options) {
  return internal::ReadIoCsv(path, options, internal::CsvLargeFile());
}

IoRecord internal::ReadIoCsv(const std::string& path, const CsvOptions& options,
                             const CsvLargeFile& limits, bool* mapped) {
  const LargeFileMap large(path, limits.threshold_bytes);
  if (mapped != nullptr) *mapped = large.mapped();
  if (large.mapped()) {
    return Parser(large.view(), path, options, &large,
                  std::max<std::ptrdiff_t>(1, limits.release_bytes))
        .Run();
  }
  const MappedFile file(path);
  return ParseIoCsv(file.view(), path, options);
}

}  // namespace sysid
