// The report's folder (report_folder.cc), for report_options.cc and report_pipeline.cc: the
// checks of --out before any work, the staging folder the stages write in, and its move into
// place. Nothing is left behind by a report that fails: the staging folder is removed.
#ifndef FLAPKIT_REPORT_FOLDER_H_
#define FLAPKIT_REPORT_FOLDER_H_

#include <filesystem>
#include <memory>
#include <string>

#include "flapkit/report.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace report_folder {

/// The name of the list of files a report wrote, kept in its folder: --force deletes only these.
inline constexpr const char* kManifest = ".flapkit-report-manifest";

/// `options.out` as the report's folder: absolute, normal, without a trailing separator.
std::filesystem::path TargetFolder(const ReportOptions& options);

/// --out DIR before any work: not the working folder or one of its ancestors (replacing it would
/// delete the folder the user stands in), not holding an input, and with --force only a folder a
/// previous report wrote (every file in it listed in its manifest): foreign files are never
/// deleted. Then its parent folder: it exists and is writable. UsageError otherwise.
void CheckReportFolder(const ReportOptions& options);

/// Writes a file of the staging folder at once (not at the end of the command, as the command's
/// output transaction would): later stages read it, and the folder moves into place as a whole.
void WriteNow(const std::string& path, const std::string& contents);

/// The temporary output folder next to the target: removed on destruction unless released.
class StagingDir {
 public:
  explicit StagingDir(const std::filesystem::path& target);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

  /// The stages ran in this folder and wrote its paths into the files' provenance (reduced_from,
  /// tuned.plants, the header's comment): they name the target instead. Then the manifest is
  /// written and the folder replaces the target (`flag_value`, --out as given, names it in the
  /// errors).
  void MoveIntoPlace(const std::string& flag_value);

 private:
  std::filesystem::path target_, path_;
  bool released_ = false;
  // Removes the folder if SIGINT, SIGTERM or SIGHUP ends the report (sysid/file_io.h).
  std::unique_ptr<sysid::SignalCleanup> cleanup_;
};

}  // namespace report_folder
}  // namespace flapkit

#endif  // FLAPKIT_REPORT_FOLDER_H_
