// Tests of the `flapkit.afc/1` controller form (afc/config.h): the contract's example
// (docs/cli.md, "Controllers"), round trips, the reference_hz / samples_per_cycle rules, and every
// bad input, each raising sysid::InputError with a message that names the problem. The
// reference values are hand-derived from the contract's definitions (N = f_s / f_r, Nyquist at
// i / N < 1/2) and written next to each test.
#include "afc/config.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "sysid/error.h"
#include "sysid/file_io.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace config_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using afc::AfcConfig;
using afc::AfcConfigFromJson;
using afc::Scheme;
using nlohmann::json;
using sysid::InputError;

// The contract's example of docs/cli.md ("Controllers"), with its "..." filled in: the paper's
// case 2 (gamma = -0.001, phi = 0.4 rad, N = 95.238, Section IV-A) and the predicted numbers
// docs/margins.md prints for it (the notch depth and time constant there are placeholders: the
// parser keeps "predicted" verbatim).
constexpr const char* kContractExample =
    R"({"format": "flapkit.afc/1", "sample_rate_hz": 10000, "reference_hz": 105.0,
 "samples_per_cycle": 95.238,
 "scheme": "hrs",
 "harmonics": [{"index": 1, "gamma": -0.001, "phi_rad": 0.4}],
 "u_limit": 1.0,
 "predicted": {"closed_loop_stable": true, "max_pole_radius": 0.9995,
               "gain_margin_db": 34.7, "phase_margin_deg": 38.5, "modulus_margin": 0.62,
               "notch_depth_db": [-20.0], "time_constant_s": [0.197]}})";

// A minimal valid file; tests edit one key at a time.
json Minimal() {
  return json::parse(R"({"format": "flapkit.afc/1", "sample_rate_hz": 10000,
                         "samples_per_cycle": 95.238,
                         "harmonics": [{"index": 1, "gamma": -0.001, "phi_rad": 0.4}]})");
}

// The message of the InputError that parsing `j` raises ("" when it does not throw, "<other>"
// when it throws something else).
std::string ErrorOf(const json& j) {
  try {
    AfcConfigFromJson(j, "c.json");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "c.json");
    return e.what();
  } catch (...) {
    return "<other exception>";
  }
  return "";
}

// Same, from text through sysid::ParseJson (the path ReadAfcConfig takes).
std::string ErrorOfText(const std::string& text) {
  try {
    AfcConfigFromJson(sysid::ParseJson(text, "c.json"), "c.json");
  } catch (const InputError& e) {
    return e.what();
  } catch (...) {
    return "<other exception>";
  }
  return "";
}

void ExpectError(const json& j, const std::string& needle) {
  const std::string msg = ErrorOf(j);
  EXPECT_NE(msg, "") << "accepted: " << j.dump();
  EXPECT_NE(msg.find(needle), std::string::npos) << "message: " << msg << "\nexpected: " << needle;
  // The source is named first, in the contract's FILE: form.
  EXPECT_EQ(msg.rfind("c.json: ", 0), 0u) << msg;
}

// Minimal() with `key` set to each case's value in turn: ExpectError(j, the case's needle).
struct ValueCase {
  json value;
  std::string needle;
};
void ExpectErrorsWith(const std::string& key, const std::vector<ValueCase>& cases) {
  for (const ValueCase& c : cases) {
    SCOPED_TRACE(key + " = " + c.value.dump());
    json j = Minimal();
    j[key] = c.value;
    ExpectError(j, c.needle);
  }
}

// ---------------------------------------------------------------------------------------------
// Valid files.

TEST(AfcConfigTest, ParsesTheContractExample) {
  const AfcConfig c = AfcConfigFromJson(json::parse(kContractExample), "example.json");
  EXPECT_EQ(c.sample_rate_hz, 10000.0);
  EXPECT_EQ(c.samples_per_cycle, 95.238);  // N as given (it agrees with 105 Hz to 1e-6)
  EXPECT_EQ(c.scheme, Scheme::kHrs);
  ASSERT_EQ(c.harmonics.size(), 1u);
  EXPECT_EQ(c.harmonics[0].index, 1);
  EXPECT_EQ(c.harmonics[0].gamma, -0.001);
  EXPECT_EQ(c.harmonics[0].phi_rad, 0.4);
  ASSERT_TRUE(c.u_limit.has_value());
  EXPECT_EQ(*c.u_limit, 1.0);
  EXPECT_EQ(c.predicted["gain_margin_db"], 34.7);
  EXPECT_EQ(c.predicted["notch_depth_db"], json::array({-20.0}));
  // f_r = f_s / N = 10000 / 95.238 = 105.0001050...; w_1 = 2 pi / N.
  EXPECT_NEAR(c.reference_hz(), 105.000105000105, 1e-9);
  EXPECT_DOUBLE_EQ(c.Omega(1), 2 * M_PI / 95.238);
  EXPECT_DOUBLE_EQ(c.Omega(3), 3 * 2 * M_PI / 95.238);
  // Defaults of the optional "simulation" object (afc/config.h).
  EXPECT_EQ(c.simulation.amplitude, 1.0);
  EXPECT_EQ(c.simulation.seconds, 1.0);
  EXPECT_FALSE(c.simulation.steady_from_s.has_value());
  EXPECT_EQ(c.Validate(), "");
}

TEST(AfcConfigTest, SchemeDefaultsFromTheNumberOfHarmonics) {
  json j = Minimal();
  EXPECT_EQ(AfcConfigFromJson(j).scheme, Scheme::kAfc);  // one harmonic: Fig. 5
  j["harmonics"].push_back({{"index", 2}, {"gamma", 0.001}});
  const AfcConfig c = AfcConfigFromJson(j);
  EXPECT_EQ(c.scheme, Scheme::kHrs);       // n harmonics: eqs. (16)-(18)
  EXPECT_EQ(c.harmonics[1].phi_rad, 0.0);  // phi_rad is optional, 0 by default
  j["scheme"] = "model-based";
  EXPECT_EQ(AfcConfigFromJson(j).scheme, Scheme::kModelBased);
}

TEST(AfcConfigTest, RoundTripThroughToJsonIsExact) {
  json j = json::parse(kContractExample);
  j["harmonics"] = json::parse(R"([{"index": 1, "gamma": -0.001, "phi_rad": 0.4},
                                   {"index": 3, "gamma": 0.0005, "phi_rad": -0.1},
                                   {"index": 2, "gamma": 1e-5, "phi_rad": -0.8}])");
  j["simulation"] = json::parse(R"({"amplitude": 1.2, "seconds": 3.5,
      "amplitude_steps": [{"t_s": 2.0, "amplitude": 0.8}, {"t_s": 0.347, "amplitude": 0.95}],
      "frequency_steps": [{"t_s": 5.0, "reference_hz": 135.0}],
      "disturbance": [{"index": 2, "amplitude": 0.1, "phase_rad": 0.3}, {"index": 3, "amplitude": 0.05}],
      "noise_std": 0.01, "seed": 12345, "steady_window_s": [1.5, 3.0]})");
  const AfcConfig a = AfcConfigFromJson(j, "a.json");
  // The steps come back sorted by time.
  ASSERT_EQ(a.simulation.amplitude_steps.size(), 2u);
  EXPECT_EQ(a.simulation.amplitude_steps[0].t_s, 0.347);
  EXPECT_EQ(a.simulation.amplitude_steps[1].amplitude, 0.8);

  // Through the file form: text, bytes and back.
  TempDir dir;
  afc::WriteAfcConfig(a, dir.File("a.json"));
  const AfcConfig b = afc::ReadAfcConfig(dir.File("a.json"));
  const AfcConfig c = AfcConfigFromJson(afc::ToJson(a), "b.json");
  for (const AfcConfig* x : {&b, &c}) {
    EXPECT_EQ(afc::ToJson(*x), afc::ToJson(a));
    EXPECT_EQ(x->sample_rate_hz, a.sample_rate_hz);
    EXPECT_EQ(x->samples_per_cycle, a.samples_per_cycle);  // bit for bit
    EXPECT_EQ(x->scheme, a.scheme);
    ASSERT_EQ(x->harmonics.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(x->harmonics[i].index, a.harmonics[i].index);
      EXPECT_EQ(x->harmonics[i].gamma, a.harmonics[i].gamma);
      EXPECT_EQ(x->harmonics[i].phi_rad, a.harmonics[i].phi_rad);
    }
    ASSERT_TRUE(x->u_limit.has_value());
    EXPECT_EQ(*x->u_limit, 1.0);
    EXPECT_EQ(x->predicted, a.predicted);
    const afc::Simulation &s = x->simulation, &t = a.simulation;
    EXPECT_EQ(s.amplitude, t.amplitude);
    EXPECT_EQ(s.seconds, t.seconds);
    ASSERT_EQ(s.amplitude_steps.size(), 2u);
    ASSERT_EQ(s.frequency_steps.size(), 1u);
    EXPECT_EQ(s.frequency_steps[0].reference_hz, 135.0);
    ASSERT_EQ(s.disturbance.size(), 2u);
    EXPECT_EQ(s.disturbance[1].phase_rad, 0.0);
    EXPECT_EQ(s.noise_std, 0.01);
    EXPECT_EQ(s.seed, 12345u);
    ASSERT_TRUE(s.steady_from_s.has_value() && s.steady_to_s.has_value());
    EXPECT_EQ(*s.steady_from_s, *t.steady_from_s);
    EXPECT_EQ(*s.steady_to_s, 3.0);
  }
  // No u_limit and no predictions survive the round trip as such.
  json k = Minimal();
  const AfcConfig m = AfcConfigFromJson(k);
  const json mj = afc::ToJson(m);
  EXPECT_TRUE(mj["u_limit"].is_null());
  EXPECT_FALSE(mj.contains("predicted"));
  EXPECT_FALSE(AfcConfigFromJson(mj).u_limit.has_value());
}

TEST(AfcConfigTest, ReferenceHzAloneGivesNFromTheSampleRate) {
  json j = Minimal();
  j.erase("samples_per_cycle");
  j["reference_hz"] = 105.0;
  const AfcConfig c = AfcConfigFromJson(j);
  EXPECT_EQ(c.samples_per_cycle, 10000.0 / 105.0);  // N = f_s / f_r, real (95.238095...)
  EXPECT_DOUBLE_EQ(c.reference_hz(), 105.0);
  j["reference_hz"] = 135.0;
  j["sample_rate_hz"] = 8000.0;
  EXPECT_EQ(AfcConfigFromJson(j).samples_per_cycle, 8000.0 / 135.0);
  // A null samples_per_cycle is the same as none.
  j["samples_per_cycle"] = nullptr;
  EXPECT_EQ(AfcConfigFromJson(j).samples_per_cycle, 8000.0 / 135.0);
}

TEST(AfcConfigTest, ReferenceHzAndSamplesPerCycleMustAgree) {
  json j = Minimal();
  j["reference_hz"] = 105.0;
  // 10000 / 95.238 = 105.000105 Hz: 1.0e-6 relative to 105, within 1e-4. Accepted, N kept.
  j["samples_per_cycle"] = 95.238;
  EXPECT_EQ(AfcConfigFromJson(j).samples_per_cycle, 95.238);
  // 10000 / 90 = 111.1 Hz against 105: 5.8 % apart.
  j["samples_per_cycle"] = 90.0;
  ExpectError(j, "disagree");
  EXPECT_NE(ErrorOf(j).find("reference_hz"), std::string::npos);
  // The bound is 1e-4 relative: 10000 / 95.2 = 105.042 Hz (4.0e-4 apart) fails too.
  j["samples_per_cycle"] = 95.2;
  ExpectError(j, "disagree");
}

TEST(AfcConfigTest, HighestHarmonicBelowNyquistIsAccepted) {
  // N = 7: harmonic i is at i / 7 cycles per sample; i = 3 is 0.43 < 1/2.
  json j = Minimal();
  j["samples_per_cycle"] = 7.0;
  j["harmonics"] = json::parse(R"([{"index": 3, "gamma": 0.001}])");
  EXPECT_EQ(AfcConfigFromJson(j).harmonics[0].index, 3);
}

TEST(AfcConfigTest, ReadAfcConfigReadsAFile) {
  TempDir dir;
  WriteText(dir.File("c.json"), kContractExample);
  const AfcConfig c = afc::ReadAfcConfig(dir.File("c.json"));
  EXPECT_EQ(c.harmonics[0].gamma, -0.001);
  EXPECT_THROW(afc::ReadAfcConfig(dir.File("missing.json")), InputError);
}

// ---------------------------------------------------------------------------------------------
// Bad inputs: each an InputError naming the problem.

TEST(AfcConfigErrorTest, NotAnObject) {
  ExpectError(json::array({1, 2}), "must be a JSON object");
  ExpectError(json(3.5), "must be a JSON object");
}

TEST(AfcConfigErrorTest, WrongOrMissingFormat) {
  ExpectErrorsWith("format",
                   {{"flapkit.statespace/1",
                     "\"format\" is \"flapkit.statespace/1\", expected \"flapkit.afc/1\""},
                    {1, "expected \"flapkit.afc/1\""}});
  json j = Minimal();
  j.erase("format");
  ExpectError(j, "\"format\" is missing");
}

TEST(AfcConfigErrorTest, MissingSampleRate) {
  json j = Minimal();
  j.erase("sample_rate_hz");
  ExpectError(j, "missing key \"sample_rate_hz\"");
  j["sample_rate_hz"] = "10k";
  ExpectError(j, "\"sample_rate_hz\" is \"10k\", expected a number");
}

TEST(AfcConfigErrorTest, NonPositiveSampleRate) {
  ExpectErrorsWith("sample_rate_hz",
                   {{0, "\"sample_rate_hz\" is 0, it must be positive"},
                    {-10000, "\"sample_rate_hz\" is -10000, it must be positive"}});
}

TEST(AfcConfigErrorTest, NeitherReferenceNorSamplesPerCycle) {
  json j = Minimal();
  j.erase("samples_per_cycle");
  ExpectError(j, "give \"reference_hz\"");
  j["reference_hz"] = -105;
  ExpectError(j, "\"reference_hz\" is -105, it must be positive");
}

TEST(AfcConfigErrorTest, NoHarmonics) {
  json j = Minimal();
  j["harmonics"] = json::array();
  ExpectError(j, "no harmonics");
  j.erase("harmonics");
  ExpectError(j, "missing key \"harmonics\"");
  j["harmonics"] = json::object();
  ExpectError(j, "\"harmonics\" must be a JSON array");
}

TEST(AfcConfigErrorTest, DuplicatedIndex) {
  json j = Minimal();
  j["harmonics"].push_back({{"index", 1}, {"gamma", 0.002}});
  ExpectError(j, "harmonic index 1 is given twice");
}

TEST(AfcConfigErrorTest, IndexZeroNegativeOrNotWhole) {
  json j = Minimal();
  j["harmonics"][0]["index"] = 0;
  ExpectError(j, "harmonic index 0 is not positive");
  j["harmonics"][0]["index"] = -2;
  ExpectError(j, "harmonic index -2 is not positive");
  j["harmonics"][0]["index"] = 1.5;
  ExpectError(j, "\"harmonics[0].index\" is 1.5, expected a whole number");
  j["harmonics"][0].erase("index");
  ExpectError(j, "missing key \"harmonics[0].index\"");
}

TEST(AfcConfigErrorTest, SamplesPerCycleAtMostTwo) {
  // 2: f_r = f_s / 2, the reference at Nyquist.
  ExpectErrorsWith("samples_per_cycle", {{2.0, "it must be above 2"},
                                         {1.5, "\"samples_per_cycle\" is 1.5, it must be above 2"},
                                         {-95.238, "it must be above 2"}});
}

TEST(AfcConfigErrorTest, HarmonicAtOrAboveNyquist) {
  // N = 7, i = 4: 4 / 7 = 0.571 cycles per sample > 1/2 (4 f_r = 5714 Hz > 5000 Hz).
  json j = Minimal();
  j["samples_per_cycle"] = 7.0;
  j["harmonics"] = json::parse(R"([{"index": 1, "gamma": 0.001}, {"index": 4, "gamma": 0.001}])");
  ExpectError(j, "harmonic 4 is at 5714.");
  ExpectError(j, "at or above Nyquist (5000 Hz)");
  // N = 8, i = 4: exactly at Nyquist, also rejected.
  j["samples_per_cycle"] = 8.0;
  ExpectError(j, "harmonic 4 is at 5000 Hz, at or above Nyquist");
}

TEST(AfcConfigErrorTest, NonFiniteGamma) {
  // JSON has no NaN or infinity. 1e999 overflows a double: sysid::ParseJson rejects it.
  const std::string huge = R"({"format": "flapkit.afc/1", "sample_rate_hz": 10000,
      "samples_per_cycle": 95.238, "harmonics": [{"index": 1, "gamma": 1e999}]})";
  const std::string msg = ErrorOfText(huge);
  EXPECT_NE(msg.find("invalid JSON"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1e999"), std::string::npos) << msg;
  // A string "nan" is not a number.
  json j = Minimal();
  j["harmonics"][0]["gamma"] = "nan";
  ExpectError(j, "\"harmonics[0].gamma\" is \"nan\", expected a number");
  j["harmonics"][0]["gamma"] = nullptr;
  ExpectError(j, "\"harmonics[0].gamma\" is null, expected a number");
  // A json value holding a non-finite double (built in code, never from text) is caught too.
  j["harmonics"][0]["gamma"] = std::numeric_limits<double>::infinity();
  ExpectError(j, "\"harmonics[0].gamma\" is not finite");
  j["harmonics"][0]["gamma"] = 0.001;
  j["harmonics"][0]["phi_rad"] = std::numeric_limits<double>::quiet_NaN();
  ExpectError(j, "\"harmonics[0].phi_rad\" is not finite");
  j["harmonics"][0].erase("gamma");
  ExpectError(j, "missing key \"harmonics[0].gamma\"");
}

TEST(AfcConfigErrorTest, AfcSchemeWithTwoHarmonics) {
  json j = Minimal();
  j["scheme"] = "afc";
  j["harmonics"].push_back({{"index", 2}, {"gamma", 0.001}});
  ExpectError(j, "scheme \"afc\" has one harmonic (Fig. 5); use \"hrs\" for 2");
}

TEST(AfcConfigErrorTest, UnknownScheme) {
  ExpectErrorsWith("scheme",
                   {{"lms", "\"scheme\" is \"lms\", expected \"afc\", \"hrs\" or \"model-based\""},
                    {2, "\"scheme\" must be a string"}});
}

TEST(AfcConfigErrorTest, UnknownKey) {
  json j = Minimal();
  j["harmonics"][0].erase("gamma");
  j["harmonics"][0]["gama"] = 0.001;  // a typo
  ExpectError(j, "unknown key \"gama\" in \"harmonics[0]\" (known keys: index, gamma, phi_rad)");
  json k = Minimal();
  k["sample_rate"] = 10000;
  ExpectError(k, "unknown key \"sample_rate\" in \"(top level)\"");
  json s = Minimal();
  s["simulation"] = {{"second", 2.0}};
  ExpectError(s, "unknown key \"second\" in \"simulation\"");
}

TEST(AfcConfigErrorTest, NegativeSimulationSeconds) {
  ExpectErrorsWith("simulation",
                   {{json{{"seconds", -1.0}}, "the duration is -1 s, it must be positive"},
                    {json{{"seconds", 0.0}}, "the duration is 0 s, it must be positive"}});
}

TEST(AfcConfigErrorTest, NegativeAmplitude) {
  ExpectErrorsWith(
      "simulation",
      {{json{{"amplitude", -0.5}}, "the reference amplitude is -0.5, it must be >= 0"},
       {json::parse(R"({"amplitude_steps": [{"t_s": 0.3, "amplitude": -1}]})"),
        "an amplitude step sets A_r = -1, it must be >= 0"},
       {json::parse(R"({"disturbance": [{"index": 2, "amplitude": -0.1}]})"),
        "disturbance harmonic 2: amplitude must be >= 0"},
       {json::parse(R"({"amplitude_steps": [{"t_s": 0.3}]})"), "needs \"t_s\" and \"amplitude\""}});
}

TEST(AfcConfigErrorTest, NegativeStepTime) {
  ExpectErrorsWith("simulation",
                   {{json::parse(R"({"amplitude_steps": [{"t_s": -1, "amplitude": 1}]})"),
                     "an amplitude step is at t = -1 s, it must be >= 0"},
                    {json::parse(R"({"frequency_steps": [{"t_s": -0.25, "reference_hz": 120}]})"),
                     "a frequency step is at t = -0.25 s, it must be >= 0"}});
}

TEST(AfcConfigErrorTest, NonPositiveULimit) {
  ExpectErrorsWith("u_limit", {{0, "\"u_limit\" is 0, it must be positive"},
                               {-1, "\"u_limit\" is -1, it must be positive"}});
  json j = Minimal();
  j["u_limit"] = nullptr;  // null: no limit
  EXPECT_FALSE(AfcConfigFromJson(j).u_limit.has_value());
}

TEST(AfcConfigErrorTest, FrequencyStepPutsAHarmonicAboveNyquist) {
  // Harmonics 1..4; after a switch to 1300 Hz the 4th is at 5200 Hz > 5000 Hz.
  json j = Minimal();
  j["scheme"] = "hrs";
  for (int i = 2; i <= 4; ++i) j["harmonics"].push_back({{"index", i}, {"gamma", 0.0001}});
  j["simulation"] = json::parse(R"({"frequency_steps": [{"t_s": 0.5, "reference_hz": 1300}]})");
  ExpectError(j, "after the frequency step to 1300 Hz, harmonic 4 is at or above Nyquist");
  // 1249 Hz puts it at 4996 Hz: accepted.
  j["simulation"]["frequency_steps"][0]["reference_hz"] = 1249;
  EXPECT_EQ(ErrorOf(j), "");
  j["simulation"]["frequency_steps"][0]["reference_hz"] = 0;
  ExpectError(j, "a frequency step sets f_r = 0 Hz, it must be positive");
}

TEST(AfcConfigErrorTest, BadSteadyWindow) {
  json j = Minimal();
  j["simulation"] = json::parse(R"({"steady_window_s": [0.8, 0.2]})");
  ExpectError(j, "the steady-state window [0.8, 0.2] s is empty (give FROM < TO)");
  j["simulation"] = json::parse(R"({"steady_window_s": [0.5, 0.5]})");
  ExpectError(j, "is empty");
  j["simulation"] = json::parse(R"({"steady_window_s": [0.5]})");
  ExpectError(j, "\"simulation.steady_window_s\" must be [FROM, TO] in seconds");
  j["simulation"] = json::parse(R"({"steady_window_s": 0.5})");
  ExpectError(j, "\"simulation.steady_window_s\" must be a JSON array");
  j["simulation"] = json::parse(R"({"steady_window_s": [0.2, 0.8]})");
  EXPECT_EQ(ErrorOf(j), "");
}

TEST(AfcConfigErrorTest, BadSeedAndNoise) {
  json j = Minimal();
  j["simulation"] = {{"seed", -1}};
  ExpectError(j, "\"simulation.seed\" must be a whole number >= 0");
  j["simulation"] = {{"noise_std", -0.1}};
  ExpectError(j, "the noise standard deviation is -0.1, it must be >= 0");
}

// The position is that of the last character of the offending token (the one the parser has
// just read; nlohmann's own message names the same line and column).
void ExpectSyntaxErrorAt(const std::string& text, long line, long column) {
  TempDir dir;
  const std::string path = dir.File("bad.json");
  WriteText(path, text);
  try {
    afc::ReadAfcConfig(path);
    ADD_FAILURE() << "no error for " << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line);
    EXPECT_EQ(e.column(), column);
    const std::string msg = e.what();
    const std::string where = path + ":" + std::to_string(line) + ":" + std::to_string(column);
    EXPECT_EQ(msg.rfind(where + ": invalid JSON: syntax error", 0), 0u) << msg;
  }
}

TEST(AfcConfigErrorTest, SyntaxErrorReportsLineAndColumn) {
  // Line 3 lacks the comma after 95.238. The next token, the string literal "harmonics", spans
  // columns 2-12 of line 4 (one space, then 11 characters): reported at 4:12.
  ExpectSyntaxErrorAt(
      "{\"format\": \"flapkit.afc/1\",\n"
      " \"sample_rate_hz\": 10000,\n"
      " \"samples_per_cycle\": 95.238\n"
      " \"harmonics\": []}\n",
      4, 12);
  // A one-character token: the stray ']' at line 2, column 3 (two spaces before it).
  ExpectSyntaxErrorAt("{\"format\": \"flapkit.afc/1\",\n  ]}\n", 2, 3);
}

TEST(AfcConfigErrorTest, ValidateOfAConfigBuiltInCode) {
  AfcConfig c;
  c.samples_per_cycle = 95.238;
  EXPECT_NE(c.Validate().find("no harmonics"), std::string::npos);
  c.harmonics = {{1, 0.001, 0.0}};
  EXPECT_EQ(c.Validate(), "");
  c.simulation.noise_std = -1;
  EXPECT_NE(c.Validate().find("noise"), std::string::npos);
  c.simulation.noise_std = 0;
  c.simulation.disturbance = {{0, 0.1, 0.0}};
  EXPECT_NE(c.Validate().find("disturbance harmonic index 0 is not positive"), std::string::npos);
}

}  // namespace
}  // namespace config_test
}  // namespace flapkit_test
