// Tests of the C99 controller header (afc/controller_header.h) against its contract, read back
// from the text here: every macro and initializer holds the config's numbers to the last bit
// (%.17g round-trips a double), the oscillator coefficients are cos/sin of w_i = 2 pi i / N
// evaluated here, the symbols carry the prefix (macros upper-cased), and bad prefixes or too
// many harmonics are refused with a message. That the header compiles as strict C99 with
// afc_rt.h and runs like the library's afc_rt: tests/afc/afc_rt_test.cc.
#include "afc/controller_header.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "afc/config.h"

namespace flapkit_test {
namespace controller_header_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

afc::AfcConfig Design() {
  afc::AfcConfig c;
  c.sample_rate_hz = 10000;
  c.samples_per_cycle = 95.238;
  c.scheme = afc::Scheme::kHrs;
  c.harmonics = {{1, 0.0056522, -2.0545}, {2, -0.011353, 2.6684}, {5, 1e-7, 0.0}};
  c.u_limit = 0.75;
  return c;
}

// The line that starts with `start` (a test failure and "" when there is none).
std::string LineStartingWith(const std::string& text, const std::string& start) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.compare(0, start.size(), start) == 0) return line;
  }
  ADD_FAILURE() << "no line starts with \"" << start << "\" in\n" << text;
  return "";
}

// The numbers of a brace list "{a, b, c}" (strtod: the C parser's reading of each constant).
std::vector<double> ListAfter(const std::string& line) {
  std::vector<double> v;
  const size_t open = line.find('{'), close = line.find('}');
  if (open == std::string::npos || close == std::string::npos) {
    ADD_FAILURE() << "no {...} list in: " << line;
    return v;
  }
  std::istringstream in(line.substr(open + 1, close - open - 1));
  for (std::string item; std::getline(in, item, ',');)
    v.push_back(std::strtod(item.c_str(), nullptr));
  return v;
}

double MacroValue(const std::string& text, const std::string& name) {
  const std::string line = LineStartingWith(text, "#define " + name + " ");
  return std::strtod(line.c_str() + 9 + name.size(), nullptr);
}

TEST(ControllerHeader, MacrosHoldTheConfigsNumbersExactly) {
  const afc::AfcConfig c = Design();
  const std::string text = afc::ControllerHeader(c, "wing_afc", "made by a test");
  EXPECT_EQ(text.compare(0, 17, "/* made by a test"), 0) << text;
  EXPECT_NE(text.find("#ifndef WING_AFC_H_\n#define WING_AFC_H_\n"), std::string::npos);
  EXPECT_NE(text.find("#include \"afc_rt.h\""), std::string::npos);
  EXPECT_NE(text.find("static const afc_rt_params wing_afc_params = {"), std::string::npos);
  EXPECT_EQ(MacroValue(text, "WING_AFC_SAMPLE_RATE_HZ"), 10000.0);
  EXPECT_EQ(MacroValue(text, "WING_AFC_SAMPLES_PER_CYCLE"), 95.238);
  EXPECT_EQ(MacroValue(text, "WING_AFC_REFERENCE_HZ"), 10000.0 / 95.238);
  EXPECT_EQ(MacroValue(text, "WING_AFC_HARMONICS"), 3.0);
  EXPECT_EQ(MacroValue(text, "WING_AFC_U_LIMIT"), 0.75);
  // A C floating constant needs a '.' or an exponent: 10000 is written 10000.0.
  EXPECT_NE(text.find("#define WING_AFC_SAMPLE_RATE_HZ 10000.0\n"), std::string::npos) << text;

  const std::vector<double> phi = ListAfter(LineStartingWith(text, "#define WING_AFC_PHI_RAD "));
  const std::vector<double> cw = ListAfter(LineStartingWith(text, "#define WING_AFC_COS_W "));
  const std::vector<double> sw = ListAfter(LineStartingWith(text, "#define WING_AFC_SIN_W "));
  ASSERT_EQ(phi.size(), 3u);
  ASSERT_EQ(cw.size(), 3u);
  ASSERT_EQ(sw.size(), 3u);
  for (size_t i = 0; i < c.harmonics.size(); ++i) {
    const double w = 2 * M_PI * c.harmonics[i].index / c.samples_per_cycle;  // w_i = 2 pi i / N
    EXPECT_EQ(phi[i], c.harmonics[i].phi_rad) << i;
    EXPECT_EQ(cw[i], std::cos(w)) << i;
    EXPECT_EQ(sw[i], std::sin(w)) << i;
  }
  // The initializer, one line each: harmonics, N, u_limit; the indices; gamma; cos(phi);
  // sin(phi).
  const std::string open = "static const afc_rt_params wing_afc_params = {\n";
  std::istringstream lines(text.substr(text.find(open) + open.size()));
  std::string head_line, index_line, gamma_line, cphi_line, sphi_line;
  std::getline(lines, head_line);
  std::getline(lines, index_line);
  std::getline(lines, gamma_line);
  std::getline(lines, cphi_line);
  std::getline(lines, sphi_line);
  const std::vector<double> head = ListAfter("{" + head_line + "}");
  ASSERT_EQ(head.size(), 3u) << head_line;  // "3, N, u_limit,"
  EXPECT_EQ(head[0], 3.0);
  EXPECT_EQ(head[1], c.samples_per_cycle);
  EXPECT_EQ(head[2], 0.75);
  EXPECT_EQ(index_line, "    {1, 2, 5},");
  const std::vector<double> gamma = ListAfter(gamma_line), cphi = ListAfter(cphi_line),
                            sphi = ListAfter(sphi_line);
  ASSERT_EQ(gamma.size(), 3u);
  ASSERT_EQ(cphi.size(), 3u);
  ASSERT_EQ(sphi.size(), 3u);
  for (size_t i = 0; i < c.harmonics.size(); ++i) {
    EXPECT_EQ(gamma[i], c.harmonics[i].gamma) << i;
    EXPECT_EQ(cphi[i], std::cos(c.harmonics[i].phi_rad)) << i;
    EXPECT_EQ(sphi[i], std::sin(c.harmonics[i].phi_rad)) << i;
  }
}

TEST(ControllerHeader, NoLimitIsWrittenAsZeroWithAComment) {
  afc::AfcConfig c = Design();
  c.u_limit.reset();
  const std::string text = afc::ControllerHeader(c, "x", "");
  EXPECT_NE(text.find("#define X_U_LIMIT 0.0 /* no limit */\n"), std::string::npos) << text;
}

TEST(ControllerHeader, RejectsBadPrefix) {
  EXPECT_THROW(afc::ControllerHeader(Design(), "9lives", ""), std::invalid_argument);
  EXPECT_THROW(afc::ControllerHeader(Design(), "a-b", ""), std::invalid_argument);
  try {
    afc::ControllerHeader(Design(), "", "");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "\"\" is not a C identifier");
  }
}

// afc_rt.h's AFC_RT_MAX_HARMONICS is 32: 32 harmonics are written, 33 refused.
TEST(ControllerHeader, RefusesMoreHarmonicsThanAfcRtHolds) {
  afc::AfcConfig c = Design();
  c.harmonics.clear();
  for (int i = 1; i <= 32; ++i) c.harmonics.push_back({i, 1e-4, 0.0});
  EXPECT_EQ(MacroValue(afc::ControllerHeader(c, "p", ""), "P_HARMONICS"), 32.0);
  c.harmonics.push_back({33, 1e-4, 0.0});
  try {
    afc::ControllerHeader(c, "p", "");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at most 32 harmonics (AFC_RT_MAX_HARMONICS)"),
              std::string::npos)
        << e.what();
  }
}

TEST(IsCIdentifier, LettersDigitsAndUnderscoreNotLeadingDigit) {
  for (const char* ok : {"a", "_", "_9", "flapkit_afc", "A1_b2"})
    EXPECT_TRUE(afc::IsCIdentifier(ok)) << ok;
  for (const char* bad : {"", "9a", "a-b", "a b", "a.b", "\xc3\xa9t\xc3\xa9"}) {
    EXPECT_FALSE(afc::IsCIdentifier(bad)) << bad;
  }
}

}  // namespace
}  // namespace controller_header_test
}  // namespace flapkit_test
