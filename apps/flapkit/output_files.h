// The output rules (docs/reliability.md, "Output rules") as the commands check them before any
// work, and the writing of their files: every output is checked (writable, not an input, not
// another output) before the first input is read, and written whole or not at all.
#ifndef FLAPKIT_OUTPUT_FILES_H_
#define FLAPKIT_OUTPUT_FILES_H_

#include <string>
#include <utility>
#include <vector>

#include "flapkit/plot.h"

namespace flapkit {

/// Throws UsageError unless `path` can be an output by the output rules (docs/reliability.md:
/// not empty, not a folder or special file; a regular file's folder, a symbolic link's target's
/// folder, exists and is writable), so that commands fail before doing their work, not after.
void CheckWritable(const std::string& path, const std::string& flag);

/// The output rules across a command's files, checked before any work: UsageError when an output
/// is one of the `inputs` (the same file by device and inode, so hard links, symbolic links and
/// "../" spellings are caught) or two outputs name one file. `outputs` are (flag, path) pairs;
/// empty paths (flags not given) are skipped. Character devices (/dev/null, /dev/stdout on a
/// terminal) are exempt: writing one destroys nothing.
void CheckOutputs(const std::vector<std::string>& inputs,
                  const std::vector<std::pair<std::string, std::string>>& outputs);

/// The files of a Matrix Market descriptor PREFIX (PREFIX_{E,A,B,C,D}.mtx), for CheckOutputs.
std::vector<std::string> SparseInputs(const std::string& prefix);

/// UsageError "PATH is given for two outputs (FLAGS): give each its own file" for the first
/// path of `outputs` that stands twice in it (as given; CheckOutputs compares the files).
void CheckDistinct(const std::vector<std::string>& outputs, const std::string& flags);

/// The check of a --plot FILE before any work: UsageError unless the name ends in .svg or .png
/// (the format follows the extension) and its folder exists and is writable.
void CheckPlotPath(const std::string& path, const std::string& flag);

/// --plot-format: "svg" or "png" -> ".svg" or ".png"; UsageError naming `flag` otherwise.
std::string PlotExtension(const std::string& format, const std::string& flag);

/// Draws a figure (plot.h) to `path`: std::runtime_error from the plotting library or the file
/// system becomes UsageError (the usual cause is the output folder), a bad figure NumericalError.
void RenderPlot(const plot::Figure& figure, const std::string& path);

/// Writes `contents` to `path` whole or not at all (sysid::WriteFileAtomic); the file system's
/// error (sysid::OutputError, which names the reason and the fix) becomes UsageError.
void WriteOutput(const std::string& path, const std::string& contents);

/// WriteOutput for each (path, contents) of `files` in order, appending each path to `*written`
/// once it is in place.
void WriteOutputs(const std::vector<std::pair<std::string, std::string>>& files,
                  std::vector<std::string>* written);

}  // namespace flapkit

#endif  // FLAPKIT_OUTPUT_FILES_H_
