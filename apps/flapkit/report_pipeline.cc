// The typed run of `flapkit report` (flapkit/report.h): the pipeline identify, reduce, bode,
// tune, analyze, simulate (and lift and fly with --lift), each stage by its command's typed run
// (flapkit/<cmd>.h) in a staging folder next to --out; then the page (report_html.cc) and the
// move into place (report_folder.cc). A failure leaves nothing behind.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "afc/config.h"
#include "flapkit/common.h"
#include "flapkit/report.h"
#include "flapkit/report_folder.h"
#include "flapkit/run_support.h"
#include "sysid/csv.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace report_pipeline {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

using report_folder::StagingDir;
using report_folder::WriteNow;

// Called in a catch block: the error of stage `name`, rethrown with the stage named and its
// exit code kept (2 for usage and input errors, 1 for numerical ones).
[[noreturn]] void RethrowAsStageError(const std::string& name) {
  try {
    throw;
  } catch (const DetailedError& e) {
    const std::string m = "report: stage '" + name + "' failed: " + e.what();
    if (e.code() == 2) throw UsageError(m);
    throw NumericalError(m);
  } catch (const sysid::OutputError& e) {
    throw UsageError("report: stage '" + name + "' failed: " + e.what());
  } catch (const std::invalid_argument& e) {  // also UsageError and sysid::InputError
    throw UsageError("report: stage '" + name + "' failed: " + e.what());
  } catch (const std::exception& e) {
    throw NumericalError("report: stage '" + name + "' failed: " + e.what());
  }
}

class Pipeline {
 public:
  explicit Pipeline(bool quiet) : quiet_(quiet) {}

  // Runs one stage by its typed run (flapkit/<cmd>.h): the progress lines, the timing, the
  // stage's own output transaction, a failure rethrown naming the stage (RethrowAsStageError),
  // then the Outcome's warnings printed.
  template <typename F>
  auto Typed(const std::string& name, F&& run) -> decltype(run()) {
    const Stopwatch stage;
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
    const double s = stage.Seconds();
    timings_.push_back({name, s});
    if (!quiet_) Progress("report: " + name + " done in " + Fmt(s, 3) + " s");
    return out;
  }

  const std::vector<std::pair<std::string, double>>& timings() const { return timings_; }
  double Elapsed() const { return clock_.Seconds(); }

 private:
  bool quiet_;
  Stopwatch clock_;
  std::vector<std::pair<std::string, double>> timings_;
};

// What every stage needs: the flags, the staging folder, the pipeline.
struct Stages {
  const ReportOptions& f;
  const StagingDir& dir;
  Pipeline& p;
  std::string Model(int order) const {
    return dir.File("model_" + std::to_string(order) + ".json");
  }
  std::string Full() const { return Model(f.order); }
};

// The later stages' parameters that depend on the record's sample rate, checked before the
// first stage runs (issue 16: --seconds 0.5 failed at the simulation, after every other stage,
// advising --psd-segment, which report does not have). The simulation's PSD segment follows
// the run's length: the default 8192 samples, halved until it fits.
int PsdSegment(const ReportOptions& f) {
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
  return static_cast<int>(psd_segment);
}

// 1-3. identify; reduce, each order with its Hankel singular value plot; bode, the full model
// with the reduced ones overlaid (Fig. 4), and each reduced model.
void RunModelStages(const Stages& c, ReportOutcome* out) {
  IdentifyOptions io;
  io.data = c.f.data;
  io.order = std::to_string(c.f.order);
  io.out = c.Full();
  io.validate = c.f.validate;
  out->identify = c.p.Typed("identify", [&] { return RunIdentify(io); });
  for (int r : out->orders) {
    const std::string rs = std::to_string(r);
    ReduceOptions ro;
    ro.model = c.Full();
    ro.order = r;
    ro.order_given = true;
    ro.out = c.Model(r);
    ro.plot = c.dir.File("hsv_" + rs + ".svg");
    ro.band = c.f.band;
    out->reductions.push_back(c.p.Typed("reduce to " + rs, [&] { return RunReduce(ro); }));
  }
  BodeOptions bo;
  bo.model = c.Full();
  bo.plot = c.dir.File("bode.svg");
  for (int r : out->orders) bo.overlay.push_back(c.Model(r));
  out->bode = c.p.Typed("bode", [&] { return RunBode(bo); });
  for (int r : out->orders) {
    BodeOptions o;
    o.model = c.Model(r);
    out->bodes.push_back(c.p.Typed("bode " + std::to_string(r), [&] { return RunBode(o); }));
  }
}

// 4-5. tune on the identified model, with the C header for the target; analyze the tuned design
// (Figs. 12-15) on the identified and on each reduced model.
void RunDesignStages(const Stages& c, ReportOutcome* out) {
  out->tune = c.p.Typed("tune", [&] {
    return RunTune(c.f.TuneStageOptions(c.Full(), c.dir.File("controller.json"),
                                        c.dir.File("afc_controller.h")));
  });
  AnalyzeOptions ao;
  ao.plant = c.Full();
  ao.afc = c.dir.File("controller.json");
  ao.plot_prefix = c.dir.File("analyze_");
  ao.output = c.dir.File("controller_analyzed.json");
  out->analysis = c.p.Typed("analyze", [&] { return RunAnalyze(ao); });
  for (int r : out->orders) {
    AnalyzeOptions o;
    o.plant = c.Model(r);
    o.afc = c.dir.File("controller.json");
    out->analyses_reduced.push_back(
        c.p.Typed("analyze on " + std::to_string(r), [&] { return RunAnalyze(o); }));
  }
}

// 6. simulate (Figs. 7-10, 20); then Table I's case 4: the same gains in the model-based scheme
// (Fig. 6), the law driven by each reduced model instead of the measured y, on the identified
// model: the error left is the model's (|1 - P/P_hat| at the harmonics).
void RunSimulationStages(const Stages& c, int psd_segment, ReportOutcome* out) {
  SimulateOptions so;
  so.plant = c.Full();
  so.afc = c.dir.File("controller.json");
  so.seconds = c.f.seconds;
  so.plot_prefix = c.dir.File("simulate_");
  so.psd_segment = psd_segment;
  out->simulation = c.p.Typed("simulate", [&] { return RunSimulate(so); });
  // The tuned controller as written (controller.json), in the model-based scheme and without
  // the predictions, which are the tuned scheme's.
  afc::AfcConfig model_based = out->tune.config;
  model_based.scheme = afc::Scheme::kModelBased;
  model_based.predicted = nlohmann::json();
  WriteNow(c.dir.File("controller_model_based.json"), sysid::DumpJson(afc::ToJson(model_based)));
  for (int r : out->orders) {
    const std::string rs = std::to_string(r);
    SimulateOptions o;
    o.plant = c.Full();
    o.afc = c.dir.File("controller_model_based.json");
    o.model = c.Model(r);
    o.seconds = c.f.seconds;
    out->simulations_model_based.push_back(
        c.p.Typed("simulate model-based " + rs, [&] { return RunSimulate(o); }));
  }
}

// 7. lift and fly (Figs. 17, 21-22), with --lift. The lift record's plant: --lift-plant, or the
// identified model. Two wings carry the mass.
void RunFlightStages(const Stages& c, ReportOutcome* out) {
  LiftOptions lo;
  lo.lift = c.f.lift;
  lo.plant = c.f.lift_plant.empty() ? c.Full() : c.f.lift_plant;
  lo.target_mg = c.f.mass_mg / 2;
  lo.plot = c.dir.File("lift.svg");
  if (!c.f.u_limit.empty()) lo.u_limit = c.f.u_limit;
  out->lift = c.p.Typed("lift", [&] { return RunLift(lo); });
  FlyOptions fo;
  fo.lift = c.f.lift;
  fo.plant = lo.plant;
  fo.mass_mg = c.f.mass_mg;
  fo.plot = c.dir.File("fly.svg");
  if (!c.f.u_limit.empty()) fo.u_limit = c.f.u_limit;
  out->fly = c.p.Typed("fly", [&] { return RunFly(fo); });
}

}  // namespace
}  // namespace report_pipeline

ReportOutcome RunReport(const ReportOptions& f) {
  using namespace report_pipeline;
  f.Validate();
  ReportOutcome out;
  out.options = f;
  out.orders = f.ReducedOrders();
  const std::filesystem::path target = report_folder::TargetFolder(f);
  const int psd_segment = PsdSegment(f);

  StagingDir dir(target);
  Pipeline p(f.quiet);
  const Stages stages{f, dir, p};
  RunModelStages(stages, &out);
  RunDesignStages(stages, &out);
  RunSimulationStages(stages, psd_segment, &out);
  if (!f.lift.empty()) RunFlightStages(stages, &out);
  out.stage_seconds = p.timings();
  out.out = target.string();
  out.index = (target / "index.html").string();

  // The page, then the folder into place.
  if (!f.quiet) Progress("report: writing index.html ...");
  WriteNow(dir.File("index.html"), ReportHtml(out, dir.path().string()));
  dir.MoveIntoPlace(f.out);
  out.seconds = p.Elapsed();
  return out;
}

}  // namespace flapkit
