// End-to-end tests of `flapkit bode` against the public contract (shared/design/cli.md): the
// real binary, exit codes, the one-line error form, nothing on stdout and no output file created
// or changed on error (atomic writes), the --json keys (`dc_gain_db`, `peak_hz`, `peak_db`,
// `natural_frequencies_hz`) and the CSV columns `hz,magnitude_db,phase_deg,re,im` at round-trip
// precision, checked against the model itself (the seed paper's Appendix plant).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sysid/frequency_response.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace bode_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Splits a CSV line at commas and parses each cell.
std::vector<double> Cells(const std::string& line) {
  std::vector<double> v;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
  return v;
}

class BodeCliTest : public TempDirTest {
 protected:
  // The Appendix plant as a model file.
  std::string AppendixModel() const {
    const std::string path = File("plant.json");
    sysid::WriteStateSpace(AppendixPlant(), path);
    return path;
  }

  // `flapkit bode ARGS --csv OUT` for bad input, three ways: (a) OUT in an empty folder: nothing
  // may appear there; (b) OUT exists: it stays byte-for-byte the same; (c) as (a) with --json.
  void ExpectBadInput(const std::string& args, const std::string& prefix,
                      const std::vector<std::string>& words) {
    ExpectBadInputThreeWays({"bode", args, "--csv", File("out"), "r.csv",
                             "hz,magnitude_db,phase_deg,re,im\n1,2,3,4,5\n"},
                            prefix, words);
  }

  json BodeJson(const std::string& args) {
    return QuietJsonOutput(RunFlapkit("bode " + args + " --json"));
  }
};

// A model file with one key replaced (`value` is raw JSON text).
std::string PlantJsonWith(const std::string& key, const std::string& value) {
  json j = sysid::ToJson(AppendixPlant());
  j[key] = json::parse(value);
  return j.dump();
}

// ---------------------------------------------------------------------------------------------
// Success paths.

TEST_F(BodeCliTest, CsvHeaderAndRowsMatchTheModel) {
  const std::string model = AppendixModel();
  const std::string csv = File("r.csv");
  const CommandResult r = RunFlapkit("bode " + Quote(model) + " --csv " + Quote(csv));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "") << Show(r);
  EXPECT_NE(r.out.find("wrote " + csv), std::string::npos) << Show(r);
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"plant.json", "r.csv"}));

  const std::vector<std::string> lines = SplitLines(ReadBytes(csv));
  ASSERT_EQ(lines.size(), 1001u);  // header + the default 1000 points
  EXPECT_EQ(lines[0], "hz,magnitude_db,phase_deg,re,im");
  // Default grid: fs/10000 = 1 Hz to Nyquist, log-spaced, numbers at round-trip precision.
  const std::vector<double> grid = sysid::LogGrid(1.0, 5000.0, 1000);
  const sysid::StateSpace plant = AppendixPlant();
  double previous_phase = 0;
  for (size_t k = 0; k < grid.size(); ++k) {
    const std::vector<double> v = Cells(lines[k + 1]);
    ASSERT_EQ(v.size(), 5u) << lines[k + 1];
    EXPECT_EQ(v[0], grid[k]) << "row " << k;  // bit for bit
    const std::complex<double> g = plant.Evaluate(grid[k]);
    EXPECT_NEAR(v[3], g.real(), 1e-12 * std::abs(g)) << "row " << k;
    EXPECT_NEAR(v[4], g.imag(), 1e-12 * std::abs(g)) << "row " << k;
    EXPECT_NEAR(v[1], 20 * std::log10(std::abs(g)), 1e-11) << "row " << k;
    const double turns = (v[2] - std::arg(g) * 180 / M_PI) / 360.0;
    EXPECT_NEAR(turns, std::round(turns), 1e-12) << "row " << k;
    if (k > 0) {
      EXPECT_LE(std::abs(v[2] - previous_phase), 180.0) << "phase not unwrapped at row " << k;
    }
    previous_phase = v[2];
  }
  EXPECT_EQ(Cells(lines[1])[0], 1.0);
  EXPECT_EQ(Cells(lines.back())[0], 5000.0);
}

TEST_F(BodeCliTest, CustomGrid) {
  const std::string model = AppendixModel();
  const std::string csv = File("r.csv");
  const CommandResult r =
      RunFlapkit("bode " + Quote(model) + " --from 10 --to 1000 --points 7 --csv " + Quote(csv));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const std::vector<std::string> lines = SplitLines(ReadBytes(csv));
  ASSERT_EQ(lines.size(), 8u);
  const std::vector<double> grid = sysid::LogGrid(10.0, 1000.0, 7);
  for (size_t k = 0; k < grid.size(); ++k) EXPECT_EQ(Cells(lines[k + 1])[0], grid[k]);
  // --to exactly at Nyquist is allowed.
  const CommandResult nyq =
      RunFlapkit("bode " + Quote(model) + " --to 5000 --points 2 --csv " + Quote(csv));
  ASSERT_EQ(nyq.exit_code, 0) << Show(nyq);
  EXPECT_EQ(Cells(SplitLines(ReadBytes(csv)).back())[0], 5000.0);
}

TEST_F(BodeCliTest, JsonHasTheContractKeys) {
  const json j = BodeJson(Quote(AppendixModel()));
  for (const char* key : {"dc_gain_db", "peak_hz", "peak_db", "natural_frequencies_hz",
                          "damping_ratios", "modes", "stable", "max_pole_radius", "order"}) {
    EXPECT_TRUE(j.contains(key)) << key << " missing in " << j.dump();
  }
  EXPECT_NEAR(j.at("peak_hz").get<double>(), 117.4, 0.1);  // paper_facts.md
  EXPECT_NEAR(j.at("dc_gain_db").get<double>(), 0.0, 0.05);
  ASSERT_EQ(j.at("natural_frequencies_hz").size(), 1u);
  EXPECT_NEAR(j.at("natural_frequencies_hz")[0].get<double>(), 747.28, 0.01);
  EXPECT_NEAR(j.at("damping_ratios")[0].get<double>(), 0.0879, 1e-4);
  ASSERT_EQ(j.at("modes").size(), 2u);  // every pole pair, with lightly_damped flags
  EXPECT_EQ(j.at("modes")[0].at("lightly_damped"), false);
  EXPECT_EQ(j.at("modes")[1].at("lightly_damped"), true);
  EXPECT_EQ(j.at("order"), 4);
  EXPECT_EQ(j.at("stable"), true);
  EXPECT_EQ(j.at("csv"), nullptr);
  EXPECT_EQ(j.at("from_hz").get<double>(), 1.0);
  EXPECT_EQ(j.at("to_hz").get<double>(), 5000.0);
  EXPECT_EQ(j.at("points"), 1000);
  EXPECT_EQ(ListFolder(dir_.path()), std::vector<std::string>{"plant.json"});
  // A lower threshold drops the 747 Hz pair (zeta 0.088).
  const json k = BodeJson(Quote(File("plant.json")) + " --damping-threshold 0.05");
  EXPECT_EQ(k.at("natural_frequencies_hz").size(), 0u);
}

TEST_F(BodeCliTest, NormalizeDc) {
  const std::string model = AppendixModel();
  const json j = BodeJson(Quote(model) + " --normalize-dc");
  EXPECT_NEAR(j.at("dc_gain_db").get<double>(), 0.0, 1e-12);
  EXPECT_EQ(j.at("normalized_dc"), true);
  EXPECT_NEAR(j.at("dc_normalization_factor").get<double>(), 1.0 / AppendixPlant().DcGain(), 1e-15);
  const CommandResult text = RunFlapkit("bode " + Quote(model) + " --normalize-dc");
  ASSERT_EQ(text.exit_code, 0) << Show(text);
  EXPECT_NE(text.out.find("normalized to 0 dB DC gain"), std::string::npos) << Show(text);
}

// `identify --normalize-dc` (the paper's "each normalized to 0 dB DC gain"), then bode.
TEST_F(BodeCliTest, IdentifyNormalizeDcThenBode) {
  const std::string data = SourcePath("data/ident.csv");
  const std::string model = File("m.json");
  const CommandResult r =
      RunFlapkit("identify " + Quote(data) + " --order 4 --normalize-dc -o " + Quote(model));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(r.out.find("normalized to 0 dB DC gain"), std::string::npos) << Show(r);
  const sysid::StateSpace m = sysid::ReadStateSpace(model);
  EXPECT_NEAR(m.DcGain(), 1.0, 1e-14);
  ASSERT_TRUE(m.provenance.contains("dc_normalization_factor")) << m.provenance.dump();
  const double before = m.provenance.at("dc_gain_before_normalization").get<double>();
  EXPECT_NEAR(m.provenance.at("dc_normalization_factor").get<double>() * before, 1.0, 1e-14);
  EXPECT_NEAR(BodeJson(Quote(model)).at("dc_gain_db").get<double>(), 0.0, 1e-12);

  const CommandResult j =
      RunFlapkit("identify " + Quote(data) + " --order 4 --normalize-dc --json");
  ASSERT_EQ(j.exit_code, 0) << Show(j);
  const json out = json::parse(j.out);
  EXPECT_EQ(out.at("normalized_dc"), true);
  EXPECT_NEAR(out.at("dc_normalization_factor").get<double>() * before, 1.0, 1e-12);
}

TEST_F(BodeCliTest, TextSummary) {
  const CommandResult r = RunFlapkit("bode " + Quote(AppendixModel()));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "");
  for (const char* w : {"DC gain:", "peak:", "117.4", "747.28", "lightly damped"}) {
    EXPECT_NE(r.out.find(w), std::string::npos) << w << "\n" << Show(r);
  }
}

TEST_F(BodeCliTest, IntegratorHasNoDcGain) {
  // y(k+1) = 0.5 y(k) ... plus an integrator: G = 1/(z - 1) + 1/(z - 0.5).
  const std::string model =
      Write("integ.json",
            R"({"format": "flapkit.statespace/1", "sample_rate_hz": 100, "A": [[1, 0], [0, 0.5]],
          "B": [[1], [1]], "C": [[1, 1]], "D": [[0]]})");
  const CommandResult r = RunFlapkit("bode " + Quote(model) + " --json");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("dc_gain_db"), nullptr);
  EXPECT_NE(j.at("dc_gain_note").get<std::string>().find("pole at z = 1"), std::string::npos);
  EXPECT_EQ(j.at("stable"), false);
  EXPECT_NE(r.err.find("warning"), std::string::npos) << "the instability is a warning";
  const CommandResult t = RunFlapkit("bode " + Quote(model));
  EXPECT_NE(t.out.find("DC gain: undefined"), std::string::npos) << Show(t);
}

TEST_F(BodeCliTest, Help) {
  const CommandResult overview = RunFlapkit("help");
  EXPECT_NE(overview.out.find("bode"), std::string::npos) << Show(overview);
  const CommandResult help = RunFlapkit("help bode");
  EXPECT_EQ(help.exit_code, 0) << Show(help);
  for (const char* flag : {"--from", "--to", "--points", "--csv", "--normalize-dc", "--json"}) {
    EXPECT_NE(help.out.find(flag), std::string::npos) << flag << "\n" << Show(help);
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, one line, nothing written.

TEST_F(BodeCliTest, BadFrom) {
  const std::string m = Quote(AppendixModel());
  ExpectBadInput(m + " --from 0", "--from is 0 Hz", {"positive"});
  ExpectBadInput(m + " --from -5", "--from is -5 Hz", {"positive"});
  ExpectBadInput(m + " --from abc", "--from is 'abc'", {"Hz"});
  ExpectBadInput(m + " --from nan", "--from is 'nan'", {"Hz"});
}

TEST_F(BodeCliTest, ToAboveNyquist) {
  const std::string m = AppendixModel();
  ExpectBadInput(Quote(m) + " --to 5000.5", "--to is 5000.5 Hz", {"Nyquist", "5000 Hz", m});
  ExpectBadInput(Quote(m) + " --to 0", "--to is 0 Hz", {"positive"});
}

TEST_F(BodeCliTest, FromNotBelowTo) {
  const std::string m = Quote(AppendixModel());
  ExpectBadInput(m + " --from 100 --to 50", "--from (100 Hz) must be below --to (50 Hz)", {});
  ExpectBadInput(m + " --from 100 --to 100", "--from (100 Hz) must be below --to", {});
  ExpectBadInput(m + " --to 0.5", "--from (1 Hz, the default) must be below --to (0.5 Hz)", {});
  ExpectBadInput(m + " --from 5000", "--from (5000 Hz) must be below --to", {"Nyquist"});
}

TEST_F(BodeCliTest, BadPoints) {
  const std::string m = Quote(AppendixModel());
  for (const std::string p :
       {"1", "0", "-3", "10000001", "abc", "2.5", "1e3", "99999999999999999999"}) {
    SCOPED_TRACE("--points " + p);
    ExpectBadInput(m + " --points " + Quote(p), "--points is '" + p + "'", {"2 to 10000000"});
  }
}

TEST_F(BodeCliTest, BadModelFiles) {
  const std::string not_json = Write("a.json", "this is not JSON\n");
  ExpectBadInput(Quote(not_json), not_json + ":1:", {"invalid JSON"});
  const std::string truncated = Write("b.json", "{\"format\": \"flapkit.statespace/1\",\n");
  ExpectBadInput(Quote(truncated), truncated + ":", {"invalid JSON"});
  json j = sysid::ToJson(AppendixPlant());
  j.erase("A");
  const std::string missing = Write("c.json", j.dump());
  ExpectBadInput(Quote(missing), missing + ": ", {"missing key \"A\""});
  const std::string dims = Write("d.json", PlantJsonWith("B", "[[1], [2], [3]]"));
  ExpectBadInput(Quote(dims), dims + ": ", {"\"B\" is 3 x 1", "4 x 1"});
  const std::string nonsquare = Write("e.json", PlantJsonWith("A", "[[1, 2], [3, 4], [5, 6]]"));
  ExpectBadInput(Quote(nonsquare), nonsquare + ": ", {"square"});
  const std::string inf = Write("f.json", PlantJsonWith("D", "[[7]]"));
  {
    std::string text = ReadBytes(inf);
    text.replace(text.find("\"D\":[[7]]"), 9, "\"D\":[[1e999]]");
    WriteText(inf, text);
  }
  ExpectBadInput(Quote(inf), inf + ": ", {"invalid JSON", "finite"});
  const std::string text_entry = Write("g.json", PlantJsonWith("C", "[[1, \"x\", 3, 4]]"));
  ExpectBadInput(Quote(text_entry), text_entry + ": ", {"\"C\"[0][1]", "not a number"});
  for (const std::string rate : {"0", "-10000"}) {
    const std::string bad_fs = Write("h.json", PlantJsonWith("sample_rate_hz", rate));
    ExpectBadInput(Quote(bad_fs), bad_fs + ": ", {"\"sample_rate_hz\" is " + rate, "positive"});
  }
  const std::string no_format = Write("i.json", PlantJsonWith("format", "\"flapkit.afc/1\""));
  ExpectBadInput(Quote(no_format), no_format + ": ", {"\"format\"", "flapkit.statespace/1"});
  const std::string missing_file = File("no_such.json");
  ExpectBadInput(Quote(missing_file), missing_file + ": ", {"cannot read"});
}

TEST_F(BodeCliTest, NormalizeDcRejectsZeroDcGain) {
  // G = 1 - z^-1: G(1) = 0.
  const std::string model =
      Write("diff.json", R"({"format": "flapkit.statespace/1", "sample_rate_hz": 100, "A": [[0]],
                       "B": [[1]], "C": [[-1]], "D": [[1]]})");
  ExpectBadInput(Quote(model) + " --normalize-dc",
                 model + ": --normalize-dc: ", {"DC gain G(1) is 0", "zero at z = 1"});
  // Without the flag the model is fine: the DC gain is reported as undefined.
  const json j = BodeJson(Quote(model));
  EXPECT_EQ(j.at("dc_gain_db"), nullptr);
  EXPECT_EQ(j.at("dc_gain"), 0.0);
}

TEST_F(BodeCliTest, BadDampingThreshold) {
  const std::string m = Quote(AppendixModel());
  ExpectBadInput(m + " --damping-threshold 0", "--damping-threshold: ", {"(0, 1]"});
  ExpectBadInput(m + " --damping-threshold 1.5", "--damping-threshold: ", {"(0, 1]"});
}

TEST_F(BodeCliTest, UnwritableCsv) {
  const std::string m = Quote(AppendixModel());
  {
    const CommandResult r = RunFlapkit("bode " + m + " --csv /nonexistent/dir/r.csv");
    ExpectOneLineError(r, "/nonexistent/dir/r.csv: ", {"does not exist"});
    EXPECT_FALSE(fs::exists("/nonexistent"));
  }
  {
    const std::string folder = File("folder.csv");
    fs::create_directory(folder);
    const CommandResult r = RunFlapkit("bode " + m + " --csv " + Quote(folder));
    ExpectOneLineError(r, folder + ": ", {"folder"});
    EXPECT_EQ(ListFolder(folder), std::vector<std::string>{});
  }
  if (::geteuid() != 0) {
    const std::string ro = File("readonly");
    fs::create_directory(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    const CommandResult r = RunFlapkit("bode " + m + " --csv " + Quote(ro + "/r.csv"));
    fs::permissions(ro, fs::perms::owner_all);
    ExpectOneLineError(r, ro + "/r.csv: ", {"not writable"});
    EXPECT_EQ(ListFolder(ro), std::vector<std::string>{});
  }
}

TEST_F(BodeCliTest, UnknownFlagAndBadPlotName) {
  // --plot exists since issue 7 (tests/apps/plot_cli_test.cc); a name that is not .svg or .png
  // is bad input.
  const std::string m = Quote(AppendixModel());
  ExpectBadInput(m + " --plot r.txt", "--plot", {"must end in .svg or .png"});
  ExpectBadInput(m + " --bogus", "", {"--bogus"});
  const CommandResult r = RunFlapkit("bode");
  ExpectOneLineError(r, "", {"model"});
}

}  // namespace
}  // namespace bode_cli_test
}  // namespace flapkit_test
