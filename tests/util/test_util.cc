#include "util/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace flapkit_test {

std::string SourcePath(const std::string& relative) {
  return std::string(FLAPKIT_SOURCE_DIR) + "/" + relative;
}

std::string AppendixPlantPath() {
  return SourcePath("data/reference/appendix_plant_4th_order.json");
}

sysid::StateSpace AppendixPlant() {
  sysid::StateSpace p;
  p.A.resize(4, 4);
  p.A << 0.9920, -0.0684, 0.0148, 0.0346,  //
      0.0684, 0.9602, 0.1562, 0.0089,      //
      0.0148, -0.1562, 0.8619, -0.4068,    //
      -0.0346, 0.0089, 0.4068, 0.8308;
  p.B.resize(4);
  p.B << -0.0327, 0.0591, 0.0632, -0.0562;
  p.C.resize(4);
  p.C << -0.4644, -0.8401, 0.8980, 0.7987;
  p.D = 0.0;
  p.sample_rate_hz = 10000.0;
  return p;
}

sysid::StateSpace FirstOrder(double k, double b, double a, double fs) {
  sysid::StateSpace s;
  s.A = Eigen::MatrixXd::Constant(1, 1, a);
  s.B = Eigen::VectorXd::Constant(1, 1.0);
  s.C = Eigen::RowVectorXd::Constant(1, k * (a - b));
  s.D = k;
  s.sample_rate_hz = fs;
  return s;
}

sysid::StateSpace StaticGain(double D, double fs) {
  sysid::StateSpace g;
  g.A.resize(0, 0);
  g.B.resize(0);
  g.C.resize(0);
  g.D = D;
  g.sample_rate_hz = fs;
  return g;
}

sysid::StateSpace GainDelay(double K, double fs) {
  sysid::StateSpace L;
  L.A = Eigen::MatrixXd::Zero(1, 1);
  L.B = Eigen::VectorXd::Ones(1);
  L.C = Eigen::RowVectorXd::Constant(1, K);
  L.D = 0;
  L.sample_rate_hz = fs;
  return L;
}

Eigen::VectorXd WhiteNoise(long n, double std, uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> d(0.0, std);
  Eigen::VectorXd v(n);
  for (long k = 0; k < n; ++k) v(k) = d(gen);
  return v;
}

IoSignals WhiteNoiseResponse(const sysid::StateSpace& plant, long n, uint64_t seed) {
  IoSignals r;
  r.u = WhiteNoise(n, 1.0, seed);
  r.y = sysid::Simulate(plant, r.u);
  return r;
}

double MaxRelativeResponseError(const sysid::StateSpace& G, const sysid::StateSpace& H,
                                double lo_hz, double hi_hz, int points) {
  double worst = 0.0;
  for (int k = 0; k < points; ++k) {
    const double f = lo_hz * std::pow(hi_hz / lo_hz, k / double(points - 1));
    const std::complex<double> h = H.Evaluate(f);
    worst = std::max(worst, std::abs(G.Evaluate(f) - h) / std::abs(h));
  }
  return worst;
}

Eigen::VectorXd LowPassNoise(long n, double corner, int order, uint64_t seed) {
  constexpr long kDiscard = 1000;
  Eigen::VectorXd x = WhiteNoise(n + kDiscard, 1.0, seed);
  const double w0 = M_PI * corner;
  for (int k = 0; k < order / 2; ++k) {
    const double q = 1.0 / (2.0 * std::sin((2 * k + 1) * M_PI / (2 * order)));
    const double alpha = std::sin(w0) / (2.0 * q), cw = std::cos(w0), a0 = 1.0 + alpha;
    const double b0 = (1.0 - cw) / 2.0 / a0, b1 = (1.0 - cw) / a0, b2 = b0;
    const double a1 = -2.0 * cw / a0, a2 = (1.0 - alpha) / a0;
    BiquadInPlace(x, b0, b1, b2, a1, a2);
  }
  Eigen::VectorXd out = x.tail(n);
  return out / std::sqrt(out.squaredNorm() / static_cast<double>(n));
}

double MaxNormalizedResponseError(const sysid::StateSpace& G, const sysid::StateSpace& H,
                                  double lo_hz, double hi_hz, int points) {
  double worst = 0.0, peak = 0.0;
  for (int k = 0; k < points; ++k) {
    const double f = lo_hz * std::pow(hi_hz / lo_hz, k / double(points - 1));
    const std::complex<double> h = H.Evaluate(f);
    worst = std::max(worst, std::abs(G.Evaluate(f) - h));
    peak = std::max(peak, std::abs(h));
  }
  return worst / peak;
}

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "flapkit_test_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

CommandResult Run(const std::string& command) {
  TempDir dir;
  const std::string out = dir.File("out"), err = dir.File("err");
  const std::string full = command + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  auto slurp = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// stdout of a failed run: nothing, or (with --json) exactly one JSON object carrying the error
// line's message as "error" and the exit code as "exit_code".
void ExpectErrorStdout(const CommandResult& r) {
  if (r.out.empty()) return;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(r.out);
  } catch (const nlohmann::json::exception&) {
    ADD_FAILURE() << "stdout of a failed run is neither empty nor one JSON object:\n" << Show(r);
    return;
  }
  ASSERT_TRUE(j.is_object()) << Show(r);
  ASSERT_TRUE(j.contains("error") && j["error"].is_string()) << Show(r);
  const std::string prefix = "flapkit: error: ";
  std::string line = r.err;
  if (line.rfind(prefix, 0) == 0) line = line.substr(prefix.size());
  if (!line.empty() && line.back() == '\n') line.pop_back();
  EXPECT_EQ(j["error"].get<std::string>(), line) << Show(r);
  EXPECT_EQ(j.value("exit_code", -1), r.exit_code) << Show(r);
}

void ExpectOneLineError(const CommandResult& r, int code, const std::string& needle) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  ExpectErrorStdout(r);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("flapkit: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << r.err;
}

std::vector<std::string> ListFolder(const std::string& path) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(path)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

void WriteIoCsv(const std::string& path, const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                double fs) {
  const double dt = 1.0 / fs;
  std::string csv = "t,u,y\n";
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    csv += Fmt(k * dt, 10) + "," + Fmt(u(k), 17) + "," + Fmt(y(k), 17) + "\n";
  }
  WriteText(path, csv);
}

std::string Show(const CommandResult& r) {
  return "exit " + std::to_string(r.exit_code) + "\n--- stdout:\n" + r.out + "\n--- stderr:\n" +
         r.err;
}

void ExpectOneLineError(const CommandResult& r, const std::string& prefix,
                        const std::vector<std::string>& words) {
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  ExpectErrorStdout(r);
  ASSERT_FALSE(r.err.empty()) << Show(r);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "not one line:\n" << Show(r);
  EXPECT_EQ(r.err.back(), '\n') << Show(r);
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << Show(r);
  const std::string full_prefix = "flapkit: error: " + prefix;
  EXPECT_EQ(r.err.compare(0, full_prefix.size(), full_prefix), 0)
      << "expected the line to start with\n  " << full_prefix << "\n" << Show(r);
  for (const std::string& w : words) {
    EXPECT_NE(r.err.find(w), std::string::npos) << "missing '" << w << "'\n" << Show(r);
  }
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  return lines;
}

const std::vector<double>& CsvTable::Column(const std::string& name) const {
  static const std::vector<double> kEmpty;
  for (size_t c = 0; c < header.size() && c < columns.size(); ++c) {
    if (header[c] == name) return columns[c];
  }
  ADD_FAILURE() << "no column '" << name << "'";
  return kEmpty;
}

CsvTable ReadCsv(const std::string& path) {
  CsvTable t;
  const std::vector<std::string> lines = SplitLines(ReadBytes(path));
  if (lines.empty()) {
    ADD_FAILURE() << path << ": missing or empty";
    return t;
  }
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
  };
  t.header = split(lines[0]);
  t.columns.assign(t.header.size(), {});
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> cells = split(lines[i]);
    if (cells.size() != t.header.size()) {
      ADD_FAILURE() << path << ":" << i + 1 << ": " << cells.size() << " cells, the header has "
                    << t.header.size();
      return t;
    }
    for (size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size() || !std::isfinite(v)) {
        ADD_FAILURE() << path << ":" << i + 1 << ":" << c + 1 << ": '" << cells[c]
                      << "' is not a finite number";
        return t;
      }
      t.columns[c].push_back(v);
    }
  }
  t.ok = true;
  return t;
}

nlohmann::json JsonOutput(const CommandResult& r) {
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(r.out);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << "stdout is not one JSON object: " << e.what() << "\n" << Show(r);
  }
  EXPECT_TRUE(j.is_object()) << Show(r);
  return j;
}

std::vector<std::string> SvgStrings(const std::string& svg) {
  std::vector<std::string> out;
  size_t pos = 0;
  while ((pos = svg.find("<text", pos)) != std::string::npos) {
    const size_t open_end = svg.find('>', pos);
    const size_t close = svg.find("</text>", pos);
    if (open_end == std::string::npos || close == std::string::npos) break;
    std::string raw = svg.substr(open_end + 1, close - open_end - 1), text;
    bool in_tag = false;
    for (size_t k = 0; k < raw.size(); ++k) {
      const char c = raw[k];
      if (c == '<') in_tag = true;
      if (!in_tag) {
        if (c == '&') {
          const size_t semi = raw.find(';', k);
          if (semi == std::string::npos) break;
          const std::string ent = raw.substr(k + 1, semi - k - 1);
          if (ent.size() > 2 && ent[0] == '#' && (ent[1] == 'x' || ent[1] == 'X')) {
            const long code = std::strtol(ent.c_str() + 2, nullptr, 16);
            if (code < 0x80) {
              text += static_cast<char>(code);
            } else if (code < 0x800) {
              text += static_cast<char>(0xC0 | (code >> 6));
              text += static_cast<char>(0x80 | (code & 0x3F));
            } else {
              text += static_cast<char>(0xE0 | (code >> 12));
              text += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
              text += static_cast<char>(0x80 | (code & 0x3F));
            }
          } else if (ent.size() > 1 && ent[0] == '#') {
            text += static_cast<char>(std::strtol(ent.c_str() + 1, nullptr, 10));
          } else if (ent == "amp") {
            text += '&';
          } else if (ent == "lt") {
            text += '<';
          } else if (ent == "gt") {
            text += '>';
          } else if (ent == "quot") {
            text += '"';
          }
          k = semi;
        } else {
          text += c;
        }
      }
      if (c == '>') in_tag = false;
    }
    out.push_back(text);
    pos = close + 7;
  }
  return out;
}

std::string SvgText(const std::string& svg) {
  std::string out;
  bool in_tag = false;
  for (size_t k = 0; k < svg.size(); ++k) {
    if (in_tag) {
      in_tag = svg[k] != '>';
    } else if (svg[k] == '<') {
      in_tag = true;
    } else if (svg.compare(k, 3, "&#x") == 0 && svg.find(';', k) != std::string::npos) {
      const size_t end = svg.find(';', k);
      const long code = std::strtol(svg.substr(k + 3, end - k - 3).c_str(), nullptr, 16);
      out += code > 0 && code < 128 ? static_cast<char>(code) : '?';
      k = end;
    } else {
      out += svg[k];
    }
  }
  return out;
}

bool HasSvgSignature(const std::string& bytes) {
  return bytes.rfind("<?xml", 0) == 0 || bytes.find("<svg") != std::string::npos;
}

bool HasPngSignature(const std::string& bytes) {
  return bytes.size() > 8 && bytes.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) == 0;
}

bool SvgHasText(const std::string& svg, const std::string& text) {
  for (const std::string& s : SvgStrings(svg)) {
    if (s.find(text) != std::string::npos) return true;
  }
  return false;
}

namespace {
// exp(M) by scaling and squaring with a Taylor series: scaled to ||M||_1 <= 1/2, 30 terms leave
// a truncation error far below rounding.
Eigen::MatrixXd Expm(const Eigen::MatrixXd& M) {
  int s = 0;
  double norm = M.lpNorm<1>();
  while (norm > 0.5) {
    norm /= 2;
    ++s;
  }
  const Eigen::MatrixXd X = M / std::ldexp(1.0, s);
  Eigen::MatrixXd E = Eigen::MatrixXd::Identity(M.rows(), M.cols());
  Eigen::MatrixXd term = E;
  for (int k = 1; k <= 30; ++k) {
    term = term * X / k;
    E += term;
  }
  for (int i = 0; i < s; ++i) E = E * E;
  return E;
}
}  // namespace

TwoModePlant TwoModePlantAt(double fs, double zeta1, double zeta2) {
  const double w1 = 2 * M_PI * 60, w2 = 2 * M_PI * 300, T = 1.0 / fs;
  const double a1 = 2 * zeta1 * w1 + 2 * zeta2 * w2;
  const double a2 = w1 * w1 + w2 * w2 + 4 * zeta1 * zeta2 * w1 * w2;
  const double a3 = 2 * zeta1 * w1 * w2 * w2 + 2 * zeta2 * w2 * w1 * w1;
  const double a4 = w1 * w1 * w2 * w2;
  const double w0 = std::sqrt(w1 * w2);
  Eigen::VectorXd t(4);
  t << w0 * w0 * w0, w0 * w0, w0, 1.0;
  Eigen::MatrixXd Ac(4, 4);
  Ac << -a1, -a2, -a3, -a4, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0;
  // A_hat = T^-1 A T: A_hat(i, j) = A(i, j) t_j / t_i, entries of the order of w0.
  const Eigen::MatrixXd Ahat = t.cwiseInverse().asDiagonal() * Ac * t.asDiagonal();
  // expm([A_hat e1; 0 0] T): the ZOH of the input e1 (B_hat = e1 / w0^3).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(5, 5);
  M.topLeftCorner(4, 4) = Ahat * T;
  M(0, 4) = T;
  const Eigen::MatrixXd E = Expm(M);
  const Eigen::MatrixXd Ad_hat = E.topLeftCorner(4, 4);
  const Eigen::VectorXd b_hat = E.topRightCorner(4, 1);
  TwoModePlant r;
  r.reference.A = Ad_hat;
  r.reference.B = b_hat;
  r.reference.C = Eigen::RowVectorXd::Zero(4);
  r.reference.C(3) = a4 / (w0 * w0 * w0);
  r.reference.D = 0;
  r.reference.sample_rate_hz = fs;
  r.companion.A = t.asDiagonal() * Ad_hat * t.cwiseInverse().asDiagonal();
  r.companion.B = t.cwiseProduct(b_hat) / (w0 * w0 * w0);
  r.companion.C = Eigen::RowVectorXd::Zero(4);
  r.companion.C(3) = a4;
  r.companion.D = 0;
  r.companion.sample_rate_hz = fs;
  r.largest_radius = std::max(std::exp(-zeta1 * w1 * T), std::exp(-zeta2 * w2 * T));
  return r;
}

std::complex<double> DirectResponseAt(const sysid::StateSpace& s, std::complex<double> z) {
  using Complex = std::complex<double>;
  const int n = s.order();
  // Plain arrays for small models (no allocation per call: the sweep tests make hundreds of
  // thousands of calls, and under the sanitizers every allocation is checked).
  constexpr int kSmall = 8;
  Complex small[kSmall][kSmall + 1];
  std::vector<std::vector<Complex>> large;
  if (n > kSmall) large.assign(n, std::vector<Complex>(n + 1));
  auto m = [&](int i) -> Complex* { return n > kSmall ? large[i].data() : small[i]; };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) m(i)[j] = (i == j ? z : Complex(0.0)) - s.A(i, j);
    m(i)[n] = s.B(i);
  }
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int i = k + 1; i < n; ++i)
      if (std::abs(m(i)[k]) > std::abs(m(p)[k])) p = i;
    if (p != k) {
      for (int j = 0; j <= n; ++j) std::swap(m(k)[j], m(p)[j]);
    }
    for (int i = k + 1; i < n; ++i) {
      const Complex f = m(i)[k] / m(k)[k];
      for (int j = k; j <= n; ++j) m(i)[j] -= f * m(k)[j];
    }
  }
  // Back substitution into the right-hand side column.
  for (int k = n - 1; k >= 0; --k) {
    Complex acc = m(k)[n];
    for (int j = k + 1; j < n; ++j) acc -= m(k)[j] * m(j)[n];
    m(k)[n] = acc / m(k)[k];
  }
  Complex y = s.D;
  for (int i = 0; i < n; ++i) y += s.C(i) * m(i)[n];
  return y;
}

TempDir* LabRecordsTest::dir_ = nullptr;

void GenerateLabRecords(const std::string& out, const std::string& args) {
  const CommandResult r = flapkit_test::Run(
      "python3 " + Quote(SourcePath("scripts/gen_lab_records.py")) + " --out " + Quote(out) + args);
  ASSERT_EQ(r.exit_code, 0) << Show(r);
}

void LabRecordsTest::SetUpTestSuite() {
  dir_ = new TempDir();
  ASSERT_NO_FATAL_FAILURE(GenerateLabRecords(dir_->path()));
}

void LabRecordsTest::TearDownTestSuite() {
  delete dir_;
  dir_ = nullptr;
}

std::string LabRecordsTest::Path(const std::string& name) { return dir_->File(name); }

}  // namespace flapkit_test
