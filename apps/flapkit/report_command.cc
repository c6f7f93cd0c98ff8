// flapkit report --data DATA.csv [--validate VAL.csv] --order 48 --reduce 12,4
//                --reference-hz F --harmonics n --out DIR [--force] [--quiet] ...
//
// The whole pipeline (identify, reduce, bode, tune, analyze, simulate; lift and fly with --lift)
// run in this process through the commands themselves (app.h RunInProcess, with --json), and one
// self-contained HTML page, DIR/index.html, with the summary tables and every plot embedded
// (data: URIs, no network), the models, the controller and the plots as files beside it.
// Everything is written to a temporary folder next to DIR and renamed into place at the end, so
// a failure leaves nothing behind.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "flapkit/analyze.h"
#include "flapkit/app.h"
#include "flapkit/common.h"
#include "flapkit/fly.h"
#include "flapkit/lift.h"
#include "flapkit/margins_report.h"
#include "flapkit/simulate.h"
#include "sysid/csv.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace report_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ReportFlags {
  std::string data, validate, reduce = "12,4", band, out, lift, lift_plant, u_limit;
  int order = 48;
  double reference_hz = 0.0;
  int harmonics = 0;
  double seconds = 2.0;
  double mass_mg = 0.0;
  std::string min_gm_db, min_pm_deg;
  // Passed on to tune as given (tune checks them): --notch-half-width-hz (alias --band-hz),
  // --max-notch-db, --min-modulus-margin, --max-pole-radius.
  std::string notch_half_width_hz, max_notch_db, min_modulus_margin, max_pole_radius;
  bool force = false, quiet = false, json = false;
};

std::vector<int> ParseOrders(const std::string& text) {
  std::vector<int> orders;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t pos = 0;
      const int v = std::stoi(item, &pos);
      if (pos == item.size() && v >= 1) {
        orders.push_back(v);
        continue;
      }
    } catch (const std::exception&) {
    }
    throw UsageError("--reduce is '" + text +
                     "': give the reduced orders as a comma-separated list, e.g. --reduce 12,4");
  }
  if (orders.empty()) throw UsageError("--reduce is empty: give e.g. --reduce 12,4");
  return orders;
}

std::string HtmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string Base64(const std::string& in) {
  static const char* kTable =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += kTable[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += i + 1 < in.size() ? kTable[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// A number for a table cell: %.*g, "-" for null, "inf" for non-finite.
std::string Cell(const json& v, int digits = 4) {
  if (v.is_null()) return "&ndash;";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number()) {
    const double d = v.get<double>();
    return std::isfinite(d) ? Fmt(d, digits) : "inf";
  }
  if (v.is_string()) return HtmlEscape(v.get<std::string>());
  return HtmlEscape(v.dump());
}

// A number of a typed run's Outcome as its --json shows it: null when not finite.
json Value(double v) { return std::isfinite(v) ? json(v) : json(); }

// The margins table's cells of one analysis (the keys of analyze --json).
std::vector<std::string> MarginsCells(const std::string& name, const AnalyzeOutcome& a) {
  const sysid::Margins& m = a.analysis.margins;
  return {name,
          Cell(m.closed_loop_stable),
          Cell(Value(m.max_pole_radius), 8),
          Cell(OptionalNumber(m.gain_margin_db), 4),
          Cell(OptionalNumber(m.gain_margin_hz), 5),
          Cell(OptionalNumber(m.phase_margin_deg), 4),
          Cell(OptionalNumber(m.phase_margin_hz), 5),
          Cell(Value(m.modulus_margin), 4),
          Cell(Value(a.analysis.peak_sensitivity_db), 4)};
}

// The temporary output folder: removed on destruction unless released.
class StagingDir {
 public:
  explicit StagingDir(const fs::path& target)
      : path_(target.parent_path() /
              ("." + target.filename().string() + ".report-tmp" + std::to_string(::getpid()))) {
    std::error_code ec;
    fs::remove_all(path_, ec);
    if (!fs::create_directory(path_, ec)) {
      throw UsageError("--out " + Shown(target.string()) + ": cannot create a folder in " +
                       Shown(target.parent_path().string()) + " (" + ec.message() + ")");
    }
    cleanup_ = std::make_unique<sysid::SignalCleanup>(path_.string(), /*tree=*/true);
  }
  ~StagingDir() {
    if (!released_) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  void Release() {
    released_ = true;
    cleanup_.reset();
  }

 private:
  fs::path path_;
  bool released_ = false;
  // Removes the folder if SIGINT, SIGTERM or SIGHUP ends the report (sysid/file_io.h).
  std::unique_ptr<sysid::SignalCleanup> cleanup_;
};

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

// The stages ran in the staging folder and wrote its paths into the files' provenance
// (reduced_from, tuned.plants, the header's comment): they name the final folder instead.
void NameFinalPaths(const StagingDir& dir, const fs::path& target) {
  const std::string from = dir.path().string(), to = target.string();
  for (const fs::directory_entry& e : fs::directory_iterator(dir.path())) {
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
    sysid::OutputTransaction now;  // written at once, like WriteNow below
    sysid::WriteFileAtomic(e.path().string(), text);
    now.Commit();
  }
}

// Called in a catch block: the error of stage `name`, rethrown with the stage named and its
// exit code kept (2 for usage and input errors, 1 for numerical ones).
[[noreturn]] void RethrowAsStageError(const std::string& name) {
  try {
    throw;
  } catch (const DetailedError& e) {
    const std::string m = "report: stage '" + name + "' failed: " + e.what();
    if (e.code() == 2) throw UsageError(m);
    throw NumericalError(m);
  } catch (const sysid::InputError& e) {
    throw UsageError("report: stage '" + name + "' failed: " + e.what());
  } catch (const sysid::OutputError& e) {
    throw UsageError("report: stage '" + name + "' failed: " + e.what());
  } catch (const UsageError& e) {
    throw UsageError("report: stage '" + name + "' failed: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError("report: stage '" + name + "' failed: " + e.what());
  } catch (const std::exception& e) {
    throw NumericalError("report: stage '" + name + "' failed: " + e.what());
  }
}

class Pipeline {
 public:
  Pipeline(bool quiet) : quiet_(quiet), t0_(std::chrono::steady_clock::now()) {}

  // Runs one stage; a failure is rethrown with the stage named, keeping its exit code.
  json Stage(const std::string& name, const std::vector<std::string>& args) {
    const auto start = std::chrono::steady_clock::now();
    if (!quiet_) Progress("report: " + name + " ...");
    std::string out;
    try {
      RunInProcess(args, &out);
    } catch (...) {
      RethrowAsStageError(name);
    }
    json j;
    try {
      j = json::parse(out);
    } catch (const json::exception&) {
      throw NumericalError("report: stage '" + name + "' printed no JSON");
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    timings_.push_back({name, s});
    if (!quiet_) Progress("report: " + name + " done in " + Fmt(s, 3) + " s");
    return j;
  }

  // Runs one stage by its typed run (flapkit/<cmd>.h: simulate, analyze, lift, fly): the progress
  // lines, the timing, the stage's own output transaction and the errors as Stage's, the
  // Outcome instead of JSON read back from a captured stdout; its warnings printed.
  template <typename F>
  auto Typed(const std::string& name, F&& run) -> decltype(run()) {
    const auto start = std::chrono::steady_clock::now();
    if (!quiet_) Progress("report: " + name + " ...");
    decltype(run()) out;
    try {
      sysid::OutputTransaction outputs;  // the stage's files, in place only when it succeeds
      out = run();
      outputs.Commit();
    } catch (...) {
      RethrowAsStageError(name);
    }
    for (const std::string& w : out.warnings) Warn(w);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    timings_.push_back({name, s});
    if (!quiet_) Progress("report: " + name + " done in " + Fmt(s, 3) + " s");
    return out;
  }

  const std::vector<std::pair<std::string, double>>& timings() const { return timings_; }
  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  bool quiet_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<std::pair<std::string, double>> timings_;
};

std::string Figure(const StagingDir& dir, const std::string& file, const std::string& caption) {
  const std::string bytes = sysid::ReadFile(dir.File(file));
  const std::string mime = file.size() > 4 && file.substr(file.size() - 4) == ".png"
                               ? "image/png"
                               : "image/svg+xml";
  return "<figure><img alt=\"" + HtmlEscape(caption) + "\" src=\"data:" + mime + ";base64," +
         Base64(bytes) + "\"><figcaption>" + HtmlEscape(caption) + " (<a href=\"" +
         HtmlEscape(file) + "\">" + HtmlEscape(file) + "</a>)</figcaption></figure>\n";
}

std::string Row(const std::vector<std::string>& cells, bool header = false) {
  std::string r = "<tr>";
  for (const std::string& c : cells) r += (header ? "<th>" : "<td>") + c + (header ? "</th>" : "</td>");
  return r + "</tr>\n";
}

constexpr const char* kStyle = R"(
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; margin: 2em auto;
       max-width: 1000px; color: #222; background: #fff; line-height: 1.4; }
h1 { font-size: 1.6em; border-bottom: 2px solid #0072b2; padding-bottom: .2em; }
h2 { font-size: 1.25em; margin-top: 1.8em; color: #0072b2; }
table { border-collapse: collapse; margin: .6em 0 1em; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #eef4fa; }
td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0; }
figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85em; color: #555; }
.note { font-size: .85em; color: #555; }
.bad { color: #b00; font-weight: bold; }
)";

// Images loaded: the test (tests/apps/report_cli_test.cc) reads these attributes from the DOM
// that headless Chromium dumps after the load event.
constexpr const char* kScript = R"(
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-loaded', ok);
});
)";

// Writes a file of the staging folder at once (not at the end of the command, as the command's
// output transaction would): later stages read it, and the folder moves into place as a whole.
void WriteNow(const std::string& path, const std::string& contents) {
  sysid::OutputTransaction now;
  sysid::WriteFileAtomic(path, contents);
  now.Commit();
}

// The name of the list of files a report wrote, kept in its folder: --force deletes only these.
constexpr const char* kManifest = ".flapkit-report-manifest";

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

// --out DIR before any work: not the working folder or one of its ancestors (replacing it would
// delete the folder the user stands in), not holding an input, and with --force only a folder a
// previous report wrote (every file in it listed in its manifest): foreign files are never
// deleted.
void CheckReportFolder(const ReportFlags& f, const fs::path& target) {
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
  if (::access(target.c_str(), W_OK) != 0) {
    throw UsageError("--out " + Shown(f.out) + " is not writable");
  }
  std::set<std::string> listed;
  {
    std::ifstream manifest(target / kManifest);
    if (!manifest) {
      throw UsageError("--out " + Shown(f.out) + " was not written by flapkit report (it has no " +
                       kManifest + "): --force replaces only a report's folder; give another "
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

int RunReport(const ReportFlags& f) {
  if (f.data.empty()) throw UsageError("--data is required (the identification record, CSV)");
  if (f.out.empty()) throw UsageError("--out is required (the report folder)");
  if (!(f.reference_hz > 0) || !std::isfinite(f.reference_hz)) {
    throw UsageError("--reference-hz is required: give the drive frequency f_r in Hz, e.g. "
                     "--reference-hz 105");
  }
  if (f.harmonics < 1) throw UsageError("--harmonics is required: give n >= 1, e.g. --harmonics 4");
  if (f.order < 2) throw UsageError("--order is " + std::to_string(f.order) + ": give 2 or more");
  if (!(f.seconds > 0) || !std::isfinite(f.seconds)) {
    throw UsageError("--seconds is " + Fmt(f.seconds) + ": give a positive duration");
  }
  const std::vector<int> orders = ParseOrders(f.reduce);
  for (int r : orders) {
    if (r >= f.order) {
      throw UsageError("--reduce " + std::to_string(r) + " is not below --order " +
                       std::to_string(f.order));
    }
  }
  if (!f.lift.empty() && !(f.mass_mg > 0)) {
    throw UsageError("--lift needs --mass-mg (the robot's mass for the flight simulation)");
  }

  // The output folder: its parent must exist and be writable; an existing non-empty folder needs
  // --force.
  const fs::path target = fs::absolute(fs::path(f.out)).lexically_normal();
  const fs::path target_clean =
      target.filename().empty() ? target.parent_path() : target;  // "dir/" -> "dir"
  CheckReportFolder(f, target_clean);
  const fs::path parent = target_clean.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw UsageError("--out " + f.out + ": folder " + parent.string() +
                     " does not exist (create it first)");
  }
  if (::access(parent.c_str(), W_OK) != 0) {
    throw UsageError("--out " + f.out + ": folder " + parent.string() + " is not writable");
  }

  // The later stages' parameters that depend on the record's sample rate, checked before the
  // first stage runs (issue 16: --seconds 0.5 failed at the simulation, after every other stage,
  // advising --psd-segment, which report does not have). The simulation's PSD segment follows
  // the run's length: the default 8192 samples, halved until it fits.
  double fs = 0;
  try {
    fs = sysid::ReadIoCsv(f.data).sample_rate_hz;
  } catch (const sysid::InputError& e) {
    throw UsageError("report: stage 'identify' failed: " + std::string(e.what()));
  }
  const double samples = f.seconds * fs;
  constexpr double kMinSimulationSamples = 16;  // simulate's shortest PSD segment
  if (!(samples >= kMinSimulationSamples)) {
    throw UsageError("--seconds " + Shortest(f.seconds) + " is " + Fmt(samples, 6) +
                     " samples at the record's " + Shortest(fs) + " Hz; the simulation needs " +
                     "at least 16: give --seconds " + Fmt(kMinSimulationSamples / fs, 3) +
                     " or more");
  }
  long psd_segment = 8192;
  while (psd_segment > samples) psd_segment /= 2;

  StagingDir dir(target_clean);
  Pipeline p(f.quiet);
  const std::string order = std::to_string(f.order);
  const std::string full = "model_" + order + ".json";

  // 1. identify
  std::vector<std::string> args = {"identify", f.data, "--order", order, "-o", dir.File(full),
                                   "--json"};
  if (!f.validate.empty()) {
    args.insert(args.end(), {"--validate", f.validate});
  }
  const json ident = p.Stage("identify", args);

  // 2. reduce, each order with its Hankel singular value plot
  std::vector<json> reductions;
  for (int r : orders) {
    const std::string rs = std::to_string(r);
    args = {"reduce", dir.File(full), "--order", rs, "-o", dir.File("model_" + rs + ".json"),
            "--plot", dir.File("hsv_" + rs + ".svg"), "--json"};
    if (!f.band.empty()) args.insert(args.end(), {"--band", f.band});
    reductions.push_back(p.Stage("reduce to " + rs, args));
  }

  // 3. bode: the full model with the reduced ones overlaid (Fig. 4)
  args = {"bode", dir.File(full), "--plot", dir.File("bode.svg"), "--json"};
  for (int r : orders) {
    args.insert(args.end(), {"--overlay", dir.File("model_" + std::to_string(r) + ".json")});
  }
  const json bode = p.Stage("bode", args);
  std::vector<json> bodes;
  for (int r : orders) {
    bodes.push_back(
        p.Stage("bode " + std::to_string(r),
                {"bode", dir.File("model_" + std::to_string(r) + ".json"), "--json"}));
  }

  // 4. tune on the identified model, with the C header for the target
  args = {"tune", "--plant", dir.File(full), "--reference-hz", Fmt(f.reference_hz, 17),
          "--harmonics", std::to_string(f.harmonics), "-o", dir.File("controller.json"),
          "--header", dir.File("afc_controller.h"), "--json"};
  if (!f.min_gm_db.empty()) args.insert(args.end(), {"--min-gm-db", f.min_gm_db});
  if (!f.min_pm_deg.empty()) args.insert(args.end(), {"--min-pm-deg", f.min_pm_deg});
  if (!f.min_modulus_margin.empty()) {
    args.insert(args.end(), {"--min-modulus-margin", f.min_modulus_margin});
  }
  if (!f.max_notch_db.empty()) args.insert(args.end(), {"--max-notch-db", f.max_notch_db});
  if (!f.notch_half_width_hz.empty()) {
    args.insert(args.end(), {"--notch-half-width-hz", f.notch_half_width_hz});
  }
  if (!f.max_pole_radius.empty()) args.insert(args.end(), {"--max-pole-radius", f.max_pole_radius});
  if (f.quiet) args.push_back("--quiet");  // tune's own progress lines, per search
  const json tune = p.Stage("tune", args);

  // 5. analyze the tuned design (Figs. 12-15), on the identified and on each reduced model
  AnalyzeOptions analyze_options;
  analyze_options.plant = dir.File(full);
  analyze_options.afc = dir.File("controller.json");
  analyze_options.plot_prefix = dir.File("analyze_");
  analyze_options.output = dir.File("controller_analyzed.json");
  const AnalyzeOutcome analysis = p.Typed("analyze", [&] { return RunAnalyze(analyze_options); });
  std::vector<AnalyzeOutcome> analyses_reduced;
  for (int r : orders) {
    AnalyzeOptions o;
    o.plant = dir.File("model_" + std::to_string(r) + ".json");
    o.afc = dir.File("controller.json");
    analyses_reduced.push_back(
        p.Typed("analyze on " + std::to_string(r), [&] { return RunAnalyze(o); }));
  }

  // 6. simulate (Figs. 7-10, 20)
  SimulateOptions simulate_options;
  simulate_options.plant = dir.File(full);
  simulate_options.afc = dir.File("controller.json");
  simulate_options.seconds = f.seconds;
  simulate_options.plot_prefix = dir.File("simulate_");
  simulate_options.psd_segment = static_cast<int>(psd_segment);
  const SimulateOutcome sim = p.Typed("simulate", [&] { return RunSimulate(simulate_options); });

  // Table I's case 4: the same gains in the model-based scheme (Fig. 6), the law driven by each
  // reduced model instead of the measured y, on the identified model: the error left is the
  // model's (|1 - P/P_hat| at the harmonics).
  json tuned = json::parse(sysid::ReadFile(dir.File("controller.json")));
  tuned["scheme"] = "model-based";
  tuned.erase("predicted");
  WriteNow(dir.File("controller_model_based.json"), sysid::DumpJson(tuned));
  std::vector<SimulateOutcome> sims_model_based;
  for (int r : orders) {
    const std::string rs = std::to_string(r);
    SimulateOptions o;
    o.plant = dir.File(full);
    o.afc = dir.File("controller_model_based.json");
    o.model = dir.File("model_" + rs + ".json");
    o.seconds = f.seconds;
    sims_model_based.push_back(
        p.Typed("simulate model-based " + rs, [&] { return RunSimulate(o); }));
  }

  // 7. lift and fly (Figs. 17, 21-22), with --lift
  LiftOutcome lift;
  if (!f.lift.empty()) {
    // The lift record's plant: --lift-plant, or the identified model. Two wings carry the mass.
    LiftOptions lo;
    lo.lift = f.lift;
    lo.plant = f.lift_plant.empty() ? dir.File(full) : f.lift_plant;
    lo.target_mg = f.mass_mg / 2;
    lo.plot = dir.File("lift.svg");
    if (!f.u_limit.empty()) lo.u_limit = f.u_limit;
    lift = p.Typed("lift", [&] { return RunLift(lo); });
    FlyOptions fo;
    fo.lift = f.lift;
    fo.plant = lo.plant;
    fo.mass_mg = f.mass_mg;
    fo.plot = dir.File("fly.svg");
    if (!f.u_limit.empty()) fo.u_limit = f.u_limit;
    p.Typed("fly", [&] { return RunFly(fo); });
  }

  // The page.
  if (!f.quiet) Progress("report: writing index.html ...");
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
    << "<title>flapkit report: " << HtmlEscape(fs::path(f.data).filename().string())
    << "</title>\n<style>" << kStyle << "</style>\n<script>" << kScript << "</script>\n</head>\n"
    << "<body>\n<h1>flapkit report</h1>\n";
  h << "<p>Identification record <code>" << HtmlEscape(f.data) << "</code>"
    << (f.validate.empty() ? std::string()
                           : ", validation record <code>" + HtmlEscape(f.validate) + "</code>")
    << "; f<sub>r</sub> = " << Fmt(f.reference_hz, 8) << " Hz, " << f.harmonics
    << " harmonic(s). flapkit " << kVersion << ". The models, the controller and the plots are "
    << "files beside this page.</p>\n";

  // Model fit
  h << "<h2>1. Identified model</h2>\n<table>\n"
    << Row({"order", "method", "samples", "fit (%)", "fit on", "stable", "largest pole radius",
            "poles reflected"},
           true)
    << Row({Cell(ident["order"]), Cell(ident["method"]), Cell(ident["samples"], 8),
            Cell(ident["fit_percent"], 5), Cell(ident["fit_on"]), Cell(ident["stable"]),
            Cell(ident["max_pole_radius"], 8), Cell(ident.value("reflected_poles", json()))})
    << "</table>\n";
  if (ident.contains("warnings") && !ident["warnings"].empty()) {
    h << "<p class=\"note\">";
    for (const auto& w : ident["warnings"]) h << "Warning: " << Cell(w) << "<br>";
    h << "</p>\n";
  }

  // Reduction
  h << "<h2>2. Reduced models</h2>\n<table>\n"
    << Row({"order", "error bound ||G - G<sub>r</sub>||<sub>&infin;</sub>", "largest pole radius",
            "DC gain", "peak (dB)", "peak (Hz)"},
           true);
  h << Row({order + " (identified)", "&ndash;", Cell(ident["max_pole_radius"], 8),
            Cell(bode["dc_gain"], 6), Cell(bode["peak_db"], 5), Cell(bode["peak_hz"], 6)});
  for (size_t k = 0; k < orders.size(); ++k) {
    h << Row({std::to_string(orders[k]), Cell(reductions[k]["error_bound"], 4),
              Cell(reductions[k]["max_pole_radius"], 8), Cell(bodes[k]["dc_gain"], 6),
              Cell(bodes[k]["peak_db"], 5), Cell(bodes[k]["peak_hz"], 6)});
  }
  h << "</table>\n<p>Hankel singular values of the " << order << "th-order model (first 12"
    << (f.band.empty() ? "" : ", band-weighted") << "):</p>\n"
    << "<table>\n";
  {
    const json& hsv = reductions.front()["hankel_singular_values"];
    std::vector<std::string> head = {"i"}, vals = {"&sigma;<sub>i</sub>"};
    for (size_t i = 0; i < hsv.size() && i < 12; ++i) {
      head.push_back(std::to_string(i + 1));
      vals.push_back(Cell(hsv[i], 3));
    }
    h << Row(head, true) << Row(vals) << "</table>\n";
  }
  h << Figure(dir, "bode.svg", "Bode plot of the identified and reduced models (Fig. 4)");
  for (int r : orders) {
    h << Figure(dir, "hsv_" + std::to_string(r) + ".svg",
                "Hankel singular values with the cut at order " + std::to_string(r));
  }

  // Tuning and margins
  h << "<h2>3. Tuned controller</h2>\n";
  h << "<p>Scheme " << Cell(afc::ToString(analysis.config.scheme))
    << ", N = " << Cell(Value(analysis.config.samples_per_cycle), 8)
    << ". Controller: <a href=\"controller.json\">controller.json</a> (flapkit.afc/1, with the "
       "predicted values in <a href=\"controller_analyzed.json\">controller_analyzed.json</a>), "
       "C99 header for the target: <a href=\"afc_controller.h\">afc_controller.h</a>.</p>\n";
  h << "<table>\n"
    << Row({"harmonic", "frequency (Hz)", "&gamma;<sub>i</sub>", "&phi;<sub>i</sub> (rad)",
            "notch depth (dB)", "time constant (s)"},
           true);
  for (size_t i = 0; i < analysis.analysis.harmonics.size(); ++i) {
    const afc::HarmonicAnalysis& hm = analysis.analysis.harmonics[i];
    const afc::Harmonic& c = analysis.config.harmonics[i];
    h << Row({Cell(hm.index), Cell(Value(hm.hz), 6), Cell(Value(c.gamma), 5),
              Cell(Value(c.phi_rad), 5), Cell(Value(hm.notch_depth_db), 4),
              Cell(Value(hm.time_constant_s), 4)});
  }
  h << "</table>\n<table>\n"
    << Row({"plant", "closed loop stable", "largest pole radius", "gain margin (dB)",
            "at (Hz)", "phase margin (deg)", "at (Hz)", "modulus margin", "peak |S_e| (dB)"},
           true);
  h << Row(MarginsCells(order + "th order (tuned on)", analysis));
  for (size_t k = 0; k < orders.size(); ++k) {
    h << Row(MarginsCells(std::to_string(orders[k]) + "th order", analyses_reduced[k]));
  }
  h << "</table>\n";
  h << Figure(dir, "analyze_sensitivity.svg", "|S_e| and |Q| of the tuned design (Figs. 12, 14)");
  h << Figure(dir, "analyze_loop.svg", "Loop gain L = -PQ with the margins (Figs. 13, 15)");

  // Simulation, Table I style
  h << "<h2>4. Simulation</h2>\n<p>" << Fmt(f.seconds, 6) << " s at the record's sample rate on "
    << "the identified model, A<sub>r</sub> = 1; RMS of e<sub>y</sub> = y - y<sub>d</sub> over "
    << "the steady window (as in Table I).</p>\n<table>\n"
    << Row({"scheme", "RMS of e<sub>y</sub>", "RMS of u", "max |u|"}, true)
    << Row({"open loop, u = y<sub>d</sub> (case 1)",
            Cell(Value(sim.result.rms_error_without_control), 5), "&ndash;", "&ndash;"})
    << Row({"tuned " + Cell(afc::ToString(sim.config.scheme)) + " (cases 2, 3)",
            Cell(Value(sim.result.rms_error), 5), Cell(Value(sim.result.rms_u), 5),
            Cell(Value(sim.result.max_abs_u), 5)});
  for (size_t k = 0; k < orders.size(); ++k) {
    const afc::SimulationResult& s = sims_model_based[k].result;
    h << Row({"model-based, P&#770; = " + std::to_string(orders[k]) + "th order (case 4)",
              Cell(Value(s.rms_error), 5), Cell(Value(s.rms_u), 5), Cell(Value(s.max_abs_u), 5)});
  }
  h << "</table>\n";
  {
    const char* captions[] = {"y_d and y over time", "alpha_i and beta_i (Fig. 20)",
                              "PSD of y with and without the controller (Figs. 7-10)"};
    size_t k = 0;
    for (const std::string& pth : sim.plots) {
      const std::string name = fs::path(pth).filename().string();
      h << Figure(dir, name, k < 3 ? captions[k] : name);
      ++k;
    }
  }

  if (!f.lift.empty()) {
    h << "<h2>5. Lift and flight</h2>\n<p>Lift record <code>" << HtmlEscape(f.lift)
      << "</code>; recommended drive frequency " << Cell(*lift.plan.recommended_hz, 5)
      << " Hz.</p>\n";
    h << Figure(dir, "lift.svg", "Average lift against amplitude per frequency (Fig. 17)");
    h << Figure(dir, "fly.svg", "Simulated flight (Figs. 21-22)");
  }

  h << "<h2>Timing</h2>\n<table>\n" << Row({"stage", "seconds"}, true);
  for (const auto& [name, s] : p.timings()) h << Row({HtmlEscape(name), Fmt(s, 3)});
  h << "</table>\n<p class=\"note\">Generated by <code>flapkit report</code>. The sample record in "
       "data/ is synthetic (data/PROVENANCE.md), not measured.</p>\n</body></html>\n";
  WriteNow(dir.File("index.html"), h.str());
  NameFinalPaths(dir, target_clean);
  {
    // The manifest: what this report wrote, so that a later --force deletes nothing else.
    std::string names;
    for (const fs::directory_entry& e : fs::directory_iterator(dir.path(), ec)) {
      names += e.path().filename().string() + "\n";
    }
    WriteNow(dir.File(kManifest), names);
  }

  // Into place.
  if (fs::exists(target_clean, ec)) {
    fs::remove_all(target_clean, ec);
    if (ec) {
      throw UsageError("--out " + f.out + ": cannot replace it (" + ec.message() + ")");
    }
  }
  fs::rename(dir.path(), target_clean, ec);
  if (ec) throw UsageError("--out " + f.out + ": cannot move the report into place (" +
                           ec.message() + ")");
  dir.Release();
  const double seconds = p.Elapsed();

  if (f.json) {
    json stages = json::object();
    for (const auto& [name, s] : p.timings()) stages[name] = s;
    PrintJson({{"out", target_clean.string()},
               {"index", (target_clean / "index.html").string()},
               {"fit_percent", ident["fit_percent"]},
               {"rms_error", Value(sim.result.rms_error)},
               {"rms_error_without_control", Value(sim.result.rms_error_without_control)},
               {"gain_margin_db", OptionalNumber(analysis.analysis.margins.gain_margin_db)},
               {"phase_margin_deg", OptionalNumber(analysis.analysis.margins.phase_margin_deg)},
               {"stage_seconds", stages},
               {"seconds", seconds}});
    return 0;
  }
  std::cout << "wrote " << (target_clean / "index.html").string() << " (" << Fmt(seconds, 3)
            << " s)\n";
  return 0;
}

Command AddReportCommand(CLI::App& root) {
  auto f = std::make_shared<ReportFlags>();
  CLI::App* sub = root.add_subcommand(
      "report",
      "The whole pipeline (identify, reduce, bode, tune, analyze, simulate) and one HTML report "
      "with the tables and plots");
  sub->add_option("--data", f->data, "Identification record (CSV)");
  sub->add_option("--validate", f->validate, "Validation record (CSV): fit percent");
  sub->add_option("--order", f->order, "Order of the identified model (default 48)");
  sub->add_option("--reduce", f->reduce, "Reduced orders, comma-separated (default 12,4)");
  sub->add_option("--band", f->band, "LO:HI in Hz: band-weighted reduction (see reduce --band)");
  sub->add_option("--reference-hz", f->reference_hz, "Drive frequency f_r, Hz");
  sub->add_option("--harmonics", f->harmonics, "Harmonics 1..n to tune");
  sub->add_option("--min-gm-db", f->min_gm_db, "Passed to tune (default 6)");
  sub->add_option("--min-pm-deg", f->min_pm_deg, "Passed to tune (default 45)");
  sub->add_option("--min-modulus-margin", f->min_modulus_margin, "Passed to tune (default none)");
  sub->add_option("--max-notch-db", f->max_notch_db, "Passed to tune (default -3; none)");
  sub->add_option("--notch-half-width-hz", f->notch_half_width_hz,
                  "Passed to tune: notch half-width, Hz (default f_r / 210)");
  sub->add_option("--band-hz", f->notch_half_width_hz, "Alias of --notch-half-width-hz");
  sub->add_option("--max-pole-radius", f->max_pole_radius,
                  "Passed to tune (default 1 - 1e-6)");
  sub->add_option("--seconds", f->seconds, "Simulated time, s (default 2)");
  sub->add_option("--lift", f->lift, "Lift record (frequency_hz,amplitude,lift_mg): adds lift "
                                     "and fly");
  sub->add_option("--mass-mg", f->mass_mg, "Robot mass for fly, mg (with --lift)");
  sub->add_option("--lift-plant", f->lift_plant,
                  "Plant of the lift record (default: the identified model)");
  sub->add_option("--u-limit", f->u_limit, "Input limit for lift and fly (default 1)");
  sub->add_option("--out", f->out, "Report folder (created; DIR/index.html)");
  sub->add_flag("--force", f->force, "Replace an existing non-empty --out folder");
  sub->add_flag("--quiet", f->quiet, "No progress lines on stderr");
  sub->add_flag("--json", f->json, "Print a summary as one JSON object");
  return {sub, [f]() { return RunReport(*f); }};
}

const bool kRegistered = RegisterCommand(100, "report", &AddReportCommand);

}  // namespace
}  // namespace report_command
}  // namespace flapkit
