// flapkit._flapkit: the Python bindings of libsysid and libafc (pybind11, docs/python.md).
// numpy arrays in and out (pybind11/eigen.h); models are flapkit.StateSpace; AFC configurations
// are dicts in the flapkit.afc/1 form of docs/cli.md; reports are dicts that python/flapkit/
// turns into dataclasses. The library's std::invalid_argument (bad input, sysid::InputError
// included) becomes ValueError with the library's message, std::runtime_error RuntimeError.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Dense>
#include <complex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "afc/analyze.h"
#include "afc/config.h"
#include "afc/simulate.h"
#include "afc/tune.h"
#include "flapkit/version.h"
#include "sysid/arx.h"
#include "sysid/balanced_truncation.h"
#include "sysid/bode.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/margins.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"

namespace py = pybind11;

namespace flapkit_python {
namespace {

using namespace pybind11::literals;  // NOLINT: "name"_a, the keys of the result dicts

// JSON <-> Python objects through Python's json module (exact for doubles: both round-trip).
py::object ToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(sysid::DumpJson(j));
}

nlohmann::json FromPython(const py::handle& obj, const std::string& what) {
  const std::string text = py::str(py::module_::import("json").attr("dumps")(obj));
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(what + ": not representable as JSON (" + e.what() + ")");
  }
}

// Any array-like as a matrix: 0-d -> 1 x 1, 1-d of length n -> n x 1, 2-d as it is.
Eigen::MatrixXd ToMatrix(const py::handle& obj, const char* name) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>();
  }
  if (!a) throw std::invalid_argument(std::string(name) + ": not an array of real numbers");
  if (a.ndim() > 2) {
    throw std::invalid_argument(std::string(name) + ": has " + std::to_string(a.ndim()) +
                                " dimensions (give at most 2)");
  }
  const long rows = a.ndim() == 0 ? 1 : static_cast<long>(a.shape(0));
  const long cols = a.ndim() == 2 ? static_cast<long>(a.shape(1)) : 1;
  Eigen::MatrixXd m(rows, cols);
  const double* p = a.data();
  for (long i = 0; i < rows; ++i) {
    for (long j = 0; j < cols; ++j) m(i, j) = p[i * cols + j];
  }
  return m;
}

Eigen::VectorXd ToVector(const py::handle& obj, const char* name) {
  Eigen::MatrixXd m = ToMatrix(obj, name);
  if (m.cols() != 1 && m.rows() != 1) {
    throw std::invalid_argument(std::string(name) + ": is " + std::to_string(m.rows()) + " x " +
                                std::to_string(m.cols()) + " (give a vector)");
  }
  if (m.cols() == 1) return m.col(0);
  return m.row(0).transpose();
}

sysid::StateSpace MakeStateSpace(const py::object& A, const py::object& B, const py::object& C,
                                 const py::object& D, double fs, const py::object& provenance) {
  sysid::StateSpace s;
  s.A = ToMatrix(A, "A");
  const long n = s.A.rows();
  if (s.A.cols() != n) {
    throw std::invalid_argument("A is " + std::to_string(s.A.rows()) + " x " +
                                std::to_string(s.A.cols()) + " (give a square matrix)");
  }
  const Eigen::MatrixXd b = ToMatrix(B, "B"), c = ToMatrix(C, "C"), d = ToMatrix(D, "D");
  if (b.size() != n || (b.cols() != 1 && b.rows() != 1)) {
    throw std::invalid_argument("B is " + std::to_string(b.rows()) + " x " +
                                std::to_string(b.cols()) + ", A " + std::to_string(n) + " x " +
                                std::to_string(n) + " (give n x 1: one input)");
  }
  if (c.size() != n || (c.cols() != 1 && c.rows() != 1)) {
    throw std::invalid_argument("C is " + std::to_string(c.rows()) + " x " +
                                std::to_string(c.cols()) + ", A " + std::to_string(n) + " x " +
                                std::to_string(n) + " (give 1 x n: one output)");
  }
  if (d.size() != 1) throw std::invalid_argument("D must be a scalar (one input, one output)");
  s.B = Eigen::Map<const Eigen::VectorXd>(b.data(), n);
  s.C = Eigen::Map<const Eigen::RowVectorXd>(c.data(), n);
  s.D = d(0, 0);
  s.sample_rate_hz = fs;
  if (!provenance.is_none()) s.provenance = FromPython(provenance, "provenance");
  s.Validate();
  return s;
}

sysid::SubspaceWeighting Weighting(const std::string& method) {
  if (method == "n4sid") return sysid::SubspaceWeighting::kN4sid;
  if (method == "moesp") return sysid::SubspaceWeighting::kMoesp;
  if (method == "cva") return sysid::SubspaceWeighting::kCva;
  throw std::invalid_argument("method \"" + method + "\": give cva, n4sid, moesp or arx");
}

// The keywords both identifiers take (detrend, stabilize), set on either's Options.
template <typename Options>
Options RecordOptions(bool detrend, bool stabilize) {
  Options o;
  o.detrend = detrend;
  o.stabilize = stabilize;
  return o;
}

sysid::StateSpace Identify(const py::object& u_obj, const py::object& y_obj, double fs, int order,
                           const std::string& method, int horizon, int na, int nb, int nk,
                           bool detrend, bool estimate_d, bool stabilize) {
  const Eigen::VectorXd u = ToVector(u_obj, "u"), y = ToVector(y_obj, "y");
  if (u.size() != y.size()) {
    throw std::invalid_argument("u has " + std::to_string(u.size()) + " samples, y " +
                                std::to_string(y.size()) + " (give records of one length)");
  }
  nlohmann::json prov = {{"method", method}, {"samples", u.size()}, {"detrend", detrend},
                         {"flapkit_version", flapkit::kVersion}, {"source", "python"}};
  sysid::StateSpace model;
  if (method == "arx") {
    auto o = RecordOptions<sysid::ArxOptions>(detrend, stabilize);
    o.na = na;
    o.nb = nb;
    o.nk = nk;
    sysid::ArxResult r;
    {
      py::gil_scoped_release release;
      r = sysid::IdentifyArx(u, y, fs, o);
    }
    if (!r.success) throw std::runtime_error("identification failed: " + r.message);
    model = std::move(r.model);
    prov["na"] = na;
    prov["nb"] = nb;
    prov["nk"] = nk;
    prov["stabilized"] = r.stabilized;
    prov["seconds"] = r.seconds;
  } else {
    auto o = RecordOptions<sysid::SubspaceOptions>(detrend, stabilize);
    o.order = order;
    o.horizon = horizon;
    o.weighting = Weighting(method);
    o.estimate_d = estimate_d;
    if (const std::string err = o.Validate(); !err.empty()) throw std::invalid_argument(err);
    sysid::IdentifyResult r;
    {
      py::gil_scoped_release release;
      r = sysid::IdentifySubspace(u, y, fs, o);
    }
    if (r.status != sysid::IdentifyStatus::kSuccess) {
      throw std::runtime_error("identification failed: " + r.message);
    }
    model = std::move(r.model);
    prov["horizon"] = r.horizon;
    prov["projection"] = sysid::ToString(r.projection);
    prov["stabilized"] = r.stabilized;
    prov["seconds"] = r.seconds;
    std::vector<double> sv(r.singular_values.data(),
                           r.singular_values.data() + r.singular_values.size());
    prov["singular_values"] = sv;
  }
  prov["order"] = model.order();
  // Unstable models allowed: the fit from the estimated initial state, as `identify` does.
  const sysid::FitBasis basis =
      stabilize ? sysid::FitBasis::kZeroState : sysid::FitBasis::kInitialState;
  const sysid::ValidationReport report = sysid::ValidateModel(model, u, y, detrend, 25, basis);
  prov["fit_percent"] = report.fit();
  prov["fit_basis"] = sysid::ToString(basis);
  prov["input_mean"] = detrend ? u.mean() : 0.0;
  prov["output_mean"] = detrend ? y.mean() : 0.0;
  model.provenance = prov;
  return model;
}

sysid::StateSpace Balred(const sysid::StateSpace& sys, int order, const std::string& method,
                         const std::optional<std::pair<double, double>>& band) {
  sysid::ReduceOptions o;
  o.order = order;
  if (method == "balanced" || method == "truncate") {
    o.method = sysid::ReductionMethod::kBalanced;
  } else if (method == "matchdc") {
    o.method = sysid::ReductionMethod::kMatchDc;
  } else {
    throw std::invalid_argument("method \"" + method + "\": give balanced or matchdc");
  }
  if (band) {
    o.band_lo_hz = band->first;
    o.band_hi_hz = band->second;
  }
  if (const std::string err = o.Validate(); !err.empty()) {
    throw std::invalid_argument(err);
  }
  sysid::ReduceResult r;
  {
    py::gil_scoped_release release;
    r = sysid::ReduceModel(sys, o);
  }
  if (r.status != sysid::ReduceStatus::kSuccess) {
    throw std::runtime_error("reduction failed: " + r.message);
  }
  return r.model;
}

std::vector<double> Hz(const py::object& obj) {
  const Eigen::VectorXd v = ToVector(obj, "hz");
  return std::vector<double>(v.data(), v.data() + v.size());
}

py::dict MarginsDict(const sysid::Margins& m, const sysid::StateSpace& L) {
  auto opt = [](const std::optional<double>& v) -> py::object {
    return v ? py::object(py::float_(*v)) : py::object(py::none());
  };
  py::dict d;
  d["status"] = sysid::ToString(m.status);
  d["message"] = m.message;
  d["warnings"] = m.warnings;
  d["gain_margin"] = opt(m.gain_margin);
  d["gain_margin_db"] = opt(m.gain_margin_db);
  d["gain_margin_hz"] = opt(m.gain_margin_hz);
  d["phase_margin_deg"] = opt(m.phase_margin_deg);
  d["phase_margin_hz"] = opt(m.phase_margin_hz);
  d["modulus_margin"] = m.modulus_margin;
  d["modulus_margin_hz"] = m.modulus_margin_hz;
  d["delay_margin_samples"] = opt(m.delay_margin_samples);
  d["delay_margin_s"] = m.delay_margin_samples
                            ? py::object(py::float_(*m.delay_margin_samples / L.sample_rate_hz))
                            : py::object(py::none());
  d["delay_margin_hz"] = opt(m.delay_margin_hz);
  d["closed_loop_stable"] = m.closed_loop_stable;
  d["max_pole_radius"] = m.max_pole_radius;
  d["closed_loop_poles"] = Eigen::VectorXcd(m.closed_loop_poles);
  py::list gains, phases;
  for (const sysid::GainCrossing& c : m.gain_crossings) {
    gains.append(py::dict("hz"_a = c.hz, "phase_deg"_a = c.phase_deg,
                          "phase_margin_deg"_a = c.phase_margin_deg,
                          "delay_margin_samples"_a = c.delay_margin_samples));
  }
  for (const sysid::PhaseCrossing& c : m.phase_crossings) {
    phases.append(py::dict("hz"_a = c.hz, "loop_gain"_a = c.loop_gain,
                           "gain_margin_db"_a = c.gain_margin_db));
  }
  d["gain_crossings"] = gains;
  d["phase_crossings"] = phases;
  return d;
}

afc::AfcConfig Config(const py::object& config) {
  return afc::AfcConfigFromJson(FromPython(config, "config"), "config");
}

py::dict AnalysisDict(const afc::Analysis& a) {
  py::dict d;
  d["margins"] = MarginsDict(a.margins, a.loop);
  py::list hs;
  for (const afc::HarmonicAnalysis& h : a.harmonics) {
    hs.append(py::dict("index"_a = h.index, "hz"_a = h.hz, "plant"_a = h.plant,
                       "notch_depth_db"_a = h.notch_depth_db, "notch_worst_hz"_a = h.notch_worst_hz,
                       "pole_radius"_a = h.pole_radius, "time_constant_s"_a = h.time_constant_s));
  }
  d["harmonics"] = hs;
  d["peak_sensitivity_db"] = a.peak_sensitivity_db;
  d["peak_sensitivity_hz"] = a.peak_sensitivity_hz;
  d["q"] = a.q;
  d["loop"] = a.loop;
  d["sensitivity"] = a.sensitivity;
  d["warnings"] = a.warnings;
  d["predicted"] = ToPython(afc::PredictedJson(a));
  return d;
}

}  // namespace
}  // namespace flapkit_python

PYBIND11_MODULE(_flapkit, m) {
  using namespace flapkit_python;  // NOLINT: one file, no unity batch
  m.doc() = "flapkit: system identification and AFC controller tuning (docs/python.md)";
  m.attr("__version__") = flapkit::kVersion;

  py::class_<sysid::StateSpace>(m, "StateSpace",
                                "Discrete-time SISO model x(k+1) = A x + B u, y = C x + D u, "
                                "sampled at fs Hz (flapkit.statespace/1)")
      .def(py::init(&MakeStateSpace), py::arg("A"), py::arg("B"), py::arg("C"),
           py::arg("D") = py::float_(0.0), py::arg("fs") = 1.0,
           py::arg("provenance") = py::none())
      .def_property_readonly("A", [](const sysid::StateSpace& s) { return Eigen::MatrixXd(s.A); })
      .def_property_readonly("B", [](const sysid::StateSpace& s) { return Eigen::MatrixXd(s.B); })
      .def_property_readonly("C", [](const sysid::StateSpace& s) { return Eigen::MatrixXd(s.C); })
      .def_property_readonly("D", [](const sysid::StateSpace& s) { return s.D; })
      .def_property_readonly("fs", [](const sysid::StateSpace& s) { return s.sample_rate_hz; })
      .def_property_readonly("dt", &sysid::StateSpace::sample_time, "Sample time 1 / fs, s")
      .def_property_readonly("order", &sysid::StateSpace::order)
      .def_property_readonly("provenance",
                             [](const sysid::StateSpace& s) { return ToPython(s.provenance); })
      .def("poles", &sysid::StateSpace::Poles, "Eigenvalues of A")
      .def("dcgain", &sysid::StateSpace::DcGain, "G(1) = D + C (I - A)^-1 B")
      .def("max_pole_radius", &sysid::StateSpace::MaxPoleRadius)
      .def("is_stable", [](const sysid::StateSpace& s) { return s.MaxPoleRadius() < 1.0; })
      .def("save", [](const sysid::StateSpace& s, const std::string& path) {
             sysid::WriteStateSpace(s, path);
           }, py::arg("path"), "Writes a flapkit.statespace/1 file (atomically)")
      .def_static("load", &sysid::ReadStateSpace, py::arg("path"),
                  "Reads a flapkit.statespace/1 file")
      .def("to_json", [](const sysid::StateSpace& s) { return ToPython(sysid::ToJson(s)); })
      .def_static("from_json", [](const py::object& j) {
                    return sysid::StateSpaceFromJson(FromPython(j, "model"), "model");
                  }, py::arg("obj"))
      .def("__repr__", [](const sysid::StateSpace& s) {
        return "flapkit.StateSpace(order=" + std::to_string(s.order()) +
               ", fs=" + py::str(py::float_(s.sample_rate_hz)).cast<std::string>() + ")";
      });

  m.def("_identify", &Identify, py::arg("u"), py::arg("y"), py::arg("fs"), py::arg("order"),
        py::arg("method"), py::arg("horizon"), py::arg("na"), py::arg("nb"), py::arg("nk"),
        py::arg("detrend"), py::arg("estimate_d"), py::arg("stabilize"));
  m.def("hsvd", [](const sysid::StateSpace& s) { return sysid::HankelSingularValues(s); },
        py::arg("sys"), "Hankel singular values of the stable part, largest first");
  m.def("_balred", &Balred, py::arg("sys"), py::arg("order"), py::arg("method"),
        py::arg("band"));
  m.def("freqresp", [](const sysid::StateSpace& s, const py::object& hz) {
          return sysid::FrequencyEvaluator(s).AtHz(Hz(hz));
        }, py::arg("sys"), py::arg("hz"), "G(exp(j 2 pi hz / fs)) at each frequency (Hz)");
  m.def("_bode", [](const sysid::StateSpace& s, const py::object& hz) {
          const sysid::FrequencyResponseTable t = sysid::BodeResponse(s, Hz(hz));
          return py::make_tuple(t.magnitude_db, t.phase_deg);
        }, py::arg("sys"), py::arg("hz"));
  m.def("_margins", [](const sysid::StateSpace& L, bool certify) {
          sysid::MarginsOptions o;
          o.certify = certify;
          sysid::Margins r;
          {
            py::gil_scoped_release release;
            r = sysid::ComputeMargins(L, o);
          }
          return MarginsDict(r, L);
        }, py::arg("L"), py::arg("certify"));
  m.def("lsim", [](const sysid::StateSpace& s, const py::object& u, const py::object& x0) {
          const Eigen::VectorXd uv = ToVector(u, "u");
          Eigen::VectorXd x;
          if (!x0.is_none()) {
            x = ToVector(x0, "x0");
            if (x.size() != s.order()) {
              throw std::invalid_argument("x0 has " + std::to_string(x.size()) +
                                          " entries, the model " + std::to_string(s.order()) +
                                          " states");
            }
          }
          return sysid::Simulate(s, uv, x);
        }, py::arg("sys"), py::arg("u"), py::arg("x0") = py::none(),
        "Output y of the model for the input u (from state x0, zero by default)");
  m.def("_analyze", [](const sysid::StateSpace& plant, const py::object& config, double band_hz,
                       const std::optional<sysid::StateSpace>& model) {
          const afc::AfcConfig c = Config(config);
          afc::AnalyzeOptions o;
          o.band_hz = band_hz;
          afc::Analysis a;
          {
            py::gil_scoped_release release;
            a = afc::Analyze(plant, c, o, model ? &*model : nullptr);
          }
          return AnalysisDict(a);
        }, py::arg("plant"), py::arg("config"), py::arg("band_hz"), py::arg("model"));
  m.def("_tune", [](const std::vector<sysid::StateSpace>& plants, double samples_per_cycle,
                    const std::vector<int>& harmonics, double min_gm_db, double min_pm_deg,
                    std::optional<double> min_modulus_margin, std::optional<double> max_notch_db,
                    double band_hz, std::optional<double> u_limit, const std::string& scheme) {
          if (plants.empty()) throw std::invalid_argument("give at least one plant");
          afc::TuneOptions o;
          o.sample_rate_hz = plants.front().sample_rate_hz;
          o.samples_per_cycle = samples_per_cycle;
          o.harmonics = harmonics;
          o.min_gm_db = min_gm_db;
          o.min_pm_deg = min_pm_deg;
          o.min_modulus_margin = min_modulus_margin;
          o.max_notch_db = max_notch_db;
          o.band_hz = band_hz;
          o.u_limit = u_limit;
          o.scheme = scheme;
          if (const std::string err = o.Validate(); !err.empty()) throw std::invalid_argument(err);
          afc::TuneResult r;
          {
            py::gil_scoped_release release;
            r = afc::Tune(plants, o);
          }
          py::list as;
          for (const afc::Analysis& a : r.analyses) as.append(AnalysisDict(a));
          return py::dict("config"_a = ToPython(afc::ToJson(r.config)), "feasible"_a = r.feasible,
                          "violations"_a = r.violations, "worst_notch_db"_a = r.worst_notch_db,
                          "evaluations"_a = r.evaluations, "warnings"_a = r.warnings,
                          "analyses"_a = as);
        }, py::arg("plants"), py::arg("samples_per_cycle"), py::arg("harmonics"),
        py::arg("min_gm_db"), py::arg("min_pm_deg"), py::arg("min_modulus_margin"),
        py::arg("max_notch_db"), py::arg("band_hz"), py::arg("u_limit"), py::arg("scheme"));
  m.def("_simulate", [](const sysid::StateSpace& plant, const py::object& config,
                        const std::optional<sysid::StateSpace>& model, bool lti) {
          const afc::AfcConfig c = Config(config);
          afc::SimulationResult r;
          {
            py::gil_scoped_release release;
            const afc::Scenario s = afc::MakeScenario(c);
            r = lti ? afc::SimulateLti(plant, c, s)
                    : afc::SimulateAdaptive(plant, c, s, model ? &*model : nullptr);
          }
          return py::dict(
              "t"_a = r.t, "y_d"_a = r.y_d, "r"_a = r.r, "u"_a = r.u, "y"_a = r.y, "e"_a = r.e,
              "alpha"_a = r.alpha, "beta"_a = r.beta, "rms_error"_a = r.rms_error,
              "rms_u"_a = r.rms_u, "max_abs_u"_a = r.max_abs_u,
              "u_saturated_samples"_a = r.u_saturated_samples, "warnings"_a = r.warnings);
        }, py::arg("plant"), py::arg("config"), py::arg("model"), py::arg("lti"));
}
