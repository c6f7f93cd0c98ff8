// End-to-end tests of `flapkit margins LOOP.json [--json]` against the public contract
// (shared/design/cli.md: the `margins` row of the commands table, its JSON keys, exit codes and
// the one-line error form `flapkit: error: FILE[:LINE:COL]: ...`). The loops are written by the
// tests into a TempDir; the reference numbers are the library's (sysid/margins.h, tested against
// brute force in tests/sysid/margins_test.cc), which the JSON must reproduce bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "sysid/margins.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace margins_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;
using sysid::StateSpace;

// The seed paper's case-2 loop L = -P Q (eqs. (22), (24) of [PerezArancibia2011]): Q with
// gamma = -0.001, phi = 0.4 rad, N = 95.238, then the Appendix plant, negated.
StateSpace Case2Loop() {
  const StateSpace P = AppendixPlant();
  const double gamma = -0.001, phi = 0.4, w = 2 * M_PI / 95.238;
  const int n = P.order() + 2;
  StateSpace L;
  L.A = Eigen::MatrixXd::Zero(n, n);
  L.A(0, 0) = 2 * std::cos(w);
  L.A(0, 1) = -1;
  L.A(1, 0) = 1;
  Eigen::RowVectorXd Cq(2);
  Cq << -gamma * std::cos(phi), gamma * std::cos(w + phi);
  L.A.bottomRightCorner(4, 4) = P.A;
  L.A.bottomLeftCorner(4, 2) = P.B * Cq;
  L.B = Eigen::VectorXd::Zero(n);
  L.B(0) = 1;
  L.C = Eigen::RowVectorXd::Zero(n);
  L.C.tail(4) = -P.C;
  L.D = 0;
  L.sample_rate_hz = P.sample_rate_hz;
  L.provenance = {{"what", "case-2 loop L = -P Q, test fixture"}};
  return L;
}

class MarginsCliTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& text) const {
    WriteText(dir_.File(name), text);
    return dir_.File(name);
  }
  std::string WriteLoop(const std::string& name, const StateSpace& L) const {
    return Write(name, sysid::ToJson(L).dump(2));
  }
  json MarginsJson(const std::string& path) {
    return QuietJsonOutput(RunFlapkit("margins " + Quote(path) + " --json"));
  }
  // A valid 2-state model with one field replaced by `replacement` (raw JSON text).
  std::string ModelWith(const std::string& key, const std::string& replacement) const {
    std::vector<std::pair<std::string, std::string>> fields = {
        {"format", "\"flapkit.statespace/1\""},
        {"sample_rate_hz", "10000"},
        {"A", "[[0.5, 0.1], [0.0, 0.3]]"},
        {"B", "[[1.0], [0.5]]"},
        {"C", "[[0.2, 0.4]]"},
        {"D", "[[0.0]]"}};
    std::string text = "{\n";
    bool first = true;
    for (const auto& [k, v] : fields) {
      if (k == key && replacement.empty()) continue;  // drop the key
      text += std::string(first ? "" : ",\n") + "  \"" + k + "\": " + (k == key ? replacement : v);
      first = false;
    }
    return text + "\n}\n";
  }
  // `margins` on ModelWith(key, replacement): the contract's one-line error, its location the
  // file's name followed by `at`, with every one of `words`.
  void ExpectRejectsModelWith(const std::string& key, const std::string& replacement,
                              const std::string& at, const std::vector<std::string>& words) {
    SCOPED_TRACE(key + " = " + replacement);
    const std::string f = Write("loop.json", ModelWith(key, replacement));
    ExpectOneLineError(RunFlapkit("margins " + Quote(f)), f + at, words);
  }

  TempDir dir_;
};

// ---------------------------------------------------------------------------------------------
// Success.

TEST_F(MarginsCliTest, Case2JsonHasTheContractKeys) {
  const StateSpace L = Case2Loop();
  const std::string loop = WriteLoop("loop.json", L);
  const json j = MarginsJson(loop);
  for (const char* key : {"gain_margin_db", "gain_margin_hz", "phase_margin_deg", "phase_margin_hz",
                          "modulus_margin", "delay_margin_samples", "closed_loop_stable",
                          "max_pole_radius", "gain_crossings", "phase_crossings"}) {
    EXPECT_TRUE(j.contains(key)) << key << "\n" << j.dump(2);
  }
  ASSERT_TRUE(j["gain_margin_db"].is_number());
  ASSERT_TRUE(j["phase_margin_deg"].is_number());
  EXPECT_TRUE(j["closed_loop_stable"].is_boolean());
  ASSERT_TRUE(j["gain_crossings"].is_array());
  ASSERT_TRUE(j["phase_crossings"].is_array());
  for (const json& c : j["gain_crossings"]) {
    EXPECT_TRUE(c["hz"].is_number());
    EXPECT_TRUE(c["phase_margin_deg"].is_number());
  }
  for (const json& c : j["phase_crossings"]) {
    EXPECT_TRUE(c["hz"].is_number());
    EXPECT_TRUE(c["gain_margin_db"].is_number());
  }
  // The values (docs/margins.md), and bit for bit the library's (round-trip numbers).
  EXPECT_NEAR(j["gain_margin_db"].get<double>(), 34.7022, 1e-4);
  EXPECT_NEAR(j["gain_margin_hz"].get<double>(), 60.3178, 1e-4);
  EXPECT_NEAR(j["phase_margin_deg"].get<double>(), 38.4652, 1e-4);
  EXPECT_NEAR(j["phase_margin_hz"].get<double>(), 103.7235, 1e-4);
  EXPECT_NEAR(j["modulus_margin"].get<double>(), 0.615847, 1e-6);
  EXPECT_TRUE(j["closed_loop_stable"].get<bool>());
  EXPECT_NEAR(j["max_pole_radius"].get<double>(), 0.9994915, 1e-7);
  EXPECT_EQ(j["gain_crossings"].size(), 2u);
  EXPECT_EQ(j["phase_crossings"].size(), 4u);

  const sysid::Margins m = sysid::ComputeMargins(sysid::ReadStateSpace(loop));
  EXPECT_EQ(j["gain_margin_db"].get<double>(), *m.gain_margin_db);
  EXPECT_EQ(j["phase_margin_deg"].get<double>(), *m.phase_margin_deg);
  EXPECT_EQ(j["modulus_margin"].get<double>(), m.modulus_margin);
  EXPECT_EQ(j["delay_margin_samples"].get<double>(), *m.delay_margin_samples);
  EXPECT_EQ(j["max_pole_radius"].get<double>(), m.max_pole_radius);
  for (size_t i = 0; i < m.phase_crossings.size(); ++i) {
    EXPECT_EQ(j["phase_crossings"][i]["hz"].get<double>(), m.phase_crossings[i].hz);
    EXPECT_EQ(j["phase_crossings"][i]["gain_margin_db"].get<double>(),
              m.phase_crossings[i].gain_margin_db);
  }
  // Added keys: certificates below the contract's 1e-8, the resonator pole on the circle.
  EXPECT_LT(j["gain_margin_certificate_residual"].get<double>(), 1e-8);
  EXPECT_LT(j["phase_margin_certificate_residual"].get<double>(), 1e-8);
  ASSERT_EQ(j["unit_circle_poles_hz"].size(), 1u);
  EXPECT_NEAR(j["unit_circle_poles_hz"][0].get<double>(), 10000 / 95.238, 1e-9);
}

TEST_F(MarginsCliTest, Case2Text) {
  const std::string loop = WriteLoop("loop.json", Case2Loop());
  const CommandResult r = RunFlapkit("margins " + Quote(loop));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "");
  for (const std::string w :
       {"gain margin:    34.7022 dB", "at 60.3178", "phase margin:   38.4652 deg", "103.7235",
        "modulus margin: 0.615847", "delay margin:", "samples", "closed loop:    stable", "0.99949",
        "gain crossings (|L| = 1): 2", "phase crossings (Im L = 0, Re L < 0): 4", "105.000105 Hz",
        "1629.9"}) {
    EXPECT_NE(r.out.find(w), std::string::npos) << "missing '" << w << "'\n" << r.out;
  }
}

// Null where there is none: 0.5 z^-1 has no gain crossing (no phase or delay margin), and
// 2 z^-1 has no phase crossing with |L| < 1 (no gain margin) and an unstable closed loop; its
// one phase crossing is still listed, with a negative gain margin.
TEST_F(MarginsCliTest, NullWhereThereIsNone) {
  const json a = MarginsJson(WriteLoop("a.json", GainDelay(0.5)));
  EXPECT_TRUE(a["phase_margin_deg"].is_null()) << a.dump(2);
  EXPECT_TRUE(a["phase_margin_hz"].is_null());
  EXPECT_TRUE(a["delay_margin_samples"].is_null());
  EXPECT_EQ(a["gain_crossings"], json::array());
  EXPECT_NEAR(a["gain_margin_db"].get<double>(), 20 * std::log10(2.0), 1e-12);
  EXPECT_NEAR(a["gain_margin_hz"].get<double>(), 5000, 1e-9);
  const json b = MarginsJson(WriteLoop("b.json", GainDelay(2.0)));
  EXPECT_TRUE(b["gain_margin_db"].is_null()) << b.dump(2);
  EXPECT_TRUE(b["gain_margin_hz"].is_null());
  EXPECT_FALSE(b["closed_loop_stable"].get<bool>());
  EXPECT_NEAR(b["max_pole_radius"].get<double>(), 2.0, 1e-12);
  ASSERT_EQ(b["phase_crossings"].size(), 1u);
  EXPECT_NEAR(b["phase_crossings"][0]["gain_margin_db"].get<double>(), -20 * std::log10(2.0),
              1e-12);
  const CommandResult t = RunFlapkit("margins " + Quote(dir_.File("b.json")));
  EXPECT_NE(t.out.find("gain margin:    none"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("UNSTABLE"), std::string::npos) << t.out;
}

TEST_F(MarginsCliTest, HelpListsTheCommand) {
  const CommandResult r = RunFlapkit("help margins");
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(r.out.find("--json"), std::string::npos) << r.out;
  const CommandResult all = RunFlapkit("help");
  EXPECT_NE(all.out.find("margins"), std::string::npos) << all.out;
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, one line naming the file (and line and column for JSON syntax errors).

TEST_F(MarginsCliTest, NotJson) {
  const std::string f = Write("loop.json", "this is not JSON\n");
  const CommandResult r = RunFlapkit("margins " + Quote(f) + " --json");
  ExpectOneLineError(r, f + ":1:", {"invalid JSON"});
  EXPECT_TRUE(std::regex_search(r.err, std::regex("^flapkit: error: [^ ]+:1:[0-9]+: "))) << r.err;
}

TEST_F(MarginsCliTest, JsonSyntaxErrorGivesLineAndColumn) {
  const std::string f =
      Write("loop.json", "{\n  \"format\": \"flapkit.statespace/1\",\n  \"A\": [[1, ]]\n}\n");
  const CommandResult r = RunFlapkit("margins " + Quote(f));
  ExpectOneLineError(r, f + ":3:", {"invalid JSON", "syntax error"});
  EXPECT_TRUE(std::regex_search(r.err, std::regex("^flapkit: error: [^ ]+:3:[0-9]+: "))) << r.err;
}

TEST_F(MarginsCliTest, EmptyFile) {
  const std::string f = Write("loop.json", "");
  ExpectOneLineError(RunFlapkit("margins " + Quote(f)), f + ":", {"invalid JSON"});
}

TEST_F(MarginsCliTest, MissingKeys) {
  for (const std::string key : {"A", "B", "C", "D", "sample_rate_hz"}) {
    SCOPED_TRACE(key);
    const std::string f = Write("loop.json", ModelWith(key, ""));
    ExpectOneLineError(RunFlapkit("margins " + Quote(f) + " --json"), f + ": ",
                       {"missing key \"" + key + "\""});
  }
  const std::string f = Write("loop.json", ModelWith("format", ""));
  ExpectOneLineError(RunFlapkit("margins " + Quote(f)), f + ": ", {"\"format\"", "missing"});
}

TEST_F(MarginsCliTest, WrongDimensions) {
  ExpectRejectsModelWith("B", "[[1.0], [0.5], [2.0]]", ": ", {"\"B\" is 3 x 1", "2 x 1"});
  ExpectRejectsModelWith("C", "[[0.2, 0.4], [1, 2]]", ": ", {"\"C\" is 2 x 2", "1 x 2"});
  ExpectRejectsModelWith("A", "[[0.5, 0.1, 0], [0.0, 0.3, 0]]", ": ", {"\"A\"", "square"});
  ExpectRejectsModelWith("A", "[[0.5, 0.1], [0.0]]", ": ", {"\"A\" row 1"});
  ExpectRejectsModelWith("D", "[[0.0, 1.0]]", ": ", {"\"D\"", "1 x 1"});
}

TEST_F(MarginsCliTest, NonFiniteEntries) {
  ExpectRejectsModelWith("A", "[[1e999, 0.1], [0.0, 0.3]]", ": ", {"invalid JSON", "finite"});
  // NaN is not JSON: a syntax error at its line (C is on line 6).
  ExpectRejectsModelWith("C", "[[NaN, 0.4]]", ":6:", {"invalid JSON"});
  ExpectRejectsModelWith("B", "[[\"x\"], [0.5]]", ": ", {"\"B\"[0][0]", "not a number"});
}

TEST_F(MarginsCliTest, NonPositiveSampleRate) {
  for (const std::string fs : {"0", "-10000"}) {
    SCOPED_TRACE(fs);
    const std::string f = Write("loop.json", ModelWith("sample_rate_hz", fs));
    ExpectOneLineError(RunFlapkit("margins " + Quote(f) + " --json"), f + ": ",
                       {"\"sample_rate_hz\" is " + fs, "positive"});
  }
}

TEST_F(MarginsCliTest, IllPosedLoop) {
  const std::string f = Write("loop.json", ModelWith("D", "[[-1.0]]"));
  ExpectOneLineError(RunFlapkit("margins " + Quote(f)), f + ": ", {"ill-posed", "1 + D = 0"});
}

TEST_F(MarginsCliTest, MissingFile) {
  const std::string f = dir_.File("no_such_loop.json");
  ExpectOneLineError(RunFlapkit("margins " + Quote(f)), f + ": ", {"cannot read"});
}

TEST_F(MarginsCliTest, MissingArgument) {
  const CommandResult r = RunFlapkit("margins");
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << Show(r);
  EXPECT_EQ(r.err.rfind("flapkit: error: ", 0), 0u) << Show(r);
}

}  // namespace
}  // namespace margins_cli_test
}  // namespace flapkit_test
