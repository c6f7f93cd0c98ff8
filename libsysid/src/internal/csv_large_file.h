// The parameters of the CSV reader's path for large files (csv.cc, LargeFileMap): a regular file
// above `threshold_bytes` is mapped without being read into memory, and the pages a pass has
// left behind are released every `release_bytes`, so that a long record's text is not resident
// beside its samples. ReadIoCsv uses the defaults; a test lowers them to exercise the path on a
// small file (tests/sysid/csv_test.cc, CsvLargeFileTest).
#ifndef SYSID_INTERNAL_CSV_LARGE_FILE_H_
#define SYSID_INTERNAL_CSV_LARGE_FILE_H_

#include <cstddef>
#include <string>

#include "sysid/csv.h"

namespace sysid::internal {

struct CsvLargeFile {
  std::size_t threshold_bytes = std::size_t{64} << 20;
  std::ptrdiff_t release_bytes = std::ptrdiff_t{16} << 20;
};

/// ReadIoCsv with the large-file path's parameters; *mapped (when not null) says whether the
/// file took that path.
IoRecord ReadIoCsv(const std::string& path, const CsvOptions& options, const CsvLargeFile& large,
                   bool* mapped = nullptr);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_CSV_LARGE_FILE_H_
