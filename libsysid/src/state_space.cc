#include "sysid/state_space.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sysid/balancing.h"
#include "sysid/error.h"
#include "sysid/fast_simulator.h"
#include "sysid/file_io.h"

namespace sysid {
namespace {

using nlohmann::json;

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// Reads a finite number at j, naming `where` in errors.
double ReadNumber(const json& j, const std::string& source, const std::string& where) {
  if (!j.is_number()) {
    throw InputError(source, 0, 0,
                     where + " is " + std::string(j.type_name()) +
                         ", not a number (write a finite decimal number)");
  }
  const double v = j.get<double>();
  if (!std::isfinite(v)) {
    throw InputError(source, 0, 0, where + " is not finite (write a finite decimal number)");
  }
  return v;
}

// Reads a matrix given as nested row-major arrays. A flat array is accepted as a column
// (`as_column`) or a row. Returns rows x cols.
Eigen::MatrixXd ReadMatrix(const json& j, const std::string& source, const std::string& key,
                           bool as_column) {
  if (!j.is_array()) {
    throw InputError(source, 0, 0,
                     "\"" + key + "\" must be an array of rows (e.g. [[1, 0], [0, 1]])");
  }
  if (j.empty()) return Eigen::MatrixXd(as_column ? 0 : 1, as_column ? 1 : 0);
  const bool nested = j.front().is_array();
  if (!nested) {
    Eigen::MatrixXd m(as_column ? j.size() : 1, as_column ? 1 : j.size());
    for (size_t i = 0; i < j.size(); ++i) {
      m(as_column ? i : 0, as_column ? 0 : i) =
          ReadNumber(j[i], source, "\"" + key + "\"[" + std::to_string(i) + "]");
    }
    return m;
  }
  const size_t rows = j.size();
  const size_t cols = j.front().size();
  Eigen::MatrixXd m(rows, cols);
  for (size_t r = 0; r < rows; ++r) {
    const json& row = j[r];
    if (!row.is_array() || row.size() != cols) {
      throw InputError(source, 0, 0,
                       "\"" + key + "\" row " + std::to_string(r) + " has " +
                           (row.is_array() ? std::to_string(row.size()) : std::string("no")) +
                           " entries, row 0 has " + std::to_string(cols) +
                           " (every row must have the same length)");
    }
    for (size_t c = 0; c < cols; ++c) {
      m(r, c) = ReadNumber(row[c], source,
                           "\"" + key + "\"[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
  }
  return m;
}

json MatrixToJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

void StateSpace::Validate() const {
  const Eigen::Index n = A.rows();
  if (A.cols() != n) {
    throw std::invalid_argument("StateSpace: A is " + std::to_string(A.rows()) + " x " +
                                std::to_string(A.cols()) + ", must be square");
  }
  if (B.size() != n || C.size() != n) {
    throw std::invalid_argument("StateSpace: A is " + std::to_string(n) + " x " +
                                std::to_string(n) + " but B has " + std::to_string(B.size()) +
                                " rows and C " + std::to_string(C.size()) +
                                " columns (B must be n x 1, C 1 x n)");
  }
  if (!A.allFinite() || !B.allFinite() || !C.allFinite() || !std::isfinite(D)) {
    throw std::invalid_argument("StateSpace: A, B, C and D must be finite (found NaN or Inf)");
  }
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    throw std::invalid_argument("StateSpace: sample_rate_hz is " + Num(sample_rate_hz) +
                                ", must be positive and finite");
  }
}

// Every evaluation below works on the balanced realisation (balancing.h): LU pivoting, the
// eigenvalue iteration and the singularity test are then relative to the model's own scale,
// not to its largest entry.
std::complex<double> StateSpace::Evaluate(double hz) const {
  const std::complex<double> z = std::polar(1.0, 2.0 * M_PI * hz / sample_rate_hz);
  if (order() == 0) return D;
  const StateSpace s = Balance(*this);
  Eigen::MatrixXcd M = -s.A.cast<std::complex<double>>();
  M.diagonal().array() += z;
  const Eigen::VectorXcd x = M.partialPivLu().solve(s.B.cast<std::complex<double>>());
  return (s.C.cast<std::complex<double>>() * x)(0) + D;
}

Eigen::VectorXcd StateSpace::Poles() const {
  if (order() == 0) return Eigen::VectorXcd();
  Eigen::VectorXcd p;
  if (!BalancedEigenvalues(A, &p)) {
    return Eigen::VectorXcd::Constant(order(), std::numeric_limits<double>::quiet_NaN());
  }
  return p;
}

double StateSpace::MaxPoleRadius() const {
  if (order() == 0) return 0.0;
  const Eigen::VectorXcd p = Poles();
  if (!p.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  return p.cwiseAbs().maxCoeff();
}

double StateSpace::DcGain() const {
  if (order() == 0) return D;
  const StateSpace s = Balance(*this);
  Eigen::MatrixXd M = -s.A;
  M.diagonal().array() += 1.0;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  if (!lu.isInvertible()) return std::numeric_limits<double>::infinity();
  return (s.C * lu.solve(s.B))(0) + D;
}

Eigen::VectorXd Simulate(const StateSpace& sys, const Eigen::VectorXd& u,
                         const Eigen::VectorXd& x0) {
  const int n = sys.order();
  if (x0.size() != 0 && x0.size() != n) {
    throw std::invalid_argument("Simulate: x0 has " + std::to_string(x0.size()) +
                                " entries, the model has " + std::to_string(n) + " states");
  }
  // O(n) per sample in the block-diagonal or modal form, O(n^2 / 2) in the Hessenberg form
  // (sysid/fast_simulator.h).
  FastSimulator simulator(sys);
  if (x0.size() != 0) simulator.SetState(x0);
  return simulator.Run(u);
}

json ToJson(const StateSpace& sys) {
  json j;
  j["format"] = kStateSpaceFormat;
  j["sample_rate_hz"] = sys.sample_rate_hz;
  j["A"] = MatrixToJson(sys.A);
  j["B"] = MatrixToJson(sys.B);
  j["C"] = MatrixToJson(sys.C);
  j["D"] = json::array({json::array({sys.D})});
  j["provenance"] = sys.provenance.is_object() ? sys.provenance : json::object();
  return j;
}

int MaxDenseStates() {
  const char* env = std::getenv("FLAPKIT_MAX_STATES");
  if (env != nullptr && *env != '\0') {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (*end == '\0' && v >= 1 && v <= 1000000) return static_cast<int>(v);
  }
  return kDefaultMaxDenseStates;
}

StateSpace StateSpaceFromJson(const json& j, const std::string& source) {
  if (!j.is_object()) {
    throw InputError(source, 0, 0,
                     "a model file must be a JSON object with \"format\": \"" +
                         std::string(kStateSpaceFormat) + "\"");
  }
  const auto fmt = j.find("format");
  if (fmt == j.end() || !fmt->is_string() || fmt->get<std::string>() != kStateSpaceFormat) {
    throw InputError(source, 0, 0,
                     std::string("\"format\" is ") +
                         (fmt == j.end() ? std::string("missing") : fmt->dump()) +
                         ", expected \"" + kStateSpaceFormat + "\" (is this a model file?)");
  }
  for (const char* key : {"sample_rate_hz", "A", "B", "C", "D"}) {
    if (!j.contains(key)) {
      throw InputError(source, 0, 0,
                       std::string("missing key \"") + key + "\" (a model needs " +
                           "sample_rate_hz, A, B, C and D)");
    }
  }
  StateSpace sys;
  sys.sample_rate_hz = ReadNumber(j["sample_rate_hz"], source, "\"sample_rate_hz\"");
  if (!(sys.sample_rate_hz > 0.0)) {
    throw InputError(source, 0, 0,
                     "\"sample_rate_hz\" is " + Num(sys.sample_rate_hz) +
                         ", must be positive (the sample rate in Hz)");
  }
  // The state count limit, before any matrix is read (docs/reliability.md, "Numerical limits
  // and judgements"): the dense algorithms are cubic in it.
  if (j["A"].is_array() && j["A"].size() > static_cast<size_t>(MaxDenseStates())) {
    throw InputError(
        source, 0, 0,
        "\"A\" has " + std::to_string(j["A"].size()) + " rows, above the limit of " +
            std::to_string(MaxDenseStates()) +
            " states for a dense model (the eigenvalue and frequency-response "
            "algorithms are cubic in the order; set FLAPKIT_MAX_STATES to raise "
            "it, or give a large sparse model as Matrix Market files: 'ReduceSparse')");
  }
  Eigen::MatrixXd A = ReadMatrix(j["A"], source, "A", false);
  Eigen::MatrixXd B = ReadMatrix(j["B"], source, "B", true);
  Eigen::MatrixXd C = ReadMatrix(j["C"], source, "C", false);
  Eigen::MatrixXd D = j["D"].is_number()
                          ? Eigen::MatrixXd::Constant(1, 1, ReadNumber(j["D"], source, "\"D\""))
                          : ReadMatrix(j["D"], source, "D", true);
  if (j["A"].empty()) A.resize(0, 0);
  const Eigen::Index n = A.rows();
  auto dims = [](const Eigen::MatrixXd& m) {
    return std::to_string(m.rows()) + " x " + std::to_string(m.cols());
  };
  if (A.cols() != n) {
    throw InputError(source, 0, 0, "\"A\" is " + dims(A) + ", it must be square (n x n)");
  }
  if (j["B"].empty() && n == 0) B.resize(0, 1);
  if (j["C"].empty() && n == 0) C.resize(1, 0);
  if (B.rows() != n || B.cols() != 1) {
    throw InputError(source, 0, 0,
                     "\"B\" is " + dims(B) + ", expected " + std::to_string(n) +
                         " x 1 (SISO models only: one input)");
  }
  if (C.rows() != 1 || C.cols() != n) {
    throw InputError(source, 0, 0,
                     "\"C\" is " + dims(C) + ", expected 1 x " + std::to_string(n) +
                         " (SISO models only: one output)");
  }
  if (D.rows() != 1 || D.cols() != 1) {
    throw InputError(source, 0, 0, "\"D\" is " + dims(D) + ", expected 1 x 1");
  }
  sys.A = A;
  sys.B = B.col(0);
  sys.C = C.row(0);
  sys.D = D(0, 0);
  if (j.contains("provenance")) {
    if (!j["provenance"].is_object()) {
      throw InputError(source, 0, 0, "\"provenance\" must be a JSON object");
    }
    sys.provenance = j["provenance"];
  }
  return sys;
}

StateSpace ReadStateSpace(const std::string& path) {
  const std::string text = ReadFile(path);
  // A MAT file (v4/v5/v7 start with a text header, v7.3 is HDF5): flapkit writes models as MAT
  // files but reads them only as JSON (docs/cli.md, "MAT files"); say so rather than report the
  // binary as a JSON syntax error.
  if (text.rfind("MATLAB", 0) == 0 || text.rfind("\x89HDF", 0) == 0) {
    throw InputError(path, 0, 0,
                     "a MAT file: models are read from flapkit.statespace/1 JSON only (MAT "
                     "models are an output; give the model's .json, e.g. write it again with "
                     "-o NAME.json)");
  }
  return StateSpaceFromJson(ParseJson(text, path), path);
}

void WriteStateSpace(const StateSpace& sys, const std::string& path) {
  sys.Validate();
  WriteFileAtomic(path, DumpJson(ToJson(sys)));
}

}  // namespace sysid
