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

std::string FlapkitBinary() { return FLAPKIT_BINARY; }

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

Eigen::VectorXd WhiteNoise(long n, double std, uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> d(0.0, std);
  Eigen::VectorXd v(n);
  for (long k = 0; k < n; ++k) v(k) = d(gen);
  return v;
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

CommandResult RunFlapkit(const std::string& args) {
  return Run(Quote(FlapkitBinary()) + " " + args);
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

bool SvgHasText(const std::string& svg, const std::string& text) {
  for (const std::string& s : SvgStrings(svg)) {
    if (s.find(text) != std::string::npos) return true;
  }
  return false;
}

}  // namespace flapkit_test
