// Text that reaches a user or a JSON file from outside: file names, flag values, cells and JSON
// strings of an input. Such text may hold control characters, newlines, bytes that are not UTF-8
// and any length; a one-line message (docs/cli.md: every error is exactly one line) or a JSON
// string (nlohmann refuses invalid UTF-8 when dumping) needs it escaped first.
#ifndef SYSID_TEXT_H_
#define SYSID_TEXT_H_

#include <cstddef>
#include <string>
#include <string_view>

namespace sysid {

/// Length of the valid UTF-8 sequence starting at p (p < end), or 0 when the bytes there are not
/// one (overlong forms, surrogates and code points above U+10FFFF are not).
std::size_t Utf8Length(const unsigned char* p, const unsigned char* end);

/// `s` made safe to print on one line: control characters (below 0x20 and 0x7F) and bytes that
/// are not valid UTF-8 become \xNN; cut after `max_chars` characters (counted after escaping a
/// byte as one character) with "..." appended.
std::string Printable(std::string_view s, std::size_t max_chars);

/// `s` as valid UTF-8 for a JSON string: each byte that is not part of a valid UTF-8 sequence
/// becomes the four characters \xNN (a backslash, x and two hex digits); valid text, control
/// characters included (JSON escapes those itself), is kept as it is. Used for file names stored
/// in provenance and printed by --json: a name such as "O\xff.json" is stored as "O\\xff.json".
std::string ValidUtf8(std::string_view s);

/// `text` without a leading UTF-8 byte order mark (EF BB BF, as Excel's "CSV UTF-8" writes):
/// every text reader (the CSV records, lift records) accepts one.
std::string_view WithoutUtf8Bom(std::string_view text);

}  // namespace sysid

#endif  // SYSID_TEXT_H_
