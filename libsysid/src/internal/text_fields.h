// The fields of one line of text with their 1-based columns, for the libraries' small text
// readers (issue 17, item 5): the Matrix Market reader (matrix_market.cc: blank-separated
// entries) and libafc's lift records (lift.cc: the column of a value the CSV reader rejected).
// The CSV reader (csv.cc) splits its lines in place without building fields (large records:
// docs/identification.md, "Speed and memory") and keeps its own loop.
// Header-only (inline): libafc's sources include it too (libafc/CMakeLists.txt).
#ifndef SYSID_INTERNAL_TEXT_FIELDS_H_
#define SYSID_INTERNAL_TEXT_FIELDS_H_

#include <string_view>
#include <vector>

namespace sysid::internal {

/// A field of a line: its text (a view into the line) and the 1-based column of its first
/// character.
struct TextField {
  std::string_view text;
  long column = 0;
};

/// The runs of characters that are not in `blanks` ("1  2\t3" -> "1" at 1, "2" at 4, "3" at 6).
inline std::vector<TextField> BlankSeparatedFields(std::string_view line,
                                                   std::string_view blanks) {
  std::vector<TextField> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && blanks.find(line[i]) != std::string_view::npos) ++i;
    if (i >= line.size()) break;
    const size_t b = i;
    while (i < line.size() && blanks.find(line[i]) == std::string_view::npos) ++i;
    out.push_back({line.substr(b, i - b), static_cast<long>(b + 1)});
  }
  return out;
}

/// The fields between the `delimiter`s, each without the `blanks` around it; an empty field's
/// column is that of the delimiter (or end of line) after it ("a, b,," -> "a" at 1, "b" at 4,
/// "" at 6, "" at 7).
inline std::vector<TextField> DelimitedFields(std::string_view line, char delimiter,
                                              std::string_view blanks) {
  std::vector<TextField> out;
  auto is_blank = [&](char c) { return blanks.find(c) != std::string_view::npos; };
  size_t pos = 0;
  while (true) {
    const size_t next = line.find(delimiter, pos);
    size_t b = pos, e = next == std::string_view::npos ? line.size() : next;
    while (b < e && is_blank(line[b])) ++b;
    while (e > b && is_blank(line[e - 1])) --e;
    out.push_back({line.substr(b, e - b), static_cast<long>(b) + 1});
    if (next == std::string_view::npos) break;
    pos = next + 1;
  }
  return out;
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_TEXT_FIELDS_H_
