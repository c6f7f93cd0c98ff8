// The report's folder (report_folder.h): the checks of --out, the staging folder, the files'
// provenance pointed at the final folder, the manifest and the move into place.
#include "flapkit/report_folder.h"

#include <unistd.h>

#include <fstream>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace report_folder {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Whether `inner` is `outer` or inside it (both absolute and normal, links resolved).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto o = outer.begin(), i = inner.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  const fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

// An existing non-empty folder given with --force: only a report's own (every file listed in
// its manifest, none a link or an input).
void CheckReplaceable(const ReportOptions& f, const fs::path& target,
                      const std::vector<std::string>& inputs) {
  std::error_code ec;
  if (::access(target.c_str(), W_OK) != 0) {
    throw UsageError("--out " + Shown(f.out) + " is not writable");
  }
  std::set<std::string> listed;
  {
    std::ifstream manifest(target / kManifest);
    if (!manifest) {
      throw UsageError("--out " + Shown(f.out) + " was not written by flapkit report (it has no " +
                       kManifest +
                       "): --force replaces only a report's folder; give another "
                       "folder or empty this one yourself");
    }
    for (std::string line; std::getline(manifest, line);) listed.insert(line);
  }
  for (const fs::directory_entry& e : fs::directory_iterator(target, ec)) {
    const std::string name = e.path().filename().string();
    if (name == kManifest) continue;
    if (!listed.count(name) || !e.is_regular_file(ec) || e.is_symlink(ec)) {
      throw UsageError("--out " + Shown(f.out) + " holds " + Shown(name) +
                       ", which flapkit report did not write: --force deletes only a report's "
                       "own files (move it away, or give another folder)");
    }
  }
  // An input hard-linked into the folder is caught by its identity.
  CheckOutputs(inputs, [&] {
    std::vector<std::pair<std::string, std::string>> outs;
    for (const std::string& name : listed) outs.emplace_back("--out", (target / name).string());
    return outs;
  }());
}

void CheckTarget(const ReportOptions& f, const fs::path& target) {
  std::error_code ec;
  const fs::path dir = Resolved(target);
  if (IsWithin(Resolved(fs::current_path(ec)), dir)) {
    throw UsageError("--out " + Shown(f.out) +
                     " is the working folder or contains it: give a new folder for the report");
  }
  std::vector<std::string> inputs;
  for (const std::string* in : {&f.data, &f.validate, &f.lift, &f.lift_plant}) {
    if (in->empty()) continue;
    inputs.push_back(*in);
    if (IsWithin(Resolved(*in), dir)) {
      throw UsageError("--out " + Shown(f.out) + " contains the input " + Shown(*in) +
                       ": replacing the folder would delete it (give another folder)");
    }
  }
  if (!fs::exists(target, ec)) return;
  if (!fs::is_directory(target, ec)) {
    throw UsageError("--out " + Shown(f.out) + " exists and is not a folder");
  }
  if (fs::is_empty(target, ec)) return;
  if (!f.force) {
    throw UsageError("--out " + Shown(f.out) +
                     " exists and is not empty: give --force to replace it, or another folder");
  }
  CheckReplaceable(f, target, inputs);
}

// Every string in `j` with `from` replaced by `to`.
void ReplaceInStrings(json& j, const std::string& from, const std::string& to) {
  if (j.is_string()) {
    std::string v = j.get<std::string>();
    for (size_t at = v.find(from); at != std::string::npos; at = v.find(from, at + to.size())) {
      v.replace(at, from.size(), to);
    }
    j = v;
  } else if (j.is_structured()) {
    for (auto& item : j) ReplaceInStrings(item, from, to);
  }
}

// The files of `dir` (.json and .h) with the paths of `dir` replaced by those of `target`.
void NameFinalPaths(const fs::path& dir, const fs::path& target) {
  const std::string from = dir.string(), to = target.string();
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".json" && ext != ".h") continue;
    std::string text = sysid::ReadFile(e.path().string());
    if (text.find(from) == std::string::npos) continue;
    if (ext == ".json") {
      json j = json::parse(text);
      ReplaceInStrings(j, from, to);
      text = sysid::DumpJson(j);
    } else {
      for (size_t at = text.find(from); at != std::string::npos;
           at = text.find(from, at + to.size())) {
        text.replace(at, from.size(), to);
      }
    }
    WriteNow(e.path().string(), text);
  }
}

}  // namespace

fs::path TargetFolder(const ReportOptions& f) {
  const fs::path target = fs::absolute(fs::path(f.out)).lexically_normal();
  return target.filename().empty() ? target.parent_path() : target;  // "dir/" -> "dir"
}

void CheckReportFolder(const ReportOptions& f) {
  const fs::path target = TargetFolder(f);
  CheckTarget(f, target);
  const fs::path parent = target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw UsageError("--out " + f.out + ": folder " + parent.string() +
                     " does not exist (create it first)");
  }
  if (::access(parent.c_str(), W_OK) != 0) {
    throw UsageError("--out " + f.out + ": folder " + parent.string() + " is not writable");
  }
}

void WriteNow(const std::string& path, const std::string& contents) {
  sysid::OutputTransaction now;
  sysid::WriteFileAtomic(path, contents);
  now.Commit();
}

StagingDir::StagingDir(const fs::path& target)
    : target_(target),
      path_(target.parent_path() /
            ("." + target.filename().string() + ".report-tmp" + std::to_string(::getpid()))) {
  std::error_code ec;
  fs::remove_all(path_, ec);
  if (!fs::create_directory(path_, ec)) {
    throw UsageError("--out " + Shown(target.string()) + ": cannot create a folder in " +
                     Shown(target.parent_path().string()) + " (" + ec.message() + ")");
  }
  cleanup_ = std::make_unique<sysid::SignalCleanup>(path_.string(), /*tree=*/true);
}

StagingDir::~StagingDir() {
  if (!released_) {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
}

void StagingDir::MoveIntoPlace(const std::string& flag_value) {
  NameFinalPaths(path_, target_);
  std::error_code ec;
  {
    // The manifest: what this report wrote, so that a later --force deletes nothing else.
    std::string names;
    for (const fs::directory_entry& e : fs::directory_iterator(path_, ec)) {
      names += e.path().filename().string() + "\n";
    }
    WriteNow(File(kManifest), names);
  }
  if (fs::exists(target_, ec)) {
    fs::remove_all(target_, ec);
    if (ec) {
      throw UsageError("--out " + flag_value + ": cannot replace it (" + ec.message() + ")");
    }
  }
  fs::rename(path_, target_, ec);
  if (ec) {
    throw UsageError("--out " + flag_value + ": cannot move the report into place (" +
                     ec.message() + ")");
  }
  released_ = true;
  cleanup_.reset();
}

}  // namespace report_folder
}  // namespace flapkit
