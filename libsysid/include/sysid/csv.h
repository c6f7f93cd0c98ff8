// Reading input/output data records from CSV, exactly as the contract (docs/cli.md, "Data
// records: CSV") says:
//  - header line optional (a first non-comment line with any non-numeric field is a header);
//    names are matched case-sensitively;
//  - delimiter `,`, `;`, tab or runs of blanks, detected from the first non-comment line; a
//    numeric first line that the tabs would split into empty fields is whitespace-delimited
//    (runs of spaces and tabs: the .dat files of benchmark collections); a delimiter at the end
//    of a line (an empty last field beyond the first line's columns) is ignored;
//  - `#` starts a comment line; CRLF accepted; empty trailing lines ignored;
//  - columns chosen by name or 1-based index (defaults: the columns named `u` and `y`, else
//    columns 2 and 3 when there are 3 columns, else 1 and 2);
//  - sample rate from `fs_hz`, or from a time column (the default when a column named `t` or
//    `time` exists), which must be uniform to 1e-6 relative; with `check_time_against_fs`, a
//    time column named `t` or `time` is read even when fs_hz is given and must agree with it
//    (0.1 %); a time step giving a rate below 1 Hz or above 10 MHz is a warning (its unit may
//    not be seconds);
//  - every selected cell must be a finite number.
// Any violation throws InputError with the file, the 1-based line and column (character
// position of the offending cell) and what to do.
#ifndef SYSID_CSV_H_
#define SYSID_CSV_H_

#include <Eigen/Dense>
#include <string>
#include <string_view>
#include <vector>

namespace sysid {

struct CsvOptions {
  std::string input_column;   ///< name or 1-based index of u; empty: the default rule
  std::string output_column;  ///< name or 1-based index of y; empty: the default rule
  std::string time_column;    ///< name or 1-based index of t; empty: `t` or `time` if present
  double fs_hz = 0.0;         ///< > 0: the sample rate, and no time column is read or checked

  /// Relative tolerance on the spacing of the time column (contract: 1e-6).
  double time_tolerance = 1e-6;

  /// With fs_hz > 0: still read a column named `t` or `time` (when it is not the input or the
  /// output) and fail when its mean step gives a rate more than 0.1 % from fs_hz.
  bool check_time_against_fs = false;

  /// Empty when valid, else what is wrong (fs_hz negative or not finite, both fs_hz and
  /// time_column given).
  std::string Validate() const;
};

/// A SISO input/output record.
struct IoRecord {
  Eigen::VectorXd u;             ///< input samples
  Eigen::VectorXd y;             ///< output samples
  double sample_rate_hz = 0.0;   ///< from fs_hz or the time column
  std::string source;            ///< file name (for messages)
  std::vector<std::string> header;  ///< column names; empty when the file has no header
  int input_index = 0;           ///< 1-based column of u
  int output_index = 0;          ///< 1-based column of y
  int time_index = 0;            ///< 1-based column of t, 0 when fs_hz was used
  char delimiter = ',';          ///< detected delimiter (' ' for runs of spaces)
  std::vector<std::string> warnings;  ///< e.g. a time column whose unit may not be seconds

  long size() const { return static_cast<long>(u.size()); }
};

/// Parses CSV text. `source` names the text in error messages.
IoRecord ParseIoCsv(std::string_view text, const std::string& source,
                    const CsvOptions& options = {});

/// Reads and parses a file (the whole file is read into memory once). Throws InputError when the
/// file cannot be read or is malformed.
IoRecord ReadIoCsv(const std::string& path, const CsvOptions& options = {});

}  // namespace sysid

#endif  // SYSID_CSV_H_
